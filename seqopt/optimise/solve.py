"""Optimise a start schedule for a problem, and verify it by forward simulation.

Pipeline:

1. warm start: the problem's three strategies (concurrent, sequenced-accel,
   sequenced-breakaway) are simulated; the best one (fewest broken limits, then the
   lowest objective) starts the search;
2. coarse stage: the collocation NLP on a coarse mesh (``coarse_elements``), from the
   warm start; it finds the optimum cheaply;
   Both stages end with back-off rounds when the forward run breaks a traction limit
   between collocation points (``backoff_rounds``; see ``StartNLP.back_off``). The
   coarse stage's rounds simulate on the fine mesh (``checked_on``), so the fine stage
   starts from an optimum that already holds the limits there;
3. fine stage (``refine=True``, the default, when the problem's mesh is finer): the NLP
   on the problem's mesh, warm-started from the coarse optimum projected onto the fine
   collocation grid, with the breakpoints kept within a trust region. On the 1 km problem
   at 200 elements it took 57 iterations (one back-off round) after the 40-element
   stage's 384, 5.5 min in all, against 41 min for the 200-element NLP from the
   strategies (session 2);
4. verification: the optimum is simulated by the forward simulator (its own integrator;
   a finer mesh on request) and passes only if every limit holds within ``tolerance`` and
   the peak tension agrees with the collocation solution within 2 %.

A solve that does not converge raises :class:`~seqopt.errors.ComputationError` naming
IPOPT's status and the constraint group it violates most; nothing is written.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from seqopt.errors import ComputationError
from seqopt.limits import check_limits, drive_distance_spread
from seqopt.optimise.collocation import StartNLP
from seqopt.schema.problem import LoadedProblem
from seqopt.schema.schedule import Schedule, schedule_of_breakpoints
from seqopt.simulate import SimulationResult, compile_model, simulate

PEAK_AGREEMENT = 0.02       # collocation against forward peak tension
LIMIT_TOLERANCE = 0.01      # limits may be exceeded by 1 % of their size in the forward run
DISPLACEMENT_TOLERANCE = 1e-3
FINE_MAX_ITER = 200          # a refinement that needs more leaves the coarse optimum standing
# limits the back-off rounds tighten where the forward run breaks them between points
BACKED_OFF = ("traction", "slip_fraction", "traction_reversal")
FINE_FORMULATION = None      # name of the fine stage's formulation; None: the coarse one's
# initial barrier of a back-off re-solve on a new IPOPT instance (a cold stage's): with
# hard margins, at 1e-3 it crept for 100+ iterations at 200 elements (session 3)
BACKOFF_MU_INIT = 1e-2
# a warm stage's back-off re-solves keep its IPOPT instance (and its warm options) instead
# of building a new one: at 200 elements building costs 25-35 s, and the fine round took
# 17 iterations on the kept instance against 41 on a new one with mu_init 1e-2 (one run)
REUSE_WARM_SOLVER = True

IPOPT_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass
class StageStats:
    stage: str
    elements: int
    status: str
    iterations: int
    wall_time_s: float
    objective: float
    size: dict
    backoff_rounds: int = 0     # re-solves with traction limits backed off (forward runs)
    formulation: str = ""       # the NLP formulation that solved it (see FORMULATIONS)
    failed_attempts: list = field(default_factory=list)  # formulations tried before, why


@dataclass(frozen=True)
class Formulation:
    """How the NLP is posed to IPOPT (the problem is the same).

    ``relative_states``: belt and pouch states collocated relative to the drives' mean
    profile (:class:`StartNLP`); ``objective_scaled``: IPOPT's objective scaled by
    :meth:`StartNLP.objective_scale`.
    """

    name: str
    relative_states: bool
    objective_scaled: bool


# Tried in order; the next only when one does not converge. On the 1 km problem at 40
# elements the first took 164 iterations with one back-off round (the second: 684, three
# rounds); on the two-drive smoke problem with a reversal limit the first did not
# converge in 500 iterations and the second did in 49 (one run each, one BLAS thread).
FORMULATIONS = (Formulation("relative, scaled objective", True, True),
                Formulation("absolute", False, False))


@dataclass
class OptimisationResult:
    schedule: Schedule
    objective_value: float
    stages: list[StageStats]
    verification: dict
    results: list[SimulationResult]      # forward runs of the optimum, one per case
    collocation_peak_N: float
    wall_time_s: float
    warm_start: str
    notes: list[str] = field(default_factory=list)

    @property
    def solver(self) -> dict:
        fine = self.stages[-1]
        return {"status": fine.status, "iterations": sum(s.iterations for s in self.stages),
                "wall_time_s": self.wall_time_s,
                "stages": [vars(s) for s in self.stages], "warm_start": self.warm_start}


def ipopt_options(linear_solver: str = "mumps", quiet: bool = True, max_iter: int = 500,
                  warm: bool = False, objective_scale: float = 1.0,
                  mu_init: float | None = None) -> dict:
    """IPOPT settings measured on this problem family (benchmarks/bench_optimise.py).

    MUMPS stalls in its first factorisation here unless its MC64 permutation and scaling
    are off (``mumps_permuting_scaling``/``mumps_scaling`` = 0); SPRAL works but each
    iteration took about five times as long. ``objective_scale``: IPOPT's
    ``obj_scaling_factor`` (see :meth:`StartNLP.objective_scale`). ``mu_init`` overrides
    the initial barrier parameter.
    """
    opts = {"max_iter": max_iter, "tol": 1e-6, "acceptable_tol": 1e-4,
            "acceptable_iter": 10, "print_level": 0 if quiet else 5,
            "linear_solver": linear_solver, "sb": "yes"}
    if linear_solver == "mumps":
        opts.update(mumps_permuting_scaling=0, mumps_scaling=0)
    if objective_scale != 1.0:
        # the stopping test is on the scaled NLP: scaled alike, it asks of the problem
        # what it asked unscaled (constraint violation keeps its own absolute test)
        opts.update(obj_scaling_factor=float(objective_scale),
                    tol=opts["tol"] * objective_scale,
                    acceptable_tol=opts["acceptable_tol"] * objective_scale)
    if warm:
        # near the optimum already: a smaller barrier and a gentler push off the bounds
        opts.update(mu_init=1e-3, bound_push=1e-4, bound_frac=1e-4)
    if mu_init is not None:
        opts["mu_init"] = mu_init
    return opts


def schedule_from_solution(nlp: StartNLP, values, strategy: str = "optimised") -> Schedule:
    """The breakpoint solution as a schedule (see :func:`schedule_of_breakpoints`)."""
    return schedule_of_breakpoints(nlp.lp.model.meta.name, nlp.drive_names, values, nlp.Ts,
                                   nlp.vc, nlp.v, nlp.shape, strategy)


def _objective_of_runs(lp: LoadedProblem, runs: list[SimulationResult]) -> float:
    """The problem's objective evaluated on forward runs (for ranking warm starts)."""
    w = lp.problem.objective
    t_ref = lp.model.takeup.span_tension_at_rest_N
    val = 0.0
    if w.peak_tension:
        val += w.peak_tension * max(r.element_tension_N.max() for r in runs) / t_ref
    if w.peak_traction:
        val += w.peak_traction * max(r.drive_traction_N.max() for r in runs) / t_ref
    if w.reversal:
        val += w.reversal * float(np.mean([np.mean(np.minimum(r.drive_traction_N, 0) ** 2)
                                           for r in runs])) / t_ref**2
    return val


def best_strategy(lp: LoadedProblem, compiled: dict, settle_s: float, log) -> tuple:
    """Simulate the three strategies on the given compiled cases; return the best."""
    from seqopt.strategies import make_schedule, wave_delays

    scheds = {"concurrent": lp.reference_schedule()}
    if len(lp.model.drives) > 1:
        first = lp.problem.loading[0]
        delays = [d.travel_time_s for d in wave_delays(lp.model, first,
                                                       compiled[first].mesh.n_elements)]
        for name in ("sequenced-accel", "sequenced-breakaway"):
            try:
                scheds[name] = make_schedule(lp.model, name, delays, lp.problem.start.duration_s)
            except Exception as exc:  # a sequence that cannot close is no warm start
                log(f"  {name}: not usable as a warm start ({exc})")
    ranked = []
    for name, sched in scheds.items():
        runs = [simulate(lp.model, sched, case, compiled=c, settle_s=settle_s)
                for case, c in compiled.items()]
        broken = sum(len(check_limits(lp, r)) for r in runs)
        ranked.append((broken, _objective_of_runs(lp, runs), name, sched, runs))
        log(f"  {name}: {broken} broken limits, objective {ranked[-1][1]:.4f}")
    ranked.sort(key=lambda r: (r[0], r[1]))
    return ranked[0][2], ranked[0][3], ranked[0][4]


def _iteration_callback_class():
    import casadi as ca

    class IterationCallback(ca.Callback):
        """Reports each IPOPT iteration's objective and constraint violation, from the
        iterate IPOPT hands over (cheap: no expression is rebuilt)."""

        def __init__(self, nlp, stage, report, state):
            ca.Callback.__init__(self)
            self.nx, self.ng = nlp.opti.nx, nlp.opti.ng
            self.nlp = nlp
            self.refresh()
            self.stage, self.report, self.state = stage, report, state
            self.construct("iteration_callback", {})

        def refresh(self):
            """Take the bounds of g at the parameters' current values (the back-off
            rounds move some)."""
            opti = self.nlp.opti
            self.lbg = np.array(opti.value(opti.lbg)).ravel()
            self.ubg = np.array(opti.value(opti.ubg)).ravel()

        def get_n_in(self):
            return ca.nlpsol_n_out()

        def get_n_out(self):
            return 1

        def get_name_in(self, i):
            return ca.nlpsol_out(i)

        def get_name_out(self, i):
            return "ret"

        def get_sparsity_in(self, i):
            name = ca.nlpsol_out(i)
            if name == "f":
                return ca.Sparsity.scalar()
            if name in ("x", "lam_x"):
                return ca.Sparsity.dense(self.nx)
            if name in ("g", "lam_g"):
                return ca.Sparsity.dense(self.ng)
            return ca.Sparsity(0, 0)

        def eval(self, arg):
            g = np.array(arg[2]).ravel()
            inf = float(np.max(np.maximum(np.maximum(self.lbg - g, g - self.ubg), 0.0),
                               initial=0.0))
            self.report(self.stage, self.state["it"], float(arg[1]), inf)
            self.state["it"] += 1
            return [0]

    return IterationCallback


def _IterationCallback(nlp, stage, report, state):
    return _iteration_callback_class()(nlp, stage, report, state)


def project(lp, compiled: dict, shape, settle_s, interval_s, degree, sched, runs,
            linear_solver, relative_states: bool = True):
    """The collocated trajectory of a fixed schedule: Newton's method on the collocation
    equations alone (IPOPT on a square system), started from forward simulations.

    A forward run resolves waves the collocation grid cannot; interpolated onto the grid
    it leaves large residuals, and a stage started from it first spends its iterations
    undoing them. The projection removes them in a few iterations.
    """
    nlp = StartNLP(lp, list(compiled.values()), mode="breakpoints", interval_s=interval_s,
                   degree=degree, settle_s=settle_s, shape=shape, fixed_schedule=sched,
                   relative_states=relative_states)
    nlp.warm_start(sched, runs)
    nlp.opti.solver("ipopt", {"expand": True, "print_time": False},
                    ipopt_options(linear_solver, quiet=True, max_iter=50))
    try:
        sol = nlp.opti.solve()
    except RuntimeError:
        return None  # fall back on the interpolated runs
    return [sol.value(c.Z) for c in nlp.cases]


def _solve_stage(lp, compiled: dict, shape, settle_s, interval_s, degree, warm_sched, warm_runs,
                 linear_solver, progress, stage, warm, duration_free, mode, max_iter=500,
                 project_first=False, backoff_rounds=0, log=None,
                 formulations=FORMULATIONS, checked_on: dict | None = None):
    """One stage, in the first of ``formulations`` that converges; raises the last one's
    :class:`ComputationError` when none does.

    ``checked_on``: the compiled models (per loading case) whose forward runs the back-off
    rounds check the optimum against; default ``compiled``. A coarse stage checked on the
    fine mesh backs off for the waves the fine model has and the coarse one lacks, at the
    coarse stage's price per iteration."""
    log = log or (lambda msg: None)
    failed = []
    for form in formulations:
        t0 = time.perf_counter()
        try:
            sched, st, peak = _solve_formulation(
                lp, compiled, shape, settle_s, interval_s, degree, warm_sched, warm_runs,
                linear_solver, progress, stage, warm, duration_free, mode, max_iter,
                project_first, backoff_rounds, form, log, checked_on or compiled)
        except ComputationError as exc:
            failed.append({"formulation": form.name, "error": str(exc),
                           "wall_time_s": time.perf_counter() - t0})
            log(f"  {stage}: {form.name} did not converge ({exc})")
            if form is formulations[-1]:
                raise
            continue
        st.failed_attempts = failed
        st.wall_time_s += sum(f["wall_time_s"] for f in failed)
        return sched, st, peak


def _solve_formulation(lp, compiled, shape, settle_s, interval_s, degree, warm_sched, warm_runs,
                       linear_solver, progress, stage, warm, duration_free, mode, max_iter,
                       project_first, backoff_rounds, form: Formulation, log, checked_on):
    projected = None
    if project_first and mode == "breakpoints":
        t0 = time.perf_counter()
        projected = project(lp, compiled, shape, settle_s, interval_s, degree, warm_sched,
                            warm_runs, linear_solver, form.relative_states)
        log(f"  projection onto the {stage} grid: {time.perf_counter() - t0:.1f} s")
    nlp = StartNLP(lp, list(compiled.values()), mode=mode, interval_s=interval_s, degree=degree,
                   settle_s=settle_s, shape=shape, duration_free=duration_free,
                   trust_schedule=warm_sched if warm else None,
                   relative_states=form.relative_states, reference_schedule=warm_sched)
    nlp.warm_start(warm_sched, warm_runs)
    if projected is not None:
        for case, Z in zip(nlp.cases, projected):
            nlp.opti.set_initial(case.Z, Z)
    scale = nlp.objective_scale() if form.objective_scaled else 1.0
    opts = ipopt_options(linear_solver, quiet=True, warm=warm, max_iter=max_iter,
                         objective_scale=scale)
    cb_state = {"it": 0}
    plugin = {"expand": True, "print_time": False}
    if progress is not None:
        plugin["iteration_callback"] = _IterationCallback(nlp, stage, progress, cb_state)
    nlp.opti.solver("ipopt", plugin, opts)
    t0 = time.perf_counter()
    try:
        sol = nlp.opti.solve()
        ok = True
    except RuntimeError:
        sol = nlp.opti.debug
        ok = False
    stats = nlp.opti.stats()
    status = stats.get("return_status", "unknown")
    iters = int(stats.get("iter_count", cb_state["it"]))
    rounds = 0
    if (ok and status in IPOPT_SUCCESS and backoff_rounds and not nlp.fixed
            and nlp.mode == "breakpoints"):
        # the traction limits hold at the collocation points; make them hold between
        for rounds in range(1, backoff_rounds + 1):
            found = schedule_from_solution(nlp, [sol.value(T) for T in nlp.T])
            runs = [simulate(lp.model, found, case, compiled=c, settle_s=settle_s)
                    for case, c in checked_on.items()]
            if not any(v.limit in BACKED_OFF for r in runs
                       for v in check_limits(lp, r, tolerance=LIMIT_TOLERANCE)):
                rounds -= 1
                break
            nlp.opti.set_initial(sol.value_variables())
            nlp.opti.set_initial(nlp.opti.lam_g, sol.value(nlp.opti.lam_g))
            added = nlp.back_off(sol, runs)
            if "iteration_callback" in plugin:
                plugin["iteration_callback"].refresh()
            if not (warm and REUSE_WARM_SOLVER):
                nlp.opti.solver("ipopt", plugin,
                                ipopt_options(linear_solver, quiet=True, warm=True,
                                              max_iter=max_iter, objective_scale=scale,
                                              mu_init=BACKOFF_MU_INIT))
            good = (sol, status)
            try:
                sol = nlp.opti.solve()
            except RuntimeError:
                sol, ok = nlp.opti.debug, False
            stats = nlp.opti.stats()
            status = stats.get("return_status", "unknown")
            iters += int(stats.get("iter_count", 0))
            solved = ok and status in IPOPT_SUCCESS
            log(f"  {stage} back-off round {rounds}: added up to {added['reversal']:.0f} N "
                f"(reversal), {added['traction']:.0f} N (driving); {status} in "
                f"{int(stats.get('iter_count', 0))} iterations"
                + ("; gave up " + ", ".join(f"{v:.0f} N ({k})"
                                            for k, v in nlp.given_up_N(sol).items())
                   if solved else ""))
            if not solved:
                # the tightened NLP did not solve: the last converged optimum stands, and
                # the forward check reports what it breaks
                (sol, status), ok = good, True
                break
    wall = time.perf_counter() - t0
    plugin.pop("iteration_callback", None)
    if not ok or status not in IPOPT_SUCCESS:
        viol = nlp.violations(sol.value(nlp.opti.g), sol.value(nlp.opti.lbg),
                              sol.value(nlp.opti.ubg))
        worst = sorted(viol.items(), key=lambda kv: -kv[1])
        msg = ", ".join(f"{k} {v:.3g}" for k, v in worst[:3] if v > 0) or "none violated"
        raise ComputationError(f"IPOPT did not converge ({status}, {iters} iterations, "
                               f"{stage} stage); most violated constraint groups (scaled): {msg}")
    values = [sol.value(T) for T in nlp.T]
    sched = schedule_from_solution(nlp, values)
    peak = float(sol.value(nlp.peak)) * nlp.t_ref if nlp.peak is not None else float(
        max(np.max(sol.value(c.outputs["tension"])) for c in nlp.cases))
    st = StageStats(stage=stage, elements=next(iter(compiled.values())).mesh.n_elements,
                    status=status, iterations=iters, wall_time_s=wall,
                    objective=nlp.objective_value(sol), size=nlp.size(),
                    backoff_rounds=rounds, formulation=form.name)
    return sched, st, peak


def optimise(lp: LoadedProblem, elements: int | None = None, *, coarse_elements: int = 40,
             interval_s: float = 0.5, degree: int = 3, linear_solver: str = "mumps",
             verify_elements: int | None = None, progress=None, log=None,
             mode: str = "breakpoints", max_iter: int = 500,
             refine: bool = True, backoff_rounds: int = 4,
             warm_start: str = "strategies") -> OptimisationResult:
    """Optimise the start schedule of ``lp`` (see module docstring).

    ``warm_start``: ``strategies`` (the best of the three), ``convex`` (the QP of
    :mod:`seqopt.optimise.convex`) or ``best`` (both simulated, the lower objective).
    """
    t_start = time.perf_counter()
    log = log or (lambda msg: None)
    if mode != "breakpoints":
        from seqopt.errors import InputError

        raise InputError("", "mode", "a free-form optimum is an acceleration table, not a "
                                     "breakpoint schedule to export; measure it (verified "
                                     "forward) with free_form_gap()")
    pb = lp.problem
    check_feasible_at_rest(lp)
    elements = elements or pb.elements
    settle = pb.decision.settle_s
    nlp_settle = settle
    shapes = pb.decision.shapes or [pb.start.shape]
    duration_free = pb.decision.min_duration_s is not None

    def compiled_for(n, shape):
        return {case: compile_model(lp.model, case, n, shapes=(shape,) * len(lp.model.drives))
                for case in pb.loading}

    best = None
    stages_all: list[StageStats] = []
    notes: list[str] = []
    for shape in shapes:
        fine_c = compiled_for(elements, shape)
        n_fine = next(iter(fine_c.values())).mesh.n_elements
        n_coarse = min(coarse_elements, n_fine)
        coarse_c = compiled_for(n_coarse, shape) if n_coarse < n_fine else fine_c
        if warm_start not in ("strategies", "convex", "best"):
            raise ValueError(f"warm_start '{warm_start}': one of strategies, convex, best")
        log(f"shape {shape}: warm start from {warm_start} ({n_coarse} elements)")
        if warm_start in ("strategies", "best"):
            name, warm, warm_runs = best_strategy(lp, coarse_c, nlp_settle, log)
        if warm_start in ("convex", "best"):
            from seqopt.optimise.convex import convex_warm_start

            cs = convex_warm_start(lp, coarse_c, shape, interval_s, nlp_settle)
            runs = [simulate(lp.model, cs.schedule, case, compiled=c, settle_s=nlp_settle)
                    for case, c in coarse_c.items()]
            log(f"  convex: {cs.status}, {cs.wall_time_s:.1f} s, objective "
                f"{_objective_of_runs(lp, runs):.4f}")
            if warm_start == "convex" or (_objective_of_runs(lp, runs)
                                          < _objective_of_runs(lp, warm_runs)):
                name, warm, warm_runs = "convex", cs.schedule, runs
        warm = warm.model_copy(update={"drives": [d.model_copy(update={"shape": shape})
                                                  for d in warm.drives]})
        warm_runs = [simulate(lp.model, warm, case, compiled=c, settle_s=nlp_settle)
                     for case, c in coarse_c.items()]
        stages = []
        sched, st, peak = _solve_stage(lp, coarse_c, shape, nlp_settle, interval_s, degree,
                                       warm, warm_runs, linear_solver, progress, "coarse",
                                       False, duration_free, mode, max_iter,
                                       backoff_rounds=backoff_rounds, log=log,
                                       checked_on=fine_c if refine else coarse_c)
        stages.append(st)
        # a refinement is posed as its coarse stage was (or as FINE_FORMULATION says), and
        # not retried otherwise: if it fails, the coarse optimum stands
        fine_forms = tuple(f for f in FORMULATIONS
                           if f.name == (FINE_FORMULATION or st.formulation))
        log(f"  coarse: {st.status} in {st.iterations} iterations ({st.backoff_rounds} "
            f"back-off rounds), {st.wall_time_s:.1f} s")
        coarse_optimum = None
        if refine and coarse_c is not fine_c:
            coarse_optimum = (sched, st, peak)
            runs = [simulate(lp.model, sched, case, compiled=c, settle_s=nlp_settle)
                    for case, c in fine_c.items()]
            t0 = time.perf_counter()
            try:
                # a refinement: if it needs more than this, the coarse optimum stands
                sched, st, peak = _solve_stage(lp, fine_c, shape, nlp_settle, interval_s, degree,
                                               sched, runs, linear_solver, progress, "fine",
                                               True, duration_free, mode,
                                               min(max_iter, FINE_MAX_ITER), True,
                                               backoff_rounds=backoff_rounds, log=log,
                                               formulations=fine_forms)
                stages.append(st)
                log(f"  fine: {st.status} in {st.iterations} iterations, {st.wall_time_s:.1f} s")
            except ComputationError as exc:
                # the coarse optimum stands; the verification on the fine mesh judges it
                stages.append(StageStats("fine", n_fine, "failed: " + str(exc), 0,
                                         time.perf_counter() - t0, st.objective, {}))
                notes.append(f"fine stage did not converge ({exc}); the coarse optimum is "
                             f"verified on the fine mesh instead")
                log(f"  fine: did not converge; keeping the coarse optimum ({exc})")
                coarse_optimum = None
        stages_all += stages
        if best is None or st.objective < best[1].objective:
            best = (sched, st, peak, name, fine_c, coarse_optimum)
    sched, st, peak, warm_name, fine_c, coarse_optimum = best
    if notes:
        sched = sched.model_copy(update={"strategy": "optimised (coarse mesh)"})
    sched = sched.model_copy(update={"objective_value": st.objective})

    verification, results = verify(lp, sched, peak, fine_c, verify_elements)
    if not verification["passed"] and coarse_optimum is not None:
        # the fine optimum breaks a limit forward (back-off ran out): the coarse one,
        # checked on the same fine mesh, stands if it passes
        c_sched, c_st, c_peak = coarse_optimum
        c_sched = c_sched.model_copy(update={"strategy": "optimised (coarse mesh)",
                                             "objective_value": c_st.objective})
        c_ver, c_res = verify(lp, c_sched, c_peak, fine_c, verify_elements)
        broke = "; ".join(f"{m['limit']} at {m['where']}" for m in verification["mismatches"])
        log(f"  the fine optimum fails its forward check ({broke}); the coarse optimum "
            f"{'passes' if c_ver['passed'] else 'fails too'} on the fine mesh")
        if c_ver["passed"]:
            notes.append(f"the fine optimum failed its forward check ({broke}); the coarse "
                         f"optimum passes on the fine mesh and stands")
            sched, st, peak, verification, results = c_sched, c_st, c_peak, c_ver, c_res
    return OptimisationResult(schedule=sched, objective_value=st.objective, stages=stages_all,
                              verification=verification, results=results,
                              collocation_peak_N=peak,
                              wall_time_s=time.perf_counter() - t_start, warm_start=warm_name,
                              notes=notes)


def check_feasible_at_rest(lp: LoadedProblem) -> None:
    """Limits that the belt breaks before it moves make the problem infeasible: say so
    before any solve."""
    from seqopt.errors import InputError
    from seqopt.model.mesh import build_mesh
    from seqopt.statics import rest_tensions_N

    lim = lp.problem.limits
    for case in lp.problem.loading:
        rest = rest_tensions_N(build_mesh(lp.model, case, lp.problem.elements))
        if lim.min_tension_N is not None and rest.min() < lim.min_tension_N:
            raise InputError(lp.source, "limits.min_tension_N",
                             f"{lim.min_tension_N:.0f} N is above the belt's tension at rest "
                             f"({rest.min():.0f} N, loading '{case}'): no schedule can meet it")
        if rest.max() > lp.max_tension_N:
            raise InputError(lp.source, "limits.max_tension_N",
                             f"{lp.max_tension_N:.0f} N is below the belt's tension at rest "
                             f"({rest.max():.0f} N, loading '{case}'): no schedule can meet it")


def verify(lp: LoadedProblem, sched: Schedule, colloc_peak_N: float, compiled: dict,
           verify_elements: int | None = None, acceleration_table_m_s2=None,
           ) -> tuple[dict, list[SimulationResult]]:
    """Forward-simulate the optimum on every case and check every limit (a free-form
    optimum: its acceleration table, on models compiled with that table's grid)."""
    settle = lp.problem.decision.settle_s
    results = []
    mismatches = []
    for case, c in compiled.items():
        if verify_elements is not None:
            dyn = c.dyn
            table = ((dyn.table_intervals, dyn.table_interval_s)
                     if acceleration_table_m_s2 is not None else None)
            c = compile_model(lp.model, case, verify_elements,
                              shapes=tuple(d.shape for d in sched.drives), table=table)
        r = simulate(lp.model, sched, case, compiled=c, settle_s=settle,
                     acceleration_table_m_s2=acceleration_table_m_s2)
        results.append(r)
        for v in check_limits(lp, r, tolerance=LIMIT_TOLERANCE):
            mismatches.append({"case": case, **v.as_dict()})
    forward_peak = max(float(r.element_tension_N.max()) for r in results)
    peak_err = abs(forward_peak - colloc_peak_N) / forward_peak
    if peak_err > PEAK_AGREEMENT:
        mismatches.append({"case": "all", "limit": "peak_tension_agreement",
                           "value": peak_err, "bound": PEAK_AGREEMENT, "unit": "-",
                           "where": "collocation vs forward", "time_s": 0.0})
    spread = max(drive_distance_spread(r) for r in results)
    if spread > DISPLACEMENT_TOLERANCE:
        mismatches.append({"case": "all", "limit": "equal_displacement", "value": spread,
                           "bound": DISPLACEMENT_TOLERANCE, "unit": "-", "where": "drives",
                           "time_s": float(sched.duration_s)})
    return {
        "passed": not mismatches,
        "tolerance": {"limits_fraction": LIMIT_TOLERANCE, "peak_tension_agreement": PEAK_AGREEMENT,
                      "equal_displacement": DISPLACEMENT_TOLERANCE},
        "forward_peak_tension_N": forward_peak,
        "collocation_peak_tension_N": colloc_peak_N,
        "peak_tension_mismatch": peak_err,
        "equal_displacement_spread": spread,
        "elements": results[0].mesh.n_elements,
        "mismatches": mismatches,
    }, results


def free_form_gap(lp: LoadedProblem, elements: int | None = None, interval_s: float = 0.5,
                  linear_solver: str = "mumps") -> dict:
    """What the breakpoint form leaves on the table: the optimum of the same problem and
    mesh with the breakpoints and with a free-form acceleration per interval (jerk-bounded
    if the problem says so), both warm-started from the reference schedule, and both
    verified by forward simulation (the free-form one runs its acceleration table)."""
    settle = lp.problem.decision.settle_s
    sched = lp.reference_schedule()
    plain = {case: compile_model(lp.model, case, elements) for case in lp.problem.loading}
    runs = [simulate(lp.model, sched, case, compiled=c, settle_s=settle)
            for case, c in plain.items()]
    out = {}
    for mode in ("breakpoints", "free"):
        compiled = plain
        if mode == "free":
            n_intervals = int(math.ceil((sched.duration_s + settle) / interval_s - 1e-9))
            table = (n_intervals, (sched.duration_s + settle) / n_intervals)
            compiled = {case: compile_model(lp.model, case, elements, table=table)
                        for case in lp.problem.loading}
        nlp = StartNLP(lp, list(compiled.values()), mode=mode, interval_s=interval_s,
                       settle_s=settle)
        nlp.warm_start(sched, runs)
        nlp.opti.solver("ipopt", {"expand": True, "print_time": False},
                        ipopt_options(linear_solver, quiet=True,
                                      objective_scale=nlp.objective_scale()))
        t0 = time.perf_counter()
        try:
            sol = nlp.opti.solve()
        except RuntimeError as exc:
            raise ComputationError(f"free-form comparison: the {mode} NLP did not converge "
                                   f"({nlp.opti.stats().get('return_status')})") from exc
        wall = time.perf_counter() - t0
        peak = (float(sol.value(nlp.peak)) * nlp.t_ref if nlp.peak is not None else
                float(max(np.max(sol.value(c.outputs["tension"])) for c in nlp.cases)))
        if mode == "breakpoints":
            found = schedule_from_solution(nlp, [sol.value(T) for T in nlp.T])
            acc = None
        else:
            found = sched.model_copy(update={"strategy": "free-form"})
            acc = np.asarray(sol.value(nlp.A), float).reshape(nlp.K, nlp.N)
        ver, results = verify(lp, found, peak, compiled, acceleration_table_m_s2=acc)
        out[mode] = {"objective": nlp.objective_value(sol),
                     "peak_tension_N": peak,
                     "forward_peak_tension_N": ver["forward_peak_tension_N"],
                     "verified": ver["passed"], "mismatches": ver["mismatches"],
                     "iterations": int(nlp.opti.stats()["iter_count"]), "wall_time_s": wall}
        if acc is not None:
            out[mode]["acceleration_m_s2"] = acc.tolist()
            out[mode]["interval_s"] = nlp.h
    out["gap"] = 1.0 - out["free"]["objective"] / out["breakpoints"]["objective"]
    out["forward_peak_gap"] = 1.0 - (out["free"]["forward_peak_tension_N"]
                                     / out["breakpoints"]["forward_peak_tension_N"])
    return out
