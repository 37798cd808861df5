"""Emergency stops: the brakes' timing (and force) chosen on exact Jacobians, checked by simulation.

An ``[estop]`` problem (:mod:`seqopt.schema.estop`) fixes everything but the braked
drives' brake delay after the power failure, their force ramp and, where asked, their
force: a handful of numbers, against a belt of a few hundred states. The optimisation is
therefore single shooting on those numbers. For each loading case the belt is brought
to speed once (the problem's reference start, :func:`seqopt.simulate.integrate`), and
from the state at the power failure CVODES integrates the model's one right-hand side
(:meth:`seqopt.model.dynamics.BeltDynamics.rhs`, with the brake law of
:mod:`seqopt.physics.brake` on symbolic brake parameters) over the horizon; CasADi
differentiates the integrator by forward sensitivities, so every limit row at every
output instant comes with its exact Jacobian with respect to the brake parameters.
Direct collocation (:mod:`seqopt.optimise.transcription`) would carry every state at
every point as a decision variable (tens of thousands) for these few parameters, and its
mesh is laid on the drives' profile breakpoints, which a powerless stop does not have.

Rows, at instants ``sample_dt_s`` apart over the horizon, every loading case:

* the problem's limits (:func:`seqopt.limits.path_limits`, those imposed): tension above
  the minimum (no slack) and below the maximum, take-up inside its stops less the
  margin, each drive's grip and rating against its brake;
* overrun: no belt node faster than ``max_speed_m_s`` (default the running speed);
* stopping distance: every node's travel from the failure to the end of the horizon at
  most ``max_stopping_distance_m``; rest: every node slower than ``rest_speed_m_s`` at the
  end of the horizon.

The solver is a trust-region sequential linear programme (:func:`_slp`): at each
iterate the rows and their Jacobians (one integration with sensitivities per case)
linearise the merit, HiGHS (:func:`scipy.optimize.linprog`) solves the linear programme
in a box trust region, and a trial point is integrated without sensitivities and taken
when the merit falls by at least a tenth of the predicted fall. Each limit group's worst
row makes the merit piecewise smooth with a kink wherever its worst row changes; the
linear programme carries those kinks exactly (every row that can become the worst
within the trust region). The limit groups are one per limit (and, per drive, direction or node group as
:func:`seqopt.limits.check_limits` reports them), in units of the limit's size.

Two phases. The first minimises the shortfall, the sum over the groups of how far the
worst row of each is broken. The shortfall is not convex (sharp tension waves sampled
at fixed instants give it many local minima), so it runs from the model's own
settings, then from the middle of the bounds, then from the ``estop.starts`` points with
the least shortfall among ``estop.samples`` points of a Halton sequence over the bounds
(values only), and stops at the first run that meets every limit. Where the best leaves a
shortfall, no brake setting within the bounds that the runs found meets that limit: the
result is a design finding naming the limits and by how much the closest setting breaks
them (forward-simulated), not a solver failure. Else the second phase minimises the peak
belt tension after the failure (over the take-up's span tension at rest, as the start's
``peak_tension`` term) plus ``estop.elastic_weight`` times the shortfall, from the first
phase's point. Every result is simulated forward by :func:`seqopt.simulate.simulate`
(``event="estop"``) on the model with the chosen brake settings written into it, and
checked with :func:`seqopt.limits.check_limits` and the e-stop's own rows
(:func:`estop_violations`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from seqopt.errors import ComputationError, InputError
from seqopt.limits import Signals, Violation, check_limits, path_limits
from seqopt.model.dynamics import NEVER_S
from seqopt.optimise.objective import reference_tension_N
from seqopt.schema.problem import LoadedProblem
from seqopt.simulate import (SAMPLE_DT_S, compile_model, integrate, parameter_vector,
                             simulate, switch_times_s)

PHASE1_TOLERANCE = 1e-4
"""Shortfall (in units of a limit's size) below which the first phase counts as met."""


# ------------------------------------------------------------------------ decisions
@dataclass(frozen=True)
class Variable:
    """One decision variable: drive ``k`` (running order) named ``drive``, its
    ``quantity`` (``delay_s``, ``ramp_s`` or ``force_N``) between ``lower`` and
    ``upper``."""

    k: int
    drive: str
    quantity: str
    lower: float
    upper: float


def decision_variables(problem: LoadedProblem) -> list[Variable]:
    """The e-stop's decision variables, in the order of ``[[estop.brakes]]``; checks each
    braked drive exists and has a brake (one-line errors naming the field)."""
    spec = problem.problem.estop
    names = [d.name for d in problem.model.drives_in_running_order()]
    out = []
    for j, b in enumerate(spec.brakes):
        where = f"estop.brakes[{j}]"
        if b.drive not in names:
            raise InputError(problem.source, f"{where}.drive",
                             f"no drive '{b.drive}' in the model ({', '.join(names)})")
        k = names.index(b.drive)
        drv = problem.model.drives_in_running_order()[k]
        if b.force_N is None and drv.brake_force_N <= 0:
            raise InputError(problem.source, f"{where}.force_N",
                             f"drive '{b.drive}' has no brake (brake_force_N is 0 in the "
                             f"model): give the brake's force bounds")
        out.append(Variable(k, b.drive, "delay_s", *b.delay_s))
        out.append(Variable(k, b.drive, "ramp_s", *b.ramp_s))
        force = b.force_N or [drv.brake_force_N, drv.brake_force_N]
        out.append(Variable(k, b.drive, "force_N", *force))
    return out


def brake_settings(problem: LoadedProblem, variables: list[Variable], values
                   ) -> list[tuple]:
    """(delay_s, ramp_s, force_N) of every drive in running order: the model's, with the
    decision variables' ``values`` (numbers or symbols) where they apply."""
    drives = problem.model.drives_in_running_order()
    rows = [[d.brake_delay_s, d.brake_ramp_s, d.brake_force_N] for d in drives]
    col = {"delay_s": 0, "ramp_s": 1, "force_N": 2}
    for var, val in zip(variables, values):
        rows[var.k][col[var.quantity]] = val
    return [tuple(r) for r in rows]


def model_with_brakes(problem: LoadedProblem, variables: list[Variable], values):
    """The problem's model with the decision variables' ``values`` as its drives' brake
    settings (what the forward check simulates)."""
    drives = problem.model.drives_in_running_order()
    update = {d.name: {} for d in drives}
    names = {"delay_s": "brake_delay_s", "ramp_s": "brake_ramp_s", "force_N": "brake_force_N"}
    for var, val in zip(variables, values):
        update[var.drive][names[var.quantity]] = float(val)
    new = [d.model_copy(update=update[d.name]) for d in problem.model.drives]
    return problem.model.model_copy(update={"drives": new})


# ------------------------------------------------------------------------ timing
@dataclass(frozen=True)
class Timing:
    """The run's instants: the start's end ``start_end_s``, the power failure ``fail_s``,
    the horizon after it ``horizon_s`` and the optimiser's instants ``tau_s`` (from the
    failure)."""

    start_end_s: float
    fail_s: float
    horizon_s: float
    tau_s: np.ndarray


def timing(problem: LoadedProblem, schedule) -> Timing:
    """The e-stop's instants: the optimiser's at the forward simulation's output step
    (:data:`seqopt.simulate.SAMPLE_DT_S`, which its check samples at) over the first
    ``fine_s`` after the failure (where a released drive surges before its brake holds),
    then every ``sample_dt_s`` to the horizon."""
    spec = problem.problem.estop
    Ts = schedule.duration_s
    horizon = spec.horizon_s
    fine_end = min(spec.fine_s, horizon)
    n_fine = int(round(fine_end / SAMPLE_DT_S))
    fine = np.arange(n_fine + 1) * SAMPLE_DT_S
    n = max(int(np.ceil((horizon - fine[-1]) / spec.sample_dt_s - 1e-9)), 0)
    coarse = np.linspace(fine[-1], horizon, n + 1)[1:] if n else np.zeros(0)
    return Timing(Ts, Ts + spec.running_s, horizon, np.r_[fine, coarse])


# ------------------------------------------------------------------------ the optimisation
@dataclass
class _Case:
    loading: str
    compiled: object
    p: np.ndarray
    y_fail: np.ndarray
    limits: list


def _running_state(compiled, schedule, t_fail: float) -> tuple[np.ndarray, np.ndarray]:
    """The parameter vector (power failing at ``t_fail``) and the state at the failure,
    integrated from rest through the start."""
    p = parameter_vector(compiled.dyn, schedule, NEVER_S, t_fail)
    _t, X, _ = integrate(compiled, p, t_fail, 0.5, switch_times_s(schedule, NEVER_S, t_fail))
    return p, X[:, -1]


def _shooting_functions(compiled, variables, problem, tau_s, t_fail, rtol, atol,
                        method="bdf"):
    """CVODES from the failure over ``tau_s`` with the brake parameters as parameters,
    and the outputs on the states, both from the model's one right-hand side.

    BDF, where the simulator uses Adams: a set brake's Coulomb force (slope F / 0.01 m/s)
    against a node of some tonnes is stiff once the belt stands, and Adams then steps at
    its stability limit (measured on the downhill example at 15 elements, empty: 19081
    steps and 6.9 s per Jacobian, against 3978 steps and 1.1 s with BDF)."""
    import casadi as ca

    dyn = compiled.dyn
    t, y, p = compiled.symbols
    b = ca.SX.sym("b", len(variables))
    brakes = brake_settings(problem, variables, [b[i] for i in range(len(variables))])
    tau = ca.SX.sym("tau")
    dae = {"x": y, "p": ca.vertcat(p, b), "t": tau,
           "ode": dyn.rhs(t_fail + tau, y, p, ca, brakes)}
    opts = {"reltol": rtol, "abstol": atol, "max_num_steps": 200000,
            "linear_multistep_method": method, "linear_solver": "csparse",
            "newton_scheme": "direct"}
    integ = ca.integrator("estop", "cvodes", dae, 0.0, [float(x) for x in tau_s], opts)
    tension, traction, _vref, xc = dyn.outputs(t, y, p, ca, brakes)
    out = ca.Function("estop_out", [t, y, p, b], [tension, traction, xc])
    return integ, out.map(len(tau_s))


def _groups(pl, rows: int) -> list[tuple[str, list[int]]]:
    """The slack groups of a path limit: one per element-wide limit, else one per drive
    (driving and braking together) or take-up direction, as check_limits reports them."""
    if pl.name in ("max_tension", "min_tension"):
        return [(pl.name, list(range(rows)))]
    where = pl.where[0].split(" (")[0] if pl.name != "takeup_travel" else pl.where[0]
    return [(f"{pl.name} at {where}", list(range(rows)))]


@dataclass
class EstopResult:
    """An e-stop optimisation's outcome. ``feasible``: some brake setting within the
    bounds meets every limit, and ``values`` is the optimum; else ``values`` is the
    closest setting and ``shortfalls`` says by how much each limit is missed.
    ``verification`` holds the forward runs' metrics per loading case."""

    problem: LoadedProblem
    variables: list[Variable]
    values: np.ndarray
    feasible: bool
    shortfalls: list[dict]
    objective_value: float
    iterations: int
    verification: dict
    violations: list[Violation]
    wall_time_s: float
    runs: dict = field(default_factory=dict)

    @property
    def verified(self) -> bool:
        """A feasible optimum whose forward runs break no limit."""
        return self.feasible and not self.violations

    def settings(self) -> list[dict]:
        """The chosen brake settings per braked drive."""
        out = {}
        for var, val in zip(self.variables, self.values):
            out.setdefault(var.drive, {"drive": var.drive})[var.quantity] = float(val)
        return list(out.values())

    def as_dict(self) -> dict:
        return {"model": self.problem.model.meta.name, "problem": self.problem.source,
                "kind": "estop", "feasible": self.feasible, "verified": self.verified,
                "brakes": self.settings(),
                "objective": None if math.isnan(self.objective_value) else self.objective_value,
                "iterations": self.iterations, "wall_time_s": self.wall_time_s,
                "shortfalls": self.shortfalls,
                "violations": [v.as_dict() for v in self.violations],
                "cases": self.verification}

    def summary_lines(self) -> list[str]:
        """What ``seqopt optimise`` prints: the outcome, the brake settings and each loading
        case's figures from the forward run."""
        head = self.problem.model.meta.name
        if self.feasible:
            state = "verification " + ("passed" if self.verified else "FAILED")
            lines = [f"e-stop of {head}: objective {self.objective_value:.5g}, "
                     f"{self.iterations} iterations, {self.wall_time_s:.1f} s; {state}"]
        else:
            lines = [f"DESIGN FINDING for the e-stop of {head}: {self.finding()}"]
        for b in self.settings():
            parts = [f"delay {b['delay_s']:.3f} s", f"ramp {b['ramp_s']:.3f} s",
                     f"force {b['force_N'] / 1e3:.1f} kN"]
            lines.append(f"  {b['drive']}: " + ", ".join(parts))
        for case, m in self.verification.items():
            lines.append(f"  {case}: stopping distance {m['stopping_distance_m']:.2f} m, min "
                         f"tension {m['min_tension_N'] / 1e3:.1f} kN, max tension "
                         f"{m['max_tension_N'] / 1e3:.1f} kN, max speed "
                         f"{m['max_speed_m_s']:.3f} m/s, take-up {m['takeup_min_m']:.3f} to "
                         f"{m['takeup_max_m']:.3f} m")
            lines += [f"    breaks {v}" for v in m["violations"]]
        return lines

    def save(self, out_dir) -> list:
        """Write ``estop.json`` (:meth:`as_dict`) into ``out_dir`` (atomically)."""
        from seqopt.io import json_bytes, write_set

        return write_set(out_dir, {"estop.json": json_bytes(self.as_dict())})

    def finding(self) -> str:
        """The design finding in one line (empty where the limits are met)."""
        if self.feasible:
            return ""
        parts = [f"{s['limit']} short by {s['shortfall']:.4g} {s['unit']}"
                 for s in self.shortfalls]
        return ("no brake setting within the problem's bounds meets the limits; the closest "
                "misses " + "; ".join(parts))


def max_speed_m_s(spec, running_speed_m_s: float) -> float:
    """The overrun limit: ``estop.max_speed_m_s``, else the running speed, m/s."""
    return spec.max_speed_m_s if spec.max_speed_m_s is not None else running_speed_m_s


def _rows_of_case(case: _Case, sig: Signals, X, tau_s, spec, speed_m_s, ca):
    """The case's rows, scaled by their sizes (>= 0 where met), grouped by limit:
    ``[(group, unit, size, rows MX)]``."""
    out = []
    for pl in case.limits:
        if not pl.imposed:
            continue
        margin = pl.margin(sig)
        rows = margin / ca.repmat(ca.DM(pl.size), 1, margin.shape[1])
        for name, _idx in _groups(pl, margin.shape[0]):
            out.append((name, pl.unit, float(np.max(pl.size)), ca.vec(rows)))
    sl = case.compiled.dyn.slices()
    v = X[sl["v"], :]
    x = X[sl["x"], :]
    vmax = max_speed_m_s(spec, speed_m_s)
    out.append(("overspeed", "m/s", speed_m_s, ca.vec((vmax - v) / speed_m_s)))
    dist = x[:, -1] - x[:, 0]
    D = spec.max_stopping_distance_m
    out.append(("stopping_distance", "m", D, (D - dist) / D))
    rest = spec.rest_speed_m_s
    out.append(("rest", "m/s", speed_m_s,
                ca.vertcat(rest - v[:, -1], rest + v[:, -1]) / speed_m_s))
    return out


class _Rows:
    """Every limit group's rows and the peak rows as functions of the scaled decisions
    ``w``: values alone (one integration per loading case), or values with their exact
    Jacobian (the integration with its forward sensitivities). The last point of each
    kind is kept, so that no point is integrated twice for the same thing."""

    def __init__(self, ca, w, rows, peak_rows):
        allrows = ca.vertcat(*rows, peak_rows)
        self._cuts = np.cumsum([0] + [r.shape[0] for r in rows] + [peak_rows.shape[0]])
        self._values = ca.Function("estop_rows", [w], [allrows])
        self._jacobian = ca.Function("estop_rows_jac", [w], [allrows, ca.jacobian(allrows, w)])
        self._last_values = (None, None)
        self._last_jacobian = (None, None)

    def _split(self, a):
        parts = [a[self._cuts[i]:self._cuts[i + 1]] for i in range(len(self._cuts) - 1)]
        return parts[:-1], parts[-1]

    def values(self, wv):
        """(rows of each group, peak rows) at ``wv``."""
        key = np.asarray(wv, float).tobytes()
        if self._last_jacobian[0] == key:
            return self._last_jacobian[1][0]
        if self._last_values[0] != key:
            self._last_values = (key, self._split(np.array(self._values(wv)).ravel()))
        return self._last_values[1]

    def jacobian(self, wv):
        """((rows of each group, peak rows), (the groups' Jacobians, the peak rows'))."""
        key = np.asarray(wv, float).tobytes()
        if self._last_jacobian[0] != key:
            val, jac = self._jacobian(wv)
            self._last_jacobian = (key, (self._split(np.array(val).ravel()),
                                         self._split(np.array(jac.full()))))
        return self._last_jacobian[1]


def _merit(rows, peak, backoff, weight, with_peak):
    """The merit: the peak row's value (``with_peak``) plus ``weight`` times the sum of
    every group's shortfall (its worst row below zero, rows held ``backoff`` inside)."""
    short = np.array([max(-(float(r.min()) - backoff[i]), 0.0) for i, r in enumerate(rows)])
    return (float(peak.max()) if with_peak else 0.0) + weight * float(short.sum()), short


def _slp_step(rows, jrows, peak, jpeak, backoff, weight, with_peak, w, free, radius):
    """The trust region's linear programme at ``w`` (HiGHS): the step ``d`` within
    ``radius`` and the bounds [0, 1] that minimises the linearised merit; rows whose
    linearisation cannot reach their bound (or the peak) within the trust region are left
    out, which does not change the programme's solution. Returns (d, model merit)."""
    from scipy.optimize import linprog
    from scipy.sparse import bmat, csr_matrix, hstack

    nw = len(w)
    ng = len(rows)
    nz = 1 if with_peak else 0
    lo = np.where(free > 0, np.maximum(-radius, -w), 0.0)
    hi = np.where(free > 0, np.minimum(radius, 1.0 - w), 0.0)
    reach = np.maximum(np.abs(lo), np.abs(hi))
    blocks, rhs = [], []
    for i, (r, J) in enumerate(zip(rows, jrows)):
        c = r - backoff[i]
        keep = np.flatnonzero(c - np.abs(J) @ reach < 0.0)
        if not keep.size:
            continue
        e = np.zeros((keep.size, ng))
        e[:, i] = -1.0
        blocks.append(hstack([csr_matrix(-J[keep]), csr_matrix((keep.size, nz)), csr_matrix(e)]))
        rhs.append(c[keep])
    if with_peak:
        spread = np.abs(jpeak) @ reach
        keep = np.flatnonzero(peak + spread >= float(np.max(peak - spread)))
        blocks.append(hstack([csr_matrix(jpeak[keep]), csr_matrix(-np.ones((keep.size, 1))),
                              csr_matrix((keep.size, ng))]))
        rhs.append(-peak[keep])
    cost = np.r_[np.zeros(nw), np.ones(nz), np.full(ng, weight)]
    bounds = list(zip(lo, hi)) + [(None, None)] * nz + [(0.0, None)] * ng
    A = bmat([[b] for b in blocks]).tocsr() if blocks else None
    res = linprog(cost, A_ub=A, b_ub=np.concatenate(rhs) if rhs else None, bounds=bounds,
                  method="highs")
    if res.status != 0:
        raise ComputationError(f"the e-stop's trust-region linear programme failed "
                               f"({res.message})")
    return res.x[:nw], float(res.fun)


def _slp(evaluate: _Rows, w0, free, backoff, spec, with_peak, stage, say):
    """A trust-region sequential linear programme on the exact Jacobians: from ``w0``,
    minimise the merit (:func:`_merit`: the shortfall, or with ``with_peak`` the peak
    plus ``spec.elastic_weight`` times the shortfall). Each iteration solves the linear
    programme of :func:`_slp_step` at the current point, integrates the trial point once
    (values only) and takes it when the merit falls by at least a tenth of the predicted
    fall; the trust region (``spec.trust_radius_percent`` of each bound's span to begin)
    doubles after a good full step and halves after a poor or rejected one. It stops
    when the predicted fall is below ``spec.tol``, the trust region below
    ``spec.min_step_percent`` or after ``spec.max_iter`` iterations. Returns (w, group
    shortfalls, iterations)."""
    weight = spec.elastic_weight if with_peak else 1.0
    radius = spec.trust_radius_percent / 100.0
    min_radius = spec.min_step_percent / 100.0
    w = np.clip(np.asarray(w0, float), 0.0, 1.0) * free
    (rows, peak), (jrows, jpeak) = evaluate.jacobian(w)
    merit, short = _merit(rows, peak, backoff, weight, with_peak)
    it = 0
    reason = "iteration limit"
    while it < spec.max_iter:
        it += 1
        d, model = _slp_step(rows, jrows, peak, jpeak, backoff, weight, with_peak, w, free,
                             radius)
        predicted = merit - model
        if predicted <= spec.tol:
            reason = "no predicted decrease"
            break
        trial = np.clip(w + d, 0.0, 1.0) * free
        t_rows, t_peak = evaluate.values(trial)
        t_merit, t_short = _merit(t_rows, t_peak, backoff, weight, with_peak)
        ratio = (merit - t_merit) / predicted
        step = float(np.max(np.abs(d)))
        if ratio >= 0.1:
            w, merit, short = trial, t_merit, t_short
            (rows, peak), (jrows, jpeak) = evaluate.jacobian(w)
            if ratio >= 0.75 and step >= 0.99 * radius:
                radius = min(2.0 * radius, 1.0)
            elif ratio < 0.25:
                radius = 0.5 * step
        else:
            radius = 0.5 * step
        if radius < min_radius:
            reason = "trust region below its least"
            break
    say(f"e-stop {stage}: merit {merit:.5g} (shortfall {short.sum():.3g}) after {it} "
        f"iterations ({reason})")
    return w, short, it


def _starts(evaluate: _Rows, w_model, free, backoff, spec, say):
    """The first phase's starting points, in order (a generator, so that the samples are
    evaluated only when the first two runs leave a shortfall): the model's own settings
    (held inside the bounds), the middle of the bounds, and of ``spec.samples`` points of
    a Halton sequence over the free decisions the ``spec.starts`` with the least
    shortfall (values only, one integration each)."""
    from scipy.stats import qmc

    yield w_model
    yield 0.5 * free
    idx = np.flatnonzero(free > 0)
    if not (spec.samples and spec.starts and idx.size):
        return
    samples = []
    for q in qmc.Halton(idx.size, scramble=False).random(spec.samples):
        w = np.zeros_like(free)
        w[idx] = q
        samples.append(w)
    short = [_merit(*evaluate.values(w), backoff, 1.0, False)[0] for w in samples]
    order = np.argsort(short, kind="stable")[:spec.starts]
    say(f"e-stop: {len(samples)} sampled settings, shortfalls {min(short):.3g} to "
        f"{max(short):.3g}; the first phase runs from the {len(order)} least")
    for i in order:
        yield samples[i]


def optimise_estop(problem: LoadedProblem, elements: int | None = None, log=None
                   ) -> EstopResult:
    """Choose the braked drives' brake delay, ramp (and force) for the problem's
    ``[estop]`` (see the module docstring); the result is verified by forward simulation,
    or, where no setting meets the limits, is a design finding."""
    import casadi as ca

    t_wall = time.perf_counter()
    spec = problem.problem.estop
    if spec is None:
        raise InputError(problem.source, "estop", "the problem has no [estop] table")
    say = log or (lambda _m: None)
    variables = decision_variables(problem)
    schedule = problem.reference_schedule()
    tm = timing(problem, schedule)
    elements = elements or problem.problem.elements
    solver = problem.problem.solver
    speed = problem.speed_m_s
    Tr = reference_tension_N(problem)

    lo = np.array([v.lower for v in variables])
    hi = np.array([v.upper for v in variables])
    free = (hi > lo).astype(float)
    span = np.where(hi > lo, hi - lo, 0.0)
    nw = len(variables)
    w = ca.MX.sym("w", nw)
    b = ca.DM(lo) + ca.DM(span) * w

    groups: dict[str, list] = {}
    peaks = []
    for loading in problem.problem.loading:
        compiled = compile_model(problem.model, loading, elements,
                                 shapes=tuple(d.shape for d in schedule.drives))
        p, y_fail = _running_state(compiled, schedule, tm.fail_s)
        case = _Case(loading, compiled, p, y_fail, path_limits(problem, compiled.mesh))
        say(f"e-stop {loading}: running state at {tm.fail_s:.1f} s on "
            f"{compiled.mesh.n_elements} elements")
        integ, out = _shooting_functions(compiled, variables, problem, tm.tau_s, tm.fail_s,
                                         1e-8, 1e-8)
        X = integ(x0=ca.DM(y_fail), p=ca.vertcat(ca.DM(p), b))["xf"]
        n_t = len(tm.tau_s)
        tension, traction, xc = out(ca.DM(tm.fail_s + tm.tau_s).T, X,
                                    ca.repmat(ca.DM(p), 1, n_t), ca.repmat(b, 1, n_t))
        sig = Signals(tension, traction, xc)
        for name, unit, size, rows in _rows_of_case(case, sig, X, tm.tau_s, spec, speed, ca):
            groups.setdefault(name, [unit, size, []])[2].append(rows)
        peaks.append(ca.vec(tension) / Tr)

    names = list(groups)
    evaluate = _Rows(ca, w, [ca.vertcat(*groups[n][2]) for n in names], ca.vertcat(*peaks))
    iterations = 0

    def feasible_at(wv, backoff):
        row_vals, _pk = evaluate.values(wv)
        return all(float(v.min()) - backoff[i] >= -1e-6 for i, v in enumerate(row_vals))

    # phase 1 from the model's own settings (held inside the bounds)
    backoff = np.zeros(len(names))
    model_values = np.array([row[{"delay_s": 0, "ramp_s": 1, "force_N": 2}[v.quantity]]
                             for v in variables for row in [brake_settings(problem, [], [])[v.k]]])
    w_model = np.clip((model_values - lo) / np.where(span > 0, span, 1.0), 0.0, 1.0) * free
    best = None
    for start in _starts(evaluate, w_model, free, backoff, spec, say):
        wv, sv, it = _slp(evaluate, start, free, backoff, spec, False, "shortfall", say)
        iterations += it
        if best is None or sv.sum() < best[1].sum():
            best = (wv, sv)
        if best[1].max() <= PHASE1_TOLERANCE:
            break
    wv, sv = best
    shortfalls = [{"limit": n, "shortfall": float(sv[i] * groups[n][1]), "unit": groups[n][0],
                   "scaled": float(sv[i])}
                  for i, n in enumerate(names) if sv[i] > PHASE1_TOLERANCE]
    feasible = not shortfalls
    objective_value = float("nan")
    values = lo + span * np.clip(wv, 0.0, 1.0)
    verification, violations, runs = verify_estop(problem, variables, values, elements,
                                                  tolerance=solver.limit_tolerance)
    if feasible:
        # phase 2: the peak with the rows held, from the first phase's point; a limit the
        # forward run breaks between the optimiser's instants is solved again with its rows
        # backed off by what the run lost (at most solver.max_rounds solves)
        for verify_round in range(solver.max_rounds):
            if not feasible_at(wv, backoff):
                wv, sv, it = _slp(evaluate, wv, free, backoff, spec, False, "shortfall", say)
                iterations += it
                if sv.max() > PHASE1_TOLERANCE:
                    # backed off by what the forward runs lost, the limits cannot all be
                    # met: the finding is the last forward runs' excess
                    feasible = False
                    shortfalls = [{"limit": _group_of(v), "shortfall": abs(v.value - v.bound),
                                   "unit": v.unit, "scaled": None} for v in violations]
                    say("e-stop: backed off by the forward runs' excess, no setting meets "
                        "the limits")
                    wv = (values - lo) / np.where(span > 0, span, 1.0)
                    break
            w2, sv2, it = _slp(evaluate, wv, free, backoff, spec, True, "objective", say)
            iterations += it
            if sv2.max() <= PHASE1_TOLERANCE:
                wv = w2
            else:
                say("e-stop objective: the last point breaks a limit; the first phase's "
                    "point stands")
            _rv, pk = evaluate.values(wv)
            objective_value = float(pk.max())
            values = lo + span * np.clip(wv, 0.0, 1.0)
            verification, violations, runs = verify_estop(problem, variables, values, elements,
                                                          tolerance=solver.limit_tolerance)
            say(f"e-stop verification {verify_round + 1}: "
                + ("passed" if not violations else "; ".join(str(v) for v in violations)))
            if not violations:
                break
            grown = False
            for v in violations:
                key = _group_of(v)
                if key in names:
                    g = names.index(key)
                    excess = abs(v.value - v.bound) / groups[key][1]
                    backoff[g] += 1.5 * excess + 1e-3
                    grown = True
            if not grown:
                break
    return EstopResult(problem, variables, values, feasible, shortfalls, objective_value,
                       iterations, verification, violations, time.perf_counter() - t_wall,
                       runs)


def _group_of(v: Violation) -> str:
    """The limit group of a violation reported by check_limits or estop_violations."""
    if v.limit in ("max_tension", "min_tension", "overspeed", "stopping_distance", "rest"):
        return v.limit
    return f"{v.limit} at {v.where}"


# ------------------------------------------------------------------------ verification
def estop_metrics(result, rest_speed_m_s: float) -> dict:
    """An e-stop run's figures after the power failure: the longest node travel to the
    end of the run and to rest (the first instant no node moves faster than
    ``rest_speed_m_s``), the time to rest, the highest node speed, the tension range, the
    take-up's travel range and each drive's traction at the end."""
    i0 = int(np.searchsorted(result.t_s, result.power_fail_s - 1e-9))
    t = result.t_s[i0:] - result.t_s[i0]
    v = result.node_speed_m_s[i0:]
    x = result.states[result.compiled.dyn.slices()["x"], i0:].T
    moving = np.abs(v).max(axis=1) > rest_speed_m_s
    i_rest = int(np.argmax(~moving)) if (~moving).any() else None
    dist = x - x[0]
    T = result.element_tension_N[i0:]
    xc = result.takeup_travel_m[i0:]
    return {
        "loading": result.mesh.loading,
        "power_fail_s": float(result.power_fail_s),
        "stopping_distance_m": float(dist[-1].max()),
        "distance_to_rest_m": None if i_rest is None else float(dist[i_rest].max()),
        "time_to_rest_s": None if i_rest is None else float(t[i_rest]),
        "max_speed_m_s": float(v.max()),
        "end_speed_m_s": float(np.abs(v[-1]).max()),
        "min_tension_N": float(T.min()), "max_tension_N": float(T.max()),
        "takeup_min_m": float(xc.min()), "takeup_max_m": float(xc.max()),
        "end_traction_N": [float(f) for f in result.drive_traction_N[-1]],
    }


def estop_violations(problem: LoadedProblem, metrics: dict, tolerance: float = 0.0
                     ) -> list[Violation]:
    """The e-stop's own limits a run's :func:`estop_metrics` break by more than
    ``tolerance`` of their size: stopping distance, overrun and rest."""
    spec = problem.problem.estop
    v_run = problem.speed_m_s
    out = []
    D = spec.max_stopping_distance_m
    if metrics["stopping_distance_m"] > D * (1 + tolerance):
        out.append(Violation("stopping_distance", "belt", metrics["stopping_distance_m"], D,
                             metrics["power_fail_s"], "m"))
    vmax = max_speed_m_s(spec, v_run)
    if metrics["max_speed_m_s"] > vmax + tolerance * v_run:
        out.append(Violation("overspeed", "belt", metrics["max_speed_m_s"], vmax,
                             metrics["power_fail_s"], "m/s"))
    if metrics["end_speed_m_s"] > spec.rest_speed_m_s + tolerance * v_run:
        out.append(Violation("rest", "belt", metrics["end_speed_m_s"], spec.rest_speed_m_s,
                             metrics["power_fail_s"], "m/s"))
    return out


def _within(run, t_end_s: float):
    """The run up to ``t_end_s`` (the simulator's e-stop event runs at least the start's
    duration after the failure; the problem checks its horizon)."""
    from dataclasses import replace

    keep = run.t_s <= t_end_s + 1e-9
    cut = {name: getattr(run, name)[keep] for name in (
        "t_s", "node_speed_m_s", "element_tension_N", "takeup_travel_m", "drive_traction_N",
        "drive_speed_m_s", "drive_reference_m_s", "drive_distance_m", "drive_slip_fraction",
        "drive_limit_N")}
    return replace(run, states=None if run.states is None else run.states[:, keep], **cut)


def verify_estop(problem: LoadedProblem, variables, values, elements=None,
                 tolerance: float = 0.01):
    """Simulate the e-stop forward (:func:`seqopt.simulate.simulate`, ``event="estop"``)
    on the model with ``values`` as its brake settings, every loading case; returns
    (metrics per case, violations, runs). The limits are the problem's
    (:func:`seqopt.limits.check_limits`) and the e-stop's (:func:`estop_violations`)."""
    spec = problem.problem.estop
    model = model_with_brakes(problem, variables, values)
    schedule = problem.reference_schedule()
    tm = timing(problem, schedule)
    metrics, violations, runs = {}, [], {}
    for loading in problem.problem.loading:
        run = simulate(model, schedule, loading, event="estop", at_s=tm.fail_s,
                       elements=elements or problem.problem.elements,
                       settle_s=max(tm.horizon_s - schedule.duration_s, 0.0))
        run = _within(run, tm.fail_s + tm.horizon_s)
        met = estop_metrics(run, spec.rest_speed_m_s)
        bad = check_limits(problem, run, tolerance) + estop_violations(problem, met, tolerance)
        met["violations"] = [str(v) for v in bad]
        metrics[loading] = met
        violations += bad
        runs[loading] = run
    return metrics, violations, runs


__all__ = ["Variable", "EstopResult", "decision_variables", "brake_settings",
           "model_with_brakes", "optimise_estop", "verify_estop", "estop_metrics",
           "estop_violations"]
