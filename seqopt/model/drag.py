"""Running drag per element, assembled from the model's resistance description.

Every value is the drag at the model's running speed. Statics uses them as they are; the
dynamic model multiplies them by the velocity ramp (eq 4.61) and the IRR also by eq 4.63's
speed factor referred to the running speed, so the two agree at steady running speed.
Units: N per metre of belt.
"""

from __future__ import annotations

import numpy as np

from seqopt.model import components
from seqopt.model.mesh import Mesh
from seqopt.physics.din22101 import din22101_main_resistance_N_per_m


def running_drag_N_per_m(mesh: Mesh) -> dict[str, np.ndarray]:
    """Drag per metre of each element at running speed, split by kind (N/m).

    Keys: ``indentation`` (at running speed; multiplied in the dynamics by eq 4.63's
    velocity form referred to the running speed) and
    ``other`` (flexure, rim drag, skew, special, or the lumped DIN 22101 value; multiplied
    by the velocity ramp of eq 4.61).
    """
    n = mesh.n_elements
    indentation = np.zeros(n)
    other = np.zeros(n)
    for side_name, is_carry in (("carry", True), ("return", False)):
        side = mesh.model.side(side_name)
        sel = mesh.side_is_carry == is_carry
        spec = side.drag
        if spec.din22101_friction_factor is not None:
            other[sel] = din22101_main_resistance_N_per_m(
                spec.din22101_friction_factor, mesh.idler_reduced_kg_per_m[sel],
                mesh.belt_kg_per_m[sel], mesh.load_kg_per_m[sel], mesh.cos_angle[sel])
            continue
        irr, rest = components.side_drag_N_per_m(mesh.model, side_name, mesh.belt_kg_per_m[sel],
                                                 mesh.load_kg_per_m[sel], mesh.cos_angle[sel])
        indentation[sel] = irr
        other[sel] = rest
    return {"indentation": indentation, "other": other}


def total_running_drag_N_per_m(mesh: Mesh) -> np.ndarray:
    """All drag per metre of each element at running speed, N/m (what statics uses)."""
    d = running_drag_N_per_m(mesh)
    return d["indentation"] + d["other"]
