"""The optimiser on a small smoke problem (a few elements, two drives): it converges, its
optimum is verified by forward simulation, and failures are reported, not hidden."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seqopt.errors import ComputationError, InputError
from seqopt.optimise.collocation import radau_matrices
from seqopt.optimise.solve import optimise
from seqopt.schema.problem import load_problem

DATA = Path(__file__).parent / "data"
SMOKE = DATA / "smoke_problem.toml"


@pytest.fixture(scope="module")
def smoke():
    lp = load_problem(SMOKE)
    return lp, optimise(lp)


def test_radau_derivative_matrix_is_exact_on_polynomials():
    tau, C = radau_matrices(3)
    x = tau**3 - 2 * tau
    assert np.allclose(x @ C, 3 * tau**2 - 2)


def test_smoke_problem_converges_and_verifies(smoke):
    lp, res = smoke
    assert res.stages[-1].status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    v = res.verification
    assert v["passed"], v["mismatches"]
    assert v["peak_tension_mismatch"] < 0.02
    assert v["equal_displacement_spread"] < 1e-3
    # it beats the concurrent start it may have started from
    from seqopt.simulate import simulate

    ref = simulate(lp.model, lp.reference_schedule(), "full", settle_s=2.0)
    assert v["forward_peak_tension_N"] < ref.element_tension_N.max()


def test_breakpoints_in_order_and_within_ts(smoke):
    _lp, res = smoke
    for d in res.schedule.drives:
        assert 0 <= d.T0_s <= d.T1_s <= d.T2_s <= d.Tf_s <= d.Ts_s
        assert d.T1_s - d.T0_s >= 0.5 - 1e-3 and d.Tf_s - d.T2_s >= 2.0 - 1e-3


def test_no_convergence_is_an_error_naming_the_status():
    lp = load_problem(SMOKE)
    with pytest.raises(ComputationError) as info:
        optimise(lp, max_iter=2)
    assert "Maximum_Iterations_Exceeded" in str(info.value)
    assert "most violated" in str(info.value)


def test_infeasible_limits_are_refused_before_solving(tmp_path):
    text = SMOKE.read_text().replace("min_tension_N = 20000.0", "min_tension_N = 150000.0")
    text = text.replace('model = "smoke_pouch_2drive.toml"',
                        f'model = "{(DATA / "smoke_pouch_2drive.toml").as_posix()}"')
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(InputError) as info:
        optimise(load_problem(p))
    assert info.value.field == "limits.min_tension_N"


def conflicting_problem(tmp_path):
    """The smoke problem with drives that may pull almost nothing."""
    text = SMOKE.read_text().replace("takeup_margin_m = 0.5",
                                     "takeup_margin_m = 0.5\ntraction_utilisation = 0.02")
    text = text.replace('model = "smoke_pouch_2drive.toml"',
                        f'model = "{(DATA / "smoke_pouch_2drive.toml").as_posix()}"')
    p = tmp_path / "conflict.toml"
    p.write_text(text)
    return p


def test_conflicting_limits_make_ipopt_say_which(tmp_path):
    """Drives that may pull almost nothing cannot start a loaded belt: the solve fails and
    names the traction limit among the violated groups."""
    p = conflicting_problem(tmp_path)
    with pytest.raises(ComputationError) as info:
        optimise(load_problem(p), max_iter=150)
    assert "traction limit" in str(info.value)


def test_cli_optimise_writes_verified_outputs(tmp_path):
    out = tmp_path / "opt"
    r = subprocess.run([sys.executable, "-m", "seqopt.cli", "optimise", str(SMOKE), "--out",
                        str(out), "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    sched = json.loads((out / "schedule.json").read_text())
    assert sched["strategy"] == "optimised" and "objective_value" in sched
    met = json.loads((out / "metrics.json").read_text())
    assert met["verification"]["passed"] is True
    assert {"status", "iterations", "wall_time_s"} <= set(met["solver"])
    assert {"belt", "sections", "drives", "takeup"} <= set(met)
    report = (out / "report.md").read_text()
    assert "optimised" in report and "Verification" in report
    assert list(out.glob("*.png"))


def test_cli_optimise_failure_writes_no_schedule(tmp_path):
    p = conflicting_problem(tmp_path)
    out = tmp_path / "opt"
    r = subprocess.run([sys.executable, "-m", "seqopt.cli", "optimise", str(p), "--out", str(out),
                        "--quiet"], capture_output=True, text=True)
    assert r.returncode != 0
    assert len(r.stderr.strip().splitlines()) == 1 and "IPOPT" in r.stderr
    assert not (out / "schedule.json").exists()


def test_unknown_objective_term_is_one_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "seqopt.cli", "optimise", str(SMOKE),
                        "--objective", "peak_tensoin=1", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "unknown term 'peak_tensoin'" in r.stderr


def test_free_form_measures_what_breakpoints_leave():
    """The free-form parametrisation (acceleration per interval) has the breakpoint form
    as a special case up to the grid, so its optimum is no worse; the gap is what the
    breakpoint form leaves on the table."""
    from seqopt.optimise.solve import free_form_gap

    gap = free_form_gap(load_problem(SMOKE))
    assert gap["free"]["objective"] <= gap["breakpoints"]["objective"] * 1.001
    assert 0 <= gap["gap"] < 0.5
    # both optima ran forward: the free-form one on its own acceleration table
    for mode in ("breakpoints", "free"):
        g = gap[mode]
        assert g["forward_peak_tension_N"] == pytest.approx(g["peak_tension_N"], rel=0.02)
    assert gap["breakpoints"]["verified"]
    assert gap["forward_peak_gap"] == pytest.approx(gap["gap"], abs=0.02)


def test_reversal_limit_holds_between_collocation_points():
    """With a reversal limit, the first optimum reverses a drive between collocation
    points (forward run); the back-off rounds raise the floor there until the forward
    run keeps every drive above -5 % of its running traction."""
    from seqopt.limits import check_limits

    lp = load_problem(SMOKE)
    lp.problem = lp.problem.model_copy(update={"limits": lp.problem.limits.model_copy(
        update={"min_traction_fraction": -0.05})})
    res = optimise(lp)
    assert res.stages[0].backoff_rounds >= 1
    assert res.verification["passed"], res.verification["mismatches"]
    for r in res.results:
        assert not [v for v in check_limits(lp, r, tolerance=0.01)
                    if v.limit == "traction_reversal"]
    no_backoff = optimise(lp, backoff_rounds=0)
    assert not no_backoff.verification["passed"]


@pytest.mark.slow
def test_default_problem_meets_the_targets_of_its_issue():
    """The 1 km pouch problem on 200 elements (issue 5): converged and verified, equal
    displacement within 0.1 %, peak tension no higher than the concurrent start's, no
    drive below -5 % of its running traction, and the take-up's travel at most half the
    sequenced-breakaway start's; the strategies are simulated here on the same mesh."""
    from seqopt.simulate import compile_model, simulate
    from seqopt.strategies import make_schedule, wave_delays

    lp = load_problem("robinson2016_pouch_1km")
    res = optimise(lp)
    assert res.verification["passed"], res.verification["mismatches"]
    assert res.verification["elements"] == 200
    assert res.verification["equal_displacement_spread"] <= 1e-3
    settle = lp.problem.decision.settle_s
    delays = [d.travel_time_s for d in wave_delays(lp.model, lp.problem.loading[0], 200)]
    breakaway = make_schedule(lp.model, "sequenced-breakaway", delays,
                              lp.problem.start.duration_s)

    def travel(metrics):
        return max(abs(metrics["takeup"]["min_travel_m"]),
                   abs(metrics["takeup"]["max_travel_m"]))

    for r in res.results:
        case = r.mesh.loading
        compiled = compile_model(lp.model, case, 200)
        concurrent = simulate(lp.model, lp.reference_schedule(), case, compiled=compiled,
                              settle_s=settle).metrics()
        sequenced = simulate(lp.model, breakaway, case, compiled=compiled,
                             settle_s=settle).metrics()
        m = r.metrics()
        assert m["belt"]["max_tension_N"] <= concurrent["belt"]["max_tension_N"]
        for d in m["drives"]:
            assert d["min_traction_N"] >= -0.05 * abs(d["running_traction_N"]), d["name"]
        assert travel(m) <= 0.5 * travel(sequenced)
