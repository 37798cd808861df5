"""Controlled stops: the [stop] table, the steady running state a stop begins in, the stop
strategies, and the optimiser on stop problems (verified by forward simulation and held
against the stop strategies on every loading case)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from seqopt.errors import InputError
from seqopt.limits import check_limits
from seqopt.optimise.objective import objective_of_runs
from seqopt.optimise.solve import optimise
from seqopt.optimise.transcription import breakpoint_rows
from seqopt.report.compare import compare, run_comparison
from seqopt.schema.problem import load_problem
from seqopt.simulate import compile_model, running_state, simulate
from seqopt.statics import steady_tensions
from seqopt.strategies import sequenced_stop_schedule

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
POUCH_STOP = ROOT / "problems" / "robinson2016_pouch_1km_stop.toml"
DOWNHILL_STOP = ROOT / "problems" / "example_downhill_regenerative_stop.toml"
# the small versions of the shipped stop problems (the full-size ones are benchmarks)
SMALL = {"pouch": (POUCH_STOP, 16), "downhill": (DOWNHILL_STOP, 20)}


@pytest.fixture(scope="module", params=sorted(SMALL))
def solved(request):
    path, elements = SMALL[request.param]
    problem = load_problem(path)
    res = optimise(problem, elements)
    comp = compare(problem, elements=elements, progress=False)
    return problem, elements, res, comp


def test_stop_optimum_is_verified_by_forward_simulation(solved):
    problem, elements, res, _comp = solved
    assert problem.kind == "stop"
    assert res.schedule.kind == "stop"
    assert res.verification["passed"], res.verification["mismatches"]
    for r in res.results:
        assert r.mesh.n_elements == elements
        assert r.event == "stop"
        # every drive travels the same distance from the stop command to standstill
        assert np.ptp(r.drive_distance_m[-1]) < 1e-3 * r.drive_distance_m[-1].max()
        # and is at rest from its stop's end on
        assert np.abs(r.drive_speed_m_s[r.t_s >= r.start_end_s]).max() < 1e-6


def test_stop_optimum_against_the_stop_strategies_on_every_case(solved):
    problem, elements, res, comp = solved
    assert set(comp.labels) == {"concurrent-stop", "sequenced-stop"}
    tol = problem.problem.solver.limit_tolerance
    lo, hi = problem.travel_bounds_m
    top = problem.speed_m_s + problem.problem.stop.overrun_allowance_m_s
    rows = breakpoint_rows(res.schedule)
    for r in res.results:
        case = r.mesh.loading
        assert not r.slack["occurred"]
        assert r.node_speed_m_s.max() <= top * (1 + tol)
        span = hi - lo
        assert lo - tol * span <= r.takeup_travel_m.min() <= r.takeup_travel_m.max() \
            <= hi + tol * span
        assert not check_limits(problem, r, tolerance=tol)
        peak = r.element_tension_N.max()
        for run in comp.runs_for(case):
            meets = not check_limits(problem, run.result, tolerance=tol)
            if meets and problem.problem.objective.stop_time == 0:
                # the objective is the peak tension alone: no strategy that meets the
                # limits has a lower one (the collocation's peak is 0.2 % from the run's)
                assert peak <= run.result.element_tension_N.max() * 1.002, (case, run.label)
    found = objective_of_runs(problem, res.results, rows)
    for label in comp.labels:
        runs = [comp.run(label, c) for c in problem.problem.loading]
        if all(not check_limits(problem, x.result, tolerance=tol) for x in runs):
            value = objective_of_runs(problem, [x.result for x in runs],
                                      breakpoint_rows(runs[0].schedule))
            assert found <= value * 1.002, label


def test_running_state_is_steady_and_matches_the_statics():
    problem = load_problem(POUCH_STOP)
    c = compile_model(problem.model, "full", 16)
    y = running_state(c, problem.speed_m_s)
    T = np.asarray(c.out_held(y, np.full(5, 5.0), np.zeros(5))[0]).ravel()
    static = steady_tensions(c.mesh).element_tension_N
    assert np.abs(T - static).max() < 1e-3 * static.max()
    # a stop that keeps running for 5 s first: nothing moves off the running state
    ref = problem.reference_schedule()
    late = ref.model_copy(update={"drives": [d.model_copy(update={"Tf_s": 15.0, "T2_s": 4.0})
                                             for d in ref.drives]})
    r = simulate(problem.model, late, "full", event="stop", compiled=c, settle_s=1.0)
    early = r.t_s <= 5.0
    assert np.abs(r.element_tension_N[early] - r.element_tension_N[0]).max() < 1e-3
    assert np.abs(r.node_speed_m_s[early] - 5.0).max() < 1e-9
    assert r.node_speed_m_s[-1].max() < 1e-6


def test_stop_schedule_must_run_as_a_stop():
    problem = load_problem(POUCH_STOP)
    with pytest.raises(InputError, match="event 'stop'") as err:
        simulate(problem.model, problem.reference_schedule(), "full", event="start",
                 elements=8)
    assert err.value.field == "kind"


def test_sequenced_stop_delays_each_drive_and_keeps_equal_displacement():
    problem = load_problem(POUCH_STOP)
    ref = problem.reference_schedule()
    delays = [0.5, 0.25, 0.75, 1.0]
    seq = sequenced_stop_schedule(ref, delays)
    rows = breakpoint_rows(seq)         # instants from the stop command
    offsets = np.cumsum(delays[::-1])[::-1]
    assert np.allclose(rows[:, 0], np.r_[offsets, 0.0])     # slowing down begins later
    assert np.allclose(rows[:, 2:], breakpoint_rows(ref)[:, 2:])  # creep and rest alike
    dist = [d.distance_m() for d in seq.drives]
    assert np.ptp(dist) < 1e-9 and abs(dist[0] - ref.drives[0].distance_m()) < 1e-9
    with pytest.raises(InputError, match="delays"):
        sequenced_stop_schedule(ref, [9.0, 9.0, 9.0, 9.0])


def test_compare_refuses_a_start_schedule_for_a_stop_problem(tmp_path):
    problem = load_problem(POUCH_STOP)
    start = load_problem(ROOT / "problems" / "robinson2016_pouch_1km.toml").reference_schedule()
    with pytest.raises(InputError, match="kind"):
        run_comparison(problem, {"a start": start}, elements=8, progress=False)
    stop = problem.reference_schedule()
    path = tmp_path / "stop.json"
    path.write_text(json.dumps(stop.model_dump(mode="json")))
    comp = compare(problem, [], [path], elements=8, progress=False)
    assert comp.labels == ["stop"] and comp.as_dict()["kind"] == "stop"


def test_problem_with_start_and_stop_optimises_the_start_unless_asked(tmp_path):
    start = (ROOT / "problems" / "robinson2016_pouch_1km.toml").read_text()
    stop = POUCH_STOP.read_text()
    table = stop[stop.index("[stop]"):stop.index("[limits]")]
    path = tmp_path / "both.toml"
    path.write_text(start.replace("[limits]", table + "[limits]").replace(
        'model = "robinson2016_pouch_1km"', f'model = "{ROOT}/models/robinson2016_pouch_1km.toml"'))
    both = load_problem(path)
    assert both.kind == "start" and both.reference_schedule().kind == "start"
    assert both.for_stop().kind == "stop"
    assert both.for_stop().reference_schedule().kind == "stop"
    assert both.for_stop().motion.duration_s == 20.0


def _stop_problem(tmp_path, old, new):
    text = POUCH_STOP.read_text()
    assert old in text
    path = tmp_path / "p.toml"
    path.write_text(text.replace(old, new, 1).replace(
        'model = "robinson2016_pouch_1km"', f'model = "{ROOT}/models/robinson2016_pouch_1km.toml"'))
    return path


@pytest.mark.parametrize("old,new,field", [
    ("duration_s = 20.0 ", "duraton_s = 20.0 ", "stop.duraton_s"),
    ("duration_s = 20.0 ", "duration_s = 20.0\nmin_duration_s = 30.0 ", "stop.min_duration_s"),
    ("speed_m_s = 5.0", "speed_m_s = 6.0", "stop.speed_m_s"),
    ("creep_speed_m_s = 0.5 ", "creep_speed_m_s = 5.0 ", "stop.creep_speed_m_s"),
    ("duration_s = 20.0 ", "duration_s = 20.0\nmax_delay_s = 18.0 ", "stop.max_delay_s"),
    ("duration_s = 20.0 ", "duration_s = 3.0 ", "stop.duration_s"),
    ("duration_s = 20.0 ", "duration_s = -1.0 ", "stop.duration_s"),
    ("duration_s = 20.0 ", "duration_s = 20.0\nmin_tension_N = -5.0 ", "stop.min_tension_N"),
    ("duration_s = 20.0 ", "duration_s = 20.0\novershoot = 1.0 ", "stop.overshoot"),
    ("shape = \"harrison\"", "shape = \"cosine\"", "stop.shape"),
    ("[objective]", "[objective]\nstart_time = 1.0", "objective.start_time"),
    ("[decision]", "[decision]\nmax_T0_s = 3.0", "decision.max_T0_s"),
    ("[decision]", "[decision]\nmin_duration_s = 3.0", "decision.min_duration_s"),
    ("[stop]", "[stopp]", "stopp"),
])
def test_bad_stop_table_is_a_one_line_error_naming_the_field(tmp_path, old, new, field):
    path = _stop_problem(tmp_path, old, new)
    with pytest.raises(InputError) as err:
        load_problem(path)
    assert err.value.field == field
    assert "\n" not in str(err.value)


def test_stop_time_without_a_stop_is_refused(tmp_path):
    text = (ROOT / "problems" / "robinson2016_pouch_1km.toml").read_text()
    path = tmp_path / "p.toml"
    path.write_text(text.replace("[objective]", "[objective]\nstop_time = 1.0").replace(
        'model = "robinson2016_pouch_1km"', f'model = "{ROOT}/models/robinson2016_pouch_1km.toml"'))
    with pytest.raises(InputError, match="stop_time"):
        load_problem(path)


def test_cli_compare_a_stop_problem(tmp_path):
    from seqopt.cli import main

    assert main(["compare", str(POUCH_STOP), "--elements", "16", "--out",
                 str(tmp_path / "cmp"), "--quiet"]) == 0
    doc = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert doc["kind"] == "stop"
    assert {s["strategy"] for s in doc["strategies"]} == {"concurrent-stop", "sequenced-stop"}
    assert (tmp_path / "cmp" / "belt_speed_full.png").exists()
    md = (tmp_path / "cmp" / "comparison.md").read_text()
    assert md.startswith("# Stop strategies compared") and "stop from 5 m/s" in md
    assert "Belt speed during the stop" in md


def test_a_limit_broken_in_steady_running_is_refused_before_solving(tmp_path):
    # the loaded 1 km belt runs at up to about 108 kN: a 105 kN rating cannot be met
    path = _stop_problem(tmp_path, "max_tension_N = 200000.0", "max_tension_N = 105000.0")
    with pytest.raises(InputError, match="steady running") as err:
        optimise(load_problem(path), 8)
    assert err.value.field == "stop" and "max_tension" in str(err.value)


def test_cli_stop_flag_needs_a_stop_table(tmp_path, capsys):
    from seqopt.cli import main

    assert main(["optimise", str(ROOT / "problems" / "robinson2016_pouch_1km.toml"), "--stop",
                 "--out", str(tmp_path / "o"), "--quiet"]) != 0
    err = capsys.readouterr().err.strip()
    assert "stop: the problem has no [stop] table" in err and "\n" not in err
    assert not (tmp_path / "o" / "schedule.json").exists()


def test_overrun_and_brake_holding_are_checked_on_a_stop(tmp_path):
    """The loaded decline's concurrent stop: its belt overruns the running speed by about
    0.1 mm/s at the first waves (within the default allowance of 1 cm/s, not within 0),
    and at standstill the top drive holds about 160 kN, which a 100 kN brake cannot."""
    model = (ROOT / "models" / "example_downhill_regenerative.toml").read_text()
    assert "brake_force_N = 250000.0" in model
    (tmp_path / "weak_brake.toml").write_text(
        model.replace("brake_force_N = 250000.0", "brake_force_N = 100000.0"))
    text = DOWNHILL_STOP.read_text().replace('model = "example_downhill_regenerative"',
                                             'model = "weak_brake.toml"')
    (tmp_path / "p.toml").write_text(text)
    problem = load_problem(tmp_path / "p.toml")
    c = compile_model(problem.model, "full", 20)
    run = simulate(problem.model, problem.reference_schedule(), "full", event="stop",
                   compiled=c, settle_s=problem.problem.decision.settle_s)
    broken = {v.limit: v for v in check_limits(problem, run)}
    assert set(broken) == {"brake_holding"}
    hold = broken["brake_holding"]
    assert hold.where == "tail" and hold.time_s >= run.start_end_s
    assert 140e3 < abs(hold.value) < 200e3 and abs(hold.bound) == 100e3
    strict_text = text.replace("max_delay_s = 10.0",
                               "max_delay_s = 10.0\noverrun_allowance_m_s = 0.0")
    (tmp_path / "q.toml").write_text(strict_text)
    strict = load_problem(tmp_path / "q.toml")
    over = [v for v in check_limits(strict, run) if v.limit == "overrun"]
    assert over and 0 < over[0].value - 4.0 < 1e-3


def test_cli_optimise_writes_a_verified_stop_schedule(tmp_path):
    from seqopt.cli import main

    out = tmp_path / "o"
    assert main(["optimise", str(ROOT / "tests" / "data" / "smoke_stop_problem.toml"),
                 "--elements", "16", "--out", str(out), "--quiet"]) == 0
    sched = json.loads((out / "schedule.json").read_text())
    assert sched["kind"] == "stop" and sched["strategy"] == "optimised"
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["verification"]["passed"] and metrics["event"] == "stop"
    report = (out / "report.md").read_text()
    assert report.startswith("# Optimised stop") and "concurrent-stop" in report
    assert (out / "belt_speed_full.png").exists()


def test_site_conveyor_loaded_torque_decays_to_its_holding_value():
    """Section 5.4's trend on the 64 m site conveyor: after a controlled stop the loaded
    inclined belt's drive torque decays to a non-zero value (the force that holds the
    load on the incline, the model's holding force at rest), the empty belt's to about 0."""
    from seqopt.schema.problem import LoadedProblem
    from seqopt.schema.stop import StopSpec

    site = load_problem(ROOT / "problems" / "robinson2016_site_64m.toml")
    spec = StopSpec(duration_s=site.problem.start.duration_s)
    stop = LoadedProblem(site.problem.model_copy(update={"stop": spec}), site.model,
                         site.source).for_stop()
    ends = {}
    for case in ("full", "empty"):
        c = compile_model(stop.model, case)
        r = simulate(stop.model, stop.reference_schedule(), case, event="stop", compiled=c,
                     settle_s=5.0)
        hold = c.dyn.rest_drive_forces_N()[0]
        running, end = r.drive_traction_N[0, 0], r.drive_traction_N[-1, 0]
        assert abs(end - hold) < 0.01 * running, case
        ends[case] = (running, end)
    assert ends["full"][1] > 0.3 * ends["full"][0] > 0     # non-zero: it holds the load
    assert abs(ends["empty"][1]) < 0.01 * ends["full"][1]


@pytest.mark.slow
def test_controlled_downhill_stop_optimises_and_verifies():
    """The downhill route with master-slave drives (issue 17) stops optimised and
    verified on its model's mesh, with a peak no higher than its concurrent stop's on
    either loading case (its sequenced stop needs wave delays that the 75 m between its
    head drives cannot show on this mesh)."""
    problem = load_problem(ROOT / "problems" / "example_downhill_controlled_stop.toml")
    res = optimise(problem)
    assert res.verification["passed"], res.verification["mismatches"]
    comp = compare(problem, strategies=["concurrent-stop"], progress=False)
    for case in problem.problem.loading:
        conc = comp.run("concurrent-stop", case).result.element_tension_N.max()
        opt = next(r for r in res.results if r.mesh.loading == case).element_tension_N.max()
        assert opt <= conc * (1 + 1e-3)
