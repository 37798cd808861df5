"""How the NLP is posed: the relative and the absolute formulation are the same problem,
a stage that does not converge in one is retried in the next, and a solve repeats
exactly."""

from pathlib import Path

import numpy as np
import pytest

import seqopt.optimise.solve as solve
from seqopt.errors import ComputationError
from seqopt.optimise.collocation import StartNLP
from seqopt.optimise.solve import ipopt_options, optimise
from seqopt.schema.problem import load_problem
from seqopt.simulate import compile_model, simulate

SMOKE = Path(__file__).parent / "data" / "smoke_problem.toml"


def _collocated_tensions(lp, compiled, sched, runs, relative: bool) -> np.ndarray:
    nlp = StartNLP(lp, [compiled], interval_s=0.5, settle_s=lp.problem.decision.settle_s,
                   fixed_schedule=sched, relative_states=relative)
    nlp.warm_start(sched, runs)
    nlp.opti.solver("ipopt", {"expand": True, "print_time": False},
                    ipopt_options(quiet=True, max_iter=50))
    sol = nlp.opti.solve()
    return np.asarray(sol.value(nlp.cases[0].outputs["tension"]))


def test_relative_and_absolute_states_collocate_the_same_trajectory():
    """The relative states are a change of variables, not of the discretisation's
    physics: the collocated tensions of a fixed schedule agree."""
    lp = load_problem(SMOKE)
    c = compile_model(lp.model, "full", 16)
    sched = lp.reference_schedule()
    runs = [simulate(lp.model, sched, "full", compiled=c, settle_s=lp.problem.decision.settle_s)]
    rel = _collocated_tensions(lp, c, sched, runs, True)
    ab = _collocated_tensions(lp, c, sched, runs, False)
    assert np.max(np.abs(rel - ab)) < 1e-4 * np.max(np.abs(ab))
    # and the moving frame is not trivial: the belt travels metres in the start
    assert runs[0].states[0].max() > 5.0


def test_stage_that_fails_is_retried_in_the_next_formulation(monkeypatch):
    lp = load_problem(SMOKE)
    real = solve._solve_formulation
    tried = []

    def first_fails(*args):
        form = args[17]
        tried.append(form.name)
        if form is solve.FORMULATIONS[0]:
            raise ComputationError("IPOPT did not converge (forced by the test)")
        return real(*args)

    monkeypatch.setattr(solve, "_solve_formulation", first_fails)
    res = optimise(lp, refine=False)
    st = res.stages[0]
    assert tried == [f.name for f in solve.FORMULATIONS]
    assert st.formulation == solve.FORMULATIONS[1].name
    assert [a["formulation"] for a in st.failed_attempts] == [solve.FORMULATIONS[0].name]
    assert res.verification["passed"]


def test_every_formulation_failing_is_an_error(monkeypatch):
    lp = load_problem(SMOKE)

    def never(*args):
        raise ComputationError("IPOPT did not converge (forced by the test)")

    monkeypatch.setattr(solve, "_solve_formulation", never)
    with pytest.raises(ComputationError, match="forced"):
        optimise(lp, refine=False)


def test_a_solve_repeats_exactly():
    """One BLAS thread (seqopt/__init__.py): the same problem gives the same iterates."""
    lp = load_problem(SMOKE)
    a = optimise(lp, refine=False)
    b = optimise(lp, refine=False)
    assert a.stages[0].iterations == b.stages[0].iterations
    assert a.objective_value == b.objective_value


def test_fine_optimum_failing_forward_leaves_the_coarse_one_if_it_passes(monkeypatch):
    lp = load_problem(SMOKE)
    real = solve.verify
    calls = []

    def first_fails(lp_, sched, *args, **kw):
        ver, res = real(lp_, sched, *args, **kw)
        calls.append(sched.strategy)
        if len(calls) == 1:  # the fine optimum: pretend a limit broke between points
            ver = dict(ver, passed=False, mismatches=[{"limit": "traction_reversal",
                                                       "where": "D2"}])
        return ver, res

    monkeypatch.setattr(solve, "verify", first_fails)
    res = optimise(lp, 24, coarse_elements=16)
    assert [s.stage for s in res.stages] == ["coarse", "fine"]
    assert calls == ["optimised", "optimised (coarse mesh)"]
    assert res.verification["passed"]
    assert res.schedule.strategy == "optimised (coarse mesh)"
    assert res.objective_value == res.stages[0].objective
    assert any("coarse optimum passes" in n for n in res.notes)


def test_a_back_off_round_starts_feasible_and_prices_what_it_gives_up():
    """The back-off is elastic (StartNLP._elastic_backoff): the round starts at the last
    optimum with all that was added given up, so no row is violated; the re-solve keeps
    what it gives up within the back-off, and the reported objective leaves its price
    out."""
    import dataclasses

    from seqopt.optimise.collocation import BACKOFF_PENALTY

    lp = load_problem(SMOKE)
    lp.problem = lp.problem.model_copy(update={"limits": lp.problem.limits.model_copy(
        update={"min_traction_fraction": -0.05})})
    settle = lp.problem.decision.settle_s
    c = compile_model(lp.model, "full", 16)
    sched = lp.reference_schedule()
    runs = [simulate(lp.model, sched, "full", compiled=c, settle_s=settle)]
    nlp = StartNLP(lp, [c], interval_s=0.5, settle_s=settle)
    nlp.warm_start(sched, runs)
    opts = ipopt_options(quiet=True, max_iter=300)
    nlp.opti.solver("ipopt", {"expand": True, "print_time": False}, opts)
    sol = nlp.opti.solve()
    assert max(nlp.given_up_N(sol).values()) < 1e-6  # N: nothing to give up yet
    # a forward run that dips 300 N below the collocated traction of D1 in 2-3 s
    found = solve.schedule_from_solution(nlp, [sol.value(T) for T in nlp.T])
    run = simulate(lp.model, found, "full", compiled=c, settle_s=settle)
    q = run.drive_traction_N.copy()
    window = (run.t_s >= 2.0) & (run.t_s <= 3.0)
    floor = -0.05 * abs(q[run.t_s >= run.t_s[-1] - 1.0, 0].mean())
    q[window, 0] = floor - 300.0
    dipped = dataclasses.replace(run, drive_traction_N=q)

    nlp.opti.set_initial(sol.value_variables())
    added = nlp.back_off(sol, [dipped])
    assert added["reversal"] >= 300.0
    g0 = nlp.opti.value(nlp.opti.g, nlp.opti.initial())
    viol = nlp.violations(g0, nlp.opti.value(nlp.opti.lbg), nlp.opti.value(nlp.opti.ubg))
    before = nlp.violations(sol.value(nlp.opti.g), sol.value(nlp.opti.lbg),
                            sol.value(nlp.opti.ubg))
    assert viol["traction reversal"] <= before["traction reversal"] + 1e-9
    assert viol["back-off (given up)"] <= 1e-9

    nlp.opti.solver("ipopt", {"expand": True, "print_time": False},
                    ipopt_options(quiet=True, max_iter=300, warm=True))
    sol2 = nlp.opti.solve()
    s = np.asarray(sol2.value(nlp.cases[0].reversal_given_up[0])).ravel()
    b = np.asarray(nlp.opti.value(nlp.cases[0].reversal_backoff[0])).ravel()
    assert b.max() * nlp.t_ref >= 300.0
    assert np.all(s >= -1e-8) and np.all(s <= b + 1e-8)
    price = BACKOFF_PENALTY * sum(np.sum(np.asarray(sol2.value(v)))
                                  for v in nlp.cases[0].reversal_given_up
                                  + nlp.cases[0].traction_given_up)
    assert nlp.objective_value(sol2) == pytest.approx(float(sol2.value(nlp.opti.f)) - price)


def test_a_coarse_stage_backs_off_against_the_fine_meshs_forward_run(monkeypatch):
    """``checked_on``: the coarse stage's back-off rounds simulate its optimum on the fine
    mesh, not its own, and the optimum they leave holds the reversal limit there."""
    from seqopt.limits import check_limits

    lp = load_problem(SMOKE)
    lp.problem = lp.problem.model_copy(update={"limits": lp.problem.limits.model_copy(
        update={"min_traction_fraction": -0.05})})
    settle, shape = lp.problem.decision.settle_s, lp.problem.start.shape
    coarse = {"full": compile_model(lp.model, "full", 12)}
    fine = {"full": compile_model(lp.model, "full", 32)}
    real = solve.simulate
    warm = lp.reference_schedule()
    warm_runs = [real(lp.model, warm, "full", compiled=coarse["full"], settle_s=settle)]
    meshes = []

    def spy(model, sched, case, compiled=None, **kw):
        meshes.append(compiled.mesh.n_elements)
        return real(model, sched, case, compiled=compiled, **kw)

    monkeypatch.setattr(solve, "simulate", spy)
    sched, st, _peak = solve._solve_stage(
        lp, coarse, shape, settle, 0.5, 3, warm, warm_runs, "mumps", None, "coarse", False,
        False, "breakpoints", 500, backoff_rounds=4, checked_on=fine)
    assert meshes and set(meshes) == {32}
    run = real(lp.model, sched, "full", compiled=fine["full"], settle_s=settle)
    assert not [v for v in check_limits(lp, run, tolerance=solve.LIMIT_TOLERANCE)
                if v.limit == "traction_reversal"]
