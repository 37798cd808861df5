"""Discretisation of the belt loop into nodes and elements.

The loop is cut into ``N`` equal elements; node ``i`` sits at loop coordinate
``s_i = i * Le`` (measured from the head in the direction of travel) and element ``i``
joins node ``i`` to node ``i + 1`` (node ``N`` is node 0 again). Drives and the take-up
are snapped to the nearest node. Each element knows its side, slope, the physical mass
per metre that gravity acts on, and the reduced mass of the idlers it runs over.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from seqopt.errors import InputError
from seqopt.physics.gravity import GRAVITY_M_S2
from seqopt.schema.model import MAX_ELEMENTS, ConveyorModel, flight_is_loaded, loading_fill


@dataclass(frozen=True)
class Mesh:
    """Element and node data of one discretised loop for one loading case (SI units).

    Arrays over elements (length N): ``side_is_carry``, ``sin_angle``, ``cos_angle``,
    ``belt_kg_per_m``, ``load_kg_per_m``, ``idler_reduced_kg_per_m``, ``idler_spacing_m``.
    Arrays over nodes (length N): ``position_m``, ``elevation_m``.
    ``drive_nodes`` follows ``drive_names`` (running order from the take-up);
    ``takeup_node`` is the node the take-up pulley replaces.
    """

    model: ConveyorModel
    loading: str
    n_elements: int
    element_length_m: float
    position_m: np.ndarray
    elevation_m: np.ndarray
    side_is_carry: np.ndarray
    sin_angle: np.ndarray
    cos_angle: np.ndarray
    belt_kg_per_m: np.ndarray
    load_kg_per_m: np.ndarray
    idler_reduced_kg_per_m: np.ndarray
    idler_spacing_m: np.ndarray
    drive_names: tuple[str, ...]
    drive_nodes: tuple[int, ...]
    takeup_node: int

    @property
    def loop_length_m(self) -> float:
        return self.n_elements * self.element_length_m

    @property
    def physical_kg_per_m(self) -> np.ndarray:
        """Mass per metre that gravity acts on (belt + load), per element, kg/m (eq 4.56-4.57)."""
        return self.belt_kg_per_m + self.load_kg_per_m

    @property
    def moving_kg_per_m(self) -> np.ndarray:
        """Mass per metre each element moves with: belt, load and the idlers' reduced
        mass, per element, kg/m (eqs 4.56-4.59)."""
        return self.physical_kg_per_m + self.idler_reduced_kg_per_m

    @property
    def weight_N_per_m(self) -> np.ndarray:
        """Weight per metre of belt and load, per element, N/m."""
        return self.physical_kg_per_m * GRAVITY_M_S2

    def element_midpoints_m(self) -> np.ndarray:
        return self.position_m + 0.5 * self.element_length_m

    def node_side(self) -> list[str]:
        return ["carry" if c else "return" for c in self.side_is_carry]

    def drive(self, name: str):
        return next(d for d in self.model.drives if d.name == name)


def element_count(model: ConveyorModel, elements: int | None = None) -> int:
    """Number of elements: the override, or the model's ``elements`` / ``element_length_m``."""
    if elements is not None:
        if elements < 4:
            raise InputError("", "elements", f"{elements} is too few (at least 4)")
        return int(elements)
    d = model.discretisation
    if d.elements is not None:
        return d.elements
    n = max(4, int(round(model.loop_length_m / d.element_length_m)))
    if n > MAX_ELEMENTS:
        raise InputError("", "discretisation.element_length_m",
                         f"{d.element_length_m} m gives {n} elements over the "
                         f"{model.loop_length_m:.0f} m loop; at most {MAX_ELEMENTS}")
    return n


def _flight_at(model: ConveyorModel, s_m: float):
    """(side name, flight, elevation at s) of the loop coordinate s."""
    L_ret = model.return_side.length_m
    # elevation reference: the head at 0 m
    if s_m < L_ret:
        side, flights, s_local, z0 = "return", model.return_side.flights, s_m, 0.0
    else:
        side, flights = "carry", model.carry_side.flights
        s_local, z0 = s_m - L_ret, model.return_side.rise_m
    acc = 0.0
    z = z0
    for f in flights:
        if s_local <= acc + f.length_m or f is flights[-1]:
            frac = min(max((s_local - acc) / f.length_m, 0.0), 1.0)
            return side, f, z + frac * f.rise_m
        acc += f.length_m
        z += f.rise_m
    raise AssertionError("unreachable")


def build_mesh(model: ConveyorModel, loading: str = "empty", elements: int | None = None) -> Mesh:
    """Discretise ``model`` for a loading case (``empty``, ``full``, ``inclines``,
    ``declines``, ``worst`` or one of the model's ``extra_loading``)."""
    if loading not in model.loading_names():
        raise InputError("", "loading",
                         f"unknown loading case '{loading}' (one of {', '.join(model.loading_names())})")
    n = element_count(model, elements)
    L = model.loop_length_m
    Le = L / n
    fill, pattern = loading_fill(model, loading)
    design_load = model.design_load_kg_per_m

    pos = np.arange(n) * Le
    elev = np.zeros(n)
    carry = np.zeros(n, bool)
    sin_a = np.zeros(n)
    belt = np.full(n, model.belt.mass_kg_per_m)
    load = np.zeros(n)
    idler = np.zeros(n)
    spacing = np.zeros(n)
    for i in range(n):
        elev[i] = _flight_at(model, pos[i])[2]
        side, flight, _ = _flight_at(model, pos[i] + 0.5 * Le)
        carry[i] = side == "carry"
        sin_a[i] = flight.rise_m / flight.length_m
        s = model.side(side)
        idler[i] = s.idlers.reduced_mass_kg_per_m
        spacing[i] = s.idlers.spacing_m
        if carry[i] and flight_is_loaded(flight.rise_m, pattern):
            load[i] = fill * design_load
    cos_a = np.sqrt(1.0 - sin_a**2)

    def snap(s_m: float) -> int:
        return int(round(s_m / Le)) % n

    order = model.drives_in_running_order()
    nodes = tuple(snap(model.loop_position_m(d.side, d.distance_from_head_m)) for d in order)
    t = model.takeup
    s_takeup = model.loop_position_m(t.side, t.distance_from_head_m)
    t_node = snap(s_takeup)
    if t_node in nodes:
        # a coarse mesh: keep the take-up on its own side of the drive it landed on
        ahead = (s_takeup - t_node * Le + 0.5 * L) % L - 0.5 * L
        t_node = (t_node + (1 if ahead >= 0 else -1)) % n
    taken = {}
    for d, k in zip(order, nodes):
        if k in taken:
            raise InputError("", "elements",
                             f"{n} elements put drives '{taken[k]}' and '{d.name}' on the same "
                             f"node; use more elements")
        taken[k] = d.name
    if t_node in taken:
        raise InputError("", "elements",
                         f"{n} elements put the take-up on the node of drive '{taken[t_node]}'; "
                         f"use more elements")
    return Mesh(model=model, loading=loading, n_elements=n, element_length_m=Le,
                position_m=pos, elevation_m=elev, side_is_carry=carry, sin_angle=sin_a,
                cos_angle=cos_a, belt_kg_per_m=belt, load_kg_per_m=load,
                idler_reduced_kg_per_m=idler, idler_spacing_m=spacing,
                drive_names=tuple(d.name for d in order), drive_nodes=nodes,
                takeup_node=t_node)


def lump_to_nodes(per_element: np.ndarray) -> np.ndarray:
    """Share an element quantity (already integrated over the element) half to each end node."""
    return 0.5 * (per_element + np.roll(per_element, 1))


def sections(mesh: Mesh) -> list[tuple[str, str, int, int]]:
    """Belt sections between consecutive drives in running order.

    Returns (from drive, to drive, first element, element count) per section; the
    section from drive k runs from its node to the next drive's node.
    """
    n = mesh.n_elements
    out = []
    k = len(mesh.drive_nodes)
    for j in range(k):
        a, b = mesh.drive_nodes[j], mesh.drive_nodes[(j + 1) % k]
        count = (b - a) % n or n
        out.append((mesh.drive_names[j], mesh.drive_names[(j + 1) % k], a, count))
    return out


def section_elements(first: int, count: int, n: int) -> np.ndarray:
    return (first + np.arange(count)) % n


def element_place(mesh: Mesh, element: int) -> str:
    """Where element ``element`` is, in words: loop position of its midpoint from the head
    (m) and its side with the distance from the head along that side (m)."""
    s_m = float(mesh.element_midpoints_m()[element])
    if mesh.side_is_carry[element]:
        side, from_head_m = "carry", mesh.loop_length_m - s_m
    else:
        side, from_head_m = "return", s_m
    return f"{s_m:.1f} m along the belt ({side} side, {from_head_m:.1f} m from the head)"


__all__ = ["Mesh", "build_mesh", "element_count", "element_place", "lump_to_nodes", "sections",
           "section_elements"]
