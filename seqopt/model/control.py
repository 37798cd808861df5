"""The drives' speed controllers and load sharing, from the model file.

Joins the drive tables of the model file (``control = "speed"`` with ``[speed_control]``,
``control = "slave"`` with ``[slave]``, :class:`seqopt.schema.model.SpeedControl`) to the
controller's pure functions (:mod:`seqopt.physics.drive_control`): the gains of every PI
speed loop, its droop slope and torque limit, and which master each slave follows with
which gain. :class:`seqopt.model.dynamics.BeltDynamics` carries the plan's states (one
integrator per speed loop, one lag per delayed slave) in the one right-hand side.

How controlled drives share a steady load (:func:`shared_forces_N`), the rule the rest
state (:mod:`seqopt.model.rest`) and the statics (:mod:`seqopt.statics`) use:

* droop drives: the belt runs at one speed, ``Delta v`` below the reference, and each
  droop drive asks for ``Delta v / delta_k`` (its droop line); its slaves follow it;
* where some speed loops are isochronous (no droop), they hold the reference speed, so
  the droop drives ask for nothing; at rest nothing else decides how the isochronous
  loops split a load, so they are taken to share it in proportion to their ratings (in
  running, :mod:`seqopt.statics` splits it by the belt lengths between them instead, as
  for velocity-held drives).

Each applied force is the demand through the drive's torque limit, and a slave's the
master's applied force times its gain through its own, as in the dynamics, so a steady
state of the dynamics has exactly these forces.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from seqopt.errors import ComputationError
from seqopt.physics import drive_control as dc
from seqopt.physics._math import brentq

CONTROLLED = ("speed", "slave")
"""Controls whose force the controller sets (the others: ``velocity``, ``torque``)."""


@dataclass(frozen=True)
class ControlPlan:
    """Speed loops and slaves of one model, drives indexed in running order.

    Per speed loop (``speed``, running order): gains ``kp_N_s_per_m``, ``ki_N_per_m``,
    droop slope ``droop_m_s_per_N`` ((m/s) per N), anti-windup ``tracking_time_s``. Per
    slave: its master's index, its gain ``r F_rated,s / F_rated,m`` and lag time constant
    (0: none). ``limit_N`` is every drive's torque limit at the belt line (inf for the
    drives the plan does not control).
    """

    speed: tuple[int, ...] = ()
    kp_N_s_per_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ki_N_per_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    droop_m_s_per_N: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tracking_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    slaves: tuple[int, ...] = ()
    slave_master: tuple[int, ...] = ()
    slave_gain: np.ndarray = field(default_factory=lambda: np.zeros(0))
    slave_delay_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    limit_N: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rated_N: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def lagged(self) -> tuple[int, ...]:
        """Positions in :attr:`slaves` of the slaves with a lag (each has a state)."""
        return tuple(j for j, tau in enumerate(self.slave_delay_s) if tau > 0)

    def controls(self, k: int) -> bool:
        """Whether drive k's force is this plan's (a speed loop or a slave)."""
        return k in self.speed or k in self.slaves

    @property
    def all_controlled(self) -> bool:
        """Whether every drive is a speed loop or a slave."""
        return len(self.speed) + len(self.slaves) == len(self.limit_N) > 0

    def slaves_of(self, k: int) -> list[int]:
        """Positions in :attr:`slaves` of the slaves of drive k."""
        return [j for j, mk in enumerate(self.slave_master) if mk == k]


def loop_moving_mass_kg(model) -> float:
    """Moving mass of the whole loop at the design load, at the belt line, kg: the belt
    round the loop, the design load on the whole carry side, the idlers' reduced mass
    (eq 4.59) on each side, the terminal pulleys and the drives."""
    belt = model.belt.mass_kg_per_m * model.loop_length_m
    load = model.design_load_kg_per_m * model.carry_side.length_m
    idlers = sum(s.idlers.reduced_mass_kg_per_m * s.length_m
                 for s in (model.carry_side, model.return_side))
    pulleys = sum(p.inertia_kg_m2 / (0.5 * p.diameter_m) ** 2 for p in (model.head, model.tail))
    return belt + load + idlers + pulleys + sum(d.reduced_mass_at_belt_kg for d in model.drives)


def control_plan(model, order, loop_mass_kg=None) -> ControlPlan:
    """The control plan of the drives ``order`` (running order) of ``model``.

    ``loop_mass_kg`` is the loop's moving mass (:func:`loop_moving_mass_kg`) that the
    bandwidth of a speed loop without ``tuning_mass_kg`` is tuned for, shared by rating:
    ``M_k = M_loop F_rated,k / sum_j F_rated,j``. Left None, such a loop's gains are NaN:
    the load sharing (:func:`shared_forces_N`) needs none.
    """
    names = [d.name for d in order]
    rated = np.array([d.rated_traction_at_belt_N or np.inf for d in order])
    finite = rated[np.isfinite(rated)]
    limit = np.full(len(order), np.inf)
    speed, kp, ki, droop, tt = [], [], [], [], []
    slaves, masters, gains, delays = [], [], [], []
    for k, d in enumerate(order):
        if d.control == "speed":
            sc = d.speed_control
            if sc.bandwidth_rad_s is not None:
                mass = sc.tuning_mass_kg
                if mass is None:
                    mass = (np.nan if loop_mass_kg is None
                            else loop_mass_kg * rated[k] / finite.sum())
                p, i = dc.pi_gains(sc.bandwidth_rad_s, sc.damping_ratio, mass)
            else:
                p, i = sc.proportional_gain_N_s_per_m, sc.integral_gain_N_per_m
            speed.append(k)
            kp.append(p)
            ki.append(i)
            droop.append(dc.droop_slope_m_s_per_N(sc.droop_percent, model.running_speed_m_s,
                                                  rated[k]))
            tt.append(sc.tracking_time_s or dc.default_tracking_time_s(p, i))
            limit[k] = sc.torque_limit_fraction * rated[k]
        elif d.control == "slave":
            m = names.index(d.slave.master)
            slaves.append(k)
            masters.append(m)
            gains.append(dc.slave_demand_N(1.0, rated[m], rated[k], d.slave.ratio))
            delays.append(d.slave.delay_s)
            limit[k] = d.slave.torque_limit_fraction * rated[k]
    return ControlPlan(speed=tuple(speed), kp_N_s_per_m=np.array(kp), ki_N_per_m=np.array(ki),
                       droop_m_s_per_N=np.array(droop), tracking_time_s=np.array(tt),
                       slaves=tuple(slaves), slave_master=tuple(masters),
                       slave_gain=np.array(gains), slave_delay_s=np.array(delays),
                       limit_N=limit, rated_N=rated)


def limited_N(force_N, limit_N):
    """The force through the drive's torque limit (inf: no limit), N. RHS-safe."""
    return force_N if not np.isfinite(limit_N) else dc.torque_limited_N(force_N, limit_N)


def slave_forces_N(plan: ControlPlan, k: int, master_N: float) -> dict[int, float]:
    """Applied force of each slave of drive k when k applies ``master_N``, drive index ->
    N (steady: a slave's lag has caught up)."""
    return {plan.slaves[j]: float(limited_N(plan.slave_gain[j] * master_N,
                                            plan.limit_N[plan.slaves[j]]))
            for j in plan.slaves_of(k)}


def group_forces_N(plan: ControlPlan, k: int, demand_N: float) -> dict[int, float]:
    """Applied force of speed loop k asking for ``demand_N`` and of each of its slaves,
    drive index -> N."""
    applied = float(limited_N(demand_N, plan.limit_N[k]))
    return {k: applied, **slave_forces_N(plan, k, applied)}


def shared_forces_N(plan: ControlPlan, total_N: float, what: str) -> np.ndarray:
    """Each drive's steady force when the plan's drives share ``total_N`` (N), by the
    rule of the module docstring; only for a plan that controls every drive.

    ``what`` names the load in the error raised when the torque limits cannot carry it.
    """
    iso = [k for j, k in enumerate(plan.speed) if plan.droop_m_s_per_N[j] == 0.0]
    if iso:  # the isochronous loops hold the speed, in proportion to their ratings
        slope = {k: (plan.rated_N[k] if k in iso else 0.0) for k in plan.speed}
    else:  # the droop lines at one speed offset
        slope = {k: 1.0 / plan.droop_m_s_per_N[j] for j, k in enumerate(plan.speed)}

    def forces(lam):
        out = np.zeros(len(plan.limit_N))
        for k in plan.speed:
            for drive, f in group_forces_N(plan, k, lam * slope[k]).items():
                out[drive] = f
        return out

    if total_N == 0.0:
        return forces(0.0)
    most = float(np.sum([plan.limit_N[k] for k in plan.speed if slope[k] > 0]
                        + [plan.limit_N[s] for j, s in enumerate(plan.slaves)
                           if slope[plan.slave_master[j]] > 0]))
    if abs(total_N) >= most:
        raise ComputationError(
            f"{what} of {total_N / 1e3:.1f} kN is more than the sharing drives' torque limits "
            f"({most / 1e3:.1f} kN together) can carry")
    hi = 1.0
    while abs(forces(hi).sum()) < abs(total_N):
        hi *= 2.0
    sign = np.sign(total_N)
    lam = brentq(lambda x: forces(sign * x).sum() - total_N, 0.0, hi, xtol=1e-12 * hi,
                 rtol=1e-14)
    return forces(sign * lam)


@dataclass(frozen=True)
class ShareSetting:
    """The load-sharing settings of one controlled drive, as its drive is set up at
    commissioning (the PLC export's parameter block).

    A speed loop: its gains (``kp_N_s_per_m``, ``ki_N_per_m``, at the belt line) and
    ``droop_percent``; a slave: its ``master``, ``ratio`` and ``delay_s``; both their
    ``torque_limit_fraction`` of the rating ``rated_N``.
    """

    drive: str
    control: str
    rated_N: float
    torque_limit_fraction: float
    kp_N_s_per_m: float = 0.0
    ki_N_per_m: float = 0.0
    droop_percent: float = 0.0
    master: str = ""
    ratio: float = 0.0
    delay_s: float = 0.0


def share_settings(model, names=None) -> tuple[ShareSetting, ...]:
    """The settings of the speed-controlled and slave drives among ``names`` (default
    all, in the model's order), with the gains the model's control plan gives them."""
    order = model.drives_in_running_order()
    plan = control_plan(model, order, loop_moving_mass_kg(model))
    loop = {d.name: k for k, d in enumerate(order)}
    out = []
    for d in model.drives:
        if d.control not in CONTROLLED or (names is not None and d.name not in names):
            continue
        k = loop[d.name]
        if d.control == "speed":
            j = plan.speed.index(k)
            out.append(ShareSetting(
                drive=d.name, control="speed", rated_N=float(plan.rated_N[k]),
                torque_limit_fraction=d.speed_control.torque_limit_fraction,
                kp_N_s_per_m=float(plan.kp_N_s_per_m[j]), ki_N_per_m=float(plan.ki_N_per_m[j]),
                droop_percent=d.speed_control.droop_percent))
        else:
            out.append(ShareSetting(
                drive=d.name, control="slave", rated_N=float(plan.rated_N[k]),
                torque_limit_fraction=d.slave.torque_limit_fraction, master=d.slave.master,
                ratio=d.slave.ratio, delay_s=d.slave.delay_s))
    return tuple(out)


SHARE_FIELDS = {"speed": "droop_percent", "slave": "ratio"}
"""The share setting a commissioning engineer sets per control (the optimiser may choose
it, ``[decision.shares]``): a speed loop's droop, a slave's ratio."""


def model_with_shares(model, shares, source: str = ""):
    """``model`` with the share settings ``shares`` (drive name -> an object or dict with
    ``ratio`` for a slave or ``droop_percent`` for a speed loop, e.g. a schedule's
    :attr:`~seqopt.schema.schedule.Schedule.shares`); ``model`` itself when there are none.
    A drive the model lacks, or a setting its control does not have, is an
    :class:`~seqopt.errors.InputError` naming ``shares`` (``source`` the schedule)."""
    from seqopt.errors import InputError

    if not shares:
        return model
    drives = {d.name: d for d in model.drives}
    for name, chosen in shares.items():
        d = drives.get(name)
        if d is None:
            raise InputError(source, f"shares.{name}", f"unknown drive '{name}' (the model "
                                                       f"has {', '.join(drives)})")
        given = [k for k in ("ratio", "droop_percent")
                 if (chosen.get(k) if isinstance(chosen, dict) else getattr(chosen, k, None))
                 is not None]
        if given != [SHARE_FIELDS.get(d.control)]:
            raise InputError(source, f"shares.{name}",
                             f"drive '{name}' is '{d.control}'-controlled: its share setting "
                             f"is {SHARE_FIELDS.get(d.control, 'none')}, not "
                             f"{' and '.join(given) or 'none'}")
        value = float(chosen[given[0]] if isinstance(chosen, dict) else getattr(chosen, given[0]))
        if d.control == "speed":
            sc = d.speed_control.model_copy(update={"droop_percent": value})
            drives[name] = d.model_copy(update={"speed_control": sc})
        else:
            sl = d.slave.model_copy(update={"ratio": value})
            drives[name] = d.model_copy(update={"slave": sl})
    return model.model_copy(update={"drives": list(drives.values())})


def plan_with_shares(plan: ControlPlan, model, order, chosen: dict[int, object]) -> ControlPlan:
    """``plan`` with the share settings of the drives ``chosen`` (running-order index ->
    a number or a CasADi symbol: the droop in % of a speed loop, the ratio of a slave)
    in place of the model's: the droop slopes and slave gains become lists whose chosen
    entries are expressions, which the right-hand side takes as it takes numbers."""
    droop = list(plan.droop_m_s_per_N)
    gain = list(plan.slave_gain)
    for k, value in chosen.items():
        if k in plan.speed:
            droop[plan.speed.index(k)] = dc.droop_slope_m_s_per_N(
                value, model.running_speed_m_s, plan.rated_N[k])
        else:
            j = plan.slaves.index(k)
            gain[j] = dc.slave_demand_N(1.0, plan.rated_N[plan.slave_master[j]],
                                        plan.rated_N[k], value)
    from dataclasses import replace

    return replace(plan, droop_m_s_per_N=droop, slave_gain=gain)


def linear_shared_forces_N(plan: ControlPlan, total_N):
    """:func:`shared_forces_N` while no torque limit acts, in closed form (a list, running
    order), for a plan whose droop slopes and slave gains may be symbols
    (:func:`plan_with_shares`): the sharing loops' forces are ``lambda`` times their
    slopes (droop: 1 / delta_k; where some loops are isochronous, their ratings, and the
    droop loops none), each slave's its gain times its master's, and ``lambda`` makes them
    sum to ``total_N``."""
    iso = [k for j, k in enumerate(plan.speed)
           if isinstance(plan.droop_m_s_per_N[j], float) and plan.droop_m_s_per_N[j] == 0.0]
    slope = {}
    for j, k in enumerate(plan.speed):
        if iso:
            slope[k] = float(plan.rated_N[k]) if k in iso else 0.0
        else:
            slope[k] = 1.0 / plan.droop_m_s_per_N[j]
    weight = {k: slope[k] * (1.0 + sum(plan.slave_gain[j] for j in plan.slaves_of(k)))
              for k in plan.speed}
    lam = total_N / sum(weight.values())
    out = [0.0] * len(plan.limit_N)
    for k in plan.speed:
        out[k] = lam * slope[k]
        for j in plan.slaves_of(k):
            out[plan.slaves[j]] = plan.slave_gain[j] * out[k]
    return out
