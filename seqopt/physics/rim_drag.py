"""Rim drag of idler rolls: labyrinth seals, bearings and lip seals (eqs 4.64-4.72).

Robinson (2016) section 4.2.6. The resisting moments of a roll's seals and bearings,
turned into a force at the belt line, from the roll's parts (Wheeler's labyrinth
moments, Palmgren's bearing moments, a lip-seal fit to SKF data) or scaled from a
DIN 22112 running-resistance test value (thesis Table 4.1).

Where a formula is empirical in other units (Palmgren: cSt, rpm, mm), the conversion
is done inside the function and said so in its docstring. Results are magnitudes; the
dynamic model switches them on with the velocity ramp (:mod:`seqopt.physics.ramp`).
Functions marked *RHS-safe* use only :mod:`seqopt.physics._math` and arithmetic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from seqopt.physics import _math as m

#: DIN 22112 standard test condition for idler running resistance (thesis Table 4.1):
#: radial load (N) and roll speed (rpm).
DIN22112_TEST_LOAD_N = 250.0
DIN22112_TEST_SPEED_RPM = 650.0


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

