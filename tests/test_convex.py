"""The convex warm-start stage on the small smoke problem: the exact discretisation, the
linearised model against the nonlinear forward simulation, the QP and the breakpoint fit,
and the hook in optimise()."""

from pathlib import Path

import numpy as np
import pytest

from seqopt.optimise import convex as cv
from seqopt.physics import profiles
from seqopt.schema.problem import load_problem
from seqopt.schema.schedule import DriveProfile, Schedule
from seqopt.simulate import compile_model, simulate

SMOKE = Path(__file__).parent / "data" / "smoke_problem.toml"
ELEMENTS = 16
STEP_S = 0.5


@pytest.fixture(scope="module")
def smoke():
    lp = load_problem(SMOKE)
    compiled = {case: compile_model(lp.model, case, ELEMENTS) for case in lp.problem.loading}
    return lp, compiled


@pytest.fixture(scope="module")
def convex_start(smoke):
    lp, compiled = smoke
    return cv.convex_warm_start(lp, compiled, interval_s=STEP_S)


def test_discretisation_matches_casadi_integration_of_the_linear_system(smoke):
    import casadi as ca

    _lp, compiled = smoke
    lin = cv.linearise_case(compiled["full"])
    Ad, Bd, cd = cv.discretise(lin.A, lin.B, lin.c, STEP_S)
    rng = np.random.default_rng(1)
    z0 = rng.normal(size=lin.n_z) * 0.01
    a = rng.uniform(0.0, 1.0, size=lin.n_drives)
    z = ca.SX.sym("z", lin.n_z)
    u = ca.SX.sym("u", lin.n_drives)
    rhs = ca.mtimes(ca.DM(lin.A), z) + ca.mtimes(ca.DM(lin.B), u) + ca.DM(lin.c)
    F = ca.integrator("lin", "cvodes", {"x": z, "p": u, "ode": rhs}, 0.0, STEP_S,
                      {"reltol": 1e-12, "abstol": 1e-12})
    z_cvodes = np.array(F(x0=z0, p=a)["xf"]).ravel()
    z_exact = Ad @ z0 + Bd @ a + cd
    assert np.max(np.abs(z_exact - z_cvodes)) <= 1e-8 * max(1.0, np.max(np.abs(z_cvodes)))


@pytest.mark.parametrize("breakpoints_s", [(0.0, 1.0, 2.0, 8.0), (1.0, 2.0, 3.0, 7.0)])
def test_linearised_model_reproduces_forward_tensions(smoke, breakpoints_s):
    """Linear S-curves with breakpoints on the grid: piecewise-linear speeds, which the
    linear model takes exactly, so the difference is the linearisation alone (drag held at
    its running value, also while the belt is at rest). Measured: the largest tension
    error is 5 % (T0 = 0) and 6.5 % (T0 = 1 s) of the largest tension swing, the peak
    within 1 %."""
    lp, _ = smoke
    K = len(lp.model.drives)
    Ts, settle = lp.problem.start.duration_s, lp.problem.decision.settle_s
    vc, v = lp.problem.start.creep_speed_m_s, lp.speed_m_s
    sched = Schedule(drives=[DriveProfile(name=d.name, T0_s=breakpoints_s[0],
                                          T1_s=breakpoints_s[1], T2_s=breakpoints_s[2],
                                          Tf_s=breakpoints_s[3], Ts_s=Ts, creep_speed_m_s=vc,
                                          speed_m_s=v, shape="linear")
                             for d in lp.model.drives_in_running_order()])
    c = compile_model(lp.model, "full", ELEMENTS, shapes=("linear",) * K)
    fwd = simulate(lp.model, sched, "full", compiled=c, settle_s=settle)
    lin = cv.linearise_case(c)
    N = int(round((Ts + settle) / STEP_S))
    R = cv.sampled_responses(lin, STEP_S, N, substeps=2)
    grid = np.arange(N + 1) * STEP_S
    speed = profiles.start_speed_m_s(grid, *breakpoints_s, vc, v, "linear")
    acc = np.tile(np.diff(speed) / STEP_S, (K, 1))          # (drive, interval)
    M, m = R.tension
    lin_T = (M @ acc.T.ravel() + m).reshape(len(R.t_sample_s), -1)
    fwd_T = np.column_stack([np.interp(R.t_sample_s, fwd.t_s, fwd.element_tension_N[:, e])
                             for e in range(lin_T.shape[1])])
    swing = np.max(np.abs(fwd_T - c.dyn.rest_tension_N))
    assert swing > 0.1 * lp.model.takeup.span_tension_at_rest_N  # a start worth the name
    assert np.max(np.abs(lin_T - fwd_T)) <= 0.08 * swing
    assert abs(lin_T.max() - fwd.element_tension_N.max()) <= 0.02 * fwd.element_tension_N.max()


def test_qp_solves_with_monotone_speeds_to_running_speed(smoke, convex_start):
    lp, _ = smoke
    cs = convex_start
    assert cs.status.startswith("optimal")
    v = lp.speed_m_s
    i_ts = int(round(lp.problem.start.duration_s / (cs.t_grid_s[1] - cs.t_grid_s[0])))
    assert np.all(np.diff(cs.qp_speed_m_s, axis=1) >= -1e-9)
    assert np.allclose(cs.qp_speed_m_s[:, i_ts:], v, atol=1e-6)
    assert np.all(cs.qp_speed_m_s[:, 0] == 0.0)


def test_fitted_schedule_has_equal_displacement_and_ordered_breakpoints(smoke, convex_start):
    lp, _ = smoke
    d = lp.problem.decision
    Ts = lp.problem.start.duration_s
    dist = np.array([p.distance_m() for p in convex_start.schedule.drives])
    assert (dist.max() - dist.min()) / dist.max() < 1e-4  # 1 ms rounding of the breakpoints
    for p in convex_start.schedule.drives:
        assert 0.0 <= p.T0_s <= 0.5 * Ts + 1e-9
        assert p.T1_s - p.T0_s >= d.min_ramp_s - 1e-3
        assert p.T2_s >= p.T1_s
        assert p.Tf_s - p.T2_s >= d.min_s_curve_s - 1e-3
        assert p.Tf_s <= p.Ts_s == Ts


def test_convex_start_beats_the_concurrent_start_in_forward_simulation(smoke, convex_start):
    """Measured 125 kN against 137 kN."""
    lp, compiled = smoke
    settle = lp.problem.decision.settle_s
    peak = simulate(lp.model, convex_start.schedule, "full", compiled=compiled["full"],
                    settle_s=settle).element_tension_N.max()
    ref = simulate(lp.model, lp.reference_schedule(), "full", compiled=compiled["full"],
                   settle_s=settle).element_tension_N.max()
    assert peak < 0.97 * ref


def test_optimise_from_the_convex_warm_start_verifies():
    from seqopt.optimise.solve import optimise

    lp = load_problem(SMOKE)
    res = optimise(lp, ELEMENTS, coarse_elements=ELEMENTS, warm_start="convex")
    assert res.warm_start == "convex"
    assert res.verification["passed"], res.verification["mismatches"]


def test_unknown_warm_start_is_refused():
    from seqopt.optimise.solve import optimise

    with pytest.raises(ValueError, match="warm_start"):
        optimise(load_problem(SMOKE), ELEMENTS, coarse_elements=ELEMENTS, warm_start="magic")
