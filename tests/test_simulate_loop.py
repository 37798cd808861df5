"""The simulator driven from a loop (a search over schedules, a sweep): its integrators
are built once per compiled model and serve every schedule, so memory stays flat and a
new schedule costs no more than a repeated one, and the results do not depend on what
the cache held before."""

import time
from pathlib import Path

import numpy as np
import pytest

from seqopt.schema.problem import load_problem
from seqopt.schema.schedule import schedule_of_breakpoints
from seqopt.simulate import compile_model, simulate

SMOKE = Path(__file__).parent / "data" / "smoke_problem.toml"


def _random_schedules(problem, n, seed=0):
    rng = np.random.default_rng(seed)
    Ts = problem.problem.start.duration_s
    names = [d.name for d in problem.model.drives]
    for _ in range(n):
        T0 = rng.uniform(0, 1.0, len(names))
        T1 = T0 + rng.uniform(0.5, 1.5, len(names))
        T2 = T1 + rng.uniform(0, 1.0, len(names))
        Tf = np.minimum(T2 + rng.uniform(2.0, 4.0, len(names)), Ts)
        yield schedule_of_breakpoints(problem.model.meta.name, names, np.c_[T0, T1, T2, Tf], Ts,
                                      problem.problem.start.creep_speed_m_s,
                                      problem.problem.start.speed_m_s, "harrison", "test")


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def test_memory_stays_flat_and_the_cache_bounded_over_many_schedules():
    problem = load_problem(SMOKE)
    compiled = compile_model(problem.model, "full", 6)
    schedules = list(_random_schedules(problem, 600))
    for s in schedules[:100]:
        simulate(problem.model, s, "full", compiled=compiled, settle_s=1.0)
    rss = _rss_bytes()
    for s in schedules[100:]:
        simulate(problem.model, s, "full", compiled=compiled, settle_s=1.0)
    assert len(compiled._integrators) <= compiled.integrator_cache
    # 500 more runs: the old per-grid cache grew by megabytes per run
    assert _rss_bytes() - rss < 60e6


def test_a_new_schedule_costs_no_more_than_a_repeated_one():
    problem = load_problem(SMOKE)
    compiled = compile_model(problem.model, "full", 6)
    schedules = list(_random_schedules(problem, 40, seed=1))
    simulate(problem.model, schedules[0], "full", compiled=compiled, settle_s=1.0)
    t = time.perf_counter()
    for s in schedules[1:]:
        simulate(problem.model, s, "full", compiled=compiled, settle_s=1.0)
    new = time.perf_counter() - t
    t = time.perf_counter()
    for _ in schedules[1:]:
        simulate(problem.model, schedules[0], "full", compiled=compiled, settle_s=1.0)
    repeated = time.perf_counter() - t
    assert new < 1.5 * repeated


def test_results_do_not_depend_on_the_cache():
    problem = load_problem(SMOKE)
    s = next(_random_schedules(problem, 1, seed=2))
    fresh = simulate(problem.model, s, "full", elements=6, settle_s=1.0)
    used = compile_model(problem.model, "full", 6)
    for other in _random_schedules(problem, 10, seed=3):
        simulate(problem.model, other, "full", compiled=used, settle_s=1.0)
    again = simulate(problem.model, s, "full", compiled=used, settle_s=1.0)
    assert np.array_equal(fresh.states, again.states)


def test_velocity_held_drives_stay_exactly_on_their_reference():
    """A velocity-held drive follows its reference speed and position exactly, through
    every acceleration step of a start and of a controlled stop (no drift of the
    integrated reference acceleration)."""
    from seqopt.physics import profiles

    problem = load_problem(SMOKE)
    compiled = compile_model(problem.model, "full", 6)
    assert all(compiled.dyn.velocity_controlled)
    for s in list(_random_schedules(problem, 3, seed=4)):
        start = simulate(problem.model, s, "full", compiled=compiled, settle_s=1.0)
        assert np.array_equal(start.drive_speed_m_s, start.drive_reference_m_s)
        for k, d in enumerate(s.drives):
            x = profiles.start_position_m(start.t_s, d.T0_s, d.T1_s, d.T2_s, d.Tf_s,
                                          d.creep_speed_m_s, d.speed_m_s, d.shape)
            assert np.max(np.abs(start.drive_distance_m[:, k] - x)) < 1e-9
        stop = simulate(problem.model, s, "full", compiled=compiled, event="stop", settle_s=1.0)
        assert np.max(np.abs(stop.drive_speed_m_s - stop.drive_reference_m_s)) < 1e-12
        Ts = s.duration_s
        for k, d in enumerate(s.drives):
            one_way = profiles.start_position_m(Ts, d.T0_s, d.T1_s, d.T2_s, d.Tf_s,
                                                d.creep_speed_m_s, d.speed_m_s, d.shape)
            assert stop.drive_distance_m[-1, k] == pytest.approx(
                2 * one_way + d.speed_m_s * 1.0, abs=1e-9)
