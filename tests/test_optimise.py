"""The optimiser on a small smoke problem (a few elements, two drives): it converges, its
optimum is verified by forward simulation, its mesh follows the breakpoints, and
failures are reported, not hidden."""

import importlib
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from seqopt.errors import ComputationError, InputError
from seqopt.optimise.solve import optimise
from seqopt.optimise.transcription import (PhaseMesh, StartNLP, breakpoint_rows,
                                           radau_matrices)
from seqopt.schema.problem import load_problem
from seqopt.simulate import compile_model, simulate

DATA = Path(__file__).parent / "data"
SMOKE = DATA / "smoke_problem.toml"


@pytest.fixture(scope="module")
def smoke():
    problem = load_problem(SMOKE)
    return problem, optimise(problem)


def test_radau_derivative_matrix_is_exact_on_polynomials():
    tau, C = radau_matrices(3)
    x = tau**3 - 2 * tau
    assert np.allclose(x @ C, 3 * tau**2 - 2)


def test_smoke_problem_converges_and_verifies(smoke):
    problem, res = smoke
    assert res.rounds[-1].status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    v = res.verification
    assert v["passed"], v["mismatches"]
    assert v["peak_tension_mismatch"] < 0.02
    assert v["equal_displacement_spread"] < 1e-3
    # it beats the concurrent start it may have started from
    ref = simulate(problem.model, problem.reference_schedule(), "full", settle_s=2.0)
    assert v["forward_peak_tension_N"] < ref.element_tension_N.max()


def test_breakpoints_in_order_and_within_ts(smoke):
    _lp, res = smoke
    for d in res.schedule.drives:
        assert 0 <= d.T0_s <= d.T1_s <= d.T2_s <= d.Tf_s <= d.Ts_s
        assert d.T1_s - d.T0_s >= 0.5 - 1e-3 and d.Tf_s - d.T2_s >= 2.0 - 1e-3


def _nlp_for(problem, schedule, elements=8):
    compiled = [compile_model(problem.model, case, elements) for case in problem.problem.loading]
    opt = problem.problem.solver
    T = breakpoint_rows(schedule)
    Ts = problem.problem.start.duration_s
    mesh = PhaseMesh.from_breakpoints(T, Ts, Ts + problem.problem.decision.settle_s, opt.interval_s)
    return StartNLP(problem, compiled, mesh, schedule, opt), T


def test_no_interval_straddles_a_breakpoint():
    """Every breakpoint of every drive is a phase boundary, at any breakpoints: the points
    of a phase lie between its two boundaries, and each drive's profile segment there is
    the one its breakpoints say."""
    from seqopt.physics import profiles

    problem = load_problem(SMOKE)
    nlp, T = _nlp_for(problem, problem.reference_schedule())
    rng = np.random.default_rng(3)
    for _ in range(5):
        # breakpoints in the mesh's order, anywhere
        values = np.sort(rng.uniform(0, problem.problem.start.duration_s, len(nlp.mesh.order)))
        Tr = np.zeros_like(T)
        for (k, j), value in zip(nlp.mesh.order, values):
            Tr[k, j] = value
        B = np.array(nlp.mesh.boundaries(Tr))
        t = nlp.point_times(Tr)
        assert np.all(t >= B[nlp.col_phase] - 1e-12) and np.all(t <= B[nlp.col_phase + 1] + 1e-12)
        for p, segs in enumerate(nlp.segments):
            tp = t[nlp.col_phase == p]
            for k, seg in enumerate(segs):
                bounds = [0.0, *Tr[k], np.inf]
                i = profiles.PROFILE_SEGMENTS.index(seg)
                assert np.all(tp >= bounds[i] - 1e-9) and np.all(tp <= bounds[i + 1] + 1e-9)


def test_tied_breakpoints_share_one_boundary_and_one_variable():
    """Drives started alike (the concurrent start) share each breakpoint's boundary: one
    variable per group, no zero-length phases, no equal-displacement row between drives
    that move alike; with ``tie_s`` 0 every breakpoint has its own."""
    problem = load_problem(SMOKE)
    sched = problem.reference_schedule()
    T = breakpoint_rows(sched)
    K = T.shape[0]
    Ts = problem.problem.start.duration_s
    compiled = [compile_model(problem.model, case, 8) for case in problem.problem.loading]
    opt = problem.problem.solver
    for tie_s, groups in ((1e-3, 4), (0.0, 4 * K)):
        mesh = PhaseMesh.from_breakpoints(T, Ts, Ts + 2.0, opt.interval_s, tie_s=tie_s)
        assert len(mesh.groups) == groups and mesh.n_phases == groups + 2
        assert sorted(mesh.order) == sorted((k, j) for k in range(K) for j in range(4))
        nlp = StartNLP(problem, compiled, mesh, sched, opt)
        assert nlp._slice("breakpoints").stop - nlp._slice("breakpoints").start == groups
        w0 = nlp.initial_guess(sched, [simulate(problem.model, sched, c, compiled=m, settle_s=2.0)
                                       for c, m in zip(problem.problem.loading, compiled)])
        assert np.allclose(nlp.breakpoints_of(w0), T)
        rows = sum(b - a for a, b in nlp.groups.get("equal displacement", []))
        assert rows == (0 if tie_s else K - 1)
    # breakpoints further apart than tie_s are not tied
    T2 = T.copy()
    T2[1, 1] += 0.01
    mesh = PhaseMesh.from_breakpoints(T2, Ts, Ts + 2.0, opt.interval_s, tie_s=1e-3)
    assert len(mesh.groups) == 5


def test_elastic_limits_make_a_broken_warm_start_feasible(tmp_path):
    """A warm start that breaks a limit starts IPOPT feasible: each limit's slack is set
    just above its violation there, so every limit row holds; with ``elastic_weight`` 0
    there are no slacks."""
    p = _problem_with(tmp_path, "min_tension_N = 20000.0", "min_tension_N = 75000.0")
    problem = load_problem(p)
    sched = problem.reference_schedule()
    compiled = [compile_model(problem.model, case, 8) for case in problem.problem.loading]
    runs = [simulate(problem.model, sched, c, compiled=m, settle_s=2.0)
            for c, m in zip(problem.problem.loading, compiled)]
    from seqopt.limits import check_limits
    assert any(v.limit == "min_tension" for v in check_limits(problem, runs[0]))
    nlp, _ = _nlp_for(problem, sched)
    import casadi as ca
    w0 = nlp.with_slacks(nlp.project(nlp.initial_guess(sched, runs)))
    g = ca.Function("g", [nlp.nlp()["x"], nlp.P_sym], [nlp.nlp()["g"]])(w0, nlp.parameters())
    viol = nlp.violations(np.asarray(g))
    assert all(v <= 1e-9 for name, v in viol.items() if name.endswith("limit")), viol
    given = {k: v for k, v in nlp.slack_values(w0).items() if k.startswith("min_tension slack (full")}
    assert len(given) == 1 and next(iter(given.values())) > 0.01
    problem.problem = problem.problem.model_copy(update={"solver": problem.problem.solver.model_copy(
        update={"elastic_weight": 0.0})})
    nlp, _ = _nlp_for(problem, sched)
    assert nlp.slack_values(w0[:0]) == {}


def test_limits_are_imposed_between_the_collocation_points():
    """Each interval has ``limit_points`` extra points for the path limits, and each phase
    its start; more extra points mean more limit rows, not more variables."""
    problem = load_problem(SMOKE)
    sched = problem.reference_schedule()
    sizes = {}
    for m in (0, 1, 3):
        problem.problem = problem.problem.model_copy(update={"solver": problem.problem.solver.model_copy(
            update={"limit_points": m})})
        nlp, _ = _nlp_for(problem, sched)
        assert nlp.n_ext == m * nlp.n_intervals + nlp.mesh.n_phases
        sizes[m] = nlp.size()
    assert sizes[0]["variables"] == sizes[1]["variables"] == sizes[3]["variables"]
    assert sizes[0]["constraints"] < sizes[1]["constraints"] < sizes[3]["constraints"]


def test_identical_input_gives_an_identical_schedule(smoke):
    problem, res = smoke
    again = optimise(load_problem(SMOKE))
    assert again.schedule.model_dump() == res.schedule.model_dump()


def test_no_convergence_is_an_error_naming_the_status():
    problem = load_problem(SMOKE)
    opt = problem.problem.solver.model_copy(update={"max_iter": 2})
    with pytest.raises(ComputationError) as info:
        optimise(problem, options=opt)
    assert "Maximum_Iterations_Exceeded" in str(info.value)
    assert "most violated" in str(info.value)


def _problem_with(tmp_path, old, new, name="p.toml"):
    text = SMOKE.read_text().replace(old, new)
    text = text.replace('model = "smoke_pouch_2drive.toml"',
                        f'model = "{(DATA / "smoke_pouch_2drive.toml").as_posix()}"')
    p = tmp_path / name
    p.write_text(text)
    return p


def test_infeasible_limits_are_refused_before_solving(tmp_path):
    p = _problem_with(tmp_path, "min_tension_N = 20000.0", "min_tension_N = 150000.0")
    with pytest.raises(InputError) as info:
        optimise(load_problem(p))
    assert info.value.field == "limits.min_tension_N"


def conflicting_problem(tmp_path):
    """The smoke problem with drives that may pull almost nothing, and an iteration budget
    that ends IPOPT's hopeless search in seconds."""
    text = SMOKE.read_text().replace("takeup_margin_m = 0.5",
                                     "takeup_margin_m = 0.5\ntraction_utilisation = 0.02")
    text = text.replace("[decision]", "[solver]\nmax_iter = 40\n\n[decision]")
    text = text.replace('model = "smoke_pouch_2drive.toml"',
                        f'model = "{(DATA / "smoke_pouch_2drive.toml").as_posix()}"')
    p = tmp_path / "conflict.toml"
    p.write_text(text)
    return p


def test_conflicting_limits_make_ipopt_say_which(tmp_path):
    """Drives that may pull almost nothing cannot start a loaded belt: the solve fails and
    names the traction limit among the violated groups."""
    p = conflicting_problem(tmp_path)
    problem = load_problem(p)
    with pytest.raises(ComputationError) as info:
        optimise(problem)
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
    assert {"status", "iterations", "wall_time_s", "rounds"} <= set(met["solver"])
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


@pytest.mark.parametrize("args, needle", [
    (["--objective", "peak_tensoin=1"], "unknown term 'peak_tensoin'"),
    (["--solver", "interval=0.5"], "unknown option 'interval'"),
    (["--solver", "interval_s"], "is not KEY=VALUE"),
    (["--solver", "interval_s=fast"], "interval_s"),
    (["--solver", "interval_s=nan"], "interval_s"),
    (["--solver", "degree=0"], "degree"),
    (["--solver", "linear_solver=magic"], "linear_solver"),
])
def test_bad_optimise_flags_are_one_line(tmp_path, args, needle):
    r = subprocess.run([sys.executable, "-m", "seqopt.cli", "optimise", str(SMOKE), *args,
                        "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert r.returncode != 0 and needle in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_solver_table_in_the_problem_file_is_read(tmp_path):
    p = _problem_with(tmp_path, "[decision]", "[solver]\ninterval_s = 0.5\nlimit_points = 2\n\n"
                                              "[decision]")
    problem = load_problem(p)
    assert problem.problem.solver.interval_s == 0.5 and problem.problem.solver.limit_points == 2
    bad = _problem_with(tmp_path, "[decision]", "[solver]\nintervals = 3\n\n[decision]", "b.toml")
    with pytest.raises(InputError):
        load_problem(bad)


def test_interrupt_ends_optimise_with_130_and_writes_nothing(tmp_path):
    out = tmp_path / "opt"
    proc = subprocess.Popen([sys.executable, "-m", "seqopt.cli", "optimise", str(SMOKE),
                             "--out", str(out), "--quiet", "--solver", "interval_s=0.1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(6.0)
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.slow
def test_default_problem_meets_the_targets_of_its_issue():
    """The 1 km pouch problem on 200 elements, on each of its loading cases: converged and
    verified, equal displacement within 0.1 %, and on every loading case: peak tension no
    higher than the concurrent start's, no drive below -5 % of its running traction, and
    the take-up's travel at most half the sequenced-breakaway start's; the strategies are
    simulated here on the same mesh."""
    from seqopt.strategies import make_schedule, wave_delays

    problem = load_problem("robinson2016_pouch_1km")
    res = optimise(problem)
    assert res.verification["passed"], res.verification["mismatches"]
    assert res.verification["elements"] == 200
    assert res.verification["equal_displacement_spread"] <= 1e-3
    settle = problem.problem.decision.settle_s
    delays = [d.travel_time_s for d in wave_delays(problem.model, problem.problem.loading[0], 200)]
    breakaway = make_schedule(problem.model, "sequenced-breakaway", delays,
                              problem.problem.start.duration_s)

    def travel(metrics):
        return max(abs(metrics["takeup"]["min_travel_m"]),
                   abs(metrics["takeup"]["max_travel_m"]))

    assert {r.mesh.loading for r in res.results} == set(problem.problem.loading)
    for r in res.results:
        case = r.mesh.loading
        compiled = compile_model(problem.model, case, 200)
        concurrent = simulate(problem.model, problem.reference_schedule(), case, compiled=compiled,
                              settle_s=settle).metrics()
        sequenced = simulate(problem.model, breakaway, case, compiled=compiled,
                             settle_s=settle).metrics()
        m = r.metrics()
        assert m["belt"]["max_tension_N"] <= concurrent["belt"]["max_tension_N"]
        for d in m["drives"]:
            assert d["min_traction_N"] >= -0.05 * abs(d["running_traction_N"]), d["name"]
        assert travel(m) <= 0.5 * travel(sequenced)


def test_each_listed_shape_is_tried_and_the_best_stands(tmp_path):
    p = _problem_with(tmp_path, "[decision]", '[decision]\nshapes = ["harrison", "linear"]')
    res = optimise(load_problem(p))
    assert res.verification["passed"]
    shapes = {d.shape for d in res.schedule.drives}
    assert len(shapes) == 1
    (other,) = {"harrison", "linear"} - shapes
    assert any(n.startswith(f"shape {other}:") for n in res.notes)
    value = float(next(n for n in res.notes if n.startswith(f"shape {other}:"))
                  .split("objective ")[1].split(",")[0])
    assert res.objective_value <= value


def test_element_shifts_carry_the_fine_mesh_margin_to_the_coarse_points():
    """At the schedule they are measured on, the coarse NLP's shifted margin at each point
    is no larger than the fine mesh's worst margin around it, the shifts are never
    negative, and a limit where the coarse mesh is the tighter one gets none."""
    from seqopt.limits import path_limits, signals_of_run
    from seqopt.optimise.solve import element_shifts
    from seqopt.optimise.transcription import point_layout

    problem = load_problem(SMOKE)
    opt = problem.problem.solver
    sched = problem.reference_schedule()
    coarse = [simulate(problem.model, sched, c, elements=8, settle_s=2.0) for c in problem.problem.loading]
    fine = [simulate(problem.model, sched, c, elements=24, settle_s=2.0) for c in problem.problem.loading]
    T = breakpoint_rows(sched)
    Ts = problem.problem.start.duration_s
    mesh = PhaseMesh.from_breakpoints(T, Ts, Ts + 2.0, opt.interval_s)
    shifts = element_shifts(problem, mesh, sched, opt, coarse, fine)
    assert shifts, "the meshes disagree somewhere"
    tau, _ = radau_matrices(opt.degree)
    t_pts = point_layout(mesh, tau, opt.limit_points).times(mesh, T)
    for rc, rf in zip(coarse, fine):
        pls_c, pls_f = path_limits(problem, rc.mesh), path_limits(problem, rf.mesh)
        for i, (pc, pf) in enumerate(zip(pls_c, pls_f)):
            mc = np.asarray(pc.margin(signals_of_run(rc)), float) / pc.size[:, None]
            mf = np.asarray(pf.margin(signals_of_run(rf)), float) / pf.size[:, None]
            if mc.shape != mf.shape:
                mc, mf = mc.min(axis=0, keepdims=True), mf.min(axis=0, keepdims=True)
            at = np.vstack([np.interp(t_pts, rc.t_s, row) for row in mc])
            shift = shifts.get((rc.mesh.loading, i), np.zeros_like(at))
            assert shift.shape == at.shape and (shift >= 0).all()
            fine_at = np.vstack([np.interp(t_pts, rf.t_s, row) for row in mf])
            # the shifted margin never exceeds the fine mesh's at the point itself
            assert (at - shift <= fine_at + 1e-9).all()
            # where the coarse margin is the smaller everywhere near a point, no shift
            assert (shift[at <= np.minimum(fine_at, mf.min(axis=1, keepdims=True))] == 0).all()


def test_a_coarse_mesh_that_cannot_meet_the_shifted_limits_moves_the_nlp(monkeypatch):
    """When the problem's mesh fails the forward check where the coarse NLP's passes, and
    the coarse NLP cannot meet its limits shifted by what the problem's mesh loses, the
    next round solves on the problem's mesh (not a failure of the whole optimisation)."""
    import seqopt.optimise.solve as solve

    problem = load_problem(SMOKE)
    opt = problem.problem.solver.model_copy(update={"coarse_elements": 8})
    real_verify, real_solve = solve.verify, solve.solve_nlp
    calls = {"fine checks": 0, "shifted solves": 0}

    def verify(*args, agreement=None, **kw):
        out = real_verify(*args, agreement=agreement, **kw)
        if agreement is not None and calls["fine checks"] == 0:
            calls["fine checks"] += 1    # the first check on the problem's mesh fails
            out = dict(out, passed=False)
        return out

    def solve_nlp(*args, shifts=None, **kw):
        if shifts is not None:
            calls["shifted solves"] += 1
            raise ComputationError("IPOPT found no schedule that meets every limit (test)")
        return real_solve(*args, shifts=shifts, **kw)

    monkeypatch.setattr(solve, "verify", verify)
    monkeypatch.setattr(solve, "solve_nlp", solve_nlp)
    res = solve.optimise(problem, elements=16, options=opt)
    assert calls == {"fine checks": 1, "shifted solves": 1}
    assert [r.elements for r in res.rounds] == [8, 16]
    assert res.verification["passed"]
    assert any("moved to 16 elements" in n for n in res.notes)


@pytest.mark.parametrize("split_ties", [False, True])
def test_a_refined_mesh_splits_ties_only_with_split_ties(monkeypatch, split_ties):
    """A failed forward check refines the mesh in time; its phases keep the tied
    breakpoints together unless ``split_ties`` (a tie split where the optimum barely
    pulls leaves phases of next to no length)."""
    import seqopt.optimise.solve as solve

    problem = load_problem(SMOKE)
    opt = problem.problem.solver.model_copy(update={"split_ties": split_ties,
                                                   "case_continuation": False,
                                                   "time_shift_rounds": 0})
    real_verify, real_solve = solve.verify, solve.solve_nlp
    meshes, checks = [], []

    def verify(*args, **kw):
        out = real_verify(*args, **kw)
        checks.append(1)
        return dict(out, passed=False) if len(checks) == 1 else out

    def solve_nlp(problem, compiled, mesh, *args, **kw):
        meshes.append(mesh)
        return real_solve(problem, compiled, mesh, *args, **kw)

    def every_tie_split(nlp, w, *args):
        return [[kj] for kj in nlp.mesh.order]

    monkeypatch.setattr(solve, "verify", verify)
    monkeypatch.setattr(solve, "solve_nlp", solve_nlp)
    monkeypatch.setattr(solve, "_regrouped", every_tie_split)
    res = solve.optimise(problem, options=opt)
    assert len(meshes) >= 2 and "time" in res.rounds[0].refined
    tied = any(len(g) > 1 for g in meshes[0].groups)
    assert tied, "the smoke problem's warm start ties breakpoints"
    if split_ties:
        assert all(len(g) == 1 for g in meshes[1].groups)
    else:
        assert meshes[1].groups == meshes[0].groups
        assert sum(meshes[1].intervals) > sum(meshes[0].intervals)


SMALL_TWO_CASES = DATA / "small_overland_hill_problem.toml"


def test_the_first_case_alone_is_solved_on_the_continuation_mesh():
    """With several loading cases the first is solved alone on ``continuation_elements``
    (its optimum only the warm start); every later round is on the NLP's mesh, verified."""
    problem = load_problem(SMALL_TWO_CASES)
    opt = problem.problem.solver.model_copy(update={"continuation_elements": 8})
    lines = []
    res = optimise(problem, options=opt, log=lines.append)
    assert [r.elements for r in res.rounds][:2] == [8, 16]
    assert res.rounds[0].forward_passed is None
    assert all(r.elements == 16 for r in res.rounds[1:])
    assert res.verification["passed"]
    assert any("continuation (full alone, 8 elements)" in x for x in lines)


def test_a_continuation_mesh_that_fails_gives_way_to_the_nlps(monkeypatch):
    """A continuation mesh too coarse for the route (its solve fails, or the route cannot
    be put on it) is only a lost warm start: the first case is solved on the NLP's mesh."""
    import seqopt.optimise.solve as solve

    problem = load_problem(SMALL_TWO_CASES)
    opt = problem.problem.solver.model_copy(update={"continuation_elements": 8})
    real_solve = solve.solve_nlp

    def solve_nlp(problem, compiled, *args, **kw):
        if next(iter(compiled.values())).mesh.n_elements == 8:
            raise ComputationError("IPOPT did not converge (test)")
        return real_solve(problem, compiled, *args, **kw)

    monkeypatch.setattr(solve, "solve_nlp", solve_nlp)
    lines = []
    res = solve.optimise(problem, options=opt, log=lines.append)
    assert all(r.elements == 16 for r in res.rounds)
    assert res.verification["passed"]
    assert any("the continuation runs on 16 elements" in x for x in lines)


def test_a_continuation_mesh_too_coarse_for_the_route_gives_way():
    """A continuation mesh that cannot carry the route (it would put the take-up on a
    drive's node): the continuation runs on the NLP's mesh instead of failing."""
    from seqopt.simulate import compile_model

    problem = load_problem(SMALL_TWO_CASES)
    with pytest.raises(InputError, match="node"):
        compile_model(problem.model, "full", 4)
    opt = problem.problem.solver.model_copy(update={"continuation_elements": 4,
                                                   "max_rounds": 1})
    lines = []
    res = optimise(problem, options=opt, log=lines.append)
    assert res.rounds[0].elements == 16
    assert any("the continuation runs on 16 elements" in x for x in lines)


def _fake_limit_mismatch(case="full"):
    return {"case": case, "limit": "traction_reversal", "where": "D1", "value": -1.0,
            "bound": 0.0, "unit": "N", "time_s": 1.0}


@pytest.mark.parametrize("time_shift_rounds", [0, 1])
def test_a_limit_the_forward_run_breaks_on_the_nlps_mesh_shifts_before_refining(
        monkeypatch, time_shift_rounds):
    """When the forward run on the NLP's own mesh breaks a limit the collocation holds, the
    next solve keeps the phases and intervals with the limits shifted (time_shifts); with
    no time-shift rounds it refines the phases in time."""
    import seqopt.optimise.solve as solve

    problem = load_problem(SMOKE)
    opt = problem.problem.solver.model_copy(update={"time_shift_rounds": time_shift_rounds})
    real_verify, real_solve = solve.verify, solve.solve_nlp
    calls = []

    def verify(*args, **kw):
        out = real_verify(*args, **kw)
        if not calls[1:]:   # the first check fails, by a limit
            out = dict(out, passed=False, mismatches=[_fake_limit_mismatch()])
        return out

    def solve_nlp(problem, compiled, mesh, *args, shifts=None, **kw):
        calls.append((mesh, shifts))
        return real_solve(problem, compiled, mesh, *args, shifts=shifts, **kw)

    monkeypatch.setattr(solve, "verify", verify)
    monkeypatch.setattr(solve, "solve_nlp", solve_nlp)
    res = solve.optimise(problem, options=opt)
    assert res.verification["passed"] and len(calls) == 2
    (m0, s0), (m1, s1) = calls
    assert s0 is None
    if time_shift_rounds:
        assert res.rounds[0].refined.startswith("limits: shifted by the forward run")
        assert m1.intervals == m0.intervals and m1.groups == m0.groups
        assert s1 is not None
    else:
        assert res.rounds[0].refined.startswith("time:")
        assert s1 is None and sum(m1.intervals) > sum(m0.intervals)


def test_time_shifted_limits_that_cannot_be_met_refine_in_time(monkeypatch):
    """A re-solve that cannot meet its time-shifted limits is not a failure: the phases
    are refined in time from the round before's optimum."""
    import seqopt.optimise.solve as solve

    problem = load_problem(SMOKE)
    real_verify, real_solve = solve.verify, solve.solve_nlp
    checks, meshes = [], []

    def verify(*args, **kw):
        out = real_verify(*args, **kw)
        checks.append(1)
        if len(checks) == 1:
            out = dict(out, passed=False, mismatches=[_fake_limit_mismatch()])
        return out

    def solve_nlp(problem, compiled, mesh, *args, shifts=None, **kw):
        meshes.append(mesh)
        if shifts is not None:
            raise ComputationError("IPOPT found no schedule that meets every limit (test)")
        return real_solve(problem, compiled, mesh, *args, shifts=shifts, **kw)

    monkeypatch.setattr(solve, "verify", verify)
    monkeypatch.setattr(solve, "solve_nlp", solve_nlp)
    res = solve.optimise(problem)
    assert res.verification["passed"]
    assert len(meshes) == 3 and sum(meshes[2].intervals) > sum(meshes[0].intervals)
    assert any("refined in time instead" in n for n in res.notes)


def test_time_shifts_are_what_the_forward_run_loses_against_the_collocation(smoke):
    """Each time shift is never negative; lowering the forward run's tension by a known
    amount near one point raises that point's shift to at least that amount in units of
    the limit's size, and leaves the shifts far from it as they were."""
    from dataclasses import replace as dc_replace

    import seqopt.optimise.solve as solve
    from seqopt.limits import path_limits, signals_of_run

    problem, res = smoke
    compiled = {c: compile_model(problem.model, c, problem.problem.elements)
                for c in problem.problem.loading}
    sched = res.schedule
    runs = [simulate(problem.model, sched, c, event=sched.kind, compiled=compiled[c],
                     settle_s=problem.problem.decision.settle_s) for c in compiled]
    opt = problem.problem.solver
    Ts = problem.motion.duration_s
    mesh = PhaseMesh.from_breakpoints(breakpoint_rows(sched), Ts,
                                      Ts + problem.problem.decision.settle_s,
                                      opt.interval_s, tie_s=opt.tie_s)
    nlp = StartNLP(problem, list(compiled.values()), mesh, sched, opt)
    w = nlp.with_slacks(nlp.project(nlp.initial_guess(sched, runs)))
    base = solve.time_shifts(problem, nlp, w, runs)
    colloc = nlp.limit_margins_at_points(w)
    t_pts = nlp.layout.times(mesh, nlp.breakpoints_of(w))
    limits = path_limits(problem, runs[0].mesh)
    i = next(j for j, pl in enumerate(limits) if pl.name == "min_tension")
    key = (runs[0].mesh.loading, i)
    assert key in colloc and colloc[key].shape == (limits[i].size.size, len(t_pts))
    assert all(np.all(shift >= 0) for shift in base.values())
    # element 0's tension 5 % of the limit's size below its least at the instants
    # nearest one point
    p = int(np.argmin(np.abs(t_pts - 0.5 * Ts)))
    run = runs[0]
    near = np.abs(run.t_s - t_pts[p]) <= 0.02
    tension = run.element_tension_N.copy()
    floor = float(np.asarray(limits[i].bound(signals_of_run(run)), float).ravel()[0])
    tension[near, 0] = floor - 0.05 * limits[i].size[0]
    lowered = solve.time_shifts(problem, nlp, w, [dc_replace(run, element_tension_N=tension)])
    before = base.get(key, np.zeros_like(colloc[key]))
    assert lowered[key][0, p] == pytest.approx(colloc[key][0, p] + 0.05)
    gap = np.max(np.diff(np.unique(t_pts)))
    far = np.abs(t_pts - t_pts[p]) > 3 * gap
    assert far.any() and np.allclose(lowered[key][0, far], before[0, far])


def test_the_report_uses_the_optimisers_own_runs(smoke, tmp_path, monkeypatch):
    """The optimum's forward check and the warm start's runs of the strategies (on the
    same mesh) are the report's runs: writing it simulates nothing again."""
    from seqopt.optimise.output import write_outputs
    # the module, not the package's function of the same name
    compare_module = importlib.import_module("seqopt.report.compare")

    problem, res = smoke
    assert res.strategy_results and all(len(r) == len(problem.problem.loading)
                                        for r in res.strategy_results.values())
    calls = []
    real = compare_module.simulate
    monkeypatch.setattr(compare_module, "simulate",
                        lambda *a, **k: calls.append(a[1].strategy) or real(*a, **k))
    write_outputs(problem, res, tmp_path / "out")
    comp = json.loads((tmp_path / "out" / "comparison.json").read_text())
    assert set(res.strategy_results) | {"optimised"} == {r["strategy"] for r in comp["strategies"]}
    assert calls == []


def test_the_nlp_refuses_a_schedule_out_of_running_order():
    """The NLP holds the mesh's k-th drive node on the schedule's k-th profile: a schedule
    listing its drives in another order (the model file's, say) would put each staggered
    profile on another drive, so it is refused, and in running order it is the forward
    simulator's start (whose tractions the collocation then reproduces)."""
    from seqopt.schema.schedule import schedule_of_breakpoints

    problem = load_problem("example_overland_hill_3drive")
    st = problem.problem.start
    compiled = compile_model(problem.model, "full", 12, shapes=(st.shape,) * 3)
    running = compiled.mesh.drive_names
    declared = [d.name for d in problem.model.drives]
    assert list(running) != declared    # the case this guards
    late = {"head": 0.3, "booster": 0.3, "tail": 0.0}
    rows = {n: [late[n]] * 3 + [st.duration_s - late[n]] for n in declared}

    def schedule(names):
        return schedule_of_breakpoints(problem.model.meta.name, names, [rows[n] for n in names],
                                       st.duration_s, st.creep_speed_m_s, st.speed_m_s,
                                       st.shape)

    opt = problem.problem.solver
    settle = problem.problem.decision.settle_s
    mesh = PhaseMesh.from_breakpoints(breakpoint_rows(schedule(declared)), st.duration_s,
                                      st.duration_s + settle, opt.interval_s, tie_s=opt.tie_s)
    with pytest.raises(ValueError, match="running order"):
        StartNLP(problem, [compiled], mesh, schedule(declared), opt)
    ordered = schedule(declared).for_model(problem.model)
    assert [d.name for d in ordered.drives] == list(running)
    mesh = PhaseMesh.from_breakpoints(breakpoint_rows(ordered), st.duration_s,
                                      st.duration_s + settle, opt.interval_s, tie_s=opt.tie_s)
    nlp = StartNLP(problem, [compiled], mesh, ordered, opt)
    run = simulate(problem.model, ordered, "full", compiled=compiled, settle_s=settle)
    w0 = nlp.project(nlp.initial_guess(ordered, [run]))
    t = nlp.point_times(nlp.breakpoints_of(w0))
    traction = np.asarray(nlp.collocated(w0)[0]["traction_N"])
    mid = np.argmin(np.abs(t - 0.5 * st.duration_s))
    forward = run.drive_traction_N[np.searchsorted(run.t_s, t[mid])]
    assert np.allclose(traction[:, mid], forward, atol=0.05 * np.abs(forward).max())


def test_every_limit_has_a_slack_of_its_own_that_the_objective_pays_for():
    """Limits that share a name (a traction limit per drive, driving and braking, rated
    and by contact) each give by their own slack, each priced at ``elastic_weight`` in
    the objective and each seen by the check after the solve; a slack left unpriced would
    let the NLP break that limit for free."""
    import casadi as ca

    from seqopt.limits import path_limits

    problem = load_problem("example_overland_hill_3drive")
    st = problem.problem.start
    opt = problem.problem.solver
    compiled = [compile_model(problem.model, case, 12, shapes=(st.shape,) * 3)
                for case in problem.problem.loading]
    sched = problem.reference_schedule()
    T = breakpoint_rows(sched)
    settle = problem.problem.decision.settle_s
    mesh = PhaseMesh.from_breakpoints(T, st.duration_s, st.duration_s + settle, opt.interval_s,
                                      tie_s=opt.tie_s)
    nlp = StartNLP(problem, compiled, mesh, sched, opt)
    # the rating is the peak variable's bound when the objective weighs the peak tension
    imposed = sum(sum(1 for pl in path_limits(problem, c.mesh)
                      if pl.imposed and pl.name != "max_tension") for c in compiled)
    names = [name for name, _rows, _slack in nlp.slacks]
    assert len(names) == len(set(names)) == imposed
    assert sum(n.startswith("traction slack (full") for n in names) > 1
    x = nlp.nlp()["x"]
    grad = ca.Function("grad", [x, nlp.P_sym], [ca.gradient(nlp.nlp()["f"], x)])
    g = np.asarray(grad(np.concatenate(nlp._w0), nlp.parameters())).ravel()
    for name in names:
        assert g[nlp._slice(name)][0] == pytest.approx(opt.elastic_weight), name
    w = np.concatenate(nlp._w0)
    w[nlp._slice(names[-1])] = 0.5   # the last of them gives
    assert nlp.slack_values(w)[names[-1]] == 0.5


def test_a_solve_that_ends_with_slacks_is_solved_again_at_a_higher_price(smoke, monkeypatch):
    """Slacks left at the optimum may be the price's, not the problem's (IPOPT's path from
    a start that breaks limits depends on their price): the solve starts again from the
    same start with the slacks priced ``slack_escalation`` times higher, up to
    ``slack_retries`` times, and only slacks left then make it a failure that names the
    limits; its iterations count every attempt."""
    import seqopt.optimise.solve as solve_module
    from seqopt.optimise.transcription import StartNLP as NLP

    problem, _res = smoke
    sched = problem.reference_schedule()
    opt = problem.problem.solver
    settle = problem.problem.decision.settle_s
    compiled = {c: compile_model(problem.model, c, problem.problem.elements)
                for c in problem.problem.loading}
    runs = [simulate(problem.model, sched, c, compiled=m, settle_s=settle)
            for c, m in compiled.items()]
    mesh = PhaseMesh.from_breakpoints(breakpoint_rows(sched), problem.motion.duration_s,
                                      problem.motion.duration_s + settle, opt.interval_s,
                                      tie_s=opt.tie_s)
    prices = []
    real = NLP.slack_values

    def stays(self, w):   # a slack that no price removes
        prices.append(self.opt.elastic_weight)
        out = real(self, w)
        return {**out, next(iter(out)): 0.5}

    def solve(options, **kw):
        return solve_module.solve_nlp(problem, compiled, mesh, sched, runs, options,
                                      warm=False, stage="test", **kw)

    monkeypatch.setattr(NLP, "slack_values", stays)
    with pytest.raises(ComputationError, match="slacks at .*give way") as info:
        solve(opt)
    w, k = opt.elastic_weight, opt.slack_escalation
    assert prices == [w * k**i for i in range(opt.slack_retries + 1)]
    assert info.value.solved.nlp.opt.elastic_weight == prices[-1]
    # a warm start only: the last attempt's optimum, slacks and all
    prices.clear()
    kept = solve(opt, warm_start_only=True)
    assert len(prices) == opt.slack_retries + 1
    assert kept.iterations >= len(prices)   # every attempt counted
    prices.clear()
    solve(opt.model_copy(update={"slack_retries": 0}), warm_start_only=True)
    assert prices == [w]
    monkeypatch.setattr(NLP, "slack_values", real)
    solved = solve(opt)
    assert max(solved.nlp.slack_values(solved.w).values()) <= opt.limit_tolerance


def test_a_slack_bearing_optimum_that_holds_forward_is_a_result(monkeypatch):
    """The collocation (or the shift of its limits) may be stricter than the forward run:
    a solve that ends with slacks is a round's result when its optimum holds every limit
    in the forward run on the problem's mesh, with a note; a solve that gives no point
    is the failure it was."""
    import seqopt.optimise.solve as solve_module

    problem = load_problem(SMOKE)
    real = solve_module.solve_nlp

    def slack_bearing(*args, **kw):
        solved = real(*args, **kw)
        if not kw.get("warm_start_only"):
            raise solve_module.SlacksLeft("IPOPT found no schedule that meets every limit "
                                          "(test)", solved)
        return solved

    monkeypatch.setattr(solve_module, "solve_nlp", slack_bearing)
    res = optimise(problem)
    assert res.verification["passed"]
    assert any("holds every limit in the forward run" in n for n in res.notes)

    def no_point(*args, **kw):
        if not kw.get("warm_start_only"):
            raise ComputationError("IPOPT did not converge (test)")
        return real(*args, **kw)

    monkeypatch.setattr(solve_module, "solve_nlp", no_point)
    with pytest.raises(ComputationError, match="did not converge"):
        optimise(problem)
