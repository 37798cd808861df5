"""Optimise a start schedule: solve, simulate, refine, until the forward run agrees.

One loop (:func:`optimise`):

1. warm start: the problem's strategies (concurrent, sequenced-accel,
   sequenced-breakaway) are simulated and ranked by broken limits, then by the objective
   (:func:`seqopt.optimise.objective.objective_of_runs`); the best gives the first
   mesh's phases (its tied breakpoints share a boundary) and the initial point;
2. with several loading cases, the first case alone is solved first, on a coarser mesh
   still (``SolverOptions.continuation_elements``), and its optimum is the warm start for
   all cases together (``SolverOptions.case_continuation``);
3. solve the NLP of :mod:`seqopt.optimise.transcription` with IPOPT;
4. simulate the optimum forward on the problem's mesh (and on the NLP's, when that is
   coarser) and check every limit (:func:`verify`);
5. if the check fails, refine and re-solve from the optimum: where the NLP's own mesh
   agrees with its forward run but the problem's mesh does not, in elements (first the
   coarse NLP's limits shifted by what the problem's mesh loses against it,
   :func:`element_shifts`, then the NLP on the problem's mesh); otherwise in time: the
   limits shifted by what the forward run loses against the collocation
   (:func:`time_shifts`, on the same phases and intervals), then doubling the intervals
   of the phases where the forward run breaks a limit or the collocation and the forward
   run disagree most.
   Between rounds the phases follow the optimum's breakpoints;
6. with ``split_ties``, a verified optimum whose tied breakpoints pull apart (their
   offsets' multipliers, :func:`_regrouped`) is re-solved with them split. The loop
   returns the best verified optimum of its rounds.

A stop problem (``problem.kind`` stop) runs the same loop on its stop: its warm start is
the better of the concurrent and the sequenced stop
(:func:`seqopt.strategies.sequenced_stop_schedule`),
its NLP the start's in the stop's own time from the steady running state, and its forward
runs stops from that state.

A solve that does not converge raises :class:`~seqopt.errors.ComputationError` naming
IPOPT's status and the constraint group it violates most; a loop that ends with a
failing forward check returns its last optimum with ``verification["passed"]`` false,
which the command line reports as a failure.
"""

from __future__ import annotations

import signal
import time
from dataclasses import dataclass, field, replace

import numpy as np

from seqopt.errors import ComputationError, InputError, SeqoptError
from seqopt.limits import check_limits, drive_distance_spread, path_limits
from seqopt.optimise.objective import objective_of_runs
from seqopt.optimise.transcription import (PhaseMesh, StartNLP, breakpoint_rows,
                                           point_layout, radau_matrices)
from seqopt.schema.problem import LoadedProblem, SolverOptions
from seqopt.schema.schedule import Schedule
from seqopt.model.control import model_with_shares
from seqopt.simulate import SimulationResult, compile_model, simulate

IPOPT_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@dataclass
class Round:
    """One solve of the loop and its forward check."""

    elements: int
    phases: int
    intervals: int
    variables: int
    constraints: int
    status: str
    iterations: int
    build_time_s: float
    solve_time_s: float
    objective: float
    forward_passed: bool | None   # None: not checked (a continuation stage)
    refined: str = ""     # what the next round changed


@dataclass
class OptimisationResult:
    schedule: Schedule
    objective_value: float
    rounds: list[Round]
    verification: dict
    results: list[SimulationResult]      # forward runs of the optimum, one per case
    collocation_peak_N: float
    wall_time_s: float
    warm_start: str
    forward_runs: int = 0
    notes: list[str] = field(default_factory=list)
    # the warm start's runs of each strategy, by name, one per case of the NLP's first mesh
    strategy_results: dict[str, list[SimulationResult]] = field(default_factory=dict)

    @property
    def solver(self) -> dict:
        return {"status": self.rounds[-1].status,
                "iterations": sum(r.iterations for r in self.rounds),
                "rounds": [vars(r) for r in self.rounds], "wall_time_s": self.wall_time_s,
                "forward_runs": self.forward_runs, "warm_start": self.warm_start}


def ipopt_options(opt: SolverOptions, objective_scale: float, warm: bool) -> dict:
    """IPOPT's settings from the solver options.

    MUMPS stalls in its first factorisation on these KKT systems unless its MC64
    permutation and scaling are off. The objective is scaled by ``objective_scale`` (see
    :meth:`StartNLP.objective_scale`) and the stopping tolerances alike, so that they ask
    of the problem what they would unscaled. The breakpoints start where the warm start
    puts them (a small ``bound_push``: moving a phase boundary moves its points), the
    inequality rows' slacks as IPOPT prefers. A later round starts at a smaller barrier.
    """
    opts = {"max_iter": opt.max_iter, "tol": opt.tol * objective_scale,
            "acceptable_tol": opt.acceptable_tol * objective_scale, "acceptable_iter": 10,
            "print_level": 0, "sb": "yes", "linear_solver": opt.linear_solver,
            "obj_scaling_factor": float(objective_scale), "mu_strategy": opt.mu_strategy,
            "mu_max": opt.mu_max,
            "bound_push": 1e-6, "bound_frac": 1e-6,
            "slack_bound_push": 1e-2, "slack_bound_frac": 1e-2}
    if opt.linear_solver == "mumps":
        opts.update(mumps_permuting_scaling=0, mumps_scaling=0)
    if warm:
        opts.update(mu_init=1e-3)
    return opts


def best_strategy(problem: LoadedProblem, compiled: dict, settle_s: float, log):
    """Simulate the strategies on the compiled cases; return (name, schedule, runs) of the
    best (fewest broken limits, then the lowest objective) and every strategy's runs by
    name."""
    from seqopt.strategies import make_schedule, sequenced_stop_schedule, wave_delays

    scheds = {problem.reference_schedule().strategy: problem.reference_schedule()}
    delays = None
    if len(problem.model.drives) > 1:
        first = problem.problem.loading[0]
        try:
            delays = [d.travel_time_s for d in wave_delays(problem.model, first,
                                                           compiled[first].mesh.n_elements)]
        except SeqoptError as exc:  # a mesh too coarse to time the fronts
            log(f"  sequenced starts: no delays on this mesh ({exc})")
    if delays is not None and problem.kind == "stop":
        try:
            scheds["sequenced-stop"] = sequenced_stop_schedule(problem.reference_schedule(),
                                                               delays)
        except InputError as exc:
            log(f"  sequenced-stop: not usable as a warm start ({exc})")
    elif delays is not None:
        for name in ("sequenced-accel", "sequenced-breakaway"):
            try:
                scheds[name] = make_schedule(problem.model, name, delays,
                                             problem.problem.start.duration_s)
            except InputError as exc:  # a sequence that cannot close is no warm start
                log(f"  {name}: not usable as a warm start ({exc})")
    ranked = []
    shape = problem.motion.shape
    for name, sched in scheds.items():
        # in running order: the NLP reads the k-th profile as the mesh's k-th drive's
        sched = sched.for_model(problem.model).model_copy(update={"drives": [
            d.model_copy(update={"shape": shape}) for d in sched.drives]})
        runs = [simulate(problem.model, sched, case, event=sched.kind, compiled=c,
                         settle_s=settle_s) for case, c in compiled.items()]
        broken = sum(len(check_limits(problem, r)) for r in runs)
        value = objective_of_runs(problem, runs, breakpoint_rows(sched))
        ranked.append((broken, value, name, sched, runs))
        log(f"  {name}: {broken} broken limits, objective {value:.4f}")
    ranked.sort(key=lambda r: (r[0], r[1]))
    return ranked[0][2], ranked[0][3], ranked[0][4], {r[2]: r[4] for r in ranked}


class _Interrupt:
    """SIGINT during a solve: remembered, and IPOPT is asked to stop at its next
    iteration (CasADi would otherwise swallow the KeyboardInterrupt); re-raised after."""

    def __init__(self):
        self.hit = False

    def __enter__(self):
        self._old = signal.getsignal(signal.SIGINT)
        try:
            signal.signal(signal.SIGINT, self._handler)
        except ValueError:  # not the main thread: leave the default handling
            self._old = None
        return self

    def _handler(self, signum, frame):
        self.hit = True

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        if self.hit:
            raise KeyboardInterrupt
        return False


def _iteration_callback(nlp: StartNLP, stage: str, report, interrupt: _Interrupt):
    """An IPOPT iteration callback: reports (stage, iteration, objective, infeasibility)
    and stops the solve when an interrupt arrived."""
    import casadi as ca

    bounds = nlp.bounds()
    lbg, ubg = bounds["lbg"], bounds["ubg"]
    nx, ng = len(bounds["lbx"]), len(lbg)

    class Callback(ca.Callback):
        def __init__(self):
            ca.Callback.__init__(self)
            self.it = 0
            self.construct("iteration_callback", {})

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
                return ca.Sparsity.dense(nx)
            if name in ("g", "lam_g"):
                return ca.Sparsity.dense(ng)
            return ca.Sparsity(0, 0)

        def eval(self, arg):
            if report is not None:
                g = np.asarray(arg[2]).ravel()
                inf = float(np.max(np.maximum(np.maximum(lbg - g, g - ubg), 0.0), initial=0.0))
                report(stage, self.it, float(arg[1]), inf)
            self.it += 1
            return [1 if interrupt.hit else 0]

    return Callback()


@dataclass
class _Solved:
    nlp: StartNLP
    w: np.ndarray
    lam_g: np.ndarray
    lam_p: np.ndarray
    status: str
    iterations: int
    build_time_s: float
    solve_time_s: float


class SlacksLeft(ComputationError):
    """A solve that converged with limits giving way (elastic slacks above the tolerance);
    ``solved`` is its optimum, which the loop simulates before it takes this for a
    failure (the collocation may be stricter than the forward run)."""

    def __init__(self, message: str, solved: _Solved):
        super().__init__(message)
        self.solved = solved


def peak_rows(problem, mesh: PhaseMesh, schedule: Schedule, runs, opt: SolverOptions,
              also: list[np.ndarray] | None = None) -> list[np.ndarray] | None:
    """Per case, where the peak tension's epigraph rows are imposed: the elements and points
    whose tension in the forward ``runs`` of ``schedule`` reaches ``peak_rows_fraction`` of
    their peak, or where ``also`` says. The others cannot be the peak near this schedule;
    each of their rows would only add the barrier's push on the peak and a row to every
    factorisation. The loop checks every point after a solve and adds any that passes the
    peak."""
    if opt.peak_rows_fraction <= 0 or problem.problem.objective.peak_tension <= 0:
        return None
    tau, _ = radau_matrices(opt.degree)
    t = point_layout(mesh, tau, opt.limit_points).times(mesh, breakpoint_rows(schedule))
    tens = [np.vstack([np.interp(t, r.t_s, r.element_tension_N[:, e])
                       for e in range(r.element_tension_N.shape[1])]) for r in runs]
    top = max(float(x.max()) for x in tens)
    masks = [x >= opt.peak_rows_fraction * top for x in tens]
    if also is not None:
        masks = [m | a for m, a in zip(masks, also)]
    return masks


def solve_nlp(problem, compiled: dict, mesh: PhaseMesh, schedule: Schedule, runs,
              opt: SolverOptions, warm: bool, stage: str, progress=None, rows=None,
              shifts=None, warm_start_only: bool = False) -> _Solved:
    """Build the NLP on ``mesh`` (its limits shifted by ``shifts``, see
    :func:`element_shifts`), start it at ``schedule`` and its forward ``runs``, and solve
    it; raise :class:`ComputationError` if IPOPT does not converge.

    A solve that ends with limits giving way at ``opt.elastic_weight`` is solved again
    from the same start at prices ``slack_escalation`` times higher, up to
    ``slack_retries`` times (IPOPT's path from a warm start that breaks limits depends on
    their price); slacks left after that raise :class:`SlacksLeft`, or with
    ``warm_start_only`` (a solve whose optimum only starts the next) return the last
    optimum. The iterations and times count every attempt."""
    iterations = build_s = solve_s = 0
    for attempt in range(opt.slack_retries + 1):
        price = opt.elastic_weight * opt.slack_escalation**attempt
        priced = opt if attempt == 0 else opt.model_copy(update={"elastic_weight": price})
        at = stage if attempt == 0 else f"{stage}, slacks at {price:g}"
        solved = _solve_once(problem, compiled, mesh, schedule, runs, priced, warm, at,
                             progress, rows, shifts)
        iterations += solved.iterations
        build_s += solved.build_time_s
        solve_s += solved.solve_time_s
        given = {k: v for k, v in solved.nlp.slack_values(solved.w).items()
                 if v > opt.limit_tolerance}
        if not given:
            break
    solved = replace(solved, iterations=iterations, build_time_s=build_s,
                     solve_time_s=solve_s)
    if given and not warm_start_only:
        msg = ", ".join(f"{k.replace(' slack', '')} by {v:.3g}" for k, v in given.items())
        raise SlacksLeft(f"IPOPT found no schedule that meets every limit ({at}; "
                         f"{solved.status}, {iterations} iterations): the limits give way at "
                         f"the optimum, in units of their sizes: {msg}", solved)
    return solved


def _solve_once(problem, compiled: dict, mesh: PhaseMesh, schedule: Schedule, runs,
                opt: SolverOptions, warm: bool, stage: str, progress, rows, shifts
                ) -> _Solved:
    """One IPOPT solve of the NLP at ``opt``'s slack price (see :func:`solve_nlp`)."""
    import casadi as ca

    t0 = time.perf_counter()
    nlp = StartNLP(problem, list(compiled.values()), mesh, schedule, opt, peak_rows=rows,
                   limit_shifts=shifts)
    w0 = nlp.with_slacks(nlp.project(nlp.initial_guess(schedule, runs)))
    with _Interrupt() as interrupt:
        cb = _iteration_callback(nlp, stage, progress, interrupt)
        solver = ca.nlpsol("seqopt", "ipopt", nlp.nlp(),
                           {"expand": opt.expand, "print_time": False, "iteration_callback": cb,
                            "ipopt": ipopt_options(opt, nlp.objective_scale(), warm)})
        build = time.perf_counter() - t0
        t1 = time.perf_counter()
        res = solver(x0=w0, p=nlp.parameters(), **nlp.bounds())
        solve_time = time.perf_counter() - t1
    stats = solver.stats()
    status = stats.get("return_status", "unknown")
    iters = int(stats.get("iter_count", 0))
    if status not in IPOPT_SUCCESS:
        viol = nlp.violations(np.asarray(res["g"]).ravel())
        worst = sorted(viol.items(), key=lambda kv: -kv[1])
        msg = ", ".join(f"{k} {v:.3g}" for k, v in worst[:3] if v > 0) or "none violated"
        raise ComputationError(f"IPOPT did not converge ({status}, {iters} iterations, "
                               f"{stage}); most violated constraint groups (scaled): {msg}")
    return _Solved(nlp, np.asarray(res["x"]).ravel(), np.asarray(res["lam_g"]).ravel(),
                   np.asarray(res["lam_p"]).ravel(), status, iters, build, solve_time)


def _held_forward(problem, exc: ComputationError, run_all, target: dict,
                  opt: SolverOptions):
    """(optimum, its forward runs on the problem's mesh) of a solve that ended with slacks
    (:class:`SlacksLeft`) if those runs hold every limit: the collocation was then
    stricter than the forward run, which is the check; else None."""
    if not isinstance(exc, SlacksLeft):
        return None
    results = run_all(exc.solved.nlp.schedule_of(exc.solved.w), target)
    if any(check_limits(problem, r, tolerance=opt.limit_tolerance) for r in results):
        return None
    return exc.solved, results


def verify(problem: LoadedProblem, sched: Schedule, colloc_peak_N: float,
           results: list[SimulationResult], opt: SolverOptions,
           agreement: list[SimulationResult] | None = None) -> dict:
    """Check forward runs of an optimum (one per case) against every limit and equal
    displacement, and the collocation's peak tension against the forward runs on the
    NLP's own element mesh (``agreement``, default ``results``): that agreement measures
    the transcription in time, while the limits hold on the problem's mesh."""
    mismatches = []
    for r in results:
        for v in check_limits(problem, r, tolerance=opt.limit_tolerance):
            mismatches.append({"case": r.mesh.loading, **v.as_dict()})
    forward_peak = max(float(r.element_tension_N.max()) for r in results)
    same_mesh_peak = max(float(r.element_tension_N.max()) for r in (agreement or results))
    peak_err = abs(same_mesh_peak - colloc_peak_N) / same_mesh_peak
    if peak_err > opt.peak_agreement:
        mismatches.append({"case": "all", "limit": "peak_tension_agreement",
                           "value": peak_err, "bound": opt.peak_agreement, "unit": "-",
                           "where": "collocation vs forward", "time_s": 0.0})
    spread = max(drive_distance_spread(r) for r in results)
    if spread > opt.displacement_tolerance:
        mismatches.append({"case": "all", "limit": "equal_displacement", "value": spread,
                           "bound": opt.displacement_tolerance, "unit": "-", "where": "drives",
                           "time_s": float(sched.duration_s)})
    return {
        "passed": not mismatches,
        "tolerance": {"limits_fraction": opt.limit_tolerance,
                      "peak_tension_agreement": opt.peak_agreement,
                      "equal_displacement": opt.displacement_tolerance},
        "forward_peak_tension_N": forward_peak,
        "collocation_peak_tension_N": colloc_peak_N,
        "forward_peak_tension_on_nlp_mesh_N": same_mesh_peak,
        "peak_tension_mismatch": peak_err,
        "equal_displacement_spread": spread,
        "elements": results[0].mesh.n_elements,
        "mismatches": mismatches,
    }


def element_shifts(problem: LoadedProblem, mesh: PhaseMesh, schedule: Schedule, opt: SolverOptions,
                   nlp_runs, target_runs) -> dict:
    """How much more margin each limit row of the NLP's coarser element mesh must keep at
    each of its points so that the limit holds on the problem's mesh.

    Per (loading case, limit index in :func:`seqopt.limits.path_limits`): rows x points
    of the NLP on ``mesh`` at ``schedule``, in units of each row's size. A point's shift
    is the row's margin there in the forward run on the NLP's mesh (``nlp_runs``) less its
    smallest margin on the problem's mesh (``target_runs``) between the point's neighbours
    in time, both runs of ``schedule``; never negative. Element rows (tensions) differ in
    number between the meshes and share one shift per point, from their worst rows. At
    ``schedule`` the shifted coarse margin at each point is then the fine mesh's worst
    margin around it: the shift binds where the fine mesh comes near a limit that the
    coarse one keeps clear of (the dips at the drives' acceleration steps, which the finer
    mesh resolves more sharply) and nowhere else. The points move with the phases, so a
    shift stays with the breakpoint it belongs to."""
    from seqopt.limits import signals_of_run

    tau, _ = radau_matrices(opt.degree)
    t_pts = point_layout(mesh, tau, opt.limit_points).times(mesh, breakpoint_rows(schedule))
    out = {}
    for rc, rt in zip(nlp_runs, target_runs):
        case = rc.mesh.loading
        sig_c, sig_t = signals_of_run(rc), signals_of_run(rt)
        t = rc.t_s
        for i, (pc, pt) in enumerate(zip(path_limits(problem, rc.mesh),
                                         path_limits(problem, rt.mesh))):
            mc = np.asarray(pc.margin(sig_c), float) / pc.size[:, None]
            mt = np.asarray(pt.margin(sig_t), float) / pt.size[:, None]
            mt = np.vstack([np.interp(t, rt.t_s, row) for row in mt])
            if mc.shape != mt.shape:
                mc, mt = mc.min(axis=0, keepdims=True), mt.min(axis=0, keepdims=True)
            at_pts = np.vstack([np.interp(t_pts, t, row) for row in mc])
            shift = np.maximum(at_pts - smallest_near_points(mt, t, t_pts), 0.0)
            if np.any(shift > 0):
                out[(case, i)] = shift
    return out


def smallest_near_points(rows: np.ndarray, t_s: np.ndarray, t_pts: np.ndarray) -> np.ndarray:
    """Each row's smallest value at the instants ``t_s`` between each point's neighbours
    in time (rows x points ``t_pts``; at a point without instants there, its value
    interpolated at the point)."""
    grid = np.unique(t_pts)
    at = np.searchsorted(grid, t_pts)
    lo = grid[np.maximum(at - 1, 0)]
    hi = grid[np.minimum(at + 1, len(grid) - 1)]
    out = np.empty((rows.shape[0], len(t_pts)))
    for p in range(len(t_pts)):
        window = (t_s >= lo[p]) & (t_s <= hi[p])
        out[:, p] = (rows[:, window].min(axis=1) if window.any()
                     else [np.interp(t_pts[p], t_s, row) for row in rows])
    return out


def time_shifts(problem: LoadedProblem, nlp: StartNLP, w: np.ndarray, runs) -> dict:
    """How much more margin each limit row of the NLP must keep at each of its points so
    that the limit holds in the forward run on the NLP's own element mesh.

    Per (loading case, limit index in :func:`seqopt.limits.path_limits`): rows x points
    of ``nlp``, in units of each row's size. A point's shift is the collocation's margin
    there at the optimum ``w`` less the forward run's (``runs``, one per case, of the
    optimum) smallest margin between the point's neighbours in time; never negative. It
    binds where the polynomials are kinder than the forward run: a wave they resolve too
    smoothly, a dip between the points. The points move with the phases, so on a mesh of
    the same phases and intervals a shift stays with the instant it belongs to."""
    from seqopt.limits import scaled_margin, signals_of_run

    t_pts = nlp.layout.times(nlp.mesh, nlp.breakpoints_of(w))
    colloc = nlp.limit_margins_at_points(w)
    out = {}
    for run in runs:
        case = run.mesh.loading
        sig = signals_of_run(run)
        for i, pl in enumerate(path_limits(problem, run.mesh)):
            if (case, i) not in colloc:
                continue
            forward = scaled_margin(pl, sig, run.t_s, run.start_end_s)
            near = smallest_near_points(forward, run.t_s, t_pts)
            shift = np.broadcast_to(colloc[(case, i)], near.shape) - near
            # never negative; none where the forward run has no margin (outside a window)
            shift = np.where(shift > 0, shift, 0.0)
            if np.any(shift > 0):
                out[(case, i)] = shift
    return out


def check_feasible_at_rest(problem: LoadedProblem) -> None:
    """Limits that the belt breaks before it moves make the problem infeasible: say so
    before any solve."""
    from seqopt.model.mesh import build_mesh
    from seqopt.model.rest import rest_tensions_N

    lim = problem.problem.limits
    floor, field = lim.min_tension_N, "limits.min_tension_N"
    if problem.kind == "stop" and problem.problem.stop.min_tension_N is not None:
        # a stopped belt settles to its state at rest
        floor, field = problem.problem.stop.min_tension_N, "stop.min_tension_N"
    for case in problem.problem.loading:
        rest = rest_tensions_N(build_mesh(problem.model, case, problem.problem.elements))
        if floor is not None and rest.min() < floor:
            raise InputError(problem.source, field,
                             f"{floor:.0f} N is above the belt's tension at rest "
                             f"({rest.min():.0f} N, loading '{case}'): no schedule can meet it")
        if rest.max() > problem.max_tension_N:
            raise InputError(problem.source, "limits.max_tension_N",
                             f"{problem.max_tension_N:.0f} N is below the belt's tension at rest "
                             f"({rest.max():.0f} N, loading '{case}'): no schedule can meet it")


def check_feasible_in_running(problem: LoadedProblem, compiled: dict, tolerance: float) -> None:
    """A stop begins in steady running: a limit the belt breaks there (by more than
    ``tolerance`` of its size) makes the stop problem infeasible; say which, where and by
    how much, before any solve."""
    from seqopt.limits import Signals
    from seqopt.simulate import running_state

    v = problem.speed_m_s
    for case, c in compiled.items():
        y = running_state(c, v)
        K = c.dyn.n_drives
        tension, traction, xc = (np.asarray(a, float) for a in
                                 c.out_held(y, np.full(K, v), np.zeros(K)))
        sig = Signals(tension, traction, xc, y[c.dyn.slices()["v"]][:, None])
        for pl in path_limits(problem, c.mesh):
            if pl.window != "all":
                continue
            margin = np.asarray(pl.margin(sig), float).ravel() / pl.size
            r = int(np.argmin(margin))
            if margin[r] < -tolerance:
                raise InputError(problem.source, "stop",
                                 f"in steady running at {v:g} m/s (loading '{case}') the belt "
                                 f"breaks {pl.name} at {pl.where[r]} by {-margin[r]:.3g} of "
                                 f"its size before the stop begins: no stop can meet it")


def _regrouped(nlp: StartNLP, w: np.ndarray, lam_g: np.ndarray, lam_p: np.ndarray,
               tie_s: float, push_tol: float = 1e-4) -> list[list[tuple[int, int]]]:
    """The phase groups of an optimum: its breakpoints in time order, and within a tie
    (breakpoints closer than ``tie_s``) the mesh's groups kept unless the optimum pulls
    them apart by more than ``push_tol`` (objective per second). A breakpoint's pull is
    its sensitivity: inside a group, the multiplier of its offset from the group
    (``lam_p``, minus the objective's rate as the breakpoint moves later); between groups,
    the multiplier of the phase-order row that holds it back. A tie that is pulled apart
    is split, the breakpoints that pull earlier first; one that is not keeps the mesh's
    grouping and order, so an optimum that nothing pulls leaves the mesh as it is."""
    groups = nlp.mesh.groups
    T = nlp.breakpoints_of(w)
    push = np.zeros_like(T)
    for k in range(nlp.K):
        for j in range(4):
            push[k, j] = lam_p[4 * k + j]
    for p, row in enumerate(nlp.order_rows):
        if row is None:
            continue
        lam = lam_g[row]   # row: G[p+1] - G[p] >= 0; lam < 0 while it holds them apart
        if abs(lam) > push_tol:
            for kj in groups[p + 1]:
                push[kj] += lam / len(groups[p + 1])  # held back from moving earlier
            for kj in groups[p]:
                push[kj] -= lam / len(groups[p])      # held back from moving later
    position = {kj: i for i, kj in enumerate(nlp.mesh.order)}
    units = sorted(range(len(groups)), key=lambda g: (T[groups[g][0]], g))
    out, cluster = [], []
    for g in units + [None]:
        if g is not None and cluster and T[groups[g][0]] - T[groups[cluster[0]][0]] <= tie_s:
            cluster.append(g)
            continue
        if cluster:
            members = [kj for c in cluster for kj in groups[c]]
            pulls = [push[kj] for kj in members]
            if len(members) > 1 and max(pulls) - min(pulls) > push_tol:
                members.sort(key=lambda kj: (push[kj], position[kj]))
                out += [[kj] for kj in _own_order_kept(members)]
            else:
                out += [list(groups[c]) for c in cluster]
        cluster = [g] if g is not None else []
    return out


def _own_order_kept(group):
    """A tie group's order with each drive's breakpoints still T0 < T1 < T2 < Tf."""
    out = list(group)
    for k in {g[0] for g in group}:
        slots = [i for i, g in enumerate(out) if g[0] == k]
        mine = sorted((out[i] for i in slots), key=lambda g: g[1])
        for i, g in zip(slots, mine):
            out[i] = g
    return out


def _refine_in_time(nlp: StartNLP, w: np.ndarray, mesh: PhaseMesh, groups, runs_nlp, opt,
                    ver_nlp: dict) -> tuple[PhaseMesh, str]:
    """The next mesh in time: phases of ``groups`` with intervals of about
    ``interval_s`` at the optimum's breakpoints ``T``, and twice as many intervals (as the
    last mesh had) in the phases where the forward run on the NLP's mesh broke a limit,
    where the collocation and the forward run disagree most (in a drive's traction and in
    an element's tension), and, when the two peaks disagree, where the forward run's peak
    is."""
    T = nlp.breakpoints_of(w)
    new = PhaseMesh.from_groups(groups, T, mesh.Ts, mesh.t_end, opt.interval_s)
    B = np.array(new.boundaries(T), float)
    times = [m["time_s"] for m in ver_nlp["mismatches"] if m["case"] != "all"]
    peak_disagrees = any(m["limit"] == "peak_tension_agreement" for m in ver_nlp["mismatches"])
    # the worst disagreement of tension and traction, per case, at the collocation points
    t_col = nlp.point_times(T)
    for colloc, run in zip(nlp.collocated(w), runs_nlp):
        dev = np.zeros_like(t_col)
        for k in range(nlp.K):
            fwd = np.interp(t_col, run.t_s, run.drive_traction_N[:, k])
            dev = np.maximum(dev, np.abs(fwd - colloc["traction_N"][k]))
        times.append(float(t_col[int(np.argmax(dev))]))
        dev = np.zeros_like(t_col)
        for e, row in enumerate(np.atleast_2d(colloc["tension_N"])):
            fwd = np.interp(t_col, run.t_s, run.element_tension_N[:, e])
            dev = np.maximum(dev, np.abs(fwd - row))
        times.append(float(t_col[int(np.argmax(dev))]))
        if peak_disagrees:
            # the instant of the forward run's peak, which the collocation misses
            times.append(float(run.t_s[int(np.argmax(run.element_tension_N.max(axis=1)))]))
    refined = {int(np.clip(np.searchsorted(B, t, side="right") - 1, 0, new.n_phases - 1))
               for t in times}
    intervals = list(new.intervals)
    for p in refined:
        # phase p of the new mesh is phase p of the old one where the groups are unchanged
        old = mesh.intervals[p] if new.groups == mesh.groups else 0
        intervals[p] = 2 * max(intervals[p], old)
    new.intervals = intervals
    return new, f"time: phases {sorted(refined)} refined"


def _check_text(ver: dict) -> str:
    """The outcome of :func:`verify` in words: passed, or failed and the first mismatch."""
    if ver["passed"]:
        return "passed"
    if not ver["mismatches"]:
        return "failed"
    m, more = ver["mismatches"][0], len(ver["mismatches"]) - 1
    return (f"failed ({m['limit']} ({m['case']}) at {m['where']}: {m['value']:.4g} "
            f"{m['unit']} against {m['bound']:.4g} {m['unit']}, t = {m['time_s']:.2f} s"
            + (f"; {more} more" if more else "") + ")")


def _round_of(solved: _Solved, elements: int, mesh: PhaseMesh, passed: bool | None) -> Round:
    nlp = solved.nlp
    size = nlp.size()
    return Round(elements=elements, phases=mesh.n_phases, intervals=nlp.n_intervals,
                 variables=size["variables"], constraints=size["constraints"],
                 status=solved.status, iterations=solved.iterations,
                 build_time_s=solved.build_time_s, solve_time_s=solved.solve_time_s,
                 objective=nlp.objective_value(solved.w), forward_passed=passed)


def _best_shape(problem, elements, opt, progress, log, t_start, scenarios=None
                ) -> OptimisationResult:
    """The loop once per S-curve shape of ``decision.shapes``; the best verified optimum
    (else the lowest objective) stands, the others are named in its notes."""
    from copy import copy

    results = []
    for shape in problem.problem.decision.shapes:
        one = copy(problem)
        one.problem = problem.problem.model_copy(update={
            problem.kind: problem.motion.model_copy(update={"shape": shape}),
            "decision": problem.problem.decision.model_copy(update={"shapes": None})})
        log(f"S-curve shape {shape}")
        results.append((shape, optimise(one, elements, options=opt, progress=progress,
                                        log=log, scenarios=scenarios)))
    shape, best = min(results, key=lambda sr: (not sr[1].verification["passed"],
                                               sr[1].objective_value))
    best.notes += [f"shape {s}: objective {r.objective_value:.5g}, verification "
                   f"{'passed' if r.verification['passed'] else 'failed'}"
                   for s, r in results if r is not best]
    best.rounds = [rd for _s, r in results for rd in r.rounds]
    best.forward_runs = sum(r.forward_runs for _s, r in results)
    best.wall_time_s = time.perf_counter() - t_start
    return best


def optimise(problem: LoadedProblem, elements: int | None = None, *,
             options: SolverOptions | None = None, progress=None, log=None,
             scenarios=None) -> OptimisationResult:
    """Optimise the start schedule of ``problem`` (see the module docstring).

    ``elements``: the problem's mesh (default the problem's or the model's); ``options``:
    the solver options (default the problem's ``[solver]``); with ``decision.shapes`` the
    loop runs once per S-curve shape and the best stands; ``progress(stage, iteration,
    objective, infeasibility)`` is called at every IPOPT iteration; ``log(text)`` with each
    step of the loop. ``scenarios``: more parameter scenarios the one schedule must serve
    (robust optimisation), label -> (model, its loading cases), models with the problem's
    drives: each scenario's cases join the problem's in the NLP, the warm start's ranking
    and the forward check, under the limits of ``problem``, as cases labelled ``"case @
    label"``."""
    t_start = time.perf_counter()
    log = log or (lambda msg: None)
    opt = options or problem.problem.solver
    pb = problem.problem
    check_feasible_at_rest(problem)
    if pb.decision.shapes:
        return _best_shape(problem, elements, opt, progress, log, t_start, scenarios)
    settle = pb.decision.settle_s
    shape = problem.motion.shape
    shapes = (shape,) * len(problem.model.drives)

    def compiled_for(n, shares=None, first_only=False):
        # with chosen shares (a schedule's), the models with the drives set as it chose
        base = model_with_shares(problem.model, shares)
        out = {case: compile_model(base, case, n, shapes=shapes)
               for case in (pb.loading[:1] if first_only else pb.loading)}
        if first_only:
            return out
        for label, (model, cases) in (scenarios or {}).items():
            for case in cases:
                c = compile_model(model_with_shares(model, shares), case, n, shapes=shapes)
                c.mesh = replace(c.mesh, loading=f"{case} @ {label}")  # the case's name
                out[c.mesh.loading] = c
        return out

    target = compiled_for(elements or pb.elements)
    if problem.kind == "stop":
        check_feasible_in_running(problem, target, opt.limit_tolerance)
    n_target = next(iter(target.values())).mesh.n_elements
    n_nlp = min(opt.coarse_elements, n_target)
    nlp_c = compiled_for(n_nlp) if n_nlp < n_target else target
    forward_runs = 0

    set_as = {}

    def at_shares(compiled, sched):
        """``compiled`` with the drives set as ``sched`` chose (its ``shares``), rebuilt
        once per mesh and choice: the forward check runs them, and the next NLP starts
        from them."""
        if not sched.shares:
            return compiled
        n = next(iter(compiled.values())).mesh.n_elements
        key = (n, tuple(sorted((k, v.model_dump_json()) for k, v in sched.shares.items())),
               tuple(compiled))
        if key not in set_as:
            every = compiled_for(n, sched.shares)
            set_as[key] = {case: every[case] for case in compiled}
        return set_as[key]

    def run_all(sched, compiled):
        nonlocal forward_runs
        forward_runs += len(compiled)
        compiled = at_shares(compiled, sched)
        return [simulate(problem.model, sched, case, event=sched.kind, compiled=c,
                         settle_s=settle) for case, c in compiled.items()]

    log(f"warm start from the strategies ({n_nlp} elements)")
    warm_name, sched, runs, strategy_runs = best_strategy(problem, nlp_c, settle, log)
    forward_runs += 3 * len(nlp_c)
    T = breakpoint_rows(sched)
    Ts = problem.motion.duration_s
    mesh = PhaseMesh.from_breakpoints(T, Ts, Ts + settle, opt.interval_s, tie_s=opt.tie_s)
    rounds: list[Round] = []
    notes: list[str] = []
    extra_rows = None
    shifts = None        # limit shifts of the next solve (see shift_kind)
    shift_kind = None    # "elements" (element_shifts) or "time" (time_shifts)
    shift_rounds = time_rounds = 0
    refine_from = None   # the optimum a time-shifted solve started from, and its check
    best = None   # the best verified (objective, schedule, verification, results) so far
    results = None   # the last round's forward runs on the problem's mesh
    warm = False
    if len(nlp_c) > 1 and opt.case_continuation:
        # the first loading case alone, then every case from its optimum; the first on a
        # coarser mesh still: its optimum is only a warm start, so a mesh too coarse for
        # the route (drives on one node, a solve that fails) gives way to the NLP's
        first = next(iter(nlp_c))
        for n_first in sorted({min(opt.continuation_elements, n_nlp), n_nlp}):
            stage = f"continuation ({first} alone, {n_first} elements)"
            try:
                alone, runs_alone = {first: nlp_c[first]}, runs[:1]
                if n_first < n_nlp:
                    alone = compiled_for(n_first, first_only=True)
                    runs_alone = run_all(sched, alone)
                solved = solve_nlp(problem, alone, mesh, sched, runs_alone, opt, warm=False,
                                   stage=stage, progress=progress,
                                   rows=peak_rows(problem, mesh, sched, runs_alone, opt),
                                   warm_start_only=True)
                break
            except (InputError, ComputationError) as exc:
                if n_first == n_nlp:
                    raise
                log(f"  {stage}: {exc}; the continuation runs on {n_nlp} elements")
        rounds.append(_round_of(solved, n_first, mesh, None))
        rounds[-1].refined = "loading: every case"
        log(f"  {stage}: {solved.status} in {solved.iterations} iterations "
            f"({solved.build_time_s:.1f} s to build, {solved.solve_time_s:.1f} s to solve)")
        sched = solved.nlp.schedule_of(solved.w)
        runs = run_all(sched, nlp_c)
        mesh = PhaseMesh.from_breakpoints(breakpoint_rows(sched), mesh.Ts, mesh.t_end,
                                          opt.interval_s, tie_s=opt.tie_s)
        warm = True
    checked = 0      # rounds whose optimum was simulated and checked
    attempt = 0
    while checked < opt.max_rounds:
        attempt += 1
        stage = f"round {attempt} ({n_nlp} elements)"
        rows = peak_rows(problem, mesh, sched, runs, opt, also=extra_rows)
        failure = held = None
        try:
            solved = solve_nlp(problem, at_shares(nlp_c, sched), mesh, sched, runs, opt,
                               warm=warm or attempt > 1,
                               stage=stage, progress=progress, rows=rows, shifts=shifts)
        except ComputationError as exc:
            held = _held_forward(problem, exc, run_all, target, opt)
            if held is None:
                failure = exc
            else:
                solved = held[0]
                # the collocation's limits gave way where the forward run holds them
                notes.append(f"{stage}: {exc}; its optimum holds every limit in the "
                             f"forward run on {n_target} elements")
                log(f"  {notes[-1]}")
        if failure is not None:
            exc = failure
            if shift_kind == "time":
                # the collocation cannot keep the margins its forward run needs: refine
                # the phases in time instead, from the round before's optimum
                notes.append(f"{stage}: the limits shifted by the forward run cannot be "
                             f"met ({exc}); the phases are refined in time instead")
                log(f"  {notes[-1]}")
                shift_kind, shifts = None, None
                nlp_before, w_before, runs, ver_before = refine_from
                mesh, _what = _refine_in_time(nlp_before, w_before, mesh, mesh.groups, runs,
                                              opt, ver_before)
                continue
            if shift_kind == "elements" and results is not None and nlp_c is not target:
                # the coarse mesh cannot keep the margins the problem's mesh needs: the
                # next round solves on the problem's mesh, from the schedule this one
                # started from and its forward runs there; a solve that ends without an
                # optimum has nothing to check, so it takes none of the rounds
                notes.append(f"{stage}: the shifted limits cannot be met on {n_nlp} "
                             f"elements ({exc}); the NLP moved to {n_target} elements")
                log(f"  {notes[-1]}")
                n_nlp, nlp_c, shifts, runs = n_target, target, None, results
                shift_kind, time_rounds = None, 0   # a new mesh, its own time shifts
                continue
            if best is None:
                raise failure
            # a verified optimum stands; the round that tried to improve on it failed
            notes.append(f"{stage} did not converge ({exc}); the best verified optimum "
                         f"of the rounds before stands")
            log(f"  {notes[-1]}")
            break
        nlp, w = solved.nlp, solved.w
        extra_rows = None
        if rows is not None:
            # a point left out that passes the peak: impose its rows and solve again
            top = float(w[nlp._slice("peak_tension")][0]) * nlp.Tr
            over = [x > top * (1 + 1e-6) for x in nlp.tensions_at_points(w)]
            if any(o.any() for o in over):
                extra_rows = [o | m for o, m in zip(over, rows)]
        found = nlp.schedule_of(w)
        peak = nlp.collocation_peak_N(w)
        # a slack-bearing optimum's runs on the problem's mesh are already made
        on_target = held[1] if held is not None else None
        runs = on_target if on_target is not None and nlp_c is target else run_all(found, nlp_c)
        ver_nlp = verify(problem, found, peak, runs, opt)
        if nlp_c is target:
            results, ver = runs, ver_nlp
        else:
            results = on_target if on_target is not None else run_all(found, target)
            ver = verify(problem, found, peak, results, opt, agreement=runs)
        value = nlp.objective_value(w)
        checked += 1
        rounds.append(_round_of(solved, n_nlp, mesh, ver["passed"]))
        log(f"  {stage}: {solved.status} in {solved.iterations} iterations "
            f"({solved.build_time_s:.1f} s to build, {solved.solve_time_s:.1f} s to solve), "
            f"objective {value:.5g}; forward check {_check_text(ver)} on {n_target} elements")
        if ver["passed"] and extra_rows is None and (best is None or value < best[0]):
            best = (value, found, ver, results)
        sched_before, sched = sched, found
        if checked == opt.max_rounds:
            break
        T = nlp.breakpoints_of(w)
        groups = _regrouped(nlp, w, solved.lam_g, solved.lam_p, opt.tie_s)
        # the next mesh's phases: ties split only with split_ties, since a tie split
        # where the optimum barely pulls leaves phases of next to no length, each with
        # its own interval, which the KKT factorisation pivots around at great cost
        kept = groups if opt.split_ties else mesh.groups
        if extra_rows is not None:
            rounds[-1].refined = "peak rows: points that pass the peak imposed"
            sched = sched_before
            log(f"  then {rounds[-1].refined}")
            continue
        if ver["passed"]:
            if groups == mesh.groups or not opt.split_ties:
                break
            # tied breakpoints the optimum pulls apart: let them pass each other
            mesh = PhaseMesh.from_groups(groups, T, mesh.Ts, mesh.t_end, opt.interval_s)
            rounds[-1].refined = "order: tied breakpoints split"
        elif ver_nlp["passed"] and nlp_c is not target and \
                shift_rounds < opt.element_shift_rounds:
            # the coarse mesh agrees with itself but not with the problem's: keep it, with
            # its limits shifted by the difference the two meshes' forward runs show
            shift_rounds += 1
            mesh = PhaseMesh.from_groups(kept, T, mesh.Ts, mesh.t_end, opt.interval_s)
            shift_kind = "elements"
            rounds[-1].refined = (f"limits: shifted by the forward runs on {n_nlp} and "
                                  f"{n_target} elements")
        elif ver_nlp["passed"] and nlp_c is not target:
            n_nlp, nlp_c = n_target, target
            shifts = shift_kind = None
            time_rounds = 0   # a new mesh, its own time shifts
            mesh = PhaseMesh.from_groups(kept, T, mesh.Ts, mesh.t_end, opt.interval_s)
            runs = results
            rounds[-1].refined = f"elements: {rounds[-1].elements} -> {n_target}"
        elif time_rounds < opt.time_shift_rounds and shift_kind != "elements" and \
                kept == mesh.groups and all(m["case"] != "all" for m in ver_nlp["mismatches"]):
            # the forward run on the NLP's mesh breaks limits the collocation holds: the
            # same phases and intervals, the limits shifted by what the forward run loses
            # (a mesh is its groups and intervals; its boundaries follow the breakpoints)
            time_rounds += 1
            shift_kind = "time"
            refine_from = (nlp, w, runs, ver_nlp)   # if the shifted limits cannot be met
            rounds[-1].refined = f"limits: shifted by the forward run on {n_nlp} elements"
        else:
            mesh, what = _refine_in_time(nlp, w, mesh, kept, runs, opt, ver_nlp)
            rounds[-1].refined = what
            if shift_kind == "time":  # its points moved: the refined mesh starts unshifted
                shifts = shift_kind = None
        # the next solve's shifts, from this optimum
        if shift_kind == "elements":
            shifts = element_shifts(problem, mesh, found, opt, runs, results)
        elif shift_kind == "time":
            shifts = time_shifts(problem, nlp, w, runs)
        log(f"  then {rounds[-1].refined}")
    if best is not None:
        value, sched, ver, results = best
    else:
        value = rounds[-1].objective
    sched = sched.model_copy(update={"objective_value": value})
    return OptimisationResult(schedule=sched, objective_value=value,
                              rounds=rounds, verification=ver, results=results,
                              collocation_peak_N=ver["collocation_peak_tension_N"],
                              wall_time_s=time.perf_counter() - t_start, warm_start=warm_name,
                              forward_runs=forward_runs, notes=notes,
                              strategy_results=strategy_runs)
