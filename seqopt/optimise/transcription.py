"""Direct collocation of the start problem on a mesh that follows the breakpoints.

The horizon [0, Ts + settle] is cut into phases at every drive's breakpoints T0..Tf (in
the order a warm-start schedule gives them, kept as constraints), at Ts and at the end.
Each phase has its own number of intervals and its own time scaling: its intervals are
``(B[p+1] - B[p]) / n_p`` long, where the boundaries B are decision variables. So no
interval straddles a breakpoint, and inside a phase every drive is on one known segment
of its profile (``physics.profiles.segment_motion``): the drives' positions, speeds and
accelerations at the points are smooth in the breakpoints, with no switching.
Breakpoints that the warm start ties (drives started alike) share one boundary and one
variable, so a tie is neither a zero-length phase nor a set of dependent order rows;
each breakpoint's offset from its boundary is a parameter fixed at zero, whose
multiplier says which way the optimum pulls it.

The limits are elastic (``SolverOptions.elastic_weight``): each limit of each case may
give by a slack of its own, paid for in the objective, so that a warm start that breaks
a limit is still a feasible start for IPOPT; a solve whose slacks do not end at zero has
not met the limits (:func:`seqopt.optimise.solve.solve_nlp` says what follows).

On each interval the free states are Lagrange polynomials through the interval start and
``degree`` Radau points; the model's right-hand side (the one of
:meth:`BeltDynamics.rhs_given_reference`, compiled as ``CompiledModel.ode_held``) must hold
at each point. The velocity-held drives' nodes are not free: their position and speed
are the profile's, so equal displacement is exact. The path limits of
:func:`seqopt.limits.path_limits` and the objective's peaks hold at the collocation points,
at ``limit_points`` extra points inside every interval (the polynomials evaluated there,
no new variables), and at the start of every phase, where a drive's acceleration jumps.

Sparsity: a decision that enters the rows of every point (a phase boundary, an elastic
slack, a peak) has a copy per interval, tied to it by one equality row, and each point's
rows use its own interval's copy; so no decision is a dense column of the constraints'
Jacobian or a dense row of the Hessian, and the KKT matrix keeps the banded structure in
time of collocation.

A stop (``problem.kind`` stop, ``[stop]``) is the same NLP in the stop's own time, from the
stop command: its breakpoints are each drive's instants S0 <= S1 <= S2 <= S3 of slowing
down, reaching the creep speed, leaving it and standing still (the stop schedule's
T0..Tf mirrored, S = Ts - T reversed, :func:`breakpoint_rows`), the drives' motion is
the start profile's at the mirrored time (:func:`drive_motion`), and each case begins in
its steady running state (:func:`seqopt.simulate.running_state`) instead of at rest.

A start problem's chosen load shares (``[[decision.shares]]``) are one decision each,
within their bounds: each case's right-hand side and outputs take them as an input and
its initial state is the rest under them (:mod:`seqopt.optimise.shares`). They enter the
rows of every point, a dense column, which is small (a setting or two).

Scaling: free displacements and speeds are collocated relative to a numeric frame (the
drives' mean motion under the warm start at each point), in metres and m/s, because the
forces come from millimetres between neighbours; element forces relative to the reference
tension; limits by their sizes; the objective's peak in units of the reference tension.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seqopt.limits import Signals, path_limits
from seqopt.optimise.objective import objective_terms, reference_tension_N
from seqopt.physics import profiles
from seqopt.schema.schedule import Schedule, schedule_of_breakpoints
from seqopt.simulate import CompiledModel

BREAKPOINTS = ("T0_s", "T1_s", "T2_s", "Tf_s")
RELATIVE_POSITION_SCALE_M = 1.0    # about the take-up's travel and the belt's stretch
RELATIVE_SPEED_SCALE_M_S = 1.0     # about the creep speed and the waves' speed swings


def radau_matrices(degree: int):
    """Collocation points tau (with 0) and the derivative matrix C of the Lagrange basis:
    the derivative at point j of the interpolant is sum_r C[r, j] x_r / h."""
    import casadi as ca

    tau = np.append(0.0, ca.collocation_points(degree, "radau"))
    C = np.zeros((degree + 1, degree + 1))
    for r in range(degree + 1):
        coeff = lagrange_basis(tau, r)
        dpoly = np.polyder(coeff)
        for j in range(degree + 1):
            C[r, j] = np.polyval(dpoly, tau[j])
    return tau, C


def lagrange_basis(tau: np.ndarray, r: int) -> np.ndarray:
    """Polynomial coefficients of the r-th Lagrange basis polynomial through ``tau``."""
    coeff = np.array([1.0])
    for s in range(len(tau)):
        if s != r:
            coeff = np.convolve(coeff, [1.0, -tau[s]]) / (tau[r] - tau[s])
    return coeff


def check_running_order(schedule: Schedule, drive_names) -> None:
    """Refuse a schedule whose drives are not listed in ``drive_names`` (the mesh's running
    order): the NLP reads the k-th drive's breakpoints from the schedule's k-th profile and
    holds the mesh's k-th drive node on it (:meth:`Schedule.for_model` reorders)."""
    given = tuple(d.name for d in schedule.drives)
    if given != tuple(drive_names):
        raise ValueError(f"the schedule lists its drives as {', '.join(given)}, not in the "
                         f"mesh's running order {', '.join(drive_names)} (see "
                         f"Schedule.for_model)")


def breakpoint_rows(schedule: Schedule) -> np.ndarray:
    """Drives x [T0, T1, T2, Tf] of a start schedule, s; of a stop schedule its
    breakpoints in its own time from the stop command, in time order,
    [Ts - Tf, Ts - T2, Ts - T1, Ts - T0] (:func:`mirrored`)."""
    rows = np.array([[getattr(d, b) for b in BREAKPOINTS] for d in schedule.drives], float)
    return mirrored(rows, schedule.duration_s) if schedule.kind == "stop" else rows


def mirrored(rows, Ts: float):
    """Breakpoint rows [a, b, c, d] (numbers, or lists of symbols) as [Ts - d, Ts - c,
    Ts - b, Ts - a]: a stop's T0..Tf and its instants from the stop command, either way."""
    if isinstance(rows, np.ndarray):
        return Ts - rows[:, ::-1]
    return [[Ts - r[3], Ts - r[2], Ts - r[1], Ts - r[0]] for r in rows]


def drive_motion(segment: str, t, S, Ts: float, creep_speed_m_s: float, speed_m_s: float,
                 shape: str, stop: bool = False):
    """Position (m), speed (m/s) and acceleration (m/s^2) of a drive at times ``t`` in one
    segment of its profile with breakpoints ``S`` (:func:`profiles.segment_motion`).

    A start's are the profile's. A stop's ``S`` are its instants from the stop command
    and ``segment`` the start's segment at the mirrored time Ts - t: the speed is the
    start profile's there, the acceleration its negative, and the position (from the
    stop command) the start's distance by Ts (eq 6.26) less its position at Ts - t."""
    if not stop:
        return profiles.segment_motion(segment, t, *S, creep_speed_m_s, speed_m_s, shape)
    T = mirrored([S], Ts)[0]
    x, v, a = profiles.segment_motion(segment, Ts - t, *T, creep_speed_m_s, speed_m_s, shape)
    D = profiles.start_distance_m(*T, Ts, creep_speed_m_s, speed_m_s)
    return D - x, v, -a


@dataclass
class PhaseMesh:
    """The phases of the horizon: ``groups`` lists the breakpoints (drive, index into T0..Tf)
    in time order, each group the breakpoints that share one phase boundary (tied: one
    decision variable); phase p runs from boundary p to p + 1 of [0, *groups, Ts, t_end]
    and has ``intervals[p]`` intervals."""

    groups: list[list[tuple[int, int]]]
    intervals: list[int]
    Ts: float
    t_end: float

    @property
    def order(self) -> list[tuple[int, int]]:
        """Every breakpoint, in the mesh's time order."""
        return [kj for g in self.groups for kj in g]

    @property
    def n_phases(self) -> int:
        return len(self.groups) + 2

    def group_of(self) -> dict[tuple[int, int], int]:
        """The group (boundary) index of each breakpoint."""
        return {kj: g for g, members in enumerate(self.groups) for kj in members}

    def segments(self, n_drives: int, stop: bool = False) -> list[list[str]]:
        """Per phase, the profile segment each drive is on (of a stop, the start's segment
        at the mirrored time: after c of its breakpoints, the start's after 4 - c)."""
        out = []
        passed = [0] * n_drives
        for p in range(self.n_phases):
            out.append([profiles.PROFILE_SEGMENTS[4 - c if stop else c] for c in passed])
            if p < len(self.groups):
                for k, _j in self.groups[p]:
                    passed[k] += 1
        return out

    def boundaries(self, T) -> list:
        """Phase boundaries for breakpoint rows ``T`` (numbers or symbols): a group's
        boundary is its first breakpoint."""
        return [0.0, *[T[g[0][0]][g[0][1]] for g in self.groups], self.Ts, self.t_end]

    @staticmethod
    def from_breakpoints(T: np.ndarray, Ts: float, t_end: float, interval_s: float,
                         order: list[tuple[int, int]] | None = None,
                         tie_s: float = 0.0) -> "PhaseMesh":
        """Phases in the time order of breakpoint rows ``T`` (ties: by drive, then
        breakpoint index, so that a drive's tied breakpoints stay adjacent), each with
        intervals of about ``interval_s`` and at least one. Consecutive breakpoints within
        ``tie_s`` of a group's first share its boundary; with ``tie_s`` 0 every breakpoint
        has its own."""
        K = T.shape[0]
        if order is None:
            order = sorted(((k, j) for k in range(K) for j in range(4)),
                           key=lambda kj: (T[kj[0], kj[1]], kj[0], kj[1]))
        groups: list[list[tuple[int, int]]] = []
        for kj in order:
            if groups and tie_s > 0 and abs(T[kj] - T[groups[-1][0]]) <= tie_s:
                groups[-1].append(kj)
            else:
                groups.append([kj])
        return PhaseMesh.from_groups(groups, T, Ts, t_end, interval_s)

    @staticmethod
    def from_groups(groups: list[list[tuple[int, int]]], T: np.ndarray, Ts: float,
                    t_end: float, interval_s: float) -> "PhaseMesh":
        """Phases between the boundaries of ``groups`` at breakpoint rows ``T``, each with
        intervals of about ``interval_s`` and at least one."""
        b = [0.0, *[T[g[0]] for g in groups], Ts, t_end]
        n = [max(1, int(math.ceil((b[p + 1] - b[p]) / interval_s - 1e-6)))
             for p in range(len(b) - 1)]
        return PhaseMesh(groups=[list(g) for g in groups], intervals=n, Ts=Ts, t_end=t_end)


@dataclass
class PointLayout:
    """Where the points lie on a :class:`PhaseMesh`: per collocation point (and per extra
    limit point) its phase and its fraction of the phase, so that its time is
    B[p] + fraction (B[p+1] - B[p]); per interval its phase; per extra point its interval
    and place in it."""

    col_phase: np.ndarray
    col_frac: np.ndarray
    ext_phase: np.ndarray
    ext_frac: np.ndarray
    interval_phase: list[int]
    extra_interval: list[tuple[int, float]]

    def times(self, mesh: PhaseMesh, T: np.ndarray) -> np.ndarray:
        """Times of the collocation points, then of the extra points, at breakpoints T, s."""
        B = np.array(mesh.boundaries(T), float)
        phase = np.concatenate([self.col_phase, self.ext_phase])
        frac = np.concatenate([self.col_frac, self.ext_frac])
        return B[phase] + frac * (B[phase + 1] - B[phase])


def point_layout(mesh: PhaseMesh, tau: np.ndarray, limit_points: int) -> PointLayout:
    """The points of ``mesh`` for Radau points ``tau`` (with 0) and ``limit_points`` extra
    points inside each interval, plus one at the start of each phase (where a drive's
    acceleration jumps)."""
    col_phase, col_frac, ext_phase, ext_frac = [], [], [], []
    interval_phase, extra_interval = [], []
    interior = [(q + 0.5) / limit_points for q in range(limit_points)]
    for p, n_p in enumerate(mesh.intervals):
        for i in range(n_p):
            interval_phase.append(p)
            for j in range(1, len(tau)):
                col_phase.append(p)
                col_frac.append((i + tau[j]) / n_p)
            for t in ([0.0] if i == 0 else []) + interior:
                ext_phase.append(p)
                ext_frac.append((i + t) / n_p)
                extra_interval.append((len(interval_phase) - 1, t))
    return PointLayout(np.array(col_phase, int), np.array(col_frac), np.array(ext_phase, int),
                       np.array(ext_frac), interval_phase, extra_interval)


@dataclass
class CaseBlock:
    """One loading case's part of the NLP."""

    compiled: CompiledModel
    free: np.ndarray            # indices of the collocated states
    held_x: np.ndarray          # state indices of the velocity-held drives' positions
    held_v: np.ndarray
    held_drives: list[int]
    scale: np.ndarray           # of the free states
    rel_x: np.ndarray           # 1 where a free state is a displacement collocated relative
    rel_v: np.ndarray           # to the frame (:meth:`StartNLP._offset`), 1 for a speed
    Z: object = None            # MX n_free x n_pts, scaled
    signals: Signals = None     # at collocation and extra points
    collocation_signals: Signals = None  # at the collocation points alone
    z_index: slice = None       # where Z sits in the NLP's variables
    residual: object = None     # MX, the collocation equations' residuals
    y0: np.ndarray = None       # the state at t = 0: rest (a start) or running (a stop)


class StartNLP:
    """The start problem over its loading cases, transcribed on a :class:`PhaseMesh`.

    ``cases``: compiled models, one per loading case (same mesh); ``mesh``: the phases;
    ``reference``: the schedule whose motion is the relative states' frame and whose
    mesh times are the points' initial times (the warm start). A stop problem
    (``problem.kind``) begins each case in its steady running state
    (:func:`seqopt.simulate.running_state`).
    """

    def __init__(self, problem, cases: list[CompiledModel], mesh: PhaseMesh,
                 reference: Schedule, options, peak_rows: list[np.ndarray] | None = None,
                 limit_shifts: dict | None = None):
        """``peak_rows``: per case, a boolean mask (elements x points, collocation points
        then extra points) of the instants where a peak term's epigraph rows are imposed;
        default all (see :func:`seqopt.optimise.solve.peak_rows`). ``limit_shifts``: per
        (loading case, index of the limit in :func:`seqopt.limits.path_limits`), how much
        more margin its rows must keep at each point (rows x points, or one row for all),
        in units of the row's size (see :func:`seqopt.optimise.solve.element_shifts`)."""
        import casadi as ca

        self.limit_shifts = limit_shifts or {}
        self.peak_rows = peak_rows
        self._eval = None
        self._margins_fun = None

        self.ca = ca
        self.problem, self.pb, self.opt = problem, problem.problem, options
        self.mesh = mesh
        self.degree = options.degree
        self.tau, self.C = radau_matrices(self.degree)
        self.stop = problem.kind == "stop"
        self.Ts = problem.motion.duration_s
        self.vc = problem.motion.creep_speed_m_s
        self.v = problem.speed_m_s
        self.shape = reference.drives[0].shape
        self.Tr = reference_tension_N(problem)
        self.drive_names = cases[0].mesh.drive_names
        check_running_order(reference, self.drive_names)
        self.K = len(self.drive_names)
        self.reference = reference
        self.segments = mesh.segments(self.K, stop=self.stop)
        self._layout_points()
        self._w, self._w0, self._lbw, self._ubw, self._wname = [], [], [], [], []
        self._g, self._lbg, self._ubg = [], [], []
        self.groups: dict[str, list[tuple[int, int]]] = {}
        self._n_w = 0
        self._n_g = 0
        # decisions: one per phase boundary (a group of tied breakpoints shares one);
        # each breakpoint is its group's plus an offset, a parameter fixed at zero whose
        # multiplier says which way the breakpoint pulls from its group
        self.group_of = mesh.group_of()
        rows0 = breakpoint_rows(reference)
        g0 = [float(np.mean([rows0[kj] for kj in g])) for g in mesh.groups]
        self.T_sym = self._variable("breakpoints", len(mesh.groups), g0, -np.inf, np.inf)
        self.P_sym = ca.MX.sym("tie offsets", 4 * self.K)
        self.T = [[self.T_sym[self.group_of[(k, j)]] + self.P_sym[4 * k + j] for j in range(4)]
                  for k in range(self.K)]
        self._breakpoint_constraints()
        self._copies: dict[str, str] = {}   # decision -> its interval copies
        self.TC = self._interval_copies("breakpoints", self.T_sym, g0)
        self._share_decisions(cases, reference)
        self.cases = [self._case(c) for c in cases]
        for c in self.cases:
            self._dynamics(c)
        self._limits()
        self._objective()

    # ------------------------------------------------------------------ bookkeeping
    def _variable(self, name, n, x0, lb, ub):
        # a decision is found by its name (its slice, its interval copies, its slack)
        if any(taken == name for taken, _ in self._wname):
            raise ValueError(f"two NLP decisions named '{name}'")
        sym = self.ca.MX.sym(name, n)
        self._w.append(sym)
        self._w0.append(np.broadcast_to(np.asarray(x0, float), (n,)).copy())
        self._lbw.append(np.broadcast_to(np.asarray(lb, float), (n,)).copy())
        self._ubw.append(np.broadcast_to(np.asarray(ub, float), (n,)).copy())
        self._wname.append((name, slice(self._n_w, self._n_w + n)))
        self._n_w += n
        return sym

    def _constrain(self, group: str, expr, lb, ub):
        """Rows ``lb <= expr <= ub``, remembered under ``group`` so that a failed solve can
        name the group it violates most."""
        expr = self.ca.vec(expr)
        n = expr.shape[0]
        if n == 0:
            return
        self._g.append(expr)
        self._lbg.append(np.broadcast_to(np.asarray(lb, float), (n,)).copy())
        self._ubg.append(np.broadcast_to(np.asarray(ub, float), (n,)).copy())
        self.groups.setdefault(group, []).append((self._n_g, self._n_g + n))
        self._n_g += n

    def violations(self, g) -> dict[str, float]:
        """Largest violation of each constraint group at a point (scaled units)."""
        g = np.asarray(g, float).ravel()
        lbg, ubg = np.concatenate(self._lbg), np.concatenate(self._ubg)
        viol = np.maximum(np.maximum(lbg - g, g - ubg), 0.0)
        return {name: float(max(viol[a:b].max(initial=0.0) for a, b in spans))
                for name, spans in self.groups.items()}

    # ------------------------------------------------------------------ the mesh
    def _layout_points(self):
        self.layout = lay = point_layout(self.mesh, self.tau, self.opt.limit_points)
        self.interval_phase, self.extra_interval = lay.interval_phase, lay.extra_interval
        self.col_phase, self.col_frac = lay.col_phase, lay.col_frac
        self.ext_phase, self.ext_frac = lay.ext_phase, lay.ext_frac
        self.n_intervals = len(self.interval_phase)
        self.n_pts = len(self.col_phase)
        self.n_ext = len(self.ext_phase)
        self.col_interval_index = np.arange(self.n_pts) // self.degree
        self.ext_interval_index = np.array([i for i, _tau in self.extra_interval], int)

    def point_times(self, T: np.ndarray, extra: bool = False) -> np.ndarray:
        """Times of the collocation (or extra) points at breakpoint rows ``T``, s."""
        t = self.layout.times(self.mesh, T)
        return t[self.n_pts:] if extra else t[:self.n_pts]

    def _interval_copies(self, name: str, decision, x0):
        """Per interval a copy of each entry of ``decision`` (n x 1), tied to it by one row
        each; returns the copies as n x intervals.

        A decision that enters the rows of every point (a phase boundary, an elastic
        slack, a peak) would otherwise be a dense column of the constraints' Jacobian
        and a dense row of the Hessian; each point's rows use its own interval's copy
        instead, so that the KKT matrix keeps the banded structure in time."""
        ca = self.ca
        n, n_i = decision.shape[0], self.n_intervals
        copies = self._variable(f"{name} (interval copies)", n * n_i,
                                np.tile(np.broadcast_to(np.asarray(x0, float), (n,)), n_i),
                                -np.inf, np.inf)
        self._copies[name] = f"{name} (interval copies)"
        C = ca.reshape(copies, n, n_i)
        self._constrain(f"{name} (interval copies)", C - ca.repmat(decision, 1, n_i), 0.0, 0.0)
        return C

    def _at_points(self, C, extra: bool):
        """The interval copies ``C`` (n x intervals) at each collocation (or extra) point:
        n x points."""
        idx = self.ext_interval_index if extra else self.col_interval_index
        return C[:, [int(i) for i in idx]]

    def _at_every_point(self, C):
        """The interval copies ``C`` at the collocation points, then the extra points."""
        return self.ca.horzcat(self._at_points(C, False), self._at_points(C, True))

    def _fill_copies(self, w: np.ndarray) -> np.ndarray:
        """``w`` with every interval copy set to its decision's value."""
        for name, copies in self._copies.items():
            w[self._slice(copies)] = np.tile(w[self._slice(name)], self.n_intervals)
        return w

    def _boundary_rows(self, extra: bool):
        """Per phase boundary (0, every group, Ts, t_end), its value at each point of the
        phase: a 1 x points row of the interval copies, or a number."""
        B = self._at_points(self.TC, extra)
        return [0.0, *[B[g, :] for g in range(len(self.mesh.groups))], self.Ts, self.mesh.t_end]

    def _symbolic_point_times(self, extra: bool):
        """Times of the collocation (or extra) points in the decisions: a 1 x n row."""
        ca = self.ca
        B = self._boundary_rows(extra)
        phase, frac = ((self.ext_phase, self.ext_frac) if extra
                       else (self.col_phase, self.col_frac))
        parts = []
        for p in range(self.mesh.n_phases):
            sel = np.nonzero(phase == p)[0]
            if sel.size:
                lo, hi = (b if isinstance(b, float) else b[:, [int(i) for i in sel]]
                          for b in (B[p], B[p + 1]))
                parts.append(lo + (hi - lo) * ca.DM(frac[sel]).T)
        return ca.horzcat(*parts)

    def _drive_motion(self, t_row, extra: bool):
        """Per drive, rows of position, speed and acceleration at the points, each point on
        the segment its phase puts it on."""
        ca = self.ca
        phase = self.ext_phase if extra else self.col_phase
        B = self._at_points(self.TC, extra)
        xs, vs, accs = [], [], []
        for k in range(self.K):
            # each point's own copies of the drive's breakpoints
            T = [B[self.group_of[(k, j)], :] + self.P_sym[4 * k + j] for j in range(4)]
            px, pv, pa = [], [], []
            start = 0
            for p in range(self.mesh.n_phases):
                count = int(np.count_nonzero(phase == p))
                if not count:
                    continue
                t = t_row[:, start:start + count]
                Tp = [Tj[:, start:start + count] for Tj in T]
                x, v, a = drive_motion(self.segments[p][k], t, Tp, self.Ts, self.vc, self.v,
                                       self.shape, self.stop)
                px.append(x)
                pv.append(v)
                pa.append(a)
                start += count
            xs.append(ca.horzcat(*px))
            vs.append(ca.horzcat(*pv))
            accs.append(ca.horzcat(*pa))
        return xs, vs, accs

    def _frame(self, times: np.ndarray):
        """Mean position (m) and speed (m/s) of the drives under the reference schedule."""
        rows = breakpoint_rows(self.reference)
        if self.stop:  # the start's motion at the mirrored time, from the stop command
            Ts = self.Ts
            x = sum(profiles.start_distance_m(*T, Ts, self.vc, self.v)
                    - profiles.start_position_m(Ts - times, *T, self.vc, self.v, self.shape)
                    for T in mirrored(rows, Ts)) / self.K
            v = sum(profiles.start_speed_m_s(Ts - times, *T, self.vc, self.v, self.shape)
                    for T in mirrored(rows, Ts)) / self.K
            return x, v
        x = sum(profiles.start_position_m(times, *T, self.vc, self.v, self.shape)
                for T in rows) / self.K
        v = sum(profiles.start_speed_m_s(times, *T, self.vc, self.v, self.shape)
                for T in rows) / self.K
        return x, v

    # ------------------------------------------------------------------ set-up
    def _breakpoint_constraints(self):
        """The breakpoints' bounds as one chain through the mesh's order, so that no row is
        implied by others (tied breakpoints would otherwise make the active rows linearly
        dependent, and IPOPT regularise every step): 0 <= the first, each boundary at
        least the one before (a drive's own ramp and S-curve at least their minimum
        durations where its breakpoints are adjacent), the last <= Ts; a drive's own
        minimum durations as rows where other breakpoints lie between; T0 <= max_T0; with
        no creep speed T1 = T2 = T0. A stop's, in its own time: its S-curve first, its ramp
        last, S0 <= ``stop.max_delay_s``, with ``stop.min_duration_s`` S3 at least that,
        and with no creep speed S1 = S2 = S3."""
        d = self.pb.decision
        Ts = self.Ts
        max_T0 = d.max_T0_s if d.max_T0_s is not None else 0.5 * Ts
        min_duration = d.min_duration_s
        creep = self.vc > 0
        # the decision's minimum durations and what the acceleration and jerk limits need
        ramp, curve = (self.problem.shortest_ramp_s if creep else 0.0,
                       self.problem.shortest_s_curve_s(self.shape))
        own_min = {(0, 1): ramp, (1, 2): 0.0, (2, 3): curve}
        no_creep_pairs = ((0, 1), (1, 2))   # pairs (j, j + 1) tied without a creep speed
        if self.stop:
            own_min = {(0, 1): curve, (1, 2): 0.0, (2, 3): ramp}
            no_creep_pairs = ((1, 2), (2, 3))
            max_T0 = self.problem.motion.latest_delay_s
            min_duration = self.problem.motion.min_duration_s
        groups = self.mesh.groups
        G = [self.T_sym[p] for p in range(len(groups))]
        own_pairs = [((k, j), (k, j + 1)) for k in range(self.K) for j in range(3)]
        gof = self.group_of
        for (a, b) in own_pairs:
            if gof[a] == gof[b] and (own_min[(a[1], b[1])] > 0):
                raise ValueError(f"breakpoints {a} and {b} share a phase boundary but must be "
                                 f"{own_min[(a[1], b[1])]} s apart")
        self._constrain("breakpoint order", G[0], 0.0, np.inf)
        self.order_rows = []
        spanned = set()
        for p in range(len(groups) - 1):
            gap = G[p + 1] - G[p]
            own = [(a, b) for a, b in own_pairs if gof[a] == p and gof[b] == p + 1]
            if own:
                spanned.update(own)
                lo = max(own_min[(a[1], b[1])] for a, b in own)
                fixed = any(not creep and (a[1], b[1]) in no_creep_pairs for a, b in own)
                self.order_rows.append(None)
                self._constrain("breakpoint order", gap, lo, 0.0 if fixed else np.inf)
            else:
                self.order_rows.append(self._n_g)
                self._constrain("phase order", gap, 0.0, np.inf)
        self._constrain("breakpoint order", G[-1], -np.inf, Ts)
        lo_f = min_duration if min_duration is not None else -np.inf
        for k, T in enumerate(self.T):
            for j in range(3):
                a, b = (k, j), (k, j + 1)
                if (a, b) in spanned or gof[a] == gof[b]:
                    continue
                lo = own_min[(j, j + 1)]
                if not creep and (j, j + 1) in no_creep_pairs:
                    self._constrain("breakpoint order", T[j + 1] - T[j], 0.0, 0.0)
                elif lo > 0:  # a zero minimum is implied by the chain between them
                    self._constrain("breakpoint order", T[j + 1] - T[j], lo, np.inf)
            self._constrain("breakpoint order", T[0], -np.inf, max_T0)
            if min_duration is not None:
                self._constrain("breakpoint order", T[3], lo_f, np.inf)
        # equal displacement at Ts (eq 6.26): linear in the breakpoints; drives whose
        # breakpoints share all four boundaries move alike, one row per such class
        classes = {}
        for k in range(self.K):
            classes.setdefault(tuple(gof[(k, j)] for j in range(4)), k)
        reps = list(classes.values())
        rows = mirrored(self.T, Ts) if self.stop else self.T
        dist = [profiles.start_distance_m(*rows[k], Ts, self.vc, self.v) for k in reps]
        for i in range(1, len(reps)):
            self._constrain("equal displacement", dist[i] - dist[0], 0.0, 0.0)

    def _case(self, compiled: CompiledModel) -> CaseBlock:
        dyn = compiled.dyn
        sl = dyn.slices()
        held = [k for k in range(self.K) if dyn.velocity_controlled[k]]
        held_x = np.array([sl["x"].start + dyn.drive_nodes[k] for k in held], int)
        held_v = np.array([sl["v"].start + dyn.drive_nodes[k] for k in held], int)
        fixed = set(held_x) | set(held_v)
        if dyn.takeup_kind == "winch_displacement":
            fixed |= {sl["xc"].start, sl["vc"].start}
        free = np.array([i for i in range(dyn.n_states) if i not in fixed], int)
        scale = np.ones(dyn.n_states)
        rel_x, rel_v = np.zeros(dyn.n_states), np.zeros(dyn.n_states)
        for key in ("x", "xs"):
            rel_x[sl[key]] = 1.0
            scale[sl[key]] = RELATIVE_POSITION_SCALE_M
        for key in ("v", "vs"):
            rel_v[sl[key]] = 1.0
            scale[sl[key]] = RELATIVE_SPEED_SCALE_M_S
        scale[sl["F"]] = self.Tr
        scale[sl["xc"]] = max(1.0, 0.25 * (dyn.travel_max_m - dyn.travel_min_m))
        scale[sl["vc"]] = 0.5
        if self.stop:
            from seqopt.simulate import running_state

            y0 = running_state(compiled, self.v)
        else:
            y0 = dyn.initial_state()
        return CaseBlock(compiled=compiled, free=free, held_x=held_x, held_v=held_v,
                         held_drives=held, scale=scale[free], rel_x=rel_x[free],
                         rel_v=rel_v[free], y0=y0)

    def _offset(self, case: CaseBlock, t):
        """The free states' frame at times ``t`` (numbers or a symbolic row): the drives'
        mean motion under the reference schedule, a fixed function of time, so that when
        the solver moves a phase boundary the frame moves with its points."""
        ca = self.ca
        fx, fv = self._frame(t)
        if isinstance(t, np.ndarray):
            return np.outer(case.rel_x, fx) + np.outer(case.rel_v, fv)
        return (ca.mtimes(ca.sparsify(ca.DM(case.rel_x)), fx)
                + ca.mtimes(ca.sparsify(ca.DM(case.rel_v)), fv))

    def _full_states(self, case: CaseBlock, free_abs, xs, vs, n):
        """All states at n points: the free ones, the held drives' profile, the rest (a
        displacement-held winch) at rest; assembled by a row permutation."""
        ca = self.ca
        dyn = case.compiled.dyn
        y0 = case.y0
        blocks, order = [free_abs], list(case.free)
        if case.held_drives:
            blocks.append(ca.vertcat(*[xs[k] for k in case.held_drives],
                                     *[vs[k] for k in case.held_drives]))
            order += list(case.held_x) + list(case.held_v)
        rest = np.setdiff1d(np.arange(dyn.n_states), order)
        if rest.size:
            blocks.append(ca.repmat(ca.DM(y0[rest]), 1, n))
            order += list(rest)
        inverse = np.argsort(np.array(order))
        return ca.vertcat(*blocks)[list(inverse), :]

    def _share_decisions(self, cases, reference: Schedule) -> None:
        """The load-share settings the problem lets the optimiser choose (a start's
        ``[[decision.shares]]``, :mod:`seqopt.optimise.shares`): one decision each, within
        its bounds, from the reference schedule's recorded values or the model's."""
        from seqopt.optimise import shares as sh

        model = cases[0].mesh.model
        self.shares = [] if self.stop else sh.share_decisions(self.problem, model)
        self.S_sym = None
        for c in cases:
            sh.check_supported(self.shares, c.dyn, self.problem.source)
        if self.shares:
            self.S_sym = self._variable("shares", len(self.shares),
                                        sh.start_values(self.shares, model, reference),
                                        [d.lower for d in self.shares],
                                        [d.upper for d in self.shares])

    def _held_functions(self, case: CaseBlock):
        """The case's right-hand side and outputs with the drives' references given
        (``CompiledModel.ode_held``, ``out_held``) and the extra arguments they take: with
        chosen shares, the same built with the shares as an input, and the shares."""
        if not self.shares:
            return case.compiled.ode_held, case.compiled.out_held, []
        from seqopt.optimise.shares import share_functions

        ode, out = share_functions(case.compiled.dyn, self.shares)
        return ode, out, [self.S_sym]

    def _initial_free(self, case: CaseBlock):
        """The free states at t = 0: the case's initial state, or with chosen shares its
        rest under them (:func:`seqopt.optimise.shares.initial_state`)."""
        ca = self.ca
        if not self.shares:
            return ca.DM(case.y0[case.free])
        from seqopt.optimise.shares import initial_state

        return initial_state(case.compiled.dyn, self.shares, self.S_sym)[list(case.free)]

    def _dynamics(self, case: CaseBlock):
        ca, d = self.ca, self.degree
        dyn = case.compiled.dyn
        nf, n = len(case.free), self.n_pts
        y0 = case.y0
        z0 = y0[case.free] / case.scale
        Z0 = np.tile(z0[:, None], (1, n))
        case.Z = self._variable(f"states ({case.compiled.mesh.loading})", nf * n, Z0.ravel("F"),
                                -np.inf, np.inf)
        case.z_index = self._wname[-1][1]
        Z = ca.reshape(case.Z, nf, n)
        S = ca.DM(case.scale)
        t_col = self._symbolic_point_times(extra=False)
        xs, vs, accs = self._drive_motion(t_col, extra=False)
        offset = self._offset(case, t_col)
        free_abs = ca.repmat(S, 1, n) * Z + offset
        Y = self._full_states(case, free_abs, xs, vs, n)
        v_ref, a_ref = ca.vertcat(*vs), ca.vertcat(*accs)
        ode, out, chosen = self._held_functions(case)
        F = ode.map(n, "serial")(Y, v_ref, a_ref, *chosen)
        y0_free = self._initial_free(case)
        # collocation equations, all intervals at once: the interval start is the previous
        # interval's last point (the initial state for the first)
        A = ca.horzcat(y0_free / S, Z + offset / ca.repmat(S, 1, n))
        D = np.zeros((n + 1, n))
        for i in range(self.n_intervals):
            for j in range(d):
                for r in range(d + 1):
                    D[i * d + r, i * d + j] = self.C[r, j + 1]
        deriv = ca.mtimes(A, ca.sparsify(ca.DM(D)))
        h_row = self._interval_lengths_at_points()
        resid = deriv - (F[list(case.free), :] / ca.repmat(S, 1, n)) * ca.repmat(h_row, nf, 1)
        self._constrain("dynamics", resid, 0.0, 0.0)
        case.residual = ca.vec(resid)

        tension, traction, xc = out.map(n, "serial")(Y, v_ref, a_ref, *chosen)
        # the extra points: the interval polynomials evaluated inside, no new variables
        L = np.zeros((n + 1, self.n_ext))
        for e, (i, tau) in enumerate(self.extra_interval):
            for r in range(d + 1):
                L[i * d + r, e] = np.polyval(lagrange_basis(self.tau, r), tau)
        A_abs = ca.horzcat(y0_free, free_abs)
        free_e = ca.mtimes(A_abs, ca.sparsify(ca.DM(L)))
        t_ext = self._symbolic_point_times(extra=True)
        xe, ve, ae = self._drive_motion(t_ext, extra=True)
        Ye = self._full_states(case, free_e, xe, ve, self.n_ext)
        te, qe, xce = out.map(self.n_ext, "serial")(
            Ye, ca.vertcat(*ve), ca.vertcat(*ae), *chosen)
        speeds = dyn.slices()["v"]
        case.signals = Signals(tension_N=ca.horzcat(tension, te),
                               traction_N=ca.horzcat(traction, qe),
                               takeup_travel_m=ca.horzcat(xc, xce),
                               speed_m_s=ca.horzcat(Y[speeds, :], Ye[speeds, :]))
        case.collocation_signals = Signals(tension, traction, xc, Y[speeds, :])

    def _interval_lengths_at_points(self):
        """1 x n_pts: the length of the interval each collocation point is in."""
        ca = self.ca
        B = self._boundary_rows(extra=False)
        parts = []
        for p, n_p in enumerate(self.mesh.intervals):
            sel = [int(i) for i in np.nonzero(self.col_phase == p)[0]]
            lo, hi = (b if isinstance(b, float) else b[:, sel] for b in (B[p], B[p + 1]))
            length = (hi - lo) / n_p
            parts.append(ca.repmat(length, 1, len(sel)) if isinstance(length, float) else length)
        return ca.horzcat(*parts)

    def _limits(self):
        self.slacks = []
        self._limit_margins = {}   # (loading, limit index): margins at every point, unshifted
        terms = {t.name for t in objective_terms(self.problem)}
        for case in self.cases:
            loading = case.compiled.mesh.loading
            for i, pl in enumerate(path_limits(self.problem, case.compiled.mesh)):
                if not pl.imposed:
                    continue
                if pl.name == "max_tension" and "peak_tension" in terms:
                    continue  # the peak variable carries the rating: tension <= peak <= rating
                margin = pl.margin(case.signals)
                rows = margin / self.ca.repmat(self.ca.DM(pl.size), 1, margin.shape[1])
                self._limit_margins[(loading, i)] = rows
                if pl.window != "all":  # at standstill: the points after the stop's end
                    rows = rows[:, [int(i) for i in self._standstill_points()]]
                shift = self.limit_shifts.get((loading, i))
                if shift is not None:
                    shift = np.asarray(shift, float)
                    if pl.window != "all" and shift.shape[-1] == self.n_pts + self.n_ext:
                        shift = shift[..., [int(j) for j in self._standstill_points()]]
                    shift = np.broadcast_to(shift, rows.shape)
                    rows = rows - self.ca.DM(shift)
                if self.opt.elastic_weight > 0:
                    # elastic: the limit may give by a slack the objective pays for, so
                    # that a warm start that breaks it is a feasible start
                    name = self._slack_name(pl, case.compiled.mesh.loading)
                    slack = self._variable(name, 1, 0.0, 0.0, np.inf)
                    self.slacks.append((name, self.ca.vec(rows), slack))
                    at = self._at_every_point(self._interval_copies(name, slack, 0.0))
                    if pl.window != "all":
                        at = at[:, [int(i) for i in self._standstill_points()]]
                    rows = rows + self.ca.repmat(at, rows.shape[0], 1)
                self._constrain(f"{pl.name} limit", rows, 0.0, np.inf)

    def _slack_name(self, pl, loading: str) -> str:
        """A limit's slack, named by the limit, its loading case and where it holds (the
        first and last place of several), numbered where two limits share all three (a
        drive's rated traction and its contact's): each limit has a slack of its own."""
        where = pl.where[0] if len(pl.where) == 1 else f"{pl.where[0]} .. {pl.where[-1]}"
        name = f"{pl.name} slack ({loading}, {where})"
        taken = {n for n, _ in self._wname}
        k = 1
        while (name if k == 1 else f"{name} #{k}") in taken:
            k += 1
        return name if k == 1 else f"{name} #{k}"

    def _standstill_points(self) -> np.ndarray:
        """Indices (collocation points, then extra points) of the points after Ts: the
        last phase."""
        last = self.mesh.n_phases - 1
        return np.concatenate([np.nonzero(self.col_phase == last)[0],
                               self.n_pts + np.nonzero(self.ext_phase == last)[0]])

    def _objective(self):
        ca = self.ca
        from seqopt.optimise.objective import settle_tension_N

        running = {c.compiled.mesh.loading: settle_tension_N(self.problem, c.compiled.mesh)
                   for c in self.cases}
        f = 0
        self.peaks = {}
        settle = [np.nonzero(self.col_phase == self.mesh.n_phases - 1)[0] for _ in self.cases]
        for term in objective_terms(self.problem, running):
            if term.kind == "breakpoints":
                top = self._variable(term.name, 1, self.Ts, -np.inf, np.inf)
                for T in self.T:
                    self._constrain(f"{term.name} (objective)", top - term.signal(T), 0.0, np.inf)
                f = f + term.weight * top
                continue
            if term.kind == "peak":
                bound = (self.problem.max_tension_N / self.Tr if term.name == "peak_tension"
                         else np.inf)
                top = self._variable(term.name, 1, 1.0, -np.inf, bound)
                self.peaks[term.name] = top
                at = self._at_every_point(self._interval_copies(term.name, top, 1.0))
                for i, case in enumerate(self.cases):
                    signal = term.signal(case.signals, case.compiled.mesh.loading)
                    s = ca.repmat(at, signal.shape[0], 1) - signal
                    if self.peak_rows is not None and term.name == "peak_tension":
                        keep = np.nonzero(self.peak_rows[i].ravel(order="F"))[0]
                        s = ca.vec(s)[list(keep)]
                    self._constrain(f"{term.name} (objective)", s, 0.0, np.inf)
                f = f + term.weight * top
                continue
            total, count = 0, 0
            for case, cols in zip(self.cases, settle):
                sig = case.collocation_signals
                if term.window == "settle":
                    sig = Signals(sig.tension_N[:, list(cols)], sig.traction_N[:, list(cols)],
                                  sig.takeup_travel_m[:, list(cols)],
                                  sig.speed_m_s[:, list(cols)])
                s = term.signal(sig, case.compiled.mesh.loading)
                total = total + ca.sumsqr(s)
                count += s.numel()
            f = f + term.weight * total / max(count, 1)
        for _name, _rows, slack in self.slacks:
            f = f + self.opt.elastic_weight * slack
        self.f = f

    # ------------------------------------------------------------------ the NLP
    def nlp(self) -> dict:
        ca = self.ca
        return {"x": ca.vertcat(*self._w), "p": self.P_sym, "f": self.f,
                "g": ca.vertcat(*self._g)}

    def parameters(self) -> np.ndarray:
        """The NLP's parameters: the tie offsets, zero."""
        return np.zeros(self.P_sym.shape[0])

    def bounds(self) -> dict:
        return {"lbx": np.concatenate(self._lbw), "ubx": np.concatenate(self._ubw),
                "lbg": np.concatenate(self._lbg), "ubg": np.concatenate(self._ubg)}

    def initial_guess(self, schedule: Schedule, runs) -> np.ndarray:
        """The NLP's variables from a schedule and its forward runs (one per case), which
        are interpolated at the points' times under that schedule."""
        check_running_order(schedule, self.drive_names)
        w0 = np.concatenate(self._w0).copy()
        T = breakpoint_rows(schedule)
        w0[self._slice("breakpoints")] = [np.mean([T[kj] for kj in g]) for g in self.mesh.groups]
        T = self.breakpoints_of(w0)
        t_col = self.point_times(T)
        peak_values = {}
        for case, run in zip(self.cases, runs):
            X = run.states
            Y = np.vstack([np.interp(t_col, run.t_s, X[i]) for i in case.free])
            w0[case.z_index] = ((Y - self._offset(case, t_col)) / case.scale[:, None]).ravel("F")
            peak_values.setdefault("peak_tension", []).append(run.element_tension_N.max())
            peak_values.setdefault("peak_traction", []).append(run.drive_traction_N.max())
        for name in self.peaks:
            w0[self._slice(name)] = max(peak_values[name]) / self.Tr
        for name, sl in self._wname:
            if name == "start_time":
                w0[sl] = float(T[:, 3 if self.pb.decision.min_duration_s else 0].max() / self.Ts)
            if name == "stop_time":
                w0[sl] = float(T[:, 3].max() / self.Ts)
        return self._fill_copies(w0)

    def project(self, w0: np.ndarray, iterations: int = 5, tol: float = 1e-8) -> np.ndarray:
        """``w0`` with each case's states moved onto the collocation equations at its
        breakpoints (Newton's method on the square system of the equations alone, with a
        sparse direct solve): forward runs interpolated onto the points leave residuals
        where they resolve waves the polynomials cannot, and an NLP started from them
        would first spend its iterations undoing those."""
        import scipy.sparse.linalg as spla

        ca = self.ca
        w = np.asarray(w0, float).copy()
        for case in self.cases:
            others = [s for s in self._w if s is not case.Z]
            fun = ca.Function("residual", [case.Z, *others, self.P_sym],
                              [case.residual, ca.jacobian(case.residual, case.Z)]).expand()
            rest = [w[sl] for name, sl in self._wname if name != self._name_of(case)]
            rest.append(self.parameters())
            for _ in range(iterations):
                r, J = fun(w[case.z_index], *rest)
                r = np.asarray(r).ravel()
                if np.max(np.abs(r), initial=0.0) < tol:
                    break
                w[case.z_index] -= spla.spsolve(J.sparse().tocsc(), r)
        return w

    def with_slacks(self, w0: np.ndarray, margin: float = 1e-2) -> np.ndarray:
        """``w0`` with each limit's elastic slack just above the limit's worst violation
        there (scaled units), so that the start is strictly feasible."""
        if not self.slacks:
            return w0
        ca = self.ca
        w = np.asarray(w0, float).copy()
        fun = ca.Function("limit_rows", [ca.vertcat(*self._w), self.P_sym],
                          [rows for _name, rows, _slack in self.slacks])
        out = fun(w, self.parameters())
        for (name, _rows, _slack), rows in zip(self.slacks, out if isinstance(out, (list, tuple))
                                               else [out]):
            w[self._slice(name)] = max(0.0, -float(np.min(np.asarray(rows)))) + margin
        return self._fill_copies(w)

    def slack_values(self, w) -> dict[str, float]:
        """The elastic slacks at ``w``: how far each limit gives (scaled units)."""
        w = np.asarray(w, float).ravel()
        return {name: float(w[self._slice(name)][0]) for name, _rows, _slack in self.slacks}

    def _name_of(self, case: CaseBlock) -> str:
        return f"states ({case.compiled.mesh.loading})"

    def _slice(self, name: str) -> slice:
        for n, sl in self._wname:
            if n == name:
                return sl
        raise KeyError(name)

    def breakpoints_of(self, w) -> np.ndarray:
        """Drives x [T0, T1, T2, Tf] at the NLP variables ``w``, s."""
        g = np.asarray(w, float).ravel()[self._slice("breakpoints")]
        return np.array([[g[self.group_of[(k, j)]] for j in range(4)] for k in range(self.K)])

    def schedule_of(self, w, strategy: str = "optimised") -> Schedule:
        # IPOPT holds bounds to within its tolerance: -1e-9 s is a start at 0
        T = np.clip(self.breakpoints_of(w), 0.0, self.Ts)
        if self.stop:
            T = mirrored(T, self.Ts)
        sched = schedule_of_breakpoints(self.problem.model.meta.name, self.drive_names,
                                        T, self.Ts, self.vc, self.v,
                                        self.shape, strategy)
        if self.shares:
            from seqopt.optimise.shares import recorded

            sched = sched.model_copy(update={"shares": recorded(self.shares,
                                                                w[self._slice("shares")])})
        return sched.model_copy(update={"kind": "stop"}) if self.stop else sched

    def objective_scale(self) -> float:
        """IPOPT's objective scaling factor.

        A peak term is an epigraph: one row per element and point below a variable whose
        objective gradient is its weight, while the barrier pushes it up with about
        mu x rows / slack. At IPOPT's initial mu, with slacks of half the reference
        tension, the push wins by about rows / 5, and the peak would run to its bound
        before it came down; the objective is scaled by that ratio."""
        rows = sum(b - a for group, spans in self.groups.items()
                   if group.endswith("(objective)") for a, b in spans)
        return max(1.0, rows / 5.0)

    def _evaluator(self):
        """One function of the NLP's variables: the objective, then per case the tensions
        and tractions at the collocation points and the tensions at every point."""
        if self._eval is None:
            ca = self.ca
            outs = [self.f]
            for case in self.cases:
                outs += [case.collocation_signals.tension_N, case.collocation_signals.traction_N,
                         case.signals.tension_N]
            fun = ca.Function("evaluate", [ca.vertcat(*self._w), self.P_sym], outs)
            self._eval = lambda w: fun(w, self.parameters())
        return self._eval

    def limit_margins_at_points(self, w) -> dict[tuple[str, int], np.ndarray]:
        """Per (loading case, index in :func:`seqopt.limits.path_limits`) of each limit the
        NLP imposes, its margin at ``w`` before any shift, in units of each row's size:
        rows x points (the collocation points, then the extra points)."""
        if not self._limit_margins:
            return {}
        if self._margins_fun is None:
            ca = self.ca
            self._margins_fun = ca.Function("limit_margins",
                                            [ca.vertcat(*self._w), self.P_sym],
                                            list(self._limit_margins.values()))
        out = self._margins_fun(w, self.parameters())
        out = out if isinstance(out, (list, tuple)) else [out]
        return {k: np.asarray(v, float) for k, v in zip(self._limit_margins, out)}

    def tensions_at_points(self, w) -> list[np.ndarray]:
        """Per case, the element tensions at the collocation and extra points at ``w``, N."""
        out = self._evaluator()(w)
        return [np.asarray(out[3 + 3 * i]) for i in range(len(self.cases))]

    def objective_value(self, w) -> float:
        """The problem's objective at the NLP variables ``w``: the NLP's less what its
        elastic slacks cost (nothing at an optimum that meets every limit)."""
        slacks = sum(max(v, 0.0) for v in self.slack_values(w).values())
        return float(self._evaluator()(w)[0]) - self.opt.elastic_weight * slacks

    def collocated(self, w) -> list[dict]:
        """Per case, the tensions and tractions at the collocation points at ``w``, N."""
        out = self._evaluator()(w)
        return [{"tension_N": np.asarray(out[1 + 3 * i]), "traction_N": np.asarray(out[2 + 3 * i])}
                for i in range(len(self.cases))]

    def collocation_peak_N(self, w) -> float:
        """The highest element tension over the collocation points of every case, N."""
        return max(float(c["tension_N"].max()) for c in self.collocated(w))

    def size(self) -> dict:
        return {"variables": int(self._n_w), "constraints": int(self._n_g),
                "phases": self.mesh.n_phases, "intervals": self.n_intervals,
                "degree": self.degree, "limit_points": self.opt.limit_points}
