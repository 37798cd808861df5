"""A black-box baseline for the optimiser: Nelder-Mead over the breakpoints on the
forward simulator.

The decision variables are each drive's T0, T1, T2 (only T0 when the creep speed is 0)
and the drives' common start distance D (eq 6.26); each drive's Tf follows from D
(:func:`seqopt.strategies.tf_for_distance_s`), so equal displacement holds by
construction. Before every simulation the point is projected into the feasible set:
D into the range of distances a profile can travel, then each drive's breakpoints
(T0, T1, T2, Tf) onto {0 <= T0 <= max_T0, T1 - T0 >= min_ramp, T2 >= T1,
Tf - T2 >= min_s_curve, Tf <= Ts, distance = D} (the exact Euclidean projection,
:class:`Projection`), and the schedule is made of the projected breakpoints
(:func:`seqopt.schema.schedule.schedule_of_breakpoints`, 1 ms resolution). The start
duration is held at ``start.duration_s``.

Each objective evaluation simulates every loading case on models compiled once per case
(a point already simulated is not simulated again) and returns the problem's objective
(:func:`seqopt.optimise.objective.objective_of_runs`: the peak tension over the reference
tension for the default problem) plus ``penalty_weight`` times the penalty: the sum over
cases and limits of ``max(0, -min(margin / size))`` (:func:`seqopt.limits.path_limits`)
and the relative spread of the drives' simulated distances beyond
``solver.displacement_tolerance``. A last term, the distance between the raw and the
projected parameters, keeps the simplex near the feasible set. The default weight makes a
limit broken by 1 % of its size cost more than the whole range the objective can take on
a schedule that keeps the tension rating.

The search starts from the best strategy (fewest broken limits, then lowest objective)
and stops after ``max_runs`` objective evaluations, or earlier when the simplex
converges. Every evaluation is checked against the limits as the optimiser's
verification checks its optimum: a point is verified when no limit is broken by more
than 1 % of its size in any case (:func:`seqopt.limits.check_limits`, tolerance 0.01)
and the drives' simulated distances agree within ``solver.displacement_tolerance``. The
time (since the variant's own start, compiling and the strategies included) and the
evaluation index at which each new best verified point (lowest objective) is reached are
recorded.

:func:`nelder_mead_baseline` runs one stage on the target mesh;
:func:`two_stage_baseline` runs one on a coarse mesh (40 elements) and a second on the
target mesh from the first stage's best point. Both return plain dicts.

    python benchmarks/baseline.py --problem tests/data/smoke_problem.toml --elements 16 --budget 20
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time

import numpy as np

VERIFY_TOLERANCE = 0.01  # fraction of each limit's size a verified point may exceed it by


class _BudgetExhausted(Exception):
    """Raised inside the objective when the evaluation budget is spent."""


# ---------------------------------------------------------------------- the feasible set
class Projection:
    """The feasible set of one drive's breakpoints (T0, T1, T2, Tf) for a given start
    distance D, and the Euclidean projection onto it.

    The set is a polytope: ``A T <= b`` (the order and minimum durations) and
    ``E T = e(D)`` (the distance of eq 6.26 equal to D; with no creep speed also
    T1 = T0 = T2). The projection enumerates the active sets of the inequalities (at most
    as many as the degrees of freedom left by the equalities), projects onto each one's
    affine subspace and keeps the nearest feasible point: by Caratheodory's theorem the
    Euclidean projection is among them.
    """

    def __init__(self, Ts: float, vc: float, v: float, max_T0: float, min_ramp: float,
                 min_s_curve: float):
        self.Ts, self.vc, self.v = float(Ts), float(vc), float(v)
        # distance = g . T + g0 (eq 6.26, linear in the breakpoints)
        self.g = np.array([-vc / 2.0, -vc / 2.0, vc - (vc + v) / 2.0, (vc + v) / 2.0 - v])
        self.g0 = v * Ts
        rows, rhs = [[-1, 0, 0, 0], [1, 0, 0, 0]], [0.0, max_T0]
        eq, eq_rhs = [self.g.tolist()], [None]  # None: the distance, set per call
        if vc > 0:
            rows += [[1, -1, 0, 0], [0, 1, -1, 0]]
            rhs += [-min_ramp, 0.0]
        else:  # no creep speed: ramp and creep have no length
            eq += [[1, -1, 0, 0], [0, 1, -1, 0]]
            eq_rhs += [0.0, 0.0]
        rows += [[0, 0, 1, -1], [0, 0, 0, 1]]
        rhs += [-min_s_curve, Ts]
        self.A, self.b = np.array(rows, float), np.array(rhs, float)
        self.E = np.array(eq, float)
        self._eq_rhs = eq_rhs
        free = 4 - len(eq)
        self._sets = []
        for size in range(free + 1):
            for S in itertools.combinations(range(len(self.A)), size):
                M = np.vstack([self.E, self.A[list(S)]])
                if np.linalg.matrix_rank(M) < M.shape[0]:
                    continue
                P = M.T @ np.linalg.inv(M @ M.T)
                self._sets.append((M, P, list(S)))
        self.distance_range_m = self._distance_range()

    def distance_m(self, T) -> float:
        return float(self.g @ np.asarray(T, float) + self.g0)

    def _distance_range(self) -> tuple[float, float]:
        from scipy.optimize import linprog

        A_eq = self.E[1:] if len(self.E) > 1 else None
        b_eq = np.zeros(len(self.E) - 1) if len(self.E) > 1 else None
        out = []
        for sign in (1.0, -1.0):
            problem = linprog(sign * self.g, A_ub=self.A, b_ub=self.b, A_eq=A_eq, b_eq=b_eq,
                         bounds=[(None, None)] * 4, method="highs")
            if problem.status != 0:
                raise ValueError("the breakpoint bounds leave no feasible profile")
            out.append(self.distance_m(problem.x))
        return out[0], out[1]

    def _rhs(self, D: float, S) -> np.ndarray:
        eq = [D - self.g0 if r is None else r for r in self._eq_rhs]
        return np.concatenate([eq, self.b[S]])

    def project(self, T, D: float, tol: float = 1e-9) -> np.ndarray:
        """The feasible breakpoints (T0, T1, T2, Tf) nearest to ``T`` travelling ``D``."""
        y = np.asarray(T, float)
        best, best_key = None, None
        for M, P, S in self._sets:
            x = y - P @ (M @ y - self._rhs(D, S))
            viol = float(np.max(self.A @ x - self.b, initial=0.0))
            key = (max(viol - tol, 0.0), float(np.sum((x - y) ** 2)))
            if best_key is None or key < best_key:
                best, best_key = x, key
        return best


# ---------------------------------------------------------------------- one stage
class _Stage:
    """The compiled cases of one mesh, the limits on it, and the penalised objective."""

    def __init__(self, problem, elements, penalty_weight, clock):
        from seqopt.limits import path_limits, running_traction_N
        from seqopt.simulate import compile_model

        self.problem = problem
        pb = problem.problem
        self.settle = pb.decision.settle_s
        self.shape = pb.start.shape
        shapes = (self.shape,) * len(problem.model.drives)
        self.compiled = {case: compile_model(problem.model, case, elements, shapes=shapes)
                         for case in pb.loading}
        first = next(iter(self.compiled.values()))
        self.elements = first.mesh.n_elements
        self.drive_names = first.mesh.drive_names
        self.limits = {case: path_limits(problem, c.mesh) for case, c in self.compiled.items()}
        self.running = {case: running_traction_N(c.mesh) for case, c in self.compiled.items()}
        self.penalty_weight = penalty_weight
        self.clock = clock
        self.forward_runs = 0
        self.evaluations = 0
        self.cache: dict = {}

    def schedule(self, rows):
        from seqopt.schema.schedule import schedule_of_breakpoints

        st = self.problem.problem.start
        return schedule_of_breakpoints(self.problem.model.meta.name, self.drive_names, rows,
                                       st.duration_s, st.creep_speed_m_s, self.problem.speed_m_s,
                                       self.shape, strategy="nelder-mead")

    def simulate(self, sched):
        """Forward runs of ``sched``, one per case, on the compiled models (whose
        integrators serve every schedule)."""
        from seqopt.simulate import simulate

        self.forward_runs += len(self.compiled)
        runs = []
        for case, c in self.compiled.items():
            runs.append(simulate(self.problem.model, sched, case, compiled=c, settle_s=self.settle))
        return runs

    def assess(self, sched, runs) -> dict:
        """Objective, penalty and verification of a schedule's runs."""
        from seqopt.limits import check_limits, drive_distance_spread, signals_of_run
        from seqopt.optimise.objective import objective_of_runs
        from seqopt.optimise.transcription import breakpoint_rows

        rows = breakpoint_rows(sched)
        objective = objective_of_runs(self.problem, runs, rows)
        penalty, within = 0.0, True
        for r in runs:
            sig = signals_of_run(r)
            for pl in self.limits[r.mesh.loading]:
                worst = float(np.min(np.asarray(pl.margin(sig), float) / pl.size[:, None]))
                penalty += max(0.0, -worst)
                within &= worst >= -VERIFY_TOLERANCE
        tol = self.problem.problem.solver.displacement_tolerance
        spread = max(drive_distance_spread(r) for r in runs)
        penalty += max(0.0, spread - tol)
        # the limits check proper confirms what the margins say
        verified = (within and spread <= tol
                    and not any(check_limits(self.problem, r, VERIFY_TOLERANCE) for r in runs))
        return {"objective": objective, "penalty": penalty, "verified": verified,
                "spread": spread,
                "penalised": objective + self.penalty_weight * penalty}


def point_metrics(problem, runs, running_traction=None) -> dict:
    """Measures of a point's forward runs (one per loading case): the peak tension, the
    worst drive traction as a percentage of its running traction (the least over drives
    and cases of min traction / |running traction|), the largest take-up travel (either
    way), the drives' distance spread, the limits broken by more than 1 % of their size,
    and whether every limit holds (none broken, distances equal within
    ``solver.displacement_tolerance``). ``running_traction``: per case, the drives'
    running tractions (default: computed, :func:`seqopt.limits.running_traction_N`)."""
    from seqopt.limits import check_limits, drive_distance_spread, running_traction_N

    worst = math.inf
    for r in runs:
        running = (running_traction[r.mesh.loading] if running_traction is not None
                   else running_traction_N(r.mesh))
        running = np.abs(np.asarray(running, float))
        worst = min(worst, float(np.min(r.drive_traction_N.min(axis=0)
                                        / np.maximum(running, 1e-9))))
    broken = [f"{r.mesh.loading}: {v}" for r in runs
              for v in check_limits(problem, r, VERIFY_TOLERANCE)]
    spread = max(drive_distance_spread(r) for r in runs)
    return {"peak_tension_N": max(float(r.element_tension_N.max()) for r in runs),
            "worst_traction_pct_of_running": 100.0 * worst,
            "takeup_travel_max_abs_m": max(float(np.abs(r.takeup_travel_m).max())
                                           for r in runs),
            "equal_displacement_spread": spread,
            "broken_limits": broken,
            "all_limits_hold": (not broken
                                and spread <= problem.problem.solver.displacement_tolerance)}


def _start_point(problem, stage: _Stage, log):
    """The best strategy on the stage's cases: (name, breakpoint rows, simulations run
    that ``stage.forward_runs`` does not count).

    Uses :func:`seqopt.optimise.solve.best_strategy` when it imports (its simulations
    counted as the optimiser counts them: three strategies per case, one with one drive);
    otherwise ranks the strategies here the same way (fewest broken limits, then the
    lowest objective), simulating them on the stage."""
    from seqopt.optimise.transcription import breakpoint_rows

    K = len(problem.model.drives)
    try:
        from seqopt.optimise.solve import best_strategy
    except ImportError:
        best_strategy = None
    if best_strategy is not None:
        name, sched, _, _ = best_strategy(problem, stage.compiled, stage.settle, log)
        return name, breakpoint_rows(sched), (3 if K > 1 else 1) * len(stage.compiled)
    from seqopt.errors import InputError, SeqoptError
    from seqopt.limits import check_limits
    from seqopt.optimise.objective import objective_of_runs
    from seqopt.strategies import make_schedule, wave_delays

    scheds = {"concurrent": problem.reference_schedule()}
    delays = None
    if K > 1:
        first = problem.problem.loading[0]
        try:
            delays = [d.travel_time_s for d in wave_delays(problem.model, first, stage.elements)]
        except SeqoptError as exc:  # a mesh too coarse to time the fronts
            log(f"  sequenced starts: no delays on this mesh ({exc})")
    if delays is not None:
        for name in ("sequenced-accel", "sequenced-breakaway"):
            try:
                scheds[name] = make_schedule(problem.model, name, delays,
                                             problem.problem.start.duration_s)
            except InputError as exc:
                log(f"  {name}: not usable as a start ({exc})")
    ranked = []
    for name, sched in scheds.items():
        sched = sched.model_copy(update={"drives": [d.model_copy(update={"shape": stage.shape})
                                                    for d in sched.drives]})
        runs = stage.simulate(sched)
        broken = sum(len(check_limits(problem, r)) for r in runs)
        value = objective_of_runs(problem, runs, breakpoint_rows(sched))
        log(f"  {name}: {broken} broken limits, objective {value:.4f}")
        ranked.append((broken, value, name, sched))
    ranked.sort(key=lambda r: (r[0], r[1]))
    return ranked[0][2], breakpoint_rows(ranked[0][3]), 0


class _Search:
    """Nelder-Mead in normalised parameters z: times over Ts, the distance over v Ts."""

    def __init__(self, problem):
        d, st = problem.problem.decision, problem.problem.start
        self.Ts, self.vc, self.v = st.duration_s, st.creep_speed_m_s, problem.speed_m_s
        max_T0 = d.max_T0_s if d.max_T0_s is not None else 0.5 * self.Ts
        self.proj = Projection(self.Ts, self.vc, self.v, max_T0, d.min_ramp_s, d.min_s_curve_s)
        self.K = len(problem.model.drives)
        self.per_drive = 3 if self.vc > 0 else 1
        self.d_scale = self.v * self.Ts

    def z_of_rows(self, rows) -> np.ndarray:
        rows = np.asarray(rows, float)
        D = float(np.mean([self.proj.distance_m(T) for T in rows]))
        return np.concatenate([rows[:, :self.per_drive].ravel() / self.Ts, [D / self.d_scale]])

    def rows_of_z(self, z) -> tuple[np.ndarray, np.ndarray]:
        """Projected breakpoint rows (drives x [T0, T1, T2, Tf]) of z, and the z of them."""
        from seqopt.strategies import tf_for_distance_s

        z = np.asarray(z, float)
        lo, hi = self.proj.distance_range_m
        D = float(np.clip(z[-1] * self.d_scale, lo, hi))
        times = z[:-1].reshape(self.K, self.per_drive) * self.Ts
        rows = []
        for t in times:
            T0, T1, T2 = (t[0], t[1], t[2]) if self.per_drive == 3 else (t[0],) * 3
            Tf = tf_for_distance_s(D, T0, T1, T2, self.Ts, self.vc, self.v)
            rows.append(self.proj.project([T0, T1, T2, Tf], D))
        rows = np.array(rows)
        zp = np.concatenate([rows[:, :self.per_drive].ravel() / self.Ts, [D / self.d_scale]])
        return rows, zp

    def simplex(self, z0, step: float) -> np.ndarray:
        """An initial simplex around z0: one step per parameter, on the side that stays
        feasible where one does."""
        pts = [z0]
        for i in range(len(z0)):
            for s in (step, -step):
                z = z0.copy()
                z[i] += s
                if np.linalg.norm(self.rows_of_z(z)[1] - z) < 1e-12:
                    break
            else:
                z = z0.copy()
                z[i] += step
            pts.append(z)
        return np.array(pts)


def _run_stage(problem, stage: _Stage, search: _Search, z0, max_runs: int, verified_here: bool,
               state: dict, distance_weight: float, step: float, log):
    """Nelder-Mead from z0 for at most ``max_runs`` evaluations on ``stage``; updates
    ``state`` (best point, best verified point and the trace of improvements)."""
    from scipy.optimize import minimize

    from seqopt.errors import ComputationError

    failed_value = stage.penalty_weight * 10.0 + 10.0

    def f(z):
        if stage.evaluations >= max_runs:
            raise _BudgetExhausted
        stage.evaluations += 1
        rows, zp = search.rows_of_z(z)
        sched = stage.schedule(rows)
        key = tuple(np.round(np.asarray([[d.T0_s, d.T1_s, d.T2_s, d.Tf_s]
                                          for d in sched.drives]).ravel(), 6))
        if key in stage.cache:
            a = stage.cache[key]
        else:
            try:
                runs = stage.simulate(sched)
                a = stage.assess(sched, runs)
            except ComputationError as exc:
                log(f"  evaluation {stage.evaluations}: {exc}")
                runs, a = None, {"objective": math.nan, "penalty": math.inf,
                                 "verified": False, "penalised": failed_value}
            stage.cache[key] = a
            if runs is not None:
                if a["penalised"] < state["best_penalised"]:
                    state.update(best_penalised=a["penalised"], best_z=zp, best_runs=runs,
                                 best_stage=stage, best_rows=rows)
                if verified_here and a["verified"] and a["objective"] < state["best_verified"]:
                    t = stage.clock()
                    peak = max(float(r.element_tension_N.max()) for r in runs)
                    state.update(best_verified=a["objective"], verified_runs=runs,
                                 verified_rows=rows, verified_stage=stage,
                                 time_to_best_verified_s=t,
                                 evaluation_of_best_verified=state["evaluations_before"]
                                 + stage.evaluations)
                    state["improvements"].append({
                        "evaluation": state["evaluations_before"] + stage.evaluations,
                        "time_s": t, "objective": a["objective"], "peak_tension_N": peak,
                        "elements": stage.elements})
        return a["penalised"] + distance_weight * float(np.linalg.norm(np.asarray(z) - zp))

    z0 = np.asarray(z0, float)
    sim = search.simplex(z0, step)
    try:
        minimize(f, z0, method="Nelder-Mead",
                 options={"initial_simplex": sim, "maxfev": 10 * max_runs + 100,
                          "maxiter": 10 * max_runs + 100, "xatol": 1e-5, "fatol": 1e-7,
                          "adaptive": len(z0) > 6})
    except _BudgetExhausted:
        pass


def _new_state() -> dict:
    return {"best_penalised": math.inf, "best_z": None, "best_runs": None, "best_rows": None,
            "best_stage": None, "best_verified": math.inf, "verified_runs": None,
            "verified_rows": None, "verified_stage": None, "time_to_best_verified_s": None,
            "evaluation_of_best_verified": None, "improvements": [], "evaluations_before": 0}


def default_penalty_weight(problem) -> float:
    """Weight of the normalised limit penalty: a limit broken by 1 % of its size costs as
    much as the objective's range up to the tension rating (max tension over the
    reference tension)."""
    from seqopt.optimise.objective import reference_tension_N

    return 100.0 * max(problem.max_tension_N / reference_tension_N(problem), 1.0)


def _summary(problem, variant: str, elements, state: dict, stages: list[dict], t_start: float,
             forward_runs: int, evaluations: int, start: str) -> dict:
    if state["verified_runs"] is not None:
        runs, rows, st = state["verified_runs"], state["verified_rows"], state["verified_stage"]
        point = "best verified"
    else:
        runs, rows, st = state["best_runs"], state["best_rows"], state["best_stage"]
        point = "best penalised (no verified point)"
    out = {"variant": variant, "elements": elements, "start": start,
           "wall_time_s": time.perf_counter() - t_start, "forward_runs": forward_runs,
           "evaluations": evaluations, "stages": stages,
           "best_verified_objective": (None if state["verified_runs"] is None
                                       else state["best_verified"]),
           "best_verified_peak_N": (None if state["verified_runs"] is None else
                                    max(float(r.element_tension_N.max()) for r in runs)),
           "time_to_best_verified_s": state["time_to_best_verified_s"],
           "evaluation_of_best_verified": state["evaluation_of_best_verified"],
           "improvements": state["improvements"], "reported_point": point}
    if runs is not None:
        out.update(point_metrics(problem, runs, st.running))
        out["breakpoints_s"] = np.asarray(rows).round(4).tolist()
    return out


def nelder_mead_baseline(problem, elements: int | None = None, max_runs: int = 500, *,
                         penalty_weight: float | None = None, distance_weight: float = 1.0,
                         step: float = 0.05, log=None) -> dict:
    """One Nelder-Mead stage on ``elements`` (default the problem's or the model's mesh)
    with at most ``max_runs`` objective evaluations, from the best strategy.

    ``step``: the initial simplex's edge in normalised parameters (times over Ts, the
    distance over v Ts). Returns a dict: ``wall_time_s``, ``forward_runs`` (simulations,
    the strategies' included), ``evaluations``, ``best_verified_peak_N`` and
    ``time_to_best_verified_s`` / ``evaluation_of_best_verified`` (None when no verified
    point was reached), ``improvements`` (each new best verified point), and the reported
    point's (the best verified one, else the best penalised one) ``peak_tension_N``,
    ``worst_traction_pct_of_running``, ``takeup_travel_max_abs_m``, ``all_limits_hold``,
    ``broken_limits`` and ``breakpoints_s``."""
    if max_runs < 1:
        raise ValueError("the evaluation budget must be at least 1")
    t_start = time.perf_counter()
    log = log or (lambda msg: None)
    weight = default_penalty_weight(problem) if penalty_weight is None else penalty_weight

    def clock():
        return time.perf_counter() - t_start

    state = _new_state()
    stage = _Stage(problem, elements, weight, clock)
    search = _Search(problem)
    name, rows0, strategy_runs = _start_point(problem, stage, log)
    log(f"nelder-mead on {stage.elements} elements from {name}, {max_runs} evaluations")
    _run_stage(problem, stage, search, search.z_of_rows(rows0), max_runs, True, state,
               distance_weight, step, log)
    stages = [{"elements": stage.elements, "evaluations": stage.evaluations,
               "forward_runs": stage.forward_runs + strategy_runs, "wall_s": clock()}]
    return _summary(problem, "nelder-mead", stage.elements, state, stages, t_start,
                    stage.forward_runs + strategy_runs, stage.evaluations, name)


def two_stage_baseline(problem, elements: int | None = None, max_runs: int = 500,
                       second_runs: int = 300, *, coarse_elements: int = 40,
                       penalty_weight: float | None = None, distance_weight: float = 1.0,
                       step: float = 0.05, second_step: float = 0.02, log=None) -> dict:
    """Nelder-Mead with ``max_runs`` evaluations on ``coarse_elements``, then
    ``second_runs`` on ``elements`` from the first stage's best (penalised) point, with a
    smaller initial simplex (edge ``second_step``).

    Only the second stage's points count as verified (they are simulated on the target
    mesh); times run from this function's start, the first stage included. Returns the
    dict of :func:`nelder_mead_baseline`, with both stages under ``stages``."""
    if max_runs < 1 or second_runs < 1:
        raise ValueError("the evaluation budgets must be at least 1")
    t_start = time.perf_counter()
    log = log or (lambda msg: None)
    weight = default_penalty_weight(problem) if penalty_weight is None else penalty_weight

    def clock():
        return time.perf_counter() - t_start

    state = _new_state()
    search = _Search(problem)
    coarse = _Stage(problem, coarse_elements, weight, clock)
    name, rows0, strategy_runs = _start_point(problem, coarse, log)
    log(f"nelder-mead stage 1 on {coarse.elements} elements from {name}, {max_runs} evaluations")
    _run_stage(problem, coarse, search, search.z_of_rows(rows0), max_runs, False, state,
               distance_weight, step, log)
    stages = [{"elements": coarse.elements, "evaluations": coarse.evaluations,
               "forward_runs": coarse.forward_runs + strategy_runs, "wall_s": clock()}]
    z1 = state["best_z"] if state["best_z"] is not None else search.z_of_rows(rows0)
    fine = _Stage(problem, elements, weight, clock)
    state.update(evaluations_before=coarse.evaluations, best_penalised=math.inf,
                 best_z=None, best_runs=None, best_rows=None, best_stage=None)
    log(f"nelder-mead stage 2 on {fine.elements} elements, {second_runs} evaluations")
    t1 = clock()
    _run_stage(problem, fine, search, z1, second_runs, True, state, distance_weight, second_step,
               log)
    stages.append({"elements": fine.elements, "evaluations": fine.evaluations,
                   "forward_runs": fine.forward_runs, "wall_s": clock() - t1})
    runs = coarse.forward_runs + strategy_runs + fine.forward_runs
    return _summary(problem, "nelder-mead two-stage", fine.elements, state, stages, t_start, runs,
                    coarse.evaluations + fine.evaluations, name)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="robinson2016_pouch_1km")
    ap.add_argument("--elements", type=int, default=None)
    ap.add_argument("--budget", type=int, default=500)
    ap.add_argument("--second-budget", type=int, default=0,
                    help="run the two-stage variant with this second budget (0: one stage)")
    ap.add_argument("--coarse-elements", type=int, default=40)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    from seqopt.schema.problem import load_problem

    problem = load_problem(args.problem)
    log = (lambda msg: None) if args.json else print
    if args.second_budget > 0:
        out = two_stage_baseline(problem, args.elements, args.budget, args.second_budget,
                                 coarse_elements=args.coarse_elements, log=log)
    else:
        out = nelder_mead_baseline(problem, args.elements, args.budget, log=log)
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    peak = out["best_verified_peak_N"]
    print(f"{out['variant']} on {out['elements']} elements: {out['evaluations']} evaluations, "
          f"{out['forward_runs']} forward runs, {out['wall_time_s']:.1f} s; best verified peak "
          + ("none" if peak is None else f"{peak / 1e3:.1f} kN after "
             f"{out['time_to_best_verified_s']:.1f} s (evaluation "
             f"{out['evaluation_of_best_verified']})"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
