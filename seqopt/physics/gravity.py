"""Gravity: the acceleration and the weight component along the belt (eq 4.60).

Robinson (2016) section 4.2.6. Every weight in the package (belt, load, counterweight,
take-up span tension) is a mass times :data:`GRAVITY_M_S2`.
"""

from __future__ import annotations

#: Standard gravitational acceleration, m/s^2 (the value of DIN 22101 and the thesis).
GRAVITY_M_S2 = 9.81


def gravity_force_N(mass_kg, slope_sine):
    """Component of a weight along the belt, eq 4.60: ``F_g = M g sin(theta)``.

    RHS-safe (arithmetic only). With ``sin(theta) = rise / length`` of a straight flight
    the forces of a flight's elements add up to ``q g H`` whatever the mesh.

    Parameters
    ----------
    mass_kg : float or array or casadi symbol
        Physical mass of belt and bulk load (kg). Not the reduced mass of rotating
        parts: those add inertia but no weight (section 4.2.5).
    slope_sine : float or array or casadi symbol
        Sine of the inclination in the direction of travel (dimensionless), positive
        when the belt rises.

    Returns
    -------
    force_N
        Gravity force along the belt (N), positive when it opposes travel (uphill).
    """
    return mass_kg * GRAVITY_M_S2 * slope_sine
