"""The load-share settings as decisions of the start NLP (``[[decision.shares]]``).

The compiled model (:class:`seqopt.simulate.CompiledModel`) holds the drives' share
settings as numbers of its control plan. Where a problem lets the optimiser choose some
(:mod:`seqopt.schema.shares`), the NLP gets one decision per chosen setting, and each
case's right-hand side and outputs are built again from the same
:meth:`~seqopt.model.dynamics.BeltDynamics.rhs_given_reference` with those settings as
symbols (:func:`share_functions`, :func:`seqopt.model.control.plan_with_shares`).

The case's state at t = 0 is the model's rest under the chosen settings
(:func:`initial_state`): the controllers' integrators apply the drives' holding forces.
Where every drive is speed-controlled or a slave, the drives share the belt's pull at
rest by the chosen settings (:func:`seqopt.model.control.linear_shared_forces_N`, no
torque limit at rest), so the rest tensions move with them: the initial state is the
static equilibrium of the compiled (linear elastic) belt under those holding forces, the
element forces at the rest tensions the loop rule of :mod:`seqopt.model.rest` gives and
the displacements and take-up travel that stretch the belt to them. The sag springs stay
those of the compiled model's rest, the one approximation, which the forward check (run
on a model built with the chosen settings, :func:`seqopt.model.control.model_with_shares`)
measures with everything else.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from seqopt.errors import InputError
from seqopt.model.control import SHARE_FIELDS, linear_shared_forces_N, plan_with_shares
from seqopt.model.rest import node_gravity_N
from seqopt.schema.shares import ChosenShare, share_value


@dataclass(frozen=True)
class ShareDecision:
    """One chosen share setting: its drives (names, running-order indices ``ks``: one
    setting for all of them), the setting (``field``: ``ratio`` or ``droop_percent``) and
    its bounds."""

    drives: tuple[str, ...]
    ks: tuple[int, ...]
    field: str
    lower: float
    upper: float


def share_decisions(problem, model) -> list[ShareDecision]:
    """The problem's ``[[decision.shares]]`` on ``model``'s drives (running order)."""
    names = [d.name for d in model.drives_in_running_order()]
    return [ShareDecision(tuple(s.names), tuple(names.index(n) for n in s.names), s.field,
                          *s.bounds)
            for s in problem.problem.decision.shares]


def start_values(decisions: list[ShareDecision], model, schedule=None) -> np.ndarray:
    """The decisions' starting values: the ``schedule``'s recorded shares where it has
    them, else the model's settings."""
    drives = {d.name: d for d in model.drives}
    chosen = (schedule.shares or {}) if schedule is not None else {}
    out = []
    for s in decisions:
        first = s.drives[0]
        value = getattr(chosen.get(first), s.field, None) if first in chosen else None
        out.append(share_value(drives[first]) if value is None else float(value))
    return np.array(out, float)


def recorded(decisions: list[ShareDecision], values) -> dict[str, ChosenShare]:
    """The chosen values as a schedule records them (``Schedule.shares``), each held to
    its bounds (IPOPT keeps bounds to within its tolerance)."""
    return {name: ChosenShare(**{s.field: float(np.clip(v, s.lower, s.upper))})
            for s, v in zip(decisions, values) for name in s.drives}


def check_supported(decisions: list[ShareDecision], dyn, source: str = "") -> None:
    """Refuse, in one line, share decisions the NLP cannot take on this model: where the
    drives share the pull at rest, a pouch's point-contact drives (their suspended masses'
    rest) and a displacement take-up (the loop's length fixed)."""
    if not decisions or not dyn.control.all_controlled:
        return
    if dyn.n_pouch:
        raise InputError(source, "decision.shares", "chosen shares on a pouch model whose "
                                                    "drives all share the load are not "
                                                    "supported (the suspended masses' rest)")
    if dyn.takeup_kind == "winch_displacement":
        raise InputError(source, "decision.shares", "chosen shares where every drive shares "
                                                    "the load need a gravity or force take-up")
    for s in decisions:
        for name in s.drives:
            if SHARE_FIELDS[dyn.mesh.drive(name).control] != s.field:
                raise InputError(source, "decision.shares", f"drive '{name}': {s.field} is "
                                                            f"not its setting")


def _plan(dyn, decisions, s):
    order = [dyn.mesh.drive(name) for name in dyn.mesh.drive_names]
    return plan_with_shares(dyn.control, dyn.mesh.model, order,
                            {k: s[i] for i, d in enumerate(decisions) for k in d.ks})


def share_functions(dyn, decisions: list[ShareDecision]):
    """``ode(y, v_ref, a_ref, s)`` and ``out(y, v_ref, a_ref, s) -> (tension, traction,
    xc)``: :attr:`CompiledModel.ode_held` and ``out_held`` with the chosen settings ``s``
    (in the order of ``decisions``) as inputs."""
    import casadi as ca

    K = dyn.n_drives
    y = ca.SX.sym("y", dyn.n_states)
    v_ref, a_ref = ca.SX.sym("v_ref", K), ca.SX.sym("a_ref", K)
    s = ca.SX.sym("shares", len(decisions))
    chosen = replace(dyn, control=_plan(dyn, decisions, s))
    vs, accs = [v_ref[k] for k in range(K)], [a_ref[k] for k in range(K)]
    ode = ca.Function("ode_shares", [y, v_ref, a_ref, s],
                      [chosen.rhs_given_reference(y, vs, accs, 1.0, ca)])
    tension, traction, _vref, xc = chosen.outputs_given_reference(y, vs, accs, 1.0, ca)
    out = ca.Function("out_shares", [y, v_ref, a_ref, s], [tension, traction, xc])
    return ode, out


def rest_tension_map(dyn) -> np.ndarray:
    """d T_rest / d H (elements x drives): how each element's rest tension falls with each
    drive's holding force on the loop rule of :mod:`seqopt.model.rest` (from the take-up
    round the loop in the direction of travel, T_j = T_(j-1) + g_j - H_j)."""
    n, t = dyn.n_nodes, dyn.takeup_node
    pos = (np.arange(n) - t) % n
    M = np.zeros((n, dyn.n_drives))
    for k, i in enumerate(dyn.drive_nodes):
        M[:, k] = -((pos[i] >= 1) & (pos >= pos[i])).astype(float)
    return M


def initial_state(dyn, decisions: list[ShareDecision], s):
    """The state at t = 0 under the chosen settings ``s`` (a CasADi column): the compiled
    model's rest with the controllers holding the belt (see the module docstring)."""
    import casadi as ca

    y0 = ca.DM(dyn.initial_state())
    c = _plan(dyn, decisions, s)
    sl = dyn.slices()
    if c.all_controlled:
        n = dyn.n_nodes
        total = float(node_gravity_N(dyn.mesh).sum())
        hold = ca.vertcat(*linear_shared_forces_N(c, total))
        hold0 = np.asarray(dyn.rest_drive_forces_N())
        T = ca.DM(dyn.rest_tension_N) + ca.mtimes(ca.DM(rest_tension_map(dyn)),
                                                  hold - ca.DM(hold0))
        # the element law at rest: 0 = -J (F - T_rest) - P d
        d = -ca.DM(dyn.J / dyn.P) * (T - ca.DM(dyn.rest_tension_N))
        tn = dyn.takeup_node
        at_takeup = np.zeros(n)
        at_takeup[[(tn - 1) % n, tn]] = 1.0
        xc = ca.sum1(d) / 2.0
        x = ca.vertcat(0.0, ca.cumsum(d[:-1] - ca.DM(at_takeup[:-1]) * xc))
        y0 = ca.vertcat(x, y0[sl["v"]], T, xc, y0[sl["vc"].start:])
    else:
        hold = ca.DM(dyn.rest_drive_forces_N())
    z = [hold[k] * (1.0 + c.kp_N_s_per_m[j] * c.droop_m_s_per_N[j]) / c.ki_N_per_m[j]
         for j, k in enumerate(c.speed)]
    phi = [hold[c.slave_master[j]] / c.rated_N[c.slave_master[j]] for j in c.lagged]
    return ca.vertcat(y0[:sl["z"].start], *z, *phi)
