"""Direct collocation of the FEM belt model, with the drives' start profiles as decisions.

The horizon [0, Ts + settle] is cut into intervals of length h; on each, the free states
are Lagrange polynomials through Radau points (degree d), and the model's right-hand side
(the same CasADi function the simulator integrates, ``BeltDynamics.functions``) must hold at
every collocation point. The drives' nodes are not free: their displacement and speed
are the analytic start profile of the breakpoints (``physics.profiles.start_position_m``,
``start_speed_m_s``), so equal displacement is exact and no profile kink has to be
resolved by a polynomial. In the free-form parametrisation they are free states driven by
a piecewise-constant acceleration per interval instead.

Everything is scaled: states by their natural sizes, constraints likewise. In breakpoint
mode the belt's and the pouch masses' displacements and speeds are collocated relative to
the drives' mean profile under a reference schedule (the warm start), in metres and m/s:
the forces depend on how far a node is from its neighbours and drives, millimetres that
would be the fifth digit of an absolute displacement. The free-form mode, and the fallback
formulation of :mod:`seqopt.optimise.solve`, scale absolute states (displacement by the
start distance, speed by the running speed); forces are scaled by the take-up's span
tension throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from seqopt.model.dynamics import NEVER_S
from seqopt.physics import profiles
from seqopt.limits import min_tension_on_mesh_N
from seqopt.physics import traction as tr
from seqopt.simulate import CompiledModel

# scales of the states collocated relative to the drives' mean profile (breakpoint mode)
RELATIVE_POSITION_SCALE_M = 1.0    # about the take-up's travel and the belt's stretch
RELATIVE_SPEED_SCALE_M_S = 1.0     # about the creep speed and the waves' speed swings
# objective per unit of back-off given up (traction / reference tension, per collocation
# point): a traction margin of 1 N at one point is worth about 10 N of peak tension
BACKOFF_PENALTY = 10.0


@dataclass
class CaseGrid:
    """Per-loading-case pieces of the NLP."""

    loading: str
    compiled: CompiledModel
    free: np.ndarray            # indices of free states
    drive_x: np.ndarray         # indices of drive node displacements
    drive_v: np.ndarray         # indices of drive node speeds
    scale: np.ndarray           # state scales
    running_traction_N: np.ndarray
    running_tension_N: np.ndarray
    # breakpoint mode: 1 where a free state is collocated relative to the drives' mean
    # profile (positions: x, xs; speeds: v, vs), 0 where absolute
    relative_x: np.ndarray = None
    relative_v: np.ndarray = None
    Z: object = None            # MX, scaled free states at collocation points (n_free x N d)
    A: object = None            # MX, drive accelerations per interval (free-form mode)
    outputs: dict = field(default_factory=dict)
    # per drive: parameters (1 x N d), scaled: the reversal floor raised and the traction
    # limit lowered at each collocation point by the back-off rounds; and variables, how
    # much of each back-off the optimum gives up (0 to all of it, at a price)
    reversal_backoff: list = field(default_factory=list)
    traction_backoff: list = field(default_factory=list)
    reversal_given_up: list = field(default_factory=list)
    traction_given_up: list = field(default_factory=list)
    traction_cap_N: list = field(default_factory=list)  # per drive; None: the forward run's


def radau_matrices(degree: int):
    """Collocation points tau (with 0) and the derivative matrix C of the Lagrange basis:
    the derivative at point j of the interpolant is sum_r C[r, j] x_r / h."""
    import casadi as ca

    tau = np.append(0.0, ca.collocation_points(degree, "radau"))
    C = np.zeros((degree + 1, degree + 1))
    for r in range(degree + 1):
        coeff = np.array([1.0])
        for s in range(degree + 1):
            if s != r:
                coeff = np.convolve(coeff, [1.0, -tau[s]]) / (tau[r] - tau[s])
        dpoly = np.polyder(coeff)
        for j in range(degree + 1):
            C[r, j] = np.polyval(dpoly, tau[j])
    return tau, C


def traction_bounds(lp, mesh) -> list[tuple[str, float | None, float | None]]:
    """Each drive's traction bound in the problem, in running order: (kind, cap N, ratio).

    Point contact: the cap is the least of the utilised sliding limit mu_eff F (eq 3.22)
    and the traction at the slip-fraction bound (eq 3.24), times the wheels, and the
    drive's rating; no ratio. Pulley: the cap is the rating (or None), and the ratio is
    the utilisation times (e^(mu theta) - 1), Euler-Eytelwein (eq 3.1), which bounds the
    traction by the slack-side tension."""
    from seqopt.model import contact

    lim = lp.problem.limits
    out = []
    for name in mesh.drive_names:
        drv = mesh.drive(name)
        rated = drv.rated_traction_at_belt_N
        if drv.kind == "point_contact":
            cc = contact.wheel_contact(drv)
            cap = min(lim.traction_utilisation * cc.mu_eff * cc.normal_force_N,
                      tr.traction_from_slip_fraction_N(lim.max_slip_fraction, cc.normal_force_N,
                                                       cc.mu_eff)) * drv.point_contact.wheels
            if rated is not None:
                cap = min(cap, rated)
            out.append(("point_contact", cap, None))
        else:
            p = drv.pulley
            ratio = tr.euler_eytelwein_ratio(p.friction_coefficient,
                                             math.radians(p.wrap_angle_deg)) - 1.0
            out.append(("pulley", rated, lim.traction_utilisation * ratio))
    return out


class StartNLP:
    """The optimal-control problem of one start schedule over several loading cases.

    ``mode``: ``breakpoints`` (T0, T1, T2, Tf per drive, Ts fixed) or ``free`` (drive
    acceleration per interval, with jerk bounds).
    """

    def __init__(self, problem, cases: list[CompiledModel], *, mode: str = "breakpoints",
                 interval_s: float = 0.25, degree: int = 3, settle_s: float | None = None,
                 shape: str | None = None, duration_free: bool = False,
                 fixed_schedule=None, trust_schedule=None, trust_s: float = 0.5,
                 map_threads: int = 1, relative_states: bool = True,
                 reference_schedule=None):
        """``fixed_schedule``: build only the collocated dynamics of that schedule (its
        breakpoints as parameters, no limits, no objective): solving it projects a
        trajectory onto the collocation scheme, the warm start of a finer stage."""
        import casadi as ca

        self.ca = ca
        # > 1: evaluate the model over the collocation points in that many threads (only
        # meaningful without expand, which inlines the map into one SX graph)
        self.map_threads = map_threads
        # breakpoint mode: belt and pouch states relative to the drives' mean profile
        # under a fixed schedule (numbers: relative to the decision variables instead,
        # every state would depend on every breakpoint, and the KKT system fills in)
        self.relative_states = relative_states
        ref = reference_schedule or fixed_schedule or trust_schedule or problem.reference_schedule()
        self.reference_breakpoints = [[d.T0_s, d.T1_s, d.T2_s, d.Tf_s] for d in ref.drives]
        self.lp = problem
        self.pb = problem.problem
        self.mode = mode
        self.degree = degree
        self.shape = shape or self.pb.start.shape
        self.Ts = self.pb.start.duration_s
        self.duration_free = duration_free
        self.vc = self.pb.start.creep_speed_m_s
        self.v = problem.speed_m_s
        settle = self.pb.decision.settle_s if settle_s is None else settle_s
        self.t_end = self.Ts + settle
        self.N = int(math.ceil(self.t_end / interval_s - 1e-9))
        self.h = self.t_end / self.N
        self.tau, self.C = radau_matrices(degree)
        # collocation times (without the interval starts), row vector of N d
        self.t_col = np.array([(i + self.tau[j]) * self.h for i in range(self.N)
                               for j in range(1, degree + 1)])
        self.t_ref = problem.model.takeup.span_tension_at_rest_N
        self.drive_names = cases[0].mesh.drive_names
        self.K = len(self.drive_names)
        self.opti = ca.Opti()
        self.groups: dict[str, list[tuple[int, int]]] = {}
        self.given_up_cost = ca.MX(0)  # the price of back-offs given up (_elastic_backoff)
        self.cases = [self._case(c) for c in cases]
        self.fixed = fixed_schedule is not None
        if self.fixed:
            self.T = []
            for d in fixed_schedule.drives:
                T = self.opti.parameter(4)
                self.opti.set_value(T, [d.T0_s, d.T1_s, d.T2_s, d.Tf_s])
                self.T.append(T)
        else:
            self._decisions()
            if trust_schedule is not None:
                # a refinement: the breakpoints stay near the coarser stage's optimum
                for T, d in zip(self.T, trust_schedule.drives):
                    ref = np.array([d.T0_s, d.T1_s, d.T2_s, d.Tf_s])
                    self._constrain("trust region", self.opti.bounded(ref - trust_s, T,
                                                                      ref + trust_s))
        for c in self.cases:
            self._dynamics(c)
        if self.fixed:
            self.peak = None
            self.opti.minimize(0)
            return
        self._limits()
        self._objective()

    # ------------------------------------------------------------------ set-up
    def _constrain(self, group: str, expr):
        """Add a constraint and remember which rows of g belong to which group, so that a
        failed solve can name the group it violates most."""
        before = self.opti.ng
        self.opti.subject_to(expr)
        self.groups.setdefault(group, []).append((before, self.opti.ng))

    def violations(self, g, lbg, ubg) -> dict[str, float]:
        """Largest violation of each constraint group at a point (scaled units)."""
        g, lbg, ubg = (np.asarray(a, float).ravel() for a in (g, lbg, ubg))
        viol = np.maximum(np.maximum(lbg - g, g - ubg), 0.0)
        return {name: float(max(viol[a:b].max(initial=0.0) for a, b in spans))
                for name, spans in self.groups.items()}

    def _case(self, compiled: CompiledModel) -> CaseGrid:
        from seqopt.statics import steady_tensions

        dyn = compiled.dyn
        sl = dyn.slices()
        n = dyn.n_states
        drive_x = np.array([sl["x"].start + i for i in dyn.drive_nodes])
        drive_v = np.array([sl["v"].start + i for i in dyn.drive_nodes])
        fixed = set(drive_x) | set(drive_v) if self.mode == "breakpoints" else set()
        if dyn.takeup_kind == "winch_displacement":
            fixed |= {sl["xc"].start, sl["vc"].start}
        free = np.array([i for i in range(n) if i not in fixed])
        scale = np.ones(n)
        dist = max(self.v * self.Ts / 2.0, 1.0)
        relative = self.mode == "breakpoints" and self.relative_states
        rel_x, rel_v = np.zeros(n), np.zeros(n)
        if relative:
            # Belt nodes and pouch masses move with the drives; what sets the forces is
            # how far they are from them (the pouch shear: 1.25e7 N/m, 5 kN in 0.4 mm).
            # Collocated as absolute positions scaled by the start distance, those mm were
            # the 5th digit of a variable, and the worst rows were these masses' speeds.
            for key in ("x", "xs"):
                rel_x[sl[key]] = 1.0
                scale[sl[key]] = RELATIVE_POSITION_SCALE_M
            for key in ("v", "vs"):
                rel_v[sl[key]] = 1.0
                scale[sl[key]] = RELATIVE_SPEED_SCALE_M_S
        else:
            scale[sl["x"]] = dist
            scale[sl["xs"]] = dist
            scale[sl["v"]] = self.v
            scale[sl["vs"]] = self.v
        scale[sl["F"]] = self.t_ref
        scale[sl["xc"]] = max(1.0, 0.25 * (dyn.travel_max_m - dyn.travel_min_m))
        scale[sl["vc"]] = 0.5
        st = steady_tensions(compiled.mesh)
        return CaseGrid(loading=compiled.mesh.loading, compiled=compiled, free=free,
                        drive_x=drive_x, drive_v=drive_v, scale=scale,
                        relative_x=rel_x[free], relative_v=rel_v[free],
                        running_traction_N=np.array([d.traction_N for d in st.drives]),
                        running_tension_N=st.element_tension_N)

    def _decisions(self):
        """Breakpoints per drive (or per-interval accelerations) and their bounds."""
        opti, pb = self.opti, self.pb
        d = pb.decision
        Ts = self.Ts
        self.T = []
        creep = self.vc > 0
        max_T0 = d.max_T0_s if d.max_T0_s is not None else 0.5 * Ts
        if self.mode == "breakpoints":
            for k in range(self.K):
                T = opti.variable(4)
                T0, T1, T2, Tf = T[0], T[1], T[2], T[3]
                self._constrain("breakpoint order", opti.bounded(0.0, T0, max_T0))
                if creep:
                    self._constrain("breakpoint order", T1 - T0 >= d.min_ramp_s)
                    self._constrain("breakpoint order", T2 - T1 >= 0.0)
                else:  # no creep speed: the ramp and creep phases do not exist
                    self._constrain("breakpoint order", T1 == T0)
                    self._constrain("breakpoint order", T2 == T1)
                self._constrain("breakpoint order", Tf - T2 >= d.min_s_curve_s)
                lo = d.min_duration_s if self.duration_free else Ts
                self._constrain("breakpoint order", Tf <= Ts)
                if self.duration_free:
                    self._constrain("breakpoint order", Tf >= lo)
                self.T.append(T)
            # equal displacement at Ts (eq 6.26): linear in the breakpoints
            dist = [self._distance(T) for T in self.T]
            for k in range(1, self.K):
                self._constrain("equal displacement", dist[k] == dist[0])
        else:
            # one free-form profile for every loading case, as one schedule would be
            self.T = None
            self.A = opti.variable(self.K, self.N)  # drive acceleration per interval

    def _distance(self, T):
        return profiles.start_distance_m(T[0], T[1], T[2], T[3], self.Ts, self.vc, self.v,
                                         self.shape)

    def parameter_row(self, k: int):
        """The model's per-drive parameter block (symbolic in breakpoint mode)."""
        ca = self.ca
        if self.mode == "breakpoints":
            T = self.T[k]
            return ca.vertcat(T[0], T[1], T[2], T[3], self.Ts, self.vc, self.v, NEVER_S)
        # free-form: the breakpoint profile never starts; the acceleration table drives
        return ca.DM([NEVER_S] * 4 + [self.Ts, 0.0, self.v, NEVER_S])

    def _dynamics(self, case: CaseGrid):
        ca, opti = self.ca, self.opti
        dyn = case.compiled.dyn
        n = dyn.n_states
        Nd = self.N * self.degree
        nf = len(case.free)
        case.Z = opti.variable(nf, Nd)
        p = ca.vertcat(*[self.parameter_row(k) for k in range(self.K)], NEVER_S)
        if self.mode == "free":
            if dyn.table_intervals != self.N or abs(dyn.table_interval_s - self.h) > 1e-9:
                raise ValueError(f"free-form collocation needs the model compiled with "
                                 f"table=({self.N}, {self.h}); it has "
                                 f"({dyn.table_intervals}, {dyn.table_interval_s})")
            case.A = self.A
            p = ca.vertcat(p, ca.vec(self.A.T))  # the table's layout: drive-major
        y0 = dyn.initial_state()
        # full states at the collocation points: the free ones (scaled), the drives'
        # analytic profile, anything else fixed at rest; assembled by a row permutation so
        # that no dense projection enters the graph
        t_row = ca.DM(self.t_col).T
        free_abs = ca.repmat(ca.DM(case.scale[case.free]), 1, Nd) * case.Z
        rate = 0  # d/dt of the offset of the relative states
        if self.mode == "breakpoints":
            rows = []
            for k in range(self.K):
                T = self.T[k]
                rows.append(profiles.start_position_m(t_row, T[0], T[1], T[2], T[3], self.vc,
                                                      self.v, self.shape))
            for k in range(self.K):
                T = self.T[k]
                rows.append(profiles.start_speed_m_s(t_row, T[0], T[1], T[2], T[3], self.vc,
                                                     self.v, self.shape))
            x_ref, v_ref = self._reference_motion(self.t_col)
            mx = ca.sparsify(ca.DM(case.relative_x))
            mv = ca.sparsify(ca.DM(case.relative_v))
            free_abs = (free_abs + ca.mtimes(mx, ca.DM(x_ref).T)
                        + ca.mtimes(mv, ca.DM(v_ref).T))
            rate = (ca.mtimes(mx, ca.DM(self._collocated_rate(x_ref)).T)
                    + ca.mtimes(mv, ca.DM(self._collocated_rate(v_ref)).T))
        blocks = [free_abs]
        order = list(case.free)
        if self.mode == "breakpoints":
            blocks.append(ca.vertcat(*rows))
            order += list(case.drive_x) + list(case.drive_v)
        rest_rows = np.setdiff1d(np.arange(n), order)
        if rest_rows.size:  # e.g. a winch at fixed displacement: stays at rest
            blocks.append(ca.repmat(ca.DM(y0[rest_rows]), 1, Nd))
            order += list(rest_rows)
        inverse = np.argsort(np.array(order))
        Y = ca.vertcat(*blocks)[list(inverse), :]
        ode_map = self._map(case.compiled.ode, Nd)
        P = ca.repmat(p, 1, Nd)
        F = ode_map(t_row, Y, P)
        # collocation equations, scaled by the state scales (the offsets start at rest: 0)
        Sf = ca.DM(case.scale[case.free])
        z0 = ca.DM(y0[case.free] / case.scale[case.free])
        d = self.degree
        Ff = F[list(case.free), :] - rate
        for i in range(self.N):
            start = z0 if i == 0 else case.Z[:, i * d - 1]
            pts = case.Z[:, i * d:(i + 1) * d]
            Xi = ca.horzcat(start, pts)
            deriv = ca.mtimes(Xi, ca.DM(self.C[:, 1:]))
            fi = Ff[:, i * d:(i + 1) * d]
            self._constrain("dynamics", ca.vec(deriv - self.h * fi / ca.repmat(Sf, 1, d)) == 0)
        out_map = self._map(case.compiled.out, Nd)
        tension, traction, vref, xc = out_map(t_row, Y, P)
        case.outputs = {"tension": tension, "traction": traction, "xc": xc, "Y": Y}
        # warm-start-friendly initial values: rest
        opti.set_initial(case.Z, np.tile(z0.full(), (1, Nd)))

    def _reference_motion(self, t):
        """Mean position (m) and speed (m/s) of the drives' profiles under the reference
        schedule at times ``t`` (arrays): the moving frame of the relative states."""
        args = (self.vc, self.v, self.shape)
        breakpoints = self.reference_breakpoints
        x = sum(profiles.start_position_m(t, T[0], T[1], T[2], T[3], *args)
                for T in breakpoints) / self.K
        v = sum(profiles.start_speed_m_s(t, T[0], T[1], T[2], T[3], *args)
                for T in breakpoints) / self.K
        return x, v

    def _collocated_rate(self, values: np.ndarray) -> np.ndarray:
        """d/dt, at the collocation points, of the collocation polynomials through a
        frame's values (0 at rest at t = 0). Subtracting this rather than the frame's
        exact derivative keeps the relative formulation the same discrete equations as
        the absolute one, only better scaled; the exact derivative carries the profile's
        kinks into the relative states (measured: 2.8 times the tension error)."""
        d = self.degree
        out = np.empty_like(values)
        for i in range(self.N):
            start = 0.0 if i == 0 else values[i * d - 1]
            pts = np.concatenate([[start], values[i * d:(i + 1) * d]])
            out[i * d:(i + 1) * d] = pts @ self.C[:, 1:] / self.h
        return out

    def _map(self, f, n):
        if self.map_threads > 1:
            return f.map(n, "thread", self.map_threads)
        return f.map(n, "serial")

    def _limits(self):
        """Path constraints at every collocation point (scaled by the reference tension)."""
        ca, opti, lp = self.ca, self.opti, self.lp
        lim = self.pb.limits
        Tr = self.t_ref
        tmax = lp.max_tension_N
        lo, hi = lp.travel_bounds_m
        for case in self.cases:
            mesh = case.compiled.mesh
            ten = case.outputs["tension"] / Tr
            tmin_e = min_tension_on_mesh_N(lp, mesh)
            self._constrain("min tension", ca.vec(ten - ca.repmat(ca.DM(tmin_e / Tr), 1, ten.shape[1])) >= 0)
            if not self.pb.objective.peak_tension > 0:
                # otherwise the peak variable carries the rating (ten <= peak <= rating):
                # a second row per point would only enlarge the KKT system
                self._constrain("max tension", ca.vec(ten) <= tmax / Tr)
            xc = case.outputs["xc"]
            self._constrain("take-up travel", opti.bounded(lo, ca.vec(xc), hi))
            Q = case.outputs["traction"] / Tr
            n = mesh.n_elements
            for k, (node, (kind, cap, ratio)) in enumerate(zip(mesh.drive_nodes,
                                                                traction_bounds(lp, mesh))):
                q = Q[k, :]
                lowered = self._elastic_backoff(case.traction_backoff,
                                                case.traction_given_up, q.shape[1])
                q_up = q + lowered  # the driving limit, less its back-off
                case.traction_cap_N.append(cap)  # None: Euler-Eytelwein alone, as run
                if cap is not None:
                    self._constrain("traction limit", ca.vec(q) >= -cap / Tr)
                    self._constrain("traction limit", ca.vec(q_up) <= cap / Tr)
                if kind == "pulley":
                    t_out = case.outputs["tension"][node, :] / Tr
                    t_in = case.outputs["tension"][(node - 1) % n, :] / Tr
                    self._constrain("traction limit", ca.vec(q_up - ratio * t_out) <= 0)
                    self._constrain("traction limit", ca.vec(-q - ratio * t_in) <= 0)
                if lim.min_traction_fraction is not None:
                    # half the allowed reversal: the margin covers the forward run's own
                    # running traction; the back-off covers waves between the points
                    floor = 0.5 * lim.min_traction_fraction * abs(case.running_traction_N[k])
                    backoff = self._elastic_backoff(case.reversal_backoff,
                                                    case.reversal_given_up, q.shape[1])
                    self._constrain("traction reversal", ca.vec(q - backoff) >= floor / Tr)
        if self.mode == "free":
            self._free_form_bounds()

    def _elastic_backoff(self, params: list, given_up: list, n: int):
        """The back-off of one drive's traction row (scaled, 1 x ``n``): a parameter ``b``,
        set by :meth:`back_off`, less a variable ``s`` in [0, b] that the objective prices
        at :data:`BACKOFF_PENALTY` per unit.

        The limit itself stays a hard row; only the margin for what the grid misses is
        elastic. So a back-off round starts feasible (``s`` = what was added) instead of
        violated, and a margin the optimum cannot afford can be given up. With hard
        margins, rounds at 200 elements crept for 100+ iterations and one did not
        converge (session 3). Elastic, the 1 km problem's 40-element stage gave up 3.5 kN
        of a 5.7 kN margin and converged in 152 iterations; a 200-element round still
        ran 200 iterations without converging once, which checking the coarse stage on
        the fine mesh avoided (``checked_on`` in ``solve``)."""
        opti = self.opti
        b = opti.parameter(1, n)
        opti.set_value(b, 0.0)
        s = opti.variable(1, n)
        # one two-sided row, so that while b = 0 IPOPT sees an equality (s fixed) rather
        # than two inequalities with no room between them (measured: 370 iterations to a
        # point whose peak was 31 % off)
        self._constrain("back-off (given up)", opti.bounded(0, self.ca.vec(s), self.ca.vec(b)))
        params.append(b)
        given_up.append(s)
        return b - s

    def _free_form_bounds(self):
        """Acceleration in the free-form mode: the drives start from rest, reach running
        speed by Ts and hold it, never run backwards; optional acceleration and jerk
        limits."""
        ca, opti = self.ca, self.opti
        lim = self.pb.limits
        i_end = int(round(self.Ts / self.h))
        A = self.A
        # drive speed at the end of each interval
        speeds = ca.mtimes(A, ca.DM(np.triu(np.ones((self.N, self.N))))) * self.h
        self._constrain("free-form speed", ca.vec(speeds) >= 0)
        self._constrain("free-form speed", ca.vec(speeds) <= self.v * 1.0001)
        self._constrain("free-form speed", speeds[:, i_end - 1] == self.v)
        self._constrain("free-form speed", ca.vec(A[:, i_end:]) == 0)
        if lim.max_acceleration_m_s2 is not None:
            self._constrain("acceleration limit", opti.bounded(-lim.max_acceleration_m_s2,
                                                               ca.vec(A),
                                                               lim.max_acceleration_m_s2))
        if lim.max_jerk_m_s3 is not None:
            dA = (A[:, 1:] - A[:, :-1]) / self.h
            self._constrain("jerk limit", opti.bounded(-lim.max_jerk_m_s3, ca.vec(dA),
                                                       lim.max_jerk_m_s3))
        # equal displacement by Ts: the distance of piecewise-linear speeds is exact as
        # the trapezoidal sum of the interval-end speeds
        ends = ca.horzcat(ca.DM.zeros(self.K, 1), speeds[:, :i_end])
        X = ca.sum2(ends[:, 1:] + ends[:, :-1]) * 0.5 * self.h
        for k in range(1, self.K):
            self._constrain("equal displacement", X[k] == X[0])

    def _objective(self):
        ca, opti = self.ca, self.opti
        w = self.pb.objective
        terms = 0
        Tr = self.t_ref
        self.peak = None
        if w.peak_tension > 0:
            self.peak = opti.variable()
            for case in self.cases:
                self._constrain("peak tension (objective)", ca.vec(case.outputs["tension"]) / Tr <= self.peak)
            terms = terms + w.peak_tension * self.peak
            # the rating bounds the peak anyway; bounded, it cannot run off while IPOPT
            # restores feasibility
            self._constrain("max tension", opti.bounded(0.0, self.peak,
                                                        self.lp.max_tension_N / Tr))
            opti.set_initial(self.peak, 1.5)
        if w.peak_traction > 0:
            self.peak_q = opti.variable()
            self._constrain("traction limit", opti.bounded(0.0, self.peak_q, 10.0))
            for case in self.cases:
                self._constrain("peak traction (objective)", ca.vec(case.outputs["traction"]) / Tr <= self.peak_q)
            terms = terms + w.peak_traction * self.peak_q
        settle_cols = np.nonzero(self.t_col > self.Ts)[0]
        if w.oscillation > 0 and settle_cols.size:
            for case in self.cases:
                ten = case.outputs["tension"][:, list(settle_cols)]
                dev = (ten - ca.repmat(ca.DM(case.running_tension_N), 1, len(settle_cols))) / Tr
                terms = terms + w.oscillation * ca.sumsqr(dev) / dev.numel()
        if w.reversal > 0:
            for case in self.cases:
                q = case.outputs["traction"] / Tr
                terms = terms + w.reversal * ca.sumsqr(ca.fmin(q, 0)) / q.numel()
        given_up = [s for case in self.cases
                    for s in case.reversal_given_up + case.traction_given_up]
        if given_up:
            # priced, not part of what is optimised: objective_value() leaves it out
            self.given_up_cost = BACKOFF_PENALTY * sum(self.ca.sum2(s) for s in given_up)
            terms = terms + self.given_up_cost
        if w.start_time > 0 and self.mode == "breakpoints":
            if self.duration_free:
                last = opti.variable()
                for T in self.T:
                    self._constrain("start time (objective)", T[3] <= last)
                terms = terms + w.start_time * last / self.Ts
            else:
                last = opti.variable()
                for T in self.T:
                    self._constrain("start time (objective)", T[0] <= last)
                terms = terms + w.start_time * last / self.Ts
        opti.minimize(terms)

    def back_off(self, sol, results, gain: float = 1.5) -> dict[str, float]:
        """Tighten the traction limits where the forward runs (one per case) break them
        between collocation points, interval by interval: raise the reversal floor by
        ``gain`` times what the forward run dips below the collocation points, and lower
        the driving limit by what it overshoots them. Returns the largest change of each,
        N. Call it after setting the NLP's initial point to ``sol``: it moves the
        given-up variables (see :meth:`_elastic_backoff`) so the re-solve starts feasible.

        The polynomials cannot see a wave front that passes between two points; the
        forward run can. Backing a path constraint off by what the grid missed is the
        classical remedy (constraint tightening from simulation)."""
        lim = self.pb.limits
        d, Tr = self.degree, self.t_ref
        worst = {"reversal": 0.0, "traction": 0.0}
        for case, r in zip(self.cases, results):
            q_col = np.atleast_2d(np.asarray(sol.value(case.outputs["traction"]), float))
            last = r.t_s >= r.t_s[-1] - 1.0
            run_cap = lim.traction_utilisation * r.drive_limit_N
            windows = [(r.t_s >= i * self.h - 1e-9) & (r.t_s <= (i + 1) * self.h + 1e-9)
                       for i in range(self.N)]
            for k in range(self.K):
                q = r.drive_traction_N[:, k]
                floor = (lim.min_traction_fraction * abs(float(q[last].mean()))
                         if lim.min_traction_fraction is not None else None)
                up, down = np.zeros(self.N * d), np.zeros(self.N * d)
                for i, sel in enumerate(windows):
                    pts = slice(i * d, (i + 1) * d)
                    if floor is not None and q[sel].min() < floor:
                        miss = float(q_col[k, pts].min() - q[sel].min())
                        up[pts] = gain * max(miss, floor - float(q[sel].min()))
                    cap = case.traction_cap_N[k]
                    limit = run_cap[sel, k] if cap is None else np.minimum(cap, run_cap[sel, k])
                    over = q[sel] - limit
                    if over.max() > 0:
                        miss = float(q[sel].max() - q_col[k, pts].max())
                        down[pts] = gain * max(miss, float(over.max()))
                for params, given_up, change, key in (
                        (case.reversal_backoff, case.reversal_given_up, up, "reversal"),
                        (case.traction_backoff, case.traction_given_up, down, "traction")):
                    if not params or not change.any():
                        continue
                    current = np.asarray(self.opti.value(params[k]), float).ravel()
                    self.opti.set_value(params[k], (current + change / Tr)[None, :])
                    # the re-solve starts where the last optimum was, feasible: it has
                    # given up all that was just added
                    held = np.asarray(sol.value(given_up[k]), float).ravel()
                    self.opti.set_initial(given_up[k], (held + change / Tr)[None, :])
                    worst[key] = max(worst[key], float(change.max()))
        return worst

    def objective_value(self, sol) -> float:
        """The objective at ``sol``, without the price of back-offs given up."""
        return float(sol.value(self.opti.f)) - float(sol.value(self.given_up_cost))

    def given_up_N(self, sol) -> dict[str, float]:
        """The largest back-off an optimum gave up, of the reversal floors' and of the
        driving limits', N."""
        def largest(pick):
            return self.t_ref * max((float(np.max(sol.value(s))) for case in self.cases
                                     for s in pick(case)), default=0.0)

        return {"reversal": largest(lambda c: c.reversal_given_up),
                "traction": largest(lambda c: c.traction_given_up)}

    # ------------------------------------------------------------------ warm start
    def objective_scale(self) -> float:
        """IPOPT's objective scaling factor for this NLP.

        An epigraph objective (the peak tension below a variable ``peak``, one row per
        element and collocation point) has gradient 1 in ``peak``, while the barrier pulls
        it up with about mu x rows / slack. At IPOPT's initial mu (0.1), with slacks of
        half the reference tension, the pull wins by rows / 5 and ``peak`` ran to its
        bound for the first 100-150 iterations; scaled by about that ratio it did not
        (1 km problem, 40 elements, absolute states, one run each: 684 iterations
        unscaled, 160 scaled by 1000).
        """
        rows = sum(b - a for group, spans in self.groups.items()
                   if group.endswith("(objective)") for a, b in spans)
        return max(1.0, rows / 5.0)

    def warm_start(self, schedule, results):
        """Initial guess from a schedule and its forward simulations (one per case)."""
        opti = self.opti
        if self.mode == "breakpoints" and not self.fixed:
            for k, d in enumerate(schedule.drives):
                opti.set_initial(self.T[k], [d.T0_s, d.T1_s, d.T2_s, d.Tf_s])
        for case, res in zip(self.cases, results):
            X = res.states
            t = res.t_s
            Yi = np.vstack([np.interp(self.t_col, t, X[i]) for i in range(X.shape[0])])
            Yf = Yi[case.free]
            if self.mode == "breakpoints":
                x_ref, v_ref = self._reference_motion(self.t_col)
                Yf = (Yf - np.outer(case.relative_x, x_ref)
                      - np.outer(case.relative_v, v_ref))
            opti.set_initial(case.Z, Yf / case.scale[case.free, None])
            if self.mode == "free" and case is self.cases[0]:
                acc = np.vstack([np.interp(np.arange(self.N) * self.h + 0.5 * self.h, t,
                                           np.gradient(X[i], t)) for i in case.drive_v])
                opti.set_initial(self.A, acc)
            if self.peak is not None:
                peak = max(float(np.max(r.element_tension_N)) for r in results) / self.t_ref
                opti.set_initial(self.peak, peak)

    def size(self) -> dict:
        return {"variables": int(self.opti.nx), "constraints": int(self.opti.ng),
                "intervals": self.N, "degree": self.degree, "interval_s": self.h}


__all__ = ["StartNLP", "radau_matrices"]
