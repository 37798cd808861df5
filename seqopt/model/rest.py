"""The belt at rest: gravity lumped at the nodes and the tensions it leaves.

The state at rest is the gravity-only tension profile, continuous from the take-up round
the loop; the drive just upstream of the take-up (the last in running order) holds the
loop's net gravity imbalance, as an anti-rollback or brake would. This choice is ours:
the thesis does not say how its pre-start tensions were found. Where every drive is a
speed-controlled drive or a slave, the drives share the imbalance by their load sharing
(droop lines or ratios, :func:`seqopt.model.control.shared_forces_N`), as they held the
belt when it came to rest and the brakes set; where only some are, the last drive in
running order that is velocity-held or torque-controlled holds it. The dynamic model starts
from this state (:mod:`seqopt.model.dynamics`) and statics refers each closed section's
belt length to it (:mod:`seqopt.statics`). A belt cannot push, so a rest state with
negative tension is refused before a simulation or an optimisation
(:func:`rest_tensions_N`).
"""

from __future__ import annotations

import numpy as np

from seqopt.errors import ComputationError, InputError
from seqopt.model.control import CONTROLLED, control_plan, shared_forces_N
from seqopt.model.mesh import Mesh, element_place, lump_to_nodes
from seqopt.physics.gravity import gravity_force_N


def node_gravity_N(mesh: Mesh) -> np.ndarray:
    """Gravity along the belt lumped at nodes, M_g g sin(theta) (eq 4.60), N.

    The take-up node carries none: the belt wrapped on the take-up pulley hangs on the
    take-up, whose own balance (eq 4.39) carries it.
    """
    per_elem = gravity_force_N(mesh.physical_kg_per_m * mesh.element_length_m, mesh.sin_angle)
    g = lump_to_nodes(per_elem)
    g[mesh.takeup_node] = 0.0
    return g


def negative_rest_tension_error(mesh: Mesh, rest_N: np.ndarray) -> InputError | None:
    """The error for a rest state with negative tension, or None where every element pulls.

    A belt cannot push: a rest state whose tension is below zero anywhere is no state the
    model (a linear elastic belt, eq 4.31) can start from.

    Parameters
    ----------
    mesh : Mesh
        The discretised loop and loading case.
    rest_N : numpy.ndarray
        Element tensions at rest (N), see :func:`rest_tensions_N`.

    Returns
    -------
    InputError or None
        Names the element of lowest tension (its place, m) and that tension (N).
    """
    e = int(np.argmin(rest_N))
    if rest_N[e] >= 0.0:
        return None
    return InputError(
        "", "takeup",
        f"the belt's tension at rest is {rest_N[e] / 1e3:.2f} kN at {element_place(mesh, e)}"
        f" in loading '{mesh.loading}': a belt cannot push; raise the take-up tension or "
        f"move the take-up or the holding drive")


def holding_forces_N(mesh: Mesh) -> np.ndarray | None:
    """Each drive's force holding the belt at rest (running order, N), where every drive
    is speed-controlled or a slave and they share the loop's gravity imbalance by their
    load sharing; None where one drive holds it all (see the module docstring)."""
    model = mesh.model
    order = [mesh.drive(name) for name in mesh.drive_names]
    plan = control_plan(model, order)
    if not plan.all_controlled:
        return None
    try:
        return shared_forces_N(plan, float(node_gravity_N(mesh).sum()),
                               f"the belt's pull at rest in loading '{mesh.loading}'")
    except ComputationError as exc:
        raise InputError("", "drives", str(exc)) from None


def holding_drive(mesh: Mesh) -> int:
    """Index (running order) of the drive that holds the whole imbalance at rest, where
    one does: the last that is neither speed-controlled nor a slave."""
    free = [k for k, name in enumerate(mesh.drive_names)
            if mesh.drive(name).control not in CONTROLLED]
    return free[-1] if free else len(mesh.drive_names) - 1


def rest_tensions_N(mesh: Mesh, refuse_negative: bool = True) -> np.ndarray:
    """Element tensions at rest: gravity only, continuous from the take-up both ways round
    the loop to the drive that holds the imbalance (:func:`holding_drive`), or, where the
    controlled drives share it (:func:`holding_forces_N`), from the take-up round the
    loop in the direction of travel, less each drive's holding force (N).

    Parameters
    ----------
    mesh : Mesh
        The discretised loop and loading case.
    refuse_negative : bool, default True
        Raise :class:`~seqopt.errors.InputError` (see :func:`negative_rest_tension_error`)
        when the tension at rest is below zero anywhere: a simulation or an optimisation
        cannot start from such a state. Statics passes False and reports the broken limit
        instead (:func:`limit_verdicts`).

    Returns
    -------
    numpy.ndarray
        Tension of every element at rest (N).
    """
    n = mesh.n_elements
    t = mesh.takeup_node
    g = node_gravity_N(mesh)
    T = np.empty(n)
    T[t] = mesh.model.takeup.span_tension_at_rest_N
    shared = holding_forces_N(mesh)
    if shared is not None:
        held = np.zeros(n)
        held[list(mesh.drive_nodes)] = shared
        j = (t + 1) % n
        while j != t:  # round the loop; the forces sum to the imbalance, so it closes
            T[j] = T[j - 1] + g[j] - held[j]
            j = (j + 1) % n
    else:
        hold = mesh.drive_nodes[holding_drive(mesh)]
        j = (t + 1) % n
        while j != hold:  # downstream of the take-up
            T[j] = T[j - 1] + g[j]
            j = (j + 1) % n
        j = t
        while j != hold:  # upstream of the take-up
            T[(j - 1) % n] = T[j] - g[j]
            j = (j - 1) % n
    if refuse_negative:
        err = negative_rest_tension_error(mesh, T)
        if err is not None:
            raise err
    return T
