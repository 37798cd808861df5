"""Resistances to motion of a belt conveyor (Robinson 2016, section 4.2.6).

Forces that act on the nodes of the belt model: gravity of the element (4.60),
the velocity ramp that switches drag on as the belt starts (4.61), flexure (4.62),
the speed dependence of indentation rolling resistance (4.63), idler rim drag from
labyrinth seals, bearings and lip seals (4.64-4.72) or from DIN 22112 test values,
idler skew after CEMA (4.73-4.81), special (point) resistances, and the lumped
DIN 22101 main and secondary resistances used for statics and cross-checks.

Conventions
-----------
* SI units inside and in every name (``speed_m_s``, ``moment_N_m``, ``load_N``).
  Where a formula is empirical in other units (Palmgren: cSt, rpm, mm; CEMA's
  misalignment table: mm and degrees), the conversion is done inside the function
  and said so in its docstring.
* Drag magnitudes are positive. The ramp ``velocity_ramp`` carries the sign of the
  velocity, so ``R(v) * F`` is a force that opposes the motion of the node.
* Functions marked *RHS-safe* use only :mod:`seqopt.physics._math` and ``+ - * / **``,
  so they evaluate on floats, numpy arrays and CasADi SX/MX symbols.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from seqopt.physics import _math as m

#: Standard gravitational acceleration used by DIN 22101 (m/s^2).
G_M_S2 = 9.81

#: Thesis ramp defaults (Fig. 4.7): exponent n and ramp speed x_f (m/s).
RAMP_EXPONENT = 20
RAMP_SPEED_M_S = 0.1

#: DIN 22112 standard test condition for idler running resistance (thesis Table 4.1).
DIN22112_TEST_LOAD_N = 250.0
DIN22112_TEST_SPEED_RPM = 650.0
DIN22112_TEST_TEMPERATURE_C = 20.0

#: Palmgren factor f of eq 4.69 by bearing series (thesis, deep-groove ball bearings).
PALMGREN_F_BY_SERIES = {"62": 0.0008, "63": 0.0009}

#: CEMA installation misalignment (thesis Table 4.3): condition -> (Delta A in mm,
#: Delta a in degrees). Kept in the table's own units; converted in the functions.
CEMA_INSTALLATION_MISALIGNMENT = {
    # permanent steel structure, specialised aligning procedures
    "steel_aligned": (6.0, 0.25),
    # permanent steel structure, no aligning procedures
    "steel_unaligned": (13.0, 0.5),
    # idler rolls on independent footings
    "independent_footings": (19.0, 0.75),
    # difficult conditions: unstable footings, underground, roof-suspended
    "difficult": (38.0, 1.5),
}

#: CEMA default manufacturing misalignment Delta A_em when no data exist (m).
CEMA_MANUFACTURING_MISALIGNMENT_M = 0.0025

#: DIN 22101 secondary-resistance coefficient C against conveyor length L (m), the
#: all-inclusive table of DIN 22101:1982 / ISO 5048:1989, valid for L >= 80 m.
#: Not in the thesis: quoted from those standards as widely reproduced.
DIN22101_C_TABLE = (
    (80.0, 1.92),
    (100.0, 1.78),
    (150.0, 1.58),
    (200.0, 1.45),
    (300.0, 1.31),
    (400.0, 1.25),
    (500.0, 1.20),
    (600.0, 1.17),
    (700.0, 1.14),
    (800.0, 1.12),
    (900.0, 1.10),
    (1000.0, 1.09),
    (1500.0, 1.06),
    (2000.0, 1.05),
    (2500.0, 1.04),
    (5000.0, 1.03),
)


# --------------------------------------------------------------------------------------
# Gravity (4.60)
# --------------------------------------------------------------------------------------


def gravity_force_N(mass_kg, slope_angle_rad, g_m_s2=G_M_S2):
    """Component of an element's weight along the belt, eq 4.60: ``F_g = M g sin(theta)``.

    RHS-safe.

    Parameters
    ----------
    mass_kg : float or array or casadi symbol
        Physical mass of the element, belt plus bulk load (kg). Not the reduced
        mass of rotating parts: those add inertia but no weight (section 4.2.5).
    slope_angle_rad : float or array or casadi symbol
        Inclination of the element in the direction of belt travel (rad),
        positive when the belt rises.
    g_m_s2 : float
        Gravitational acceleration (m/s^2).

    Returns
    -------
    force_N
        Gravity force along the belt (N), positive when it opposes travel (uphill).
    """
    return mass_kg * g_m_s2 * m.sin(slope_angle_rad)


def gravity_force_from_rise_N(mass_kg, rise_m, length_m, g_m_s2=G_M_S2):
    """Eq 4.60 with ``sin(theta) = rise / length`` of a straight element.

    RHS-safe. Using the rise instead of an angle makes the sum over a flight exact:
    with ``M_i = q L_i`` the forces add up to ``q g H`` whatever the mesh.

    Parameters
    ----------
    mass_kg : float or array
        Physical mass of the element (kg).
    rise_m : float or array
        Height gained by the element in the direction of travel (m), negative
        for a decline.
    length_m : float or array
        Length of the element measured along the belt (m), ``> |rise_m|``.
    g_m_s2 : float
        Gravitational acceleration (m/s^2).

    Returns
    -------
    force_N
        Gravity force along the belt (N), positive uphill (opposing travel).
    """
    return mass_kg * g_m_s2 * rise_m / length_m


# --------------------------------------------------------------------------------------
# Velocity ramp (4.61) and the forces it switches on (4.62, 4.63, special)
# --------------------------------------------------------------------------------------


def ramp_blend(speed_m_s, ramp_speed_m_s=RAMP_SPEED_M_S, exponent=RAMP_EXPONENT):
    """Blend ``s(v) = |v|^n / (|v|^n + x_f^n)`` of the ramp, eq 4.61.

    RHS-safe. Written as ``u^n / (1 + u^n)`` with ``u = |v|/x_f`` so that it neither
    overflows at high speed nor divides by zero at rest. For ``n >= 2`` the
    derivative at ``v = 0`` is 0 (``n u^(n-1)`` vanishes), also in CasADi.

    Parameters
    ----------
    speed_m_s : float or array or casadi symbol
        Belt speed at the node (m/s).
    ramp_speed_m_s : float
        Ramp speed ``x_f`` (m/s); ``s(x_f) = 1/2``.
    exponent : float
        Sharpness ``n`` of the corner, ``>= 2``.

    Returns
    -------
    blend
        ``s`` in [0, 1) (dimensionless).
    """
    u_n = (m.fabs(speed_m_s) / ramp_speed_m_s) ** exponent
    return u_n / (1.0 + u_n)


def velocity_ramp(speed_m_s, ramp_speed_m_s=RAMP_SPEED_M_S, exponent=RAMP_EXPONENT):
    """Velocity ramp factor of drag forces, eq 4.61 (form of physics-notes section 4).

    ``R(v) = (v / x_f) (1 - s(v)) + sign(v) s(v)``. RHS-safe.

    ``R`` is odd, ``R(0) = 0``, ``R(x_f) = 1`` exactly, and ``R -> sign(v)`` above
    ``x_f`` (``|R(2 x_f) - 1| < 1e-6`` for n = 20). It rises monotonically on
    ``[0, x_f]``; just above ``x_f`` it overshoots 1 by at most about 1.4 %
    (``R = 1 + (u - 1)/(1 + u^n)``, largest near ``u = 1.07`` for n = 20) and decays to
    1 again, so it is not monotone on the whole of ``[0, 2 x_f]``. The extracted eq 4.61
    is garbled; this is the continuous form of the physics notes.

    Parameters
    ----------
    speed_m_s : float or array or casadi symbol
        Belt speed at the node (m/s).
    ramp_speed_m_s : float
        Ramp speed ``x_f`` (m/s), thesis default 0.1.
    exponent : float
        Sharpness ``n``, thesis default 20, ``>= 2``.

    Returns
    -------
    ramp
        Signed ramp factor (dimensionless), in about [-1.015, 1.015].
    """
    s = ramp_blend(speed_m_s, ramp_speed_m_s, exponent)
    return (speed_m_s / ramp_speed_m_s) * (1.0 - s) + m.sign(speed_m_s) * s


def ramped_force_N(force_N, speed_m_s, ramp_speed_m_s=RAMP_SPEED_M_S, exponent=RAMP_EXPONENT):
    """A drag of full-speed magnitude ``force_N`` switched on by the ramp: ``R(v) F``.

    RHS-safe. This is how the thesis applies every drag force (text after eq 4.62).

    Parameters
    ----------
    force_N : float or array or casadi symbol
        Magnitude of the drag at running speed (N), ``>= 0``.
    speed_m_s : float or array or casadi symbol
        Belt speed at the node (m/s).
    ramp_speed_m_s, exponent : float
        Ramp parameters ``x_f`` (m/s) and ``n``, see :func:`velocity_ramp`.

    Returns
    -------
    force_N
        Signed drag (N), same sign as the speed, to be subtracted in the node equation.
    """
    return velocity_ramp(speed_m_s, ramp_speed_m_s, exponent) * force_N


def flexure_force_weight_fraction_N(weight_N, weight_fraction):
    """Flexure drag as a fraction of the supported weight (the thesis's implementation).

    The thesis "portrays the flexure as a full-weight percentage" (text before eq 4.61).
    RHS-safe.

    Parameters
    ----------
    weight_N : float or array or casadi symbol
        Weight of belt and bulk load carried by the element (N).
    weight_fraction : float
        Flexure drag per unit weight (dimensionless), e.g. 0.01 for 1 %.

    Returns
    -------
    force_N
        Full-speed flexure drag magnitude (N).
    """
    return weight_fraction * weight_N


def sag_ratio(tension_N, line_weight_N_m, idler_spacing_m, max_sag_ratio=0.1):
    """Static sag ratio ``h = delta / a = q a / (8 T)`` between idlers (eq 4.1).

    RHS-safe. Tension is floored at the value that gives ``max_sag_ratio``: the
    parabola is meaningless for a slack belt, and the floor keeps the expression
    finite for ``T <= 0``.

    Parameters
    ----------
    tension_N : float or array or casadi symbol
        Belt tension (N).
    line_weight_N_m : float
        Weight per metre of belt plus bulk load, ``q g`` (N/m).
    idler_spacing_m : float
        Idler spacing ``a`` (m).
    max_sag_ratio : float
        Cap on the sag ratio (dimensionless).

    Returns
    -------
    ratio
        Sag ratio (dimensionless).
    """
    q_a = line_weight_N_m * idler_spacing_m
    tension_floor_N = q_a / (8.0 * max_sag_ratio)
    return q_a / (8.0 * m.fmax(tension_N, tension_floor_N))


def flexure_force_from_tension_N(
    tension_N,
    line_weight_N_m,
    element_length_m,
    idler_spacing_m,
    weight_fraction_at_reference,
    reference_sag_ratio=0.01,
    max_sag_ratio=0.1,
):
    """Flexure drag ``F_Flex(T)`` of eq 4.62 as a function of belt tension.

    The thesis says flexure "is common to express as a function of the tension" but
    gives no formula; it implements a percentage of weight. Assumed form: the
    flexure loss of belt and bulk per idler spacing is proportional to the static
    sag ratio ``h(T) = q a / (8 T)`` (a belt that sags more is bent more between
    idlers), normalised so that at ``reference_sag_ratio`` it equals the thesis's
    weight fraction::

        F_Flex(T) = c_ref * (q Le) * h(T) / h_ref

    The default ``h_ref = 0.01`` is the 1 % sag ratio common in design (DIN 22101).
    RHS-safe.

    Parameters
    ----------
    tension_N : float or array or casadi symbol
        Belt tension in the element (N).
    line_weight_N_m : float
        Weight per metre of belt plus bulk load ``q g`` (N/m).
    element_length_m : float
        Element length ``Le`` (m).
    idler_spacing_m : float
        Idler spacing ``a`` (m).
    weight_fraction_at_reference : float
        Flexure drag per unit supported weight at the reference sag ratio
        (dimensionless); to be calibrated (e.g. on running torque, section 5.2).
    reference_sag_ratio : float
        Sag ratio at which the weight fraction applies (dimensionless).
    max_sag_ratio : float
        Cap on the sag ratio for slack belt (dimensionless), see :func:`sag_ratio`.

    Returns
    -------
    force_N
        Full-speed flexure drag magnitude of the element (N).
    """
    weight_N = line_weight_N_m * element_length_m
    h = sag_ratio(tension_N, line_weight_N_m, idler_spacing_m, max_sag_ratio)
    return weight_fraction_at_reference * weight_N * h / reference_sag_ratio


def flexure_drag_N(
    speed_m_s, flexure_force_N, ramp_speed_m_s=RAMP_SPEED_M_S, exponent=RAMP_EXPONENT
):
    """Flexure drag at the node, eq 4.62: ``F = R(v) F_Flex(T)``.

    RHS-safe.

    Parameters
    ----------
    speed_m_s : float or array or casadi symbol
        Belt speed at the node (m/s).
    flexure_force_N : float or array or casadi symbol
        Full-speed flexure drag magnitude (N), from
        :func:`flexure_force_from_tension_N` or :func:`flexure_force_weight_fraction_N`.
    ramp_speed_m_s, exponent : float
        Ramp parameters, see :func:`velocity_ramp`.

    Returns
    -------
    force_N
        Signed flexure drag (N), sign of the speed.
    """
    return ramped_force_N(flexure_force_N, speed_m_s, ramp_speed_m_s, exponent)


def irr_velocity_factor(speed_m_s, reference_speed_m_s=5.0, slope_s_per_m=0.02,
                        breakaway_share=0.9):
    """Speed factor of indentation rolling resistance, eq 4.63, referred to any speed.

    The thesis fits ``F_IRR(v) = (0.02 |v| + 0.9) F_IRR(5 m/s)`` for ``|v| > 0`` to the
    Maxwell model of its Ø125 mm, 17-profile roll at 0-5 m/s (Fig. 4.8). The line is a
    property of the cover and the roll, in absolute speed; an IRR known at another
    speed ``v_ref`` (the Maxwell model evaluated there) is carried to ``v`` by the ratio
    of the line at the two speeds::

        F_IRR(v) = F_IRR(v_ref) (0.02 |v| + 0.9) / (0.02 v_ref + 0.9)

    which is eq 4.63 itself for ``v_ref = 5 m/s``. (Rescaling the slope so that the
    breakaway share is 90 % of the drag at ``v_ref`` would instead make the rise from
    2 to 5 m/s depend on the reference chosen; the thesis's line does not.) The factor
    jumps from 0 to ``breakaway_share / (slope v_ref + breakaway_share)`` at rest:
    multiply by :func:`velocity_ramp` for a continuous signed force. RHS-safe.

    Parameters
    ----------
    speed_m_s : float or array or casadi symbol
        Belt speed (m/s).
    reference_speed_m_s : float, default 5.0
        Speed at which the IRR it multiplies was computed (m/s), ``> 0``.
    slope_s_per_m : float, default 0.02
        Slope of the line per unit of ``F_IRR(5 m/s)`` (s/m), eq 4.63.
    breakaway_share : float, default 0.9
        Intercept of the line, the drag as ``v -> 0+`` per unit of ``F_IRR(5 m/s)``
        (dimensionless), eq 4.63.

    Returns
    -------
    factor
        ``F_IRR(v) / F_IRR(v_ref)`` (dimensionless), 1 at the reference speed.
    """
    at_reference = slope_s_per_m * reference_speed_m_s + breakaway_share
    return (slope_s_per_m * m.fabs(speed_m_s) + breakaway_share) / at_reference


def special_resistance_N(
    force_N, speed_m_s, ramp_speed_m_s=RAMP_SPEED_M_S, exponent=RAMP_EXPONENT
):
    """A special (point) resistance: constant magnitude switched on by the ramp.

    Belt scrapers, skirt plates, a seized idler, load acceleration at the feed
    (section 4.2.6, "Special Resistances"). The force acts at one node;
    ``R(v) F`` with eq 4.61 so that it vanishes at rest. RHS-safe.

    Parameters
    ----------
    force_N : float
        Magnitude of the resistance at running speed (N), e.g. a scraper's
        ``A p mu`` after DIN 22101.
    speed_m_s : float or array or casadi symbol
        Belt speed at the node where it acts (m/s).
    ramp_speed_m_s, exponent : float
        Ramp parameters, see :func:`velocity_ramp`.

    Returns
    -------
    force_N
        Signed resistance (N), sign of the speed.
    """
    return ramped_force_N(force_N, speed_m_s, ramp_speed_m_s, exponent)


# --------------------------------------------------------------------------------------
# Rim drag (4.64-4.72)
# --------------------------------------------------------------------------------------


def roll_angular_speed_rad_s(speed_m_s, roll_diameter_m):
    """Angular speed of an idler roll driven by the belt without slip, ``2 v / D``.

    RHS-safe.

    Parameters
    ----------
    speed_m_s : float or array or casadi symbol
        Belt speed (m/s).
    roll_diameter_m : float
        Roll shell diameter ``D`` (m).

    Returns
    -------
    angular_speed_rad_s
        Roll angular speed (rad/s).
    """
    return 2.0 * speed_m_s / roll_diameter_m


def dynamic_viscosity_Pa_s(kinematic_viscosity_m2_s, density_kg_m3):
    """Dynamic from kinematic viscosity, eq 4.67: ``nu_d = nu_k rho``.

    Parameters
    ----------
    kinematic_viscosity_m2_s : float or array
        Kinematic viscosity (m^2/s); 1 cSt = 1e-6 m^2/s.
    density_kg_m3 : float
        Lubricant density (kg/m^3).

    Returns
    -------
    viscosity_Pa_s
        Dynamic viscosity (Pa s).
    """
    return kinematic_viscosity_m2_s * density_kg_m3


def walther_kinematic_viscosity_m2_s(temperature_C, viscosity_40C_m2_s, viscosity_100C_m2_s):
    """Kinematic viscosity of a mineral oil at a temperature (Walther, ASTM D341).

    ``log10(log10(nu + 0.7)) = A - B log10(T)`` with ``nu`` in cSt and ``T`` in K, fitted
    through the two catalogue values at 40 and 100 degC (the units of the empirical
    relation; converted inside). Not in the thesis; it gives the grease base-oil
    viscosity at the bearing or seal temperature that eqs 4.64-4.67 need, the
    dependence behind the thesis's temperature tests (Figs 4.10-4.12).

    Parameters
    ----------
    temperature_C : float or array
        Lubricant temperature (degC).
    viscosity_40C_m2_s, viscosity_100C_m2_s : float
        Kinematic viscosity at 40 and 100 degC (m^2/s), e.g. ISO VG 100: 100e-6, ~11e-6.

    Returns
    -------
    viscosity_m2_s
        Kinematic viscosity at ``temperature_C`` (m^2/s).
    """
    def loglog(nu_m2_s):
        return math.log10(math.log10(nu_m2_s * 1.0e6 + 0.7))

    t40, t100 = math.log10(313.15), math.log10(373.15)
    slope = (loglog(viscosity_100C_m2_s) - loglog(viscosity_40C_m2_s)) / (t100 - t40)
    log_t = np.log10(np.asarray(temperature_C, dtype=float) + 273.15)
    nu_cSt = 10.0 ** (10.0 ** (loglog(viscosity_40C_m2_s) + slope * (log_t - t40))) - 0.7
    return nu_cSt * 1.0e-6


def _check_pairs(*seqs):
    lengths = {len(s) for s in seqs}
    if len(lengths) != 1 or 0 in lengths:
        raise ValueError("seal geometry lists must be non-empty and of equal length")


def labyrinth_moment_axial_N_m(
    viscosity_Pa_s,
    angular_speed_rad_s,
    overlap_lengths_m: Sequence[float],
    inner_radii_m: Sequence[float],
    outer_radii_m: Sequence[float],
):
    """Viscous moment of an axially aligned labyrinth seal, eq 4.64 (Wheeler).

    Each annular gap between a rotating and a fixed cylinder is Couette flow; the
    moment on the inner cylinder of radius ``R_{2m-1}`` in a gap to ``R_{2m}`` over an
    overlap length ``L`` is ``4 pi mu Omega L R_in^2 / (1 - (R_in/R_out)^2)``, summed
    over the gaps. Newtonian lubricant, end discs neglected (as in the thesis).
    One seal (one end of the roll).

    Parameters
    ----------
    viscosity_Pa_s : float or array or casadi symbol
        Dynamic viscosity of the grease in the labyrinth (Pa s).
    angular_speed_rad_s : float or array or casadi symbol
        Roll angular speed ``Omega`` (rad/s).
    overlap_lengths_m : sequence of float
        Axial length of each annular gap ``L_{2m-1,2m}`` (m).
    inner_radii_m, outer_radii_m : sequence of float
        Radii ``R_{2m-1} < R_{2m}`` bounding each gap (m).

    Returns
    -------
    moment_N_m
        Resisting moment of the seal (N m), linear in viscosity and speed.
    """
    _check_pairs(overlap_lengths_m, inner_radii_m, outer_radii_m)
    geometry_m3 = 0.0
    for length, r_in, r_out in zip(overlap_lengths_m, inner_radii_m, outer_radii_m):
        if not 0.0 < r_in < r_out:
            raise ValueError("need 0 < inner radius < outer radius for every gap")
        geometry_m3 += length * r_in**2 / (1.0 - (r_in / r_out) ** 2)
    return 4.0 * math.pi * viscosity_Pa_s * angular_speed_rad_s * geometry_m3


def labyrinth_moment_radial_N_m(
    viscosity_Pa_s,
    angular_speed_rad_s,
    gaps_m: Sequence[float],
    inner_radii_m: Sequence[float],
    outer_radii_m: Sequence[float],
):
    """Viscous moment of a radially aligned labyrinth seal, eq 4.65 (Wheeler).

    Each gap is a pair of parallel annular discs a distance ``L`` apart, from
    ``R_{2m-1}`` to ``R_{2m}``; shear ``mu Omega r / L`` integrated over the annulus gives
    ``(pi mu Omega / 2) (R_out^4 - R_in^4) / L``, summed over the gaps. One seal.

    Parameters
    ----------
    viscosity_Pa_s : float or array or casadi symbol
        Dynamic viscosity of the grease (Pa s).
    angular_speed_rad_s : float or array or casadi symbol
        Roll angular speed (rad/s).
    gaps_m : sequence of float
        Axial clearance ``L_{2m-1,2m}`` between the discs of each gap (m).
    inner_radii_m, outer_radii_m : sequence of float
        Inner and outer radius of each annular gap (m).

    Returns
    -------
    moment_N_m
        Resisting moment of the seal (N m).
    """
    _check_pairs(gaps_m, inner_radii_m, outer_radii_m)
    geometry_m3 = 0.0
    for gap, r_in, r_out in zip(gaps_m, inner_radii_m, outer_radii_m):
        if not (gap > 0.0 and 0.0 <= r_in < r_out):
            raise ValueError("need gap > 0 and 0 <= inner radius < outer radius")
        geometry_m3 += (r_out**4 - r_in**4) / gap
    return 0.5 * math.pi * viscosity_Pa_s * angular_speed_rad_s * geometry_m3


def palmgren_no_load_moment_N_m(
    kinematic_viscosity_m2_s, angular_speed_rad_s, mean_diameter_m, f0=1.75
):
    """Palmgren's no-load bearing friction moment, eq 4.66.

    ``M0 = 1e-7 f0 (nu n)^(2/3) dm^3`` in N mm, with Palmgren's empirical units
    ``nu`` in cSt (mm^2/s), ``n`` in rpm and ``dm`` in mm: the inputs are converted to
    these inside. (The thesis's coefficient 0.1 is the same formula with ``dm`` in m
    and ``M0`` in N m.) Palmgren's formula holds for ``nu n >= 2000``; below it the
    moment is held at its value at ``nu n = 2000`` (Palmgren's own low-speed value is
    ``160e-7 f0 dm^3``; 2000^(2/3) = 158.7, 0.8 % lower, keeps it continuous).
    RHS-safe in the speed and viscosity.

    Parameters
    ----------
    kinematic_viscosity_m2_s : float or array or casadi symbol
        Kinematic viscosity of the lubricant (base oil) at operating temperature
        (m^2/s).
    angular_speed_rad_s : float or array or casadi symbol
        Bearing (roll) angular speed (rad/s); its magnitude is used.
    mean_diameter_m : float
        Bearing mean diameter ``dm = (d + D)/2`` (m).
    f0 : float
        Design factor, 1.5-2 for single-row deep-groove ball bearings (thesis);
        default the midpoint 1.75.

    Returns
    -------
    moment_N_m
        No-load friction moment of one bearing (N m).
    """
    nu_cSt = kinematic_viscosity_m2_s * 1.0e6
    n_rpm = m.fabs(angular_speed_rad_s) * 60.0 / (2.0 * math.pi)
    dm_mm = mean_diameter_m * 1.0e3
    nu_n = m.fmax(nu_cSt * n_rpm, 2000.0)
    moment_N_mm = 1.0e-7 * f0 * nu_n ** (2.0 / 3.0) * dm_mm**3
    return moment_N_mm * 1.0e-3


def palmgren_f1(radial_load_N, static_load_rating_N, f_factor=0.0008, static_load_factor=0.6):
    """Load factor ``f1 = f (0.6 F_r / C0)^0.55`` of eq 4.69.

    ``0.6 F_r`` is the static equivalent load the thesis uses for a purely radial
    load; ``f = 0.0008`` for 62-series, 0.0009 for 63-series deep-groove ball bearings
    (see ``PALMGREN_F_BY_SERIES``). Dimensionless, no unit conversion.

    Parameters
    ----------
    radial_load_N : float or array
        Radial load on the bearing ``F_r`` (N).
    static_load_rating_N : float
        Basic static load rating ``C0`` (N).
    f_factor : float
        Series factor ``f`` (dimensionless).
    static_load_factor : float
        Factor turning ``F_r`` into the static equivalent load (dimensionless).

    Returns
    -------
    f1
        Load factor (dimensionless).
    """
    p0_N = static_load_factor * m.fabs(radial_load_N)
    return f_factor * (p0_N / static_load_rating_N) ** 0.55


def palmgren_load_moment_N_m(
    radial_load_N, static_load_rating_N, mean_diameter_m, f_factor=0.0008
):
    """Palmgren's load-dependent bearing friction moment, eq 4.68: ``M1 = f1 F_r dm``.

    SI throughout (dimensionally consistent, no empirical units). ``M1`` grows as
    ``F_r^1.55``.

    Parameters
    ----------
    radial_load_N : float or array
        Radial load on the bearing ``F_r`` (N); the thesis's ``P1`` for pure radial load.
    static_load_rating_N : float
        Basic static load rating ``C0`` (N).
    mean_diameter_m : float
        Bearing mean diameter (m).
    f_factor : float
        Series factor ``f`` of eq 4.69.

    Returns
    -------
    moment_N_m
        Load-dependent friction moment of one bearing (N m).
    """
    f1 = palmgren_f1(radial_load_N, static_load_rating_N, f_factor)
    return f1 * m.fabs(radial_load_N) * mean_diameter_m


def bearing_friction_moment_N_m(
    kinematic_viscosity_m2_s,
    angular_speed_rad_s,
    radial_load_N,
    mean_diameter_m,
    static_load_rating_N,
    f0=1.75,
    f_factor=0.0008,
):
    """Total bearing friction moment, eq 4.70: ``M_brg = M0 + M1``.

    Parameters
    ----------
    kinematic_viscosity_m2_s : float or array
        Lubricant kinematic viscosity (m^2/s).
    angular_speed_rad_s : float or array
        Bearing angular speed (rad/s).
    radial_load_N : float or array
        Radial load on this bearing (N).
    mean_diameter_m : float
        Bearing mean diameter (m).
    static_load_rating_N : float
        Basic static load rating ``C0`` (N).
    f0, f_factor : float
        Palmgren factors, see :func:`palmgren_no_load_moment_N_m` and :func:`palmgren_f1`.

    Returns
    -------
    moment_N_m
        Friction moment of one bearing (N m).
    """
    m0 = palmgren_no_load_moment_N_m(
        kinematic_viscosity_m2_s, angular_speed_rad_s, mean_diameter_m, f0
    )
    m1 = palmgren_load_moment_N_m(radial_load_N, static_load_rating_N, mean_diameter_m, f_factor)
    return m0 + m1


def lip_seal_drag_N(seal_diameter_m, roll_diameter_m):
    """Rim drag of the contact lip seals, eq 4.71 (Wheeler's fit to SKF data).

    Read from the garbled extraction as ``F_ls = 0.3 exp(25 d_ls) / (pi D)`` with
    ``d_ls`` and ``D`` in metres: ``0.3 exp(25 d_ls)`` is then the energy the seals
    dissipate per revolution (J) and dividing by the circumference ``pi D`` gives the
    force at the belt line. Taken as the drag of the roll's seals together, because
    eq 4.72 adds it once while doubling the bearing and labyrinth terms. Plausibility:
    for ``d_ls`` = 25 mm it implies a moment of 0.089 N m, the order of magnitude of
    SKF's seal-moment model for two small contact seals (a few 1e-2 N m each). An
    approximation, independent of speed, as the thesis warns.

    Parameters
    ----------
    seal_diameter_m : float
        Lip seal (counterface) diameter ``d_ls`` (m).
    roll_diameter_m : float
        Roll shell diameter ``D`` (m).

    Returns
    -------
    force_N
        Lip seal drag at the belt line (N).
    """
    return 0.3 * math.exp(25.0 * seal_diameter_m) / (math.pi * roll_diameter_m)


def moment_to_belt_force_N(moment_N_m, roll_radius_m):
    """Force at the belt line equivalent to a resisting moment on a roll: ``F = M / R``.

    RHS-safe.

    Parameters
    ----------
    moment_N_m : float or array or casadi symbol
        Resisting moment about the roll axis (N m).
    roll_radius_m : float
        Roll shell radius (m).

    Returns
    -------
    force_N
        Tangential force at the belt line (N).
    """
    return moment_N_m / roll_radius_m


def rim_drag_force_N(
    labyrinth_moment_N_m,
    bearing_moment_N_m,
    roll_diameter_m,
    lip_seal_force_N=0.0,
    bearings_per_roll=2,
):
    """Total rim drag of an idler roll, eq 4.72: ``F = 4 (M_lab + M_brg) / D + F_ls``.

    ``4/D`` is two bearing-and-seal ends, each moment turned into a force at radius
    ``D/2``; ``bearings_per_roll`` generalises the 2. RHS-safe.

    Parameters
    ----------
    labyrinth_moment_N_m : float or array or casadi symbol
        Labyrinth moment of one end (N m), eq 4.64 or 4.65.
    bearing_moment_N_m : float or array or casadi symbol
        Friction moment of one bearing (N m), eq 4.70.
    roll_diameter_m : float
        Roll shell diameter ``D`` (m).
    lip_seal_force_N : float
        Lip seal drag of the roll (N), eq 4.71; 0 if the roll has none.
    bearings_per_roll : int
        Number of bearing-and-seal ends.

    Returns
    -------
    force_N
        Rim drag of the roll at the belt line (N).
    """
    per_end_N_m = labyrinth_moment_N_m + bearing_moment_N_m
    return bearings_per_roll * moment_to_belt_force_N(per_end_N_m, 0.5 * roll_diameter_m) + (
        lip_seal_force_N
    )


def idler_rim_drag_N(
    speed_m_s,
    roll_diameter_m,
    roll_load_N,
    *,
    bearing_mean_diameter_m,
    bearing_static_rating_N,
    oil_kinematic_viscosity_m2_s,
    labyrinth_viscosity_Pa_s,
    labyrinth_lengths_m: Sequence[float],
    labyrinth_inner_radii_m: Sequence[float],
    labyrinth_outer_radii_m: Sequence[float],
    labyrinth_arrangement="axial",
    lip_seal_diameter_m=None,
    f0=1.75,
    f_factor=0.0008,
    bearings_per_roll=2,
):
    """Rim drag of one idler roll from its parts, eqs 4.64-4.72 combined.

    The roll load is shared equally by the bearings. Speed enters through the roll's
    angular speed ``2 v / D``; the result is a magnitude (apply :func:`velocity_ramp`
    for the dynamic model). Viscosities are those at the operating temperature of
    the seal and bearing (the thesis finds the bearing runs hotter than its seal,
    Figs 4.11-4.12; pass the two viscosities accordingly).

    Parameters
    ----------
    speed_m_s : float or array
        Belt speed (m/s).
    roll_diameter_m : float
        Roll shell diameter (m).
    roll_load_N : float or array
        Radial load on the roll (N).
    bearing_mean_diameter_m : float
        Bearing mean diameter (m).
    bearing_static_rating_N : float
        Bearing basic static load rating ``C0`` (N).
    oil_kinematic_viscosity_m2_s : float
        Kinematic viscosity of the bearing lubricant's oil (m^2/s).
    labyrinth_viscosity_Pa_s : float
        Dynamic viscosity of the grease in the labyrinth (Pa s).
    labyrinth_lengths_m : sequence of float
        Overlap lengths (axial) or disc gaps (radial) of each labyrinth gap (m).
    labyrinth_inner_radii_m, labyrinth_outer_radii_m : sequence of float
        Radii bounding each gap (m).
    labyrinth_arrangement : {"axial", "radial"}
        Seal configuration (Fig. 4.9).
    lip_seal_diameter_m : float or None
        Lip seal diameter (m); None for a roll without contact lip seals.
    f0, f_factor : float
        Palmgren factors.
    bearings_per_roll : int
        Number of bearing-and-seal ends.

    Returns
    -------
    force_N
        Rim drag at the belt line (N).
    """
    omega_rad_s = roll_angular_speed_rad_s(m.fabs(speed_m_s), roll_diameter_m)
    if labyrinth_arrangement == "axial":
        lab_fn = labyrinth_moment_axial_N_m
    elif labyrinth_arrangement == "radial":
        lab_fn = labyrinth_moment_radial_N_m
    else:
        raise ValueError(
            f"labyrinth_arrangement must be 'axial' or 'radial', got {labyrinth_arrangement!r}"
        )
    m_lab = lab_fn(
        labyrinth_viscosity_Pa_s,
        omega_rad_s,
        labyrinth_lengths_m,
        labyrinth_inner_radii_m,
        labyrinth_outer_radii_m,
    )
    m_brg = bearing_friction_moment_N_m(
        oil_kinematic_viscosity_m2_s,
        omega_rad_s,
        roll_load_N / bearings_per_roll,
        bearing_mean_diameter_m,
        bearing_static_rating_N,
        f0,
        f_factor,
    )
    f_ls = 0.0
    if lip_seal_diameter_m is not None:
        f_ls = lip_seal_drag_N(lip_seal_diameter_m, roll_diameter_m)
    return rim_drag_force_N(m_lab, m_brg, roll_diameter_m, f_ls, bearings_per_roll)


def din22112_scaled_rim_drag_N(
    test_resistance_N,
    angular_speed_rad_s,
    roll_load_N=DIN22112_TEST_LOAD_N,
    viscosity_ratio=1.0,
    load_share=0.0,
    speed_exponent=2.0 / 3.0,
    load_exponent=1.55,
):
    """Rim drag scaled from a DIN 22112 running-resistance test (thesis Table 4.1).

    DIN 22112 measures a roll's running resistance at 250 N load, 650 rpm and
    20 degC. The thesis says the rim drag at other conditions follows from that value
    "using the above equations"; this function does so with the equations' scaling
    laws, splitting the measured value into a load-independent share ``1 - phi`` and a
    load-dependent share ``phi``::

        F = F_test [ (1 - phi) (k_nu n / 650 rpm)^a + phi (P / 250 N)^b ]

    * ``a = 2/3``: Palmgren's no-load moment ``M0 ~ (nu n)^(2/3)`` (eq 4.66), which
      dominates a lightly loaded idler bearing. Use ``a = 1`` when the viscous
      labyrinth (eqs 4.64-4.65, linear in ``nu Omega``) dominates.
    * ``k_nu = nu(T) / nu(20 degC)`` moves the viscous part with temperature, entering
      as the product ``nu n`` like eq 4.66.
    * ``b = 1.55``: ``M1 = f1 F_r dm`` with ``f1 ~ F_r^0.55`` (eqs 4.68-4.69).
    * ``phi``: share of the test value that is load dependent, e.g. ``M1/(M0+M1)`` from
      the Palmgren functions at the test condition (about 1 % for a 6204 at 125 N per
      bearing); default 0.
    * The lip-seal part (eq 4.71) is speed independent and is scaled as ``M0`` here:
      a simplification; split it off and add it unscaled if it is known.

    The speed ratio is computed in rpm because the standard states 650 rpm; the
    input is SI and converted inside. Returns the magnitude; the speed's sign is
    ignored.

    Parameters
    ----------
    test_resistance_N : float
        Running resistance measured under DIN 22112 conditions (N).
    angular_speed_rad_s : float or array
        Roll angular speed in operation (rad/s).
    roll_load_N : float or array
        Radial load on the roll in operation (N).
    viscosity_ratio : float
        Lubricant viscosity at operating temperature over that at 20 degC
        (dimensionless).
    load_share : float
        Load-dependent share ``phi`` of the test value (dimensionless, 0-1).
    speed_exponent, load_exponent : float
        Exponents ``a`` and ``b`` (dimensionless).

    Returns
    -------
    force_N
        Rim drag at the belt line in operation (N).
    """
    n_rpm = m.fabs(angular_speed_rad_s) * 60.0 / (2.0 * math.pi)
    speed_term = (viscosity_ratio * n_rpm / DIN22112_TEST_SPEED_RPM) ** speed_exponent
    load_term = (m.fabs(roll_load_N) / DIN22112_TEST_LOAD_N) ** load_exponent
    return test_resistance_N * ((1.0 - load_share) * speed_term + load_share * load_term)


# --------------------------------------------------------------------------------------
# Skew after CEMA (4.73-4.81)
# --------------------------------------------------------------------------------------


def cema_installation_misalignment_m(condition, bolt_spacing_m):
    """Installation misalignment ``Delta A_ei`` for a named condition, eq 4.74 + Table 4.3.

    ``Delta A_ei = Delta A / 2 + A_s tan(Delta a / 2)``, reading the garbled eq 4.74 with
    the half angle inside the tangent (``(A_s/2) tan(Delta a)`` differs by < 0.03 % at
    1.5 deg). Table 4.3 gives ``Delta A`` in mm and ``Delta a`` in degrees; converted to m
    and rad inside.

    Parameters
    ----------
    condition : str
        One of ``CEMA_INSTALLATION_MISALIGNMENT``: ``"steel_aligned"`` (0.25 deg),
        ``"steel_unaligned"`` (0.5 deg), ``"independent_footings"`` (0.75 deg),
        ``"difficult"`` (1.5 deg).
    bolt_spacing_m : float
        Distance ``A_s`` between the idler frame's mounting bolt holes (m).

    Returns
    -------
    misalignment_m
        Installation misalignment ``Delta A_ei`` (m).
    """
    try:
        offset_mm, angle_deg = CEMA_INSTALLATION_MISALIGNMENT[condition]
    except KeyError:
        known = ", ".join(sorted(CEMA_INSTALLATION_MISALIGNMENT))
        raise ValueError(f"unknown mounting condition {condition!r}; known: {known}") from None
    return 0.5 * offset_mm * 1.0e-3 + bolt_spacing_m * math.tan(0.5 * math.radians(angle_deg))


def cema_load_area_m2(throughput_t_h, speed_m_s, bulk_density_t_m3):
    """Cross-sectional area of the load on the belt, eq 4.76.

    ``A = Q / (3600 v rho)``; ``Q`` in t/h and ``rho`` in t/m^3 as in the thesis
    (their ratio is m^3/h, hence the 3600).

    Parameters
    ----------
    throughput_t_h : float
        Throughput (t/h).
    speed_m_s : float
        Belt speed (m/s).
    bulk_density_t_m3 : float
        Bulk density (t/m^3).

    Returns
    -------
    area_m2
        Load cross-section (m^2).
    """
    return throughput_t_h / (3600.0 * speed_m_s * bulk_density_t_m3)


def cema_wing_load_area_m2(
    belt_width_m, surcharge_radius, surcharge_chord, wing_contact_length, trough_angle_rad
):
    """Cross-section of the load above the wing rolls, eqs 4.77-4.78.

    ``A_wc = b^2 [ r_sch^2 (phi_c - sin phi_c cos phi_c)/2 + b_wmc^2 sin(beta) cos(beta) ]``,
    ``phi_c = asin(b_c / (2 r_sch))``: half the surcharge circle segment plus the two
    wing triangles. The thesis calls ``b_w, b_c, b_wmc`` dimensionless fractions; for
    eq 4.75 to give a length, ``A_wc`` must be an area, so here every length in the
    bracket is a fraction of the belt width and ``belt_width_m`` scales it (reading of
    the garbled extraction).

    Parameters
    ----------
    belt_width_m : float
        Belt width (m).
    surcharge_radius : float
        Radius of the surcharge arc, fraction of the belt width.
    surcharge_chord : float
        Chord of the surcharge arc ``b_c``, fraction of the belt width, ``<= 2 r_sch``.
    wing_contact_length : float
        Length of a wing roll in contact with the material ``b_wmc``, fraction of belt
        width.
    trough_angle_rad : float
        Troughing angle ``beta`` (rad).

    Returns
    -------
    area_m2
        Load cross-section above the wing rolls (m^2).
    """
    phi_c = math.asin(surcharge_chord / (2.0 * surcharge_radius))
    segment = surcharge_radius**2 * (phi_c - math.sin(phi_c) * math.cos(phi_c)) / 2.0
    wings = wing_contact_length**2 * math.sin(trough_angle_rad) * math.cos(trough_angle_rad)
    return belt_width_m**2 * (segment + wings)


def cema_tilt_misalignment_m(
    wing_load_area_m2, load_area_m2, bolt_centres_m, tilt_ratio, trough_angle_rad
):
    """Misalignment from idler tilt, eq 4.75: ``Delta A_et = 2 A_wc A_a a_it tan(beta) / A``.

    CEMA 6th edition treats tilt drag as negligible for precision framework
    installed with proper aligning; pass ``tilt_ratio = 0`` then.

    Parameters
    ----------
    wing_load_area_m2 : float
        Load cross-section above the wing rolls ``A_wc`` (m^2).
    load_area_m2 : float
        Total load cross-section ``A`` (m^2).
    bolt_centres_m : float
        Idler mounting bolt centres ``A_a`` (m).
    tilt_ratio : float
        Forward tilt ``a_it`` (m per m, the tangent of the tilt angle).
    trough_angle_rad : float
        Troughing angle ``beta`` (rad).

    Returns
    -------
    misalignment_m
        Tilt misalignment ``Delta A_et`` (m).
    """
    return (
        2.0 * wing_load_area_m2 * bolt_centres_m * tilt_ratio * math.tan(trough_angle_rad)
        / load_area_m2
    )


def cema_effective_misalignment_m(
    installation_m, manufacturing_m=CEMA_MANUFACTURING_MISALIGNMENT_M, tilt_m=0.0
):
    """Effective misalignment, eq 4.73: ``Delta A_e = Delta A_ei + Delta A_em + Delta A_et``.

    Parameters
    ----------
    installation_m : float
        Installation misalignment (m), e.g. :func:`cema_installation_misalignment_m`.
    manufacturing_m : float
        Manufacturing misalignment (m); CEMA's default 2.5 mm.
    tilt_m : float
        Tilt misalignment (m), :func:`cema_tilt_misalignment_m`; 0 by default.

    Returns
    -------
    misalignment_m
        Effective misalignment (m).
    """
    return installation_m + manufacturing_m + tilt_m


def cema_skew_resistance_N(
    length_m,
    belt_weight_N_m,
    load_weight_N_m,
    effective_misalignment_m,
    bolt_spacing_m,
    belt_idler_friction,
    r_rim=1.0,
):
    """Tension loss from idler misalignment (skew), eqs 4.79-4.81 after CEMA.

    ``a_im = Delta A_e / A_s`` (4.79), ``C_im = C_bi a_im`` (4.80),
    ``Delta T = C_im L (W_b + W_m) R_rim`` (4.81). SI: weights per metre in N/m (CEMA's
    lbf/ft formula is dimensionally homogeneous). RHS-safe in the weights and length.

    Parameters
    ----------
    length_m : float or array
        Conveyor (or element) length ``L`` (m).
    belt_weight_N_m : float or array
        Belt weight per metre ``W_b`` (N/m).
    load_weight_N_m : float or array or casadi symbol
        Bulk material weight per metre ``W_m`` (N/m).
    effective_misalignment_m : float
        ``Delta A_e`` (m), :func:`cema_effective_misalignment_m`.
    bolt_spacing_m : float
        Bolt hole spacing ``A_s`` (m).
    belt_idler_friction : float
        Sliding friction coefficient between belt cover and roll shell ``C_bi``
        (dimensionless); no default because the thesis gives none.
    r_rim : float
        CEMA 7th-edition modifying factor, 1 for standard installations.

    Returns
    -------
    force_N
        Full-speed skew resistance (N); apply :func:`velocity_ramp` for starting.
    """
    a_im = effective_misalignment_m / bolt_spacing_m
    c_im = belt_idler_friction * a_im
    return c_im * length_m * (belt_weight_N_m + load_weight_N_m) * r_rim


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


# --------------------------------------------------------------------------------------
# Lumped DIN 22101 resistances
# --------------------------------------------------------------------------------------


def din22101_strand_main_resistance_N(
    length_m,
    idler_mass_kg_m,
    belt_mass_kg_m,
    load_mass_kg_m=0.0,
    incline_rad=0.0,
    friction_factor=0.02,
    g_m_s2=G_M_S2,
):
    """DIN 22101 main resistance of one strand: ``f L g [q_R + (q_B + q_G) cos(delta)]``.

    For distributing the lumped main resistance over a strand's elements. Summing
    the carry and return strands of the same flight gives
    :func:`din22101_main_resistance_N`. RHS-safe.

    Parameters
    ----------
    length_m : float or array
        Strand (or element) length (m).
    idler_mass_kg_m : float
        Rotating idler mass per metre of that strand ``q_RO`` or ``q_RU`` (kg/m).
    belt_mass_kg_m : float
        Belt mass per metre ``q_B`` (kg/m).
    load_mass_kg_m : float or array or casadi symbol
        Bulk load mass per metre ``q_G`` (kg/m); 0 on the return strand.
    incline_rad : float
        Inclination ``delta`` (rad).
    friction_factor : float
        Fictitious friction factor ``f`` (dimensionless), see
        :func:`din22101_main_resistance_N`.
    g_m_s2 : float
        Gravitational acceleration (m/s^2).

    Returns
    -------
    force_N
        Main resistance of the strand (N), a magnitude.
    """
    return (
        friction_factor
        * length_m
        * g_m_s2
        * (idler_mass_kg_m + (belt_mass_kg_m + load_mass_kg_m) * m.cos(incline_rad))
    )


def din22101_main_resistance_N(
    length_m,
    carry_idler_mass_kg_m,
    return_idler_mass_kg_m,
    belt_mass_kg_m,
    load_mass_kg_m,
    incline_rad=0.0,
    friction_factor=0.02,
    g_m_s2=G_M_S2,
):
    """Lumped DIN 22101 main (primary) resistance of a flight.

    ``F_H = f L g [q_RO + q_RU + (2 q_B + q_G) cos(delta)]``. The fictitious friction
    factor ``f`` lumps idler rolling, indentation and flexure resistance; 0.020 is
    DIN 22101's standard value for normal installations (good alignment, 3-roll
    troughs, belt speeds about 5 m/s, ambient around 20 degC); lower values for
    well-aligned long, heavily loaded conveyors, higher for poor conditions, cold
    or underground. A steady-state value: for starting, apply :func:`velocity_ramp`.
    RHS-safe.

    Parameters
    ----------
    length_m : float
        Flight length (m).
    carry_idler_mass_kg_m, return_idler_mass_kg_m : float
        Rotating idler mass per metre, carry ``q_RO`` and return ``q_RU`` (kg/m).
    belt_mass_kg_m : float
        Belt mass per metre ``q_B`` (kg/m).
    load_mass_kg_m : float or array or casadi symbol
        Bulk load mass per metre ``q_G`` (kg/m).
    incline_rad : float
        Flight inclination ``delta`` (rad).
    friction_factor : float
        Fictitious friction factor ``f`` (dimensionless), default 0.02.
    g_m_s2 : float
        Gravitational acceleration (m/s^2).

    Returns
    -------
    force_N
        Main resistance ``F_H`` (N).
    """
    carry = din22101_strand_main_resistance_N(
        length_m, carry_idler_mass_kg_m, belt_mass_kg_m, load_mass_kg_m,
        incline_rad, friction_factor, g_m_s2,
    )
    ret = din22101_strand_main_resistance_N(
        length_m, return_idler_mass_kg_m, belt_mass_kg_m, 0.0,
        incline_rad, friction_factor, g_m_s2,
    )
    return carry + ret


def din22101_coefficient_C(length_m):
    """Secondary-resistance coefficient ``C(L)`` of DIN 22101, ``F_H + F_N = C F_H``.

    Interpolated linearly in ``log L`` in the all-inclusive table of DIN 22101:1982
    and ISO 5048:1989 (``DIN22101_C_TABLE``), which is stated for ``L >= 80 m``;
    shorter conveyors raise ``ValueError`` (compute their secondary resistances
    individually or give ``C`` yourself). Above 5000 m the table's last value 1.03 is
    returned. Not from the thesis.

    Parameters
    ----------
    length_m : float
        Conveyor length (m).

    Returns
    -------
    C
        Coefficient (dimensionless), ``> 1``.
    """
    table = DIN22101_C_TABLE
    if length_m < table[0][0]:
        raise ValueError(f"DIN 22101 coefficient C is tabulated for L >= 80 m, got {length_m} m")
    if length_m >= table[-1][0]:
        return table[-1][1]
    for (l0, c0), (l1, c1) in zip(table[:-1], table[1:]):
        if l0 <= length_m <= l1:
            w = math.log(length_m / l0) / math.log(l1 / l0)
            return c0 + w * (c1 - c0)
    raise AssertionError("unreachable: table covers the range")


def din22101_secondary_resistance_N(main_resistance_N, length_m=None, coefficient_C=None):
    """Lumped DIN 22101 secondary resistance ``F_N = (C - 1) F_H``.

    Parameters
    ----------
    main_resistance_N : float or array or casadi symbol
        Main resistance ``F_H`` (N).
    length_m : float, optional
        Conveyor length (m), to look ``C`` up with :func:`din22101_coefficient_C`.
    coefficient_C : float, optional
        User-given ``C`` (dimensionless); takes precedence over ``length_m``.

    Returns
    -------
    force_N
        Secondary resistance (N), at the head/tail and feed points in reality.
    """
    if coefficient_C is None:
        if length_m is None:
            raise ValueError("give length_m or coefficient_C")
        coefficient_C = din22101_coefficient_C(length_m)
    return (coefficient_C - 1.0) * main_resistance_N
