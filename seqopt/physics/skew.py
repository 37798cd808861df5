"""Idler skew resistance after CEMA (eqs 4.79-4.81).

Robinson (2016) section 4.2.6: rolls whose axes are not square to the belt push it
sideways, and the sliding between cover and roll shell costs tension in proportion to
the weight carried. The misalignment is given as an angle (the tangent of the angle
between the roll axis and the normal to the belt is the ratio ``a_im`` of eq 4.79).
"""

from __future__ import annotations

import math


def cema_skew_resistance_from_angle_N(
    length_m, belt_weight_N_m, load_weight_N_m, misalignment_rad, belt_idler_friction, r_rim=1.0
):
    """Skew resistance, eqs 4.79-4.81, from an effective misalignment angle.

    The ratio ``a_im = Delta A_e / A_s`` of eq 4.79 is the tangent of the angle between
    the roll axis and the normal to the belt; give that angle directly when the
    description has no bolt spacing. Same as :func:`cema_skew_resistance_N` with
    ``Delta A_e = A_s tan(alpha)``.

    Parameters
    ----------
    length_m : float or array
        Conveyor (or element) length (m).
    belt_weight_N_m, load_weight_N_m : float or array or casadi symbol
        Belt and bulk weight per metre (N/m).
    misalignment_rad : float
        Effective misalignment angle (rad).
    belt_idler_friction : float
        Belt-roll sliding friction coefficient ``C_bi`` (dimensionless).
    r_rim : float
        CEMA modifying factor, 1 for standard installations.

    Returns
    -------
    force_N
        Full-speed skew resistance (N).
    """
    a_im = math.tan(misalignment_rad)
    return belt_idler_friction * a_im * length_m * (belt_weight_N_m + load_weight_N_m) * r_rim

