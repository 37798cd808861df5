"""A convex warm-start stage: a QP over sampled drive speeds, fitted to breakpoints.

With the drag linearised, the belt model is linear in the drive speeds: the drives'
nodes follow their speed profiles exactly (section 4.2.6), so every other state answers
linearly to them. This module

1. linearises the model's own right-hand side (the CasADi function ``compiled.ode`` the
   simulator and the collocation NLP use; no second model is written) about a moving
   belt, treating the drive nodes' displacement and speed as inputs
   (:func:`linearise_case`);
2. takes each drive's acceleration piecewise constant on the collocation grid (so its
   speed is piecewise linear) and discretises the linear system exactly, zero-order hold
   through the matrix exponential (:func:`discretise`);
3. solves a convex problem with cvxpy and Clarabel (:func:`solve_speed_qp`): the least
   peak element tension over the reference tension (epigraph), plus the problem's
   reversal weight on negative tractions, subject to drive speeds that rise monotonically
   from rest to the running speed at Ts and hold it, equal displacement of all drives at
   Ts, and the problem's tension, traction and take-up limits, all linear here (if the
   linear model cannot meet the limits, the QP is solved again without them: a warm
   start need not be feasible, the NLP restores that);
4. fits each drive's breakpoints T0..Tf to its QP speed by least squares, within the
   NLP's bounds and order constraints and with equal displacement
   (:func:`fit_breakpoints`), and returns the schedule (:func:`convex_warm_start`).

Units: SI throughout (s, m, m/s, m/s^2, N); names carry them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from seqopt.limits import min_tension_on_mesh_N
from seqopt.model.dynamics import NEVER_S, PARAMS_PER_DRIVE
from seqopt.optimise.collocation import traction_bounds
from seqopt.physics import profiles
from seqopt.schema.schedule import Schedule, schedule_of_breakpoints

#: Clarabel's feasibility and gap tolerances: a warm start needs no more (measured on the
#: 1 km problem: 1e-8 took 2.5 times as long for a peak 1e-5 lower).
QP_TOLERANCE = 1.0e-6

#: Weight of the squared change of each drive's speed gain from one interval to the next
#: (a gentle preference for S-curve-like speeds, which the breakpoint profiles can fit).
#: Measured on the 1 km problem at 40 elements (weights 0, 0.3, 3, 30): 3 gave the fitted
#: schedule's forward peak 114 kN against 118-121 kN for the others; a coarse sweep.
SMOOTHING = 3.0

#: Sampling of the speed profiles in the breakpoint fit, s (a tenth of the QP's interval).
FIT_SAMPLE_S = 0.05


@dataclass
class LinearModel:
    """The model of one loading case, linearised: z' = A z + B a + c.

    ``z`` stacks the free states' deviation from rest (``free`` indexes them in the full
    state vector), then the drives' displacements (m) and speeds (m/s); ``a`` is the
    drives' acceleration (m/s^2), running order. Outputs are affine in (z, a):
    element tension (N) ``Ct z + dt``, drive traction (N) ``Cq z + Dq a + dq``,
    take-up travel (m) ``Cx z + dx``.
    """

    loading: str
    free: np.ndarray
    drive_x: np.ndarray
    drive_v: np.ndarray
    reference_speed_m_s: float
    A: np.ndarray
    B: np.ndarray
    c: np.ndarray
    Ct: np.ndarray
    dt: np.ndarray
    Cq: np.ndarray
    Dq: np.ndarray
    dq: np.ndarray
    Cx: np.ndarray
    dx: np.ndarray

    @property
    def n_drives(self) -> int:
        return len(self.drive_x)

    @property
    def n_z(self) -> int:
        return self.A.shape[0]


@dataclass
class ConvexStart:
    """What the convex stage returns: the fitted schedule and what it took."""

    schedule: Schedule
    status: str
    t_grid_s: np.ndarray              # grid nodes of the QP's speeds
    qp_speed_m_s: np.ndarray          # (drive, grid node)
    qp_peak_tension_N: float          # the linear model's peak at the QP optimum
    qp_objective: float
    linearise_time_s: float
    qp_time_s: float
    fit_time_s: float
    fit_rms_m_s: float                # RMS speed error of the fitted profiles
    notes: list[str] = field(default_factory=list)

    @property
    def wall_time_s(self) -> float:
        return self.linearise_time_s + self.qp_time_s + self.fit_time_s


# ---------------------------------------------------------------------------- linearise
def reference_speed_m_s(running_speed_m_s: float, ramp_speed_m_s: float) -> float:
    """The belt speed the model is linearised at, m/s.

    Drag is the velocity ramp R(v) (eq 4.61) times the running drag: linear with the
    steep slope 1/x_f below the ramp speed x_f, saturated at 1 above it. Linearised at
    rest it would become a viscous drag F v / x_f, tens of times the real drag once the
    belt moves. Linearised where the belt moves (R = 1, R' = 0), it is the constant
    running drag (plus the small linear speed term of indentation rolling resistance,
    eq 4.63), which is what the belt feels for all but the first instants of a start.
    Half the running speed, but at least three ramp speeds so that the ramp is saturated.
    """
    return max(0.5 * running_speed_m_s, 3.0 * ramp_speed_m_s)


def _held_parameters(n_drives: int, t_s: float, accel_m_s2: float) -> np.ndarray:
    """A parameter vector whose reference acceleration at ``t_s`` is ``accel_m_s2`` for
    every drive (a linear ramp through t_s; 0: all breakpoints already passed)."""
    p = []
    for _ in range(n_drives):
        if accel_m_s2 == 0.0:
            p += [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, NEVER_S]
        else:  # ramp 0 -> 2 a over [t - 1, t + 1]: acceleration a at t
            p += [t_s - 1.0, t_s + 1.0, t_s + 2.0, t_s + 3.0, t_s + 3.0, 2.0 * accel_m_s2,
                  4.0 * accel_m_s2, NEVER_S]
    p.append(NEVER_S)
    assert len(p) == PARAMS_PER_DRIVE * n_drives + 1
    return np.asarray(p, float)


def linearise_case(compiled, reference_speed: float | None = None) -> LinearModel:
    """Linearise ``compiled.ode`` and ``compiled.out`` about the belt moving as a rigid
    body at ``reference_speed`` (m/s; default :func:`reference_speed_m_s`), displacements
    zero and forces at rest, with the drive nodes as inputs.

    The free states' rows of the right-hand side must not depend on time or parameters
    (only the drive rows follow the reference profile): checked, since the linear model
    relies on it.
    """
    import casadi as ca

    dyn = compiled.dyn
    mesh = compiled.mesh
    sl = dyn.slices()
    n = dyn.n_states
    K = dyn.n_drives
    drive_x = np.array([sl["x"].start + i for i in dyn.drive_nodes])
    drive_v = np.array([sl["v"].start + i for i in dyn.drive_nodes])
    fixed = set(drive_x) | set(drive_v)
    if dyn.takeup_kind == "winch_displacement":  # held at rest, as in the NLP
        fixed |= {sl["xc"].start, sl["vc"].start}
    free = np.array([i for i in range(n) if i not in fixed])
    sel = np.concatenate([free, drive_x, drive_v])

    v_ref = reference_speed if reference_speed is not None else reference_speed_m_s(
        mesh.model.running_speed_m_s, dyn.ramp_speed_m_s)
    y_rest = dyn.initial_state()
    y_ref = y_rest.copy()
    y_ref[sl["v"]] = v_ref
    y_ref[sl["vs"]] = v_ref

    t = ca.SX.sym("t")
    y = ca.SX.sym("y", n)
    p = ca.SX.sym("p", dyn.n_params)
    f = compiled.ode(t, y, p)
    dep = ca.Function("time_parameter_dependence", [t, y, p], [ca.jacobian(f, ca.vertcat(t, p))])
    pattern = np.array(ca.DM(dep.sparsity_out(0), 1))
    if pattern[free].any():
        raise ValueError("the free states' right-hand side depends on time or parameters; "
                         "the drive-speed linearisation does not apply")
    jac = ca.Function("ode_and_jacobian", [t, y, p], [f, ca.jacobian(f, y)])
    t_star = 1.0
    p_hold = _held_parameters(K, t_star, 0.0)
    f_ref, J = (np.array(a) for a in jac(t_star, y_ref, p_hold))
    f_ref = f_ref.ravel()
    Jf = J[np.ix_(free, sel)]
    z_ref = y_ref[sel] - y_rest[sel]
    nf, nz = len(free), len(sel)
    A = np.zeros((nz, nz))
    A[:nf] = Jf
    A[nf:nf + K, nf + K:] = np.eye(K)          # drive displacement' = drive speed
    B = np.zeros((nz, K))
    B[nf + K:] = np.eye(K)                      # drive speed' = drive acceleration
    c = np.zeros(nz)
    c[:nf] = f_ref[free] - Jf @ z_ref

    outs = compiled.out(t, y, p)
    ofun = ca.Function("outputs_and_jacobians", [t, y, p],
                       [outs[0], ca.jacobian(outs[0], y), outs[1], ca.jacobian(outs[1], y),
                        outs[3], ca.jacobian(outs[3], y)])
    ten, Jt, q, Jq, xc, Jx = (np.array(a) for a in ofun(t_star, y_ref, p_hold))
    q_unit = np.array(ofun(t_star, y_ref, _held_parameters(K, t_star, 1.0))[2]).ravel()
    Dq = np.diag(q_unit - q.ravel())            # the drive node's mass (kg) times a
    Ct, Cq, Cx = Jt[:, sel], Jq[:, sel], Jx[:, sel]
    return LinearModel(
        loading=mesh.loading, free=free, drive_x=drive_x, drive_v=drive_v,
        reference_speed_m_s=float(v_ref), A=A, B=B, c=c,
        Ct=Ct, dt=ten.ravel() - Ct @ z_ref, Cq=Cq, Dq=Dq, dq=q.ravel() - Cq @ z_ref,
        Cx=Cx, dx=xc.ravel() - Cx @ z_ref)


def discretise(A: np.ndarray, B: np.ndarray, c: np.ndarray, step_s: float):
    """Exact zero-order-hold discretisation of z' = A z + B a + c over ``step_s`` (s):
    z+ = Ad z + Bd a + cd, from the exponential of the augmented matrix."""
    from scipy.linalg import expm

    nz, nu = B.shape
    M = np.zeros((nz + nu + 1, nz + nu + 1))
    M[:nz, :nz] = A
    M[:nz, nz:nz + nu] = B
    M[:nz, -1] = c
    E = expm(M * step_s)
    return E[:nz, :nz], E[:nz, nz:nz + nu], E[:nz, -1]


@dataclass
class Responses:
    """The linear model's sampled outputs as affine maps of the stacked accelerations
    ``acc`` (index ``i * K + k``: interval i, drive k; m/s^2)."""

    t_sample_s: np.ndarray            # sample times (end of each sub-step)
    interval_of_sample: np.ndarray
    tension: tuple                    # (matrix (n_sample * n_el, N K), offset), N
    traction: tuple                   # (matrix (n_sample * K, N K), offset), N
    takeup: tuple                     # (matrix (n_sample, N K), offset), m
    drive_x_at: dict                  # sample index -> (matrix (K, N K), offset), m


def sampled_responses(lin: LinearModel, step_s: float, n_intervals: int,
                      substeps: int = 1) -> Responses:
    """Propagate the discretised linear model over ``n_intervals`` intervals of
    ``step_s`` (s), each held at one acceleration per drive and sampled at ``substeps``
    equal sub-steps, as affine maps of the accelerations."""
    K = lin.n_drives
    NK = n_intervals * K
    Ad, Bd, cd = discretise(lin.A, lin.B, lin.c, step_s / substeps)
    nf = lin.n_z - 2 * K
    G = np.zeros((lin.n_z, NK))
    g = np.zeros(lin.n_z)
    rows_t, rows_q, rows_x, t_s, owner, xs = [], [], [], [], [], {}
    for i in range(n_intervals):
        cols = slice(i * K, (i + 1) * K)
        for s in range(substeps):
            G = Ad @ G
            G[:, cols] += Bd
            g = Ad @ g + cd
            j = len(t_s)
            t_s.append((i + (s + 1) / substeps) * step_s)
            owner.append(i)
            rows_t.append((lin.Ct @ G, lin.Ct @ g + lin.dt))
            Mq = lin.Cq @ G
            Mq[:, cols] += lin.Dq
            rows_q.append((Mq, lin.Cq @ g + lin.dq))
            rows_x.append((lin.Cx @ G, lin.Cx @ g + lin.dx))
            xs[j] = (G[nf:nf + K].copy(), g[nf:nf + K].copy())
    def stack(rows):
        return np.vstack([r[0] for r in rows]), np.concatenate([r[1] for r in rows])

    return Responses(t_sample_s=np.array(t_s), interval_of_sample=np.array(owner),
                     tension=stack(rows_t), traction=stack(rows_q), takeup=stack(rows_x),
                     drive_x_at=xs)


# ---------------------------------------------------------------------------- the QP
def solve_speed_qp(lp, lins: list[LinearModel], compiled: list, step_s: float, n_intervals: int,
                   Ts_s: float, substeps: int = 1, verbose: bool = False,
                   smoothing: float = SMOOTHING):
    """The convex problem over the drives' accelerations (module docstring, step 3).

    The decisions are each drive's speed gain per interval before Ts as a fraction of the
    running speed, ``w[k, i] = a[k, i] h / v``: non-negative (monotone speeds, never
    backwards) and summing to 1 (running speed at Ts; held after it, where the
    acceleration is zero). The response matrices are causal (lower block-triangular), so
    they are passed sparse.

    Returns (speeds at the grid nodes (K, N + 1) in m/s, status, peak tension N of the
    linear model, objective value).
    """
    import cvxpy as cp
    import scipy.sparse as sp

    from seqopt.statics import steady_tensions

    pb = lp.problem
    lim = pb.limits
    w_obj = pb.objective
    t_ref = lp.model.takeup.span_tension_at_rest_N
    v_run = lp.speed_m_s
    K = lins[0].n_drives
    i_ts = min(int(round(Ts_s / step_s)), n_intervals)
    n_free = i_ts * K
    to_acc = v_run / step_s                  # acc[:n_free] = to_acc * w

    def affine(pair, scale=1.0):
        """(matrix, offset) of acc -> (sparse matrix, offset) of w, times ``scale``."""
        M, m = pair
        M = M[:, :n_free] * (to_acc * scale)
        M[np.abs(M) < 1e-12 * max(np.abs(M).max(), 1e-300)] = 0.0
        return sp.csr_matrix(M), m * scale

    w = cp.Variable(n_free, nonneg=True)     # index i K + k
    W = cp.reshape(w, (K, i_ts), order="F")
    peak = cp.Variable()
    cons = [cp.sum(W, axis=1) == 1.0]
    limits = [peak <= lp.max_tension_N / t_ref]
    if lim.max_acceleration_m_s2 is not None:
        cons.append(w <= lim.max_acceleration_m_s2 / to_acc)
    if lim.max_jerk_m_s3 is not None:
        Wz = cp.hstack([W, np.zeros((K, 1))]) if i_ts < n_intervals else W
        dA = (Wz[:, 1:] - Wz[:, :-1]) * to_acc / step_s
        cons += [dA <= lim.max_jerk_m_s3, dA >= -lim.max_jerk_m_s3]
    terms = w_obj.peak_tension * peak
    if smoothing and i_ts > 1:  # speed gains that change slowly: closer to an S-curve
        terms = terms + smoothing * cp.sum_squares(W[:, 1:] - W[:, :-1])
    lo, hi = lp.travel_bounds_m
    for lin, c in zip(lins, compiled):
        R = sampled_responses(lin, step_s, n_intervals, substeps)
        mesh = c.mesh
        n_el = mesh.n_elements
        n_s = len(R.t_sample_s)
        if K > 1:  # equal displacement at Ts (the sample at the end of interval i_ts - 1)
            Gx, gx = affine(R.drive_x_at[i_ts * substeps - 1], 1.0 / (v_run * Ts_s))
            X = Gx @ w + gx
            cons.append(X[1:] == X[0])
        Mt, mt = affine(R.tension, 1.0 / t_ref)
        ten = cp.Variable(n_s * n_el)        # once, then bounded cheaply
        cons += [ten == Mt @ w + mt, ten <= peak]
        tmin_e = min_tension_on_mesh_N(lp, mesh)
        limits.append(ten >= np.tile(tmin_e, n_s) / t_ref)
        Mx, mx = affine(R.takeup)
        xc = Mx @ w + mx
        limits += [xc <= hi, xc >= lo]
        Mq, mq = affine(R.traction, 1.0 / t_ref)
        q = cp.Variable(n_s * K)             # sample-major: row j K + k
        cons.append(q == Mq @ w + mq)
        running_traction_N = [d.traction_N for d in steady_tensions(mesh).drives]
        for k, (kind, cap, ratio) in enumerate(traction_bounds(lp, mesh)):
            qk = q[k::K]
            if cap is not None:
                limits += [qk <= cap / t_ref, qk >= -cap / t_ref]
            if kind == "pulley":
                node = mesh.drive_nodes[k]
                out_rows = np.arange(n_s) * n_el + node
                in_rows = np.arange(n_s) * n_el + (node - 1) % n_el
                limits += [qk - ratio * ten[out_rows] <= 0, -qk - ratio * ten[in_rows] <= 0]
            if lim.min_traction_fraction is not None:
                # half the allowed reversal, as in the NLP
                floor = 0.5 * lim.min_traction_fraction * abs(running_traction_N[k])
                limits.append(qk >= floor / t_ref)
        if w_obj.reversal:
            terms = terms + w_obj.reversal * cp.sum_squares(cp.neg(q)) / (n_s * K)
    status = "no solve"
    for with_limits in (True, False):
        prob = cp.Problem(cp.Minimize(terms), cons + (limits if with_limits else []))
        try:
            prob.solve(solver=cp.CLARABEL, verbose=verbose, tol_feas=QP_TOLERANCE,
                       tol_gap_abs=QP_TOLERANCE, tol_gap_rel=QP_TOLERANCE)
            status = str(prob.status)
        except cp.error.SolverError as exc:
            status = f"solver error ({exc})"
        if w.value is not None and status in ("optimal", "optimal_inaccurate"):
            if not with_limits:
                status += " (without the limits)"
            break
    else:
        raise RuntimeError(f"the convex stage failed: {status}")
    gains = np.maximum(np.asarray(w.value).reshape(i_ts, K).T, 0.0)
    gains /= gains.sum(axis=1, keepdims=True)
    speeds = np.hstack([np.zeros((K, 1)), np.cumsum(gains, axis=1) * v_run,
                        np.full((K, n_intervals - i_ts), v_run)])
    return speeds, status, float(peak.value) * t_ref, float(prob.value)


# ---------------------------------------------------------------------------- the fit
def fit_breakpoints(t_grid_s: np.ndarray, speeds_m_s: np.ndarray, Ts_s: float,
                    creep_speed_m_s: float, speed_m_s: float, shape: str, decision,
                    duration_free: bool = False) -> tuple[np.ndarray, float]:
    """Breakpoints (K, 4: T0, T1, T2, Tf in s) of the start profiles nearest, in least
    squares over [0, Ts], to the piecewise-linear speeds ``speeds_m_s`` (K, grid node) on
    ``t_grid_s``, within the NLP's bounds and order constraints (``decision``: a
    :class:`~seqopt.schema.problem.Decision`) and with every drive travelling the same
    distance by Ts (eq 6.26). Returns (breakpoints, RMS speed error in m/s)."""
    from scipy.optimize import minimize

    K = speeds_m_s.shape[0]
    vc, v = creep_speed_m_s, speed_m_s
    creep = vc > 0
    max_T0 = decision.max_T0_s if decision.max_T0_s is not None else 0.5 * Ts_s
    t = np.linspace(0.0, Ts_s, int(round(Ts_s / FIT_SAMPLE_S)) + 1)
    target = np.vstack([np.interp(t, t_grid_s, s) for s in speeds_m_s])

    def speeds_of(x):
        T = x.reshape(K, 4, 1)  # broadcast over drives (rows) and times (columns)
        return profiles.start_speed_m_s(t[None, :], T[:, 0], T[:, 1], T[:, 2], T[:, 3], vc, v,
                                        shape)

    def cost(x):
        return float(np.mean((speeds_of(x) - target) ** 2)) / v**2

    # all constraints are linear in the breakpoints: rows of G x >= g and E x = e
    G_rows, g_vals, E_rows, e_vals = [], [], [], []

    def row(k, coeffs):
        r = np.zeros(4 * K)
        r[4 * k:4 * k + 4] = coeffs
        return r

    for k in range(K):
        if creep:
            G_rows += [row(k, [-1, 1, 0, 0]), row(k, [0, -1, 1, 0])]
            g_vals += [decision.min_ramp_s, 0.0]
        else:  # no creep speed: no ramp and no creep phase
            E_rows += [row(k, [-1, 1, 0, 0]), row(k, [0, -1, 1, 0])]
            e_vals += [0.0, 0.0]
        G_rows.append(row(k, [0, 0, -1, 1]))
        g_vals.append(decision.min_s_curve_s)
        if duration_free and decision.min_duration_s is not None:
            G_rows.append(row(k, [0, 0, 0, 1]))
            g_vals.append(decision.min_duration_s)
    if K > 1:
        # eq 6.26 is linear in the breakpoints: its coefficients, from the formula itself
        d0 = profiles.start_distance_m(0.0, 0.0, 0.0, 0.0, Ts_s, vc, v, shape)
        coef = np.array([profiles.start_distance_m(*np.eye(4)[j], Ts_s, vc, v, shape) - d0
                         for j in range(4)]) / (v * Ts_s)
        for k in range(1, K):
            E_rows.append(row(k, coef) - row(0, coef))
            e_vals.append(0.0)
    G, g = np.array(G_rows), np.array(g_vals)
    cons = [{"type": "ineq", "fun": lambda x: G @ x - g, "jac": lambda x: G}]
    if E_rows:
        E, e = np.array(E_rows), np.array(e_vals)
        cons.append({"type": "eq", "fun": lambda x: E @ x - e, "jac": lambda x: E})
    bounds = [(0.0, max_T0), (0.0, Ts_s), (0.0, Ts_s), (0.0, Ts_s)] * K

    def initial(k):
        s = target[k]
        ramp = decision.min_ramp_s if creep else 0.0
        moving = np.nonzero(s > 0.02 * v)[0]
        T0 = min(t[moving[0]] if moving.size else 0.0, max_T0)
        above = np.nonzero(s >= max(vc, 0.05 * v))[0]
        T2 = max(T0 + ramp, t[above[0]] if above.size else T0 + ramp)
        full = np.nonzero(s >= 0.99 * v)[0]
        Tf = min(max(T2 + decision.min_s_curve_s, t[full[0]] if full.size else Ts_s), Ts_s)
        T2 = min(T2, Tf - decision.min_s_curve_s)
        T0 = min(T0, max(T2 - ramp, 0.0))
        return [T0, T0 + ramp, T2, Tf]

    starts = [np.concatenate([initial(k) for k in range(K)]),
              np.tile([0.0, decision.min_ramp_s if creep else 0.0,
                       decision.min_ramp_s if creep else 0.0, Ts_s], K)]
    best = None
    for x0 in starts:
        r = minimize(cost, x0, method="SLSQP", bounds=bounds, constraints=cons,
                     options={"maxiter": 300, "ftol": 1e-10})
        viol = max(max(0.0, -float(np.min(G @ r.x - g))),
                   float(np.max(np.abs(E @ r.x - e))) if E_rows else 0.0)
        key = (viol > 1e-6, r.fun)
        if best is None or key < best[0]:
            best = (key, r.x)
    x = best[1]
    return x.reshape(K, 4), math.sqrt(cost(x)) * v


def convex_warm_start(lp, compiled: dict, shape: str | None = None, interval_s: float = 0.5,
                      settle_s: float | None = None, substeps: int = 1, verbose: bool = False) -> ConvexStart:
    """The convex stage on the compiled loading cases ``compiled`` ({case: CompiledModel}):
    linearise, solve the QP on the grid of the collocation NLP (intervals of about
    ``interval_s`` over [0, Ts + settle]), fit breakpoints; see the module docstring."""
    pb = lp.problem
    shape = shape or pb.start.shape
    Ts = pb.start.duration_s
    settle = pb.decision.settle_s if settle_s is None else settle_s
    t_end = Ts + settle
    N = int(math.ceil(t_end / interval_s - 1e-9))
    h = t_end / N
    notes = []
    if abs(Ts / h - round(Ts / h)) > 1e-6:
        notes.append(f"Ts = {Ts} s is not on the QP grid ({h:.4g} s): running speed and equal "
                     f"displacement are imposed at the nearest node")
    cases = list(compiled.values())
    t0 = time.perf_counter()
    lins = [linearise_case(c, reference_speed_m_s(lp.speed_m_s, c.dyn.ramp_speed_m_s))
            for c in cases]
    t1 = time.perf_counter()
    speeds, status, peak_N, obj = solve_speed_qp(lp, lins, cases, h, N, Ts, substeps,
                                                 verbose)
    t2 = time.perf_counter()
    grid = np.arange(N + 1) * h
    T, rms = fit_breakpoints(grid, speeds, Ts, pb.start.creep_speed_m_s, lp.speed_m_s, shape,
                             pb.decision, duration_free=pb.decision.min_duration_s is not None)
    sched = schedule_of_breakpoints(lp.model.meta.name, cases[0].mesh.drive_names, T, Ts,
                                    lp.problem.start.creep_speed_m_s, lp.speed_m_s, shape,
                                    strategy="convex")
    t3 = time.perf_counter()
    return ConvexStart(schedule=sched, status=status, t_grid_s=grid, qp_speed_m_s=speeds,
                       qp_peak_tension_N=peak_N, qp_objective=obj, linearise_time_s=t1 - t0,
                       qp_time_s=t2 - t1, fit_time_s=t3 - t2, fit_rms_m_s=rms, notes=notes)


__all__ = ["LinearModel", "ConvexStart", "linearise_case", "discretise", "sampled_responses",
           "solve_speed_qp", "fit_breakpoints", "convex_warm_start", "reference_speed_m_s"]
