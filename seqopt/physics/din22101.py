"""Lumped main resistance after DIN 22101, for quick studies.

The fictitious friction factor ``f`` lumps idler rolling, indentation and flexure
resistance of a strand into one value per metre (DIN 22101; not in the thesis). 0.020 is
DIN 22101's standard value for normal installations (good alignment, 3-roll troughs,
belt speeds about 5 m/s, ambient around 20 degC); lower values suit well-aligned long,
heavily loaded conveyors, higher ones poor conditions, cold or underground. A
steady-state value: the dynamic model switches it on with the velocity ramp
(:mod:`seqopt.physics.ramp`).
"""

from __future__ import annotations

from seqopt.physics.gravity import GRAVITY_M_S2


def din22101_main_resistance_N_per_m(friction_factor, idler_kg_per_m, belt_kg_per_m,
                                     load_kg_per_m, cos_angle):
    """Main resistance per metre of one strand, ``F_H / L = f g [q_R + (q_B + q_G) cos(delta)]``.

    Arithmetic only: floats, numpy arrays and CasADi symbols.

    Parameters
    ----------
    friction_factor : float
        Fictitious friction factor ``f`` (dimensionless).
    idler_kg_per_m : float or array
        Rotating idler mass per metre of the strand ``q_R`` (kg/m).
    belt_kg_per_m : float or array
        Belt mass per metre ``q_B`` (kg/m).
    load_kg_per_m : float or array
        Bulk load mass per metre ``q_G`` (kg/m); 0 on the return strand.
    cos_angle : float or array
        Cosine of the inclination ``delta`` (dimensionless).

    Returns
    -------
    force_N_per_m
        Main resistance per metre of strand (N/m), a magnitude.
    """
    return friction_factor * GRAVITY_M_S2 * (idler_kg_per_m
                                             + (belt_kg_per_m + load_kg_per_m) * cos_angle)
