"""The drives' acceleration and jerk limits (``limits.max_acceleration_m_s2``,
``limits.max_jerk_m_s3``): the peaks of each profile shape against a numerical derivative
of the profile itself, the shortest ramp and S-curve that meet them, the forward check
that reports them, the optimiser that holds them, and problems that cannot."""

import math
from pathlib import Path

import numpy as np
import pytest

from seqopt.errors import InputError
from seqopt.limits import check_limits, profile_violations
from seqopt.optimise.solve import optimise
from seqopt.physics import profiles
from seqopt.schema.load import load_model, read_toml
from seqopt.schema.problem import LoadedProblem, Problem, load_problem

DATA = Path(__file__).parent / "data"
SMOKE = DATA / "smoke_problem.toml"
SHAPES = ["harrison", "nordell", "linear"]


def _profile_derivatives(T, vc, v, shape, n=200001):
    """Acceleration and jerk of the start profile by finite differences of its speed."""
    t = np.linspace(0.0, T[3] + 1.0, n)
    speed = profiles.start_speed_m_s(t, *T, vc, v, shape)
    acc = np.gradient(speed, t)
    return t, acc, np.gradient(acc, t)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("T, vc, v", [((0.0, 1.0, 3.0, 9.0), 0.5, 5.0),
                                      ((2.0, 2.0, 2.0, 6.0), 0.0, 4.0),
                                      ((0.5, 3.0, 4.0, 30.0), 0.3, 6.5)])
def test_peak_acceleration_matches_the_profiles_derivative(shape, T, vc, v):
    _t, acc, _jerk = _profile_derivatives(T, vc, v, shape)
    peak = max(profiles.ramp_acceleration_m_s2(T[0], T[1], vc),
               profiles.peak_s_curve_acceleration_m_s2(T[2], T[3], vc, v, shape))
    assert np.max(acc) == pytest.approx(peak, rel=2e-3)


@pytest.mark.parametrize("shape", ["harrison", "nordell"])
def test_peak_s_curve_jerk_matches_the_profiles_second_derivative(shape):
    T, vc, v = (0.0, 1.0, 3.0, 11.0), 0.5, 5.0
    t, _acc, jerk = _profile_derivatives(T, vc, v, shape)
    inside = (t > T[2] + 1e-3) & (t < T[3] - 1e-3)
    expected = profiles.peak_s_curve_jerk_m_s3(T[2], T[3], vc, v, shape)
    assert np.max(np.abs(jerk[inside])) == pytest.approx(expected, rel=5e-3)


def test_the_linear_s_curve_has_unbounded_jerk():
    assert math.isinf(profiles.s_curve_peak_jerk_rate("linear"))


@pytest.mark.parametrize("shape", ["harrison", "nordell"])
@pytest.mark.parametrize("a_max, j_max", [(0.2, None), (None, 0.05), (0.5, 0.08)])
def test_the_shortest_s_curve_meets_its_limits_with_equality(shape, a_max, j_max):
    vc, v = 0.4, 4.5
    d = profiles.shortest_s_curve_s(vc, v, shape, a_max, j_max)
    a = profiles.peak_s_curve_acceleration_m_s2(0.0, d, vc, v, shape)
    j = profiles.peak_s_curve_jerk_m_s3(0.0, d, vc, v, shape)
    reached = [a / a_max if a_max else 0.0, j / j_max if j_max else 0.0]
    assert max(reached) == pytest.approx(1.0, rel=1e-12)   # the binding limit, exactly
    assert all(r <= 1.0 + 1e-12 for r in reached)


def _problem(duration_s=None, **limits):
    data = read_toml(SMOKE)
    data["limits"].update(limits)
    if duration_s is not None:
        data["start"]["duration_s"] = duration_s
    problem = Problem.model_validate(data)
    return LoadedProblem(problem, load_model(DATA / data["model"]), str(SMOKE))


def test_limits_become_minimum_durations():
    problem = _problem(duration_s=60.0, max_acceleration_m_s2=0.25, max_jerk_m_s3=0.2)
    assert problem.shortest_ramp_s == pytest.approx(0.5 / 0.25)
    harrison = max(4.5 * math.pi / 2 / 0.25, math.sqrt(4.5 * math.pi**2 / 2 / 0.2))
    assert problem.shortest_s_curve_s() == pytest.approx(harrison)
    assert problem.shortest_s_curve_s("nordell") == pytest.approx(
        max(4.5 * 2 / 0.25, math.sqrt(4.5 * 4 / 0.2)))
    # without limits the decision's own minima stand
    plain = _problem()
    assert plain.shortest_ramp_s == 0.5 and plain.shortest_s_curve_s() == 2.0


@pytest.mark.parametrize("limits, field", [
    ({"max_acceleration_m_s2": 0.5}, "limits.max_acceleration_m_s2"),   # 14 s of S-curve in 8 s
    ({"max_jerk_m_s3": 0.2}, "limits.max_jerk_m_s3"),                   # 10.5 s of S-curve
    ({"max_acceleration_m_s2": 5.0, "max_jerk_m_s3": 0.3}, "limits.max_jerk_m_s3"),
])
def test_limits_that_cannot_fit_in_the_start_are_refused(limits, field):
    with pytest.raises(InputError) as err:
        _problem(**limits)
    assert err.value.field == field and "infeasible" in err.value.reason


def test_a_jerk_limit_with_the_linear_s_curve_is_refused():
    data = read_toml(SMOKE)
    data["limits"]["max_jerk_m_s3"] = 5.0
    data["start"]["shape"] = "linear"
    with pytest.raises(InputError) as err:
        LoadedProblem(Problem.model_validate(data), load_model(DATA / data["model"]),
                      str(SMOKE))
    assert err.value.field == "limits.max_jerk_m_s3" and "unbounded" in err.value.reason


def test_the_forward_check_reports_a_profile_above_its_limits():
    problem = _problem(max_acceleration_m_s2=1.0, max_jerk_m_s3=0.5)
    sched = problem.reference_schedule()
    found = {(v.limit, v.where) for v in profile_violations(problem, sched)}
    peak = max(profiles.peak_s_curve_acceleration_m_s2(d.T2_s, d.Tf_s, d.creep_speed_m_s,
                                                       d.speed_m_s, d.shape)
               for d in sched.drives)
    assert peak > 1.0  # the concurrent start accelerates harder than the limit
    assert {v for v, _ in found} == {"max_acceleration", "max_jerk"}
    assert {w for _, w in found} == {d.name for d in sched.drives}
    # and a looser limit passes
    assert not profile_violations(_problem(max_acceleration_m_s2=10.0), sched)


@pytest.fixture(scope="module")
def limited():
    problem = _problem(max_acceleration_m_s2=1.2)
    return problem, optimise(problem)


def test_the_optimiser_holds_the_acceleration_limit(limited):
    problem, res = limited
    assert res.verification["passed"], res.verification["mismatches"]
    for d in res.schedule.drives:
        a = max(profiles.ramp_acceleration_m_s2(d.T0_s, d.T1_s, d.creep_speed_m_s),
                profiles.peak_s_curve_acceleration_m_s2(d.T2_s, d.Tf_s, d.creep_speed_m_s,
                                                        d.speed_m_s, d.shape))
        assert a <= 1.2 * (1 + 1e-3)  # IPOPT holds the rows to its tolerance
    assert not [v for r in res.results for v in check_limits(problem, r, tolerance=0.01)]


def test_the_acceleration_limit_binds_on_the_smoke_problem(limited):
    """Without the limit the smoke optimum accelerates harder: the test above is not
    passed by a limit that is never reached."""
    free = optimise(load_problem(SMOKE))
    peak = max(profiles.peak_s_curve_acceleration_m_s2(d.T2_s, d.Tf_s, d.creep_speed_m_s,
                                                       d.speed_m_s, d.shape)
               for d in free.schedule.drives)
    assert peak > 1.2
