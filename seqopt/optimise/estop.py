"""Emergency stops: the brakes' timing (and force) chosen by IPOPT, checked by simulation.

An ``[estop]`` problem (:mod:`seqopt.schema.estop`) fixes everything but the braked
drives' brake delay after the power failure, their force ramp and, where asked, their
force: a handful of numbers, against a belt of a few hundred states. The NLP is
therefore single shooting on those numbers. For each loading case the belt is brought
to speed once (the problem's reference start, :func:`seqopt.simulate.integrate`), and
from the state at the power failure CVODES integrates the model's one right-hand side
(:meth:`seqopt.model.dynamics.BeltDynamics.rhs`, with the brake law of
:mod:`seqopt.physics.brake` on symbolic brake parameters) over the horizon; CasADi
differentiates the integrator by forward sensitivities, so IPOPT gets the exact
Jacobian of every limit row at every output instant with respect to the brake
parameters (the Hessian is IPOPT's limited-memory approximation). Direct collocation
(:mod:`seqopt.optimise.transcription`) would carry every state at every point as a
decision variable (tens of thousands) for these few parameters, and its mesh is laid on
the drives' profile breakpoints, which a powerless stop does not have.

Rows, at instants ``sample_dt_s`` apart over the horizon, every loading case:

* the problem's limits (:func:`seqopt.limits.path_limits`, those imposed): tension above
  the minimum (no slack) and below the maximum, take-up inside its stops less the
  margin, each drive's grip and rating against its brake;
* overrun: no belt node faster than ``max_speed_m_s`` (default the running speed);
* stopping distance: every node's travel from the failure to the end of the horizon at
  most ``max_stopping_distance_m``; rest: every node slower than ``rest_speed_m_s`` at the
  end of the horizon.

Two phases. The first minimises the shortfall, from the model's own brake settings (held
inside the bounds) and, where that leaves one, again from the middle of the bounds (IPOPT
is a local method and the shortfall is not convex): one slack per limit (and, per drive,
direction or node group as :func:`seqopt.limits.check_limits` reports them) in units of
its size. Where its optimum leaves a slack above zero no brake setting within the
bounds meets that limit: the result is a design finding naming the limits and by how
much the closest setting breaks them (forward-simulated), not a solver failure. Else the
second phase minimises the peak belt tension after the failure (over the take-up's span
tension at rest, as the start's ``peak_tension`` term) with the rows hard, from the first
phase's point. Every result is simulated forward by
:func:`seqopt.simulate.simulate` (``event="estop"``) on the model with the chosen brake
settings written into it, and checked with :func:`seqopt.limits.check_limits` and the
e-stop's own rows (:func:`estop_violations`).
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
from seqopt.simulate import (compile_model, integrate, parameter_vector, simulate,
                             switch_times_s)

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
    the horizon after it ``horizon_s`` and the NLP's instants ``tau_s`` (from the
    failure)."""

    start_end_s: float
    fail_s: float
    horizon_s: float
    tau_s: np.ndarray


FINE_DT_S = 0.02
"""Spacing of the NLP's instants in the first ``estop.fine_s`` after the failure, s: the
forward simulation's sample step (:func:`seqopt.simulate.simulate`'s ``sample_dt_s``)."""


def timing(problem: LoadedProblem, schedule) -> Timing:
    """The e-stop's instants: the NLP's every ``FINE_DT_S`` over the first ``fine_s``
    after the failure (where a released drive surges before its brake holds), then every
    ``sample_dt_s`` to the horizon."""
    spec = problem.problem.estop
    Ts = schedule.duration_s
    horizon = spec.horizon_s
    fine_end = min(spec.fine_s, horizon)
    n_fine = int(round(fine_end / FINE_DT_S))
    fine = np.arange(n_fine + 1) * FINE_DT_S
    n = max(int(np.ceil((horizon - fine[-1]) / spec.sample_dt_s - 1e-9)), 0)
    coarse = np.linspace(fine[-1], horizon, n + 1)[1:] if n else np.zeros(0)
    return Timing(Ts, Ts + spec.running_s, horizon, np.r_[fine, coarse])


# ------------------------------------------------------------------------ the NLP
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
                     f"{self.iterations} IPOPT iterations, {self.wall_time_s:.1f} s; {state}"]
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


def _screened(values: np.ndarray, screen: float, keep: int) -> np.ndarray:
    """Indices of the rows that matter near a point: those within ``screen`` (in units of
    their size) of being broken, and at least the ``keep`` tightest."""
    near = np.flatnonzero(values < screen)
    tight = np.argsort(values)[:keep]
    return np.union1d(near, tight).astype(int)


def _solve(ca, x, f, g_rows, x0, lbx, ubx, options, stage):
    """IPOPT on ``f`` subject to ``g_rows >= 0``; returns (x, f, iterations, converged).

    The rows come from an adaptive integrator, so near the optimum their values carry its
    noise; a solve that ends without IPOPT's convergence (in restoration, say) returns its
    last point with ``converged`` False, for the caller to check against every row."""
    solver = ca.nlpsol(f"estop_{stage}", "ipopt", {"x": x, "f": f, "g": g_rows}, options)
    res = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=0.0, ubg=np.inf)
    st = solver.stats()
    ok = st["success"] or st["return_status"] == "Solved_To_Acceptable_Level"
    if not ok and st["return_status"] not in ("Infeasible_Problem_Detected",
                                              "Restoration_Failed", "Maximum_Iterations_Exceeded",
                                              "Search_Direction_Becomes_Too_Small"):
        raise ComputationError(f"IPOPT did not converge on the e-stop's {stage} "
                               f"({st['return_status']}, {st['iter_count']} iterations)")
    return np.array(res["x"]).ravel(), float(res["f"]), int(st["iter_count"]), ok


def optimise_estop(problem: LoadedProblem, elements: int | None = None, log=None, screen: float = 0.3, keep_rows: int = 5,
                   max_rounds: int = 6) -> EstopResult:
    """Choose the braked drives' brake delay, ramp (and force) for the problem's
    ``[estop]`` (see the module docstring); the result is verified by forward simulation,
    or, where no setting meets the limits, is a design finding.

    The NLP carries, of each limit's rows, those within ``screen`` of their size of being
    broken (at least the ``keep_rows`` tightest) at its starting point; the rows are
    evaluated in full at each solution, and a solution that breaks a row left out is
    solved again with it (at most ``max_rounds`` solves per phase)."""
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
    rows = [ca.vertcat(*groups[n][2]) for n in names]
    peak_rows = ca.vertcat(*peaks)
    evaluate = ca.Function("estop_rows", [w], [*rows, peak_rows])

    def values_at(wv):
        """Every limit's rows and the peak rows at the scaled decisions ``wv``."""
        vals = [np.array(r).ravel() for r in evaluate(wv)]
        return vals[:len(names)], vals[-1]

    ipopt = {"ipopt.hessian_approximation": "limited-memory", "ipopt.print_level": 0,
             "print_time": False, "ipopt.max_iter": solver.max_iter, "ipopt.tol": solver.tol,
             "ipopt.acceptable_tol": solver.acceptable_tol,
             "ipopt.linear_solver": solver.linear_solver, "ipopt.sb": "yes",
             "ipopt.acceptable_iter": 5}
    iterations = 0

    s = ca.MX.sym("s", len(names))

    def shortfall_phase(wv, backoff):
        """Phase 1 (with the rows backed off): the least shortfall, one slack per limit."""
        nonlocal iterations
        row_vals, _pk = values_at(wv)
        shifted = [v - backoff[i] for i, v in enumerate(row_vals)]
        sv = np.array([max(-v.min(), 0.0) for v in shifted]) + 1e-3
        chosen = [_screened(v, screen, keep_rows) for v in shifted]
        for rnd in range(max_rounds):
            g1 = ca.vertcat(*[rows[i][list(map(int, idx))] - backoff[i] + s[i]
                              for i, idx in enumerate(chosen)])
            x1, _f, it, _ok = _solve(ca, ca.vertcat(w, s), ca.sum1(s), g1, np.r_[wv, sv],
                                     np.zeros(nw + len(names)),
                                     np.r_[free, np.full(len(names), np.inf)], ipopt,
                                     "shortfall")
            iterations += it
            wv, sv = x1[:nw], np.maximum(x1[nw:], 0.0)
            row_vals, _pk = values_at(wv)
            shifted = [v - backoff[i] for i, v in enumerate(row_vals)]
            broken = [np.flatnonzero(v + sv[i] < -1e-6) for i, v in enumerate(shifted)]
            missing = sum(len(np.setdiff1d(br, ch)) for br, ch in zip(broken, chosen))
            say(f"e-stop shortfall, solve {rnd + 1}: {sv.sum():.3g} in {it} iterations, "
                f"{sum(len(c) for c in chosen)} rows, {missing} rows left out broken")
            if not missing:
                break
            chosen = [np.union1d(ch, _screened(v + sv[i], screen, keep_rows)).astype(int)
                      for i, (ch, v) in enumerate(zip(chosen, shifted))]
        tight = sorted((float(v.min()), n) for v, n in zip(shifted, names))[:3]
        say("e-stop: tightest limits " + ", ".join(f"{n} {m:.3g}" for m, n in tight)
            + " (margins in units of their sizes)")
        return wv, sv

    def feasible_at(wv, backoff):
        row_vals, _pk = values_at(wv)
        return all(float(v.min()) - backoff[i] >= -1e-6 for i, v in enumerate(row_vals))

    # phase 1 from the model's own settings (held inside the bounds)
    backoff = np.zeros(len(names))
    model_values = np.array([row[{"delay_s": 0, "ramp_s": 1, "force_N": 2}[v.quantity]]
                             for v in variables for row in [brake_settings(problem, [], [])[v.k]]])
    w_model = np.clip((model_values - lo) / np.where(span > 0, span, 1.0), 0.0, 1.0) * free
    best = None
    for start in (w_model, 0.5 * free):  # the shortfall is not convex: a second start
        wv, sv = shortfall_phase(start, backoff)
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
        # phase 2: the objective with the rows hard, from the first phase's point; a
        # limit the forward run breaks between the NLP's instants is solved again with
        # its rows backed off by what the run lost (at most solver.max_rounds solves)
        z = ca.MX.sym("z")  # epigraph of the peak tension
        objective = z
        for verify_round in range(solver.max_rounds):
            if not feasible_at(wv, backoff):
                wv, sv = shortfall_phase(wv, backoff)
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
            wv, iters = _objective_phase(ca, values_at, rows, peak_rows, backoff,
                                         w, z, objective, wv, nw, free, ipopt, screen,
                                         keep_rows, max_rounds, say)
            iterations += iters
            _rv, pk = values_at(wv)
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
    """The NLP's slack group of a violation reported by check_limits or estop_violations."""
    if v.limit in ("max_tension", "min_tension", "overspeed", "stopping_distance", "rest"):
        return v.limit
    return f"{v.limit} at {v.where}"


def _objective_phase(ca, values_at, rows, peak_rows, backoff, w, z, objective,
                     wv, nw, free, ipopt, screen, keep_rows, max_rounds, say):
    """The second phase's solves on screened rows (see :func:`optimise_estop`), each row
    of limit i kept ``backoff[i]`` (in units of its size) inside its bound; returns the
    scaled decisions and the iterations."""
    iterations = 0
    row_vals, pk = values_at(wv)
    shifted = [v - backoff[i] for i, v in enumerate(row_vals)]
    chosen = [_screened(v, screen, keep_rows) for v in shifted]
    pk_idx = _screened(pk.max() - pk, screen, keep_rows)
    for rnd in range(max_rounds):
        g2 = ca.vertcat(*[rows[i][list(map(int, idx))] - backoff[i]
                          for i, idx in enumerate(chosen)],
                        z - peak_rows[list(map(int, pk_idx))])
        x2, f, it, ok = _solve(ca, ca.vertcat(w, z), objective, g2, np.r_[wv, pk.max()],
                               np.r_[np.zeros(nw), -np.inf], np.r_[free, np.inf], ipopt,
                               "objective")
        iterations += it
        row_vals, pk_new = values_at(x2[:nw])
        shifted = [v - backoff[i] for i, v in enumerate(row_vals)]
        if not ok and min(float(v.min()) for v in shifted) < -1e-6:
            say(f"e-stop objective, solve {rnd + 1}: IPOPT ended at an infeasible point after "
                f"{it} iterations; the last feasible point stands")
            break
        wv, zv, pk = x2[:nw], x2[nw], pk_new
        broken = [np.setdiff1d(np.flatnonzero(v < -1e-6), ch) for v, ch in zip(shifted, chosen)]
        above = np.setdiff1d(np.flatnonzero(pk > zv + 1e-6), pk_idx).size
        missing = sum(len(x) for x in broken) + above
        say(f"e-stop objective, solve {rnd + 1}: {f:.5g} in {it} iterations, {missing} rows "
            f"left out broken")
        if not missing:
            break
        chosen = [np.union1d(ch, _screened(v, screen, keep_rows)).astype(int)
                  for ch, v in zip(chosen, shifted)]
        pk_idx = np.union1d(pk_idx, _screened(pk.max() - pk, screen, keep_rows)).astype(int)
    return wv, iterations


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
