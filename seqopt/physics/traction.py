"""Drive traction: point-contact drive wheels (thesis ch. 3) and pulley drives (eq. 4.89).

A point-contact drive is a rigid cylindrical wheel of radius ``R`` pressed into the
belt's bottom cover (thickness ``h``) over a width ``B``. The cover is a Winkler
foundation: the pressure at a point is the foundation modulus times the local strain
``w/h`` (eq. 3.3/3.11). A tractive force ``Q`` splits the contact into a stick zone of
half-length ``c`` and slip zones; ``Q`` reaches the sliding limit ``mu F`` when the stick
zone vanishes (eqs. 3.17-3.24). ``mu`` itself falls with load on a curved contact
(Golden, eqs. 3.25-3.36).

Conventions
-----------
* SI everywhere; the unit is in each name.
* ``x`` runs along the belt with the wheel axis at ``x = 0``; the static contact spans
  ``-a <= x <= a``.
* Tractions are magnitudes where a limit is concerned: the slip functions use ``|Q|``
  so that braking (negative traction) is treated like driving.
* Functions marked *symbolic-safe* use only :mod:`seqopt.physics._math` and operators,
  so they evaluate on floats, numpy arrays and CasADi SX/MX alike. The others are
  numpy only (they validate their input).

References
----------
Robinson, P. (2016). *Dynamics of Open and Closed Belt Conveyor Systems Incorporating
Multiple Drives*. PhD thesis, University of Newcastle. Chapter 3; eq. 4.89.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from seqopt.physics import _math


__all__ = [
    "contact_half_length_m",
    "normal_force_from_indentation_N",
    "indentation_from_normal_force_m",
    "pressure_johnson_Pa",
    "shear_traction_johnson_Pa",
    "traction_from_stick_half_length_N",
    "stick_half_length_m",
    "slip_fraction",
    "traction_from_slip_fraction_N",
    "GoldenCover",
    "golden_theta",
    "golden_effective_friction",
    "golden_modulus_from_effective_friction_Pa",
    "GOLDEN_COVER_CALIBRATED",
    "DriveContact",
    "force_governed_contact",
    "indentation_governed_contact",
    "euler_eytelwein_ratio",
    "max_pulley_traction_N",
]

# Relative tolerance on Q <= mu F before a traction is called an overload: round-off
# from a caller that computed Q = mu F must not raise.
_OVERLOAD_RTOL = 1e-9


# --------------------------------------------------------------------------------------
# Geometry and normal force of a cylindrical wheel on a Winkler cover (eqs. 3.10-3.16)
# --------------------------------------------------------------------------------------


def contact_half_length_m(indentation_m, wheel_radius_m):
    r"""Half-length of the contact of a cylinder indenting a flat belt (eq. 3.12).

    From the parabolic indentation profile :math:`w(x) = Z_0 - x^2/(2R)` (eq. 3.10),
    the contact ends where :math:`w = 0`: :math:`a = \sqrt{2 R Z_0}`. Symbolic-safe.

    Parameters
    ----------
    indentation_m : float or array or casadi
        Peak indentation :math:`Z_0` under the wheel axis [m].
    wheel_radius_m : float or array or casadi
        Wheel radius :math:`R_1` [m].

    Returns
    -------
    float or array or casadi
        Contact half-length :math:`a` [m].
    """
    return _math.sqrt(2.0 * wheel_radius_m * indentation_m)


def normal_force_from_indentation_N(
    indentation_m, wheel_radius_m, width_m, foundation_modulus_Pa, cover_thickness_m
):
    r"""Normal force of a wheel pressed a depth :math:`Z_0` into the cover (eqs. 3.13-3.16).

    Integrating the Winkler pressure :math:`p = (K_f/h)(Z_0 - x^2/2R)` over
    :math:`[-a, a]` and the width :math:`B` gives

    .. math:: F = \tfrac{4}{3} B \frac{K_f}{h} a Z_0
                = \tfrac{4}{3} B \frac{K_f}{h} \sqrt{2R}\, Z_0^{3/2}.

    (Eq. 3.15, :math:`F = 2B(K_f/h)[Z_0 a - a^3/(6R)]`, reduces to this with
    :math:`a^2 = 2RZ_0`.) Symbolic-safe.

    Parameters
    ----------
    indentation_m : float or array or casadi
        Peak indentation :math:`Z_0` [m].
    wheel_radius_m : float or array or casadi
        Wheel radius :math:`R_1` [m].
    width_m : float or array or casadi
        Contact width :math:`B` (wheel face width in contact) [m].
    foundation_modulus_Pa : float or array or casadi
        Foundation (cover compression) modulus :math:`K_f` [Pa].
    cover_thickness_m : float or array or casadi
        Cover thickness :math:`h` [m].

    Returns
    -------
    float or array or casadi
        Normal force :math:`F` [N].
    """
    a = contact_half_length_m(indentation_m, wheel_radius_m)
    return (4.0 / 3.0) * width_m * (foundation_modulus_Pa / cover_thickness_m) * a * indentation_m


def indentation_from_normal_force_m(
    normal_force_N, wheel_radius_m, width_m, foundation_modulus_Pa, cover_thickness_m
):
    r"""Peak indentation that carries a given normal force (inverse of eq. 3.16).

    .. math:: Z_0 = \left(\frac{3 F h}{4 B K_f \sqrt{2R}}\right)^{2/3}

    Symbolic-safe (uses a real power, so ``normal_force_N`` must be >= 0).

    Parameters
    ----------
    normal_force_N : float or array or casadi
        Normal force :math:`F` [N], >= 0.
    wheel_radius_m : float or array or casadi
        Wheel radius :math:`R_1` [m].
    width_m : float or array or casadi
        Contact width :math:`B` [m].
    foundation_modulus_Pa : float or array or casadi
        Foundation modulus :math:`K_f` [Pa].
    cover_thickness_m : float or array or casadi
        Cover thickness :math:`h` [m].

    Returns
    -------
    float or array or casadi
        Peak indentation :math:`Z_0` [m].
    """
    base = (3.0 * normal_force_N * cover_thickness_m) / (
        4.0 * width_m * foundation_modulus_Pa * _math.sqrt(2.0 * wheel_radius_m)
    )
    return base ** (2.0 / 3.0)


# --------------------------------------------------------------------------------------
# Johnson's static (parabolic, Winkler) pressure and shear distributions (3.11, 3.17-3.21)
# --------------------------------------------------------------------------------------


def pressure_johnson_Pa(
    x_m, indentation_m, wheel_radius_m, foundation_modulus_Pa, cover_thickness_m
):
    r"""Johnson's static contact pressure on a Winkler cover (eq. 3.11).

    .. math:: p(x) = \frac{K_f}{h}\left(Z_0 - \frac{x^2}{2R}\right),\quad |x| \le a

    and zero outside the contact. This is parabolic, not Hertzian (Hertz's elastic
    half-space gives a semi-ellipse); :math:`B\int p\,dx` equals
    :func:`normal_force_from_indentation_N`.

    Parameters
    ----------
    x_m : float or array
        Position along the belt from the wheel axis [m].
    indentation_m : float
        Peak indentation :math:`Z_0` [m].
    wheel_radius_m : float
        Wheel radius :math:`R_1` [m].
    foundation_modulus_Pa : float
        Foundation modulus :math:`K_f` [Pa].
    cover_thickness_m : float
        Cover thickness :math:`h` [m].

    Returns
    -------
    float or array
        Contact pressure [Pa].
    """
    x = np.asarray(x_m, dtype=float)
    w = indentation_m - x**2 / (2.0 * wheel_radius_m)
    return (foundation_modulus_Pa / cover_thickness_m) * np.maximum(w, 0.0)


def shear_traction_johnson_Pa(
    x_m,
    stick_half_length_m,
    indentation_m,
    wheel_radius_m,
    foundation_modulus_Pa,
    cover_thickness_m,
    mu,
):
    r"""Shear stress in the contact at incipient sliding, stick zone central (eqs. 3.17-3.21).

    Cattaneo-Mindlin superposition on the Winkler cover: the sliding traction
    :math:`q'(x) = \mu K_f (a^2 - x^2)/(2hR)` over :math:`|x| \le a` (eq. 3.20) minus the
    stick correction :math:`q''(x) = -\mu K_f (c^2 - x^2)/(2hR)` over :math:`|x| \le c`
    (eq. 3.21). :math:`B \int (q' + q'')\,dx` equals
    :func:`traction_from_stick_half_length_N`.

    Parameters
    ----------
    x_m : float or array
        Position from the wheel axis [m].
    stick_half_length_m : float
        Stick-zone half-length :math:`c`, :math:`0 \le c \le a` [m].
    indentation_m : float
        Peak indentation :math:`Z_0` [m].
    wheel_radius_m : float
        Wheel radius :math:`R_1` [m].
    foundation_modulus_Pa : float
        Foundation modulus :math:`K_f` [Pa].
    cover_thickness_m : float
        Cover thickness :math:`h` [m].
    mu : float
        Coefficient of friction [-].

    Returns
    -------
    float or array
        Shear stress on the belt surface [Pa].
    """
    x = np.asarray(x_m, dtype=float)
    a2 = 2.0 * wheel_radius_m * indentation_m
    c2 = stick_half_length_m**2
    scale = mu * foundation_modulus_Pa / (2.0 * cover_thickness_m * wheel_radius_m)
    q_slide = scale * np.maximum(a2 - x**2, 0.0)
    q_stick = scale * np.maximum(c2 - x**2, 0.0)
    return q_slide - q_stick


# --------------------------------------------------------------------------------------
# Stick zone, slip fraction and the sliding limit (eqs. 3.2, 3.22-3.24)
# --------------------------------------------------------------------------------------


def traction_from_stick_half_length_N(stick_half_length_m, half_length_m, normal_force_N, mu):
    r"""Tractive force carried with a stick zone of half-length :math:`c` (eq. 3.24).

    .. math:: Q = \frac{2}{3}\frac{\mu B K_f}{h R}(a^3 - c^3) = \mu F\left(1 - (c/a)^3\right)

    (the thesis writes eq. 3.24 per unit width; the second form uses eq. 3.16.)
    Symbolic-safe.

    Parameters
    ----------
    stick_half_length_m : float or array or casadi
        Stick-zone half-length :math:`c`, :math:`0 \le c \le a` [m].
    half_length_m : float or array or casadi
        Contact half-length :math:`a` [m].
    normal_force_N : float or array or casadi
        Normal force :math:`F` [N].
    mu : float or array or casadi
        Coefficient of friction (use the effective one where load-dependent) [-].

    Returns
    -------
    float or array or casadi
        Tractive force :math:`Q` [N].
    """
    ratio = stick_half_length_m / half_length_m
    return mu * normal_force_N * (1.0 - ratio**3)


def _load_ratio(traction_N, normal_force_N, mu, on_overload):
    """|Q|/(mu F) as a float array, raising or clipping above 1 as asked."""
    if on_overload not in ("raise", "saturate"):
        raise ValueError(f"on_overload must be 'raise' or 'saturate', not {on_overload!r}")
    limit = mu * np.asarray(normal_force_N, dtype=float)
    q = np.abs(np.asarray(traction_N, dtype=float))
    if np.any(limit <= 0.0):
        raise ValueError("mu * normal_force_N must be positive")
    u = q / limit
    if on_overload == "raise" and np.any(u > 1.0 + _OVERLOAD_RTOL):
        worst = float(np.max(u))
        raise ValueError(
            f"traction exceeds the sliding limit mu*F (|Q|/(mu F) = {worst:.4g} > 1): "
            "the contact slides fully; pass on_overload='saturate' to get slip fraction 1"
        )
    return np.minimum(u, 1.0)


def stick_half_length_m(traction_N, half_length_m, normal_force_N, mu, on_overload="raise"):
    r"""Stick-zone half-length carrying a traction :math:`Q` (eq. 3.24 inverted).

    .. math:: c = a\,(1 - |Q|/(\mu F))^{1/3}

    Parameters
    ----------
    traction_N : float or array
        Tractive force :math:`Q` [N]; its sign is ignored.
    half_length_m : float or array
        Contact half-length :math:`a` [m].
    normal_force_N : float or array
        Normal force :math:`F` [N], > 0.
    mu : float or array
        Coefficient of friction [-], > 0.
    on_overload : {'raise', 'saturate'}
        What to do when :math:`|Q| > \mu F` (no static solution: the contact slides).
        ``'raise'`` (default) raises ``ValueError``; ``'saturate'`` returns :math:`c = 0`.

    Returns
    -------
    float or array
        Stick-zone half-length :math:`c` [m].
    """
    u = _load_ratio(traction_N, normal_force_N, mu, on_overload)
    return np.asarray(half_length_m, dtype=float) * np.cbrt(1.0 - u)


def slip_fraction(traction_N, normal_force_N, mu, on_overload="raise"):
    r"""Slip fraction :math:`(a - c)/a` of a Winkler point contact (eq. 3.24).

    .. math:: s = 1 - \left(1 - \frac{|Q|}{\mu F}\right)^{1/3}

    It is 0 at :math:`Q = 0`, rises monotonically and reaches 1 (full sliding) at the
    traction limit :math:`Q = \mu F` (eq. 3.2). It does not depend on :math:`K_f`,
    :math:`h`, :math:`R` or :math:`B`. The same law holds with the stick zone at the leading
    edge (tractive rolling, section 3.3): a brush model on the parabolic pressure gives
    :math:`Q/(\mu F) = 1 - (1-s)^3` too.

    Parameters
    ----------
    traction_N : float or array
        Tractive force :math:`Q` [N]; its sign is ignored.
    normal_force_N : float or array
        Normal force :math:`F` [N], > 0.
    mu : float or array
        Coefficient of friction (the effective one where load-dependent) [-], > 0.
    on_overload : {'raise', 'saturate'}
        ``'raise'`` (default): ``ValueError`` when :math:`|Q| > \mu F` (the wheel cannot
        carry that traction: it slides). ``'saturate'``: return 1 there.

    Returns
    -------
    float or array
        Slip fraction in [0, 1] [-].
    """
    u = _load_ratio(traction_N, normal_force_N, mu, on_overload)
    return 1.0 - np.cbrt(1.0 - u)


def traction_from_slip_fraction_N(slip_fraction, normal_force_N, mu):
    r"""Traction carried at a given slip fraction (inverse of eq. 3.24).

    .. math:: Q = \mu F\left(1 - (1 - s)^3\right)

    A polynomial, so symbolic-safe and smooth.

    Parameters
    ----------
    slip_fraction : float or array or casadi
        Slip fraction :math:`s = (a-c)/a` in [0, 1] [-].
    normal_force_N : float or array or casadi
        Normal force :math:`F` [N].
    mu : float or array or casadi
        Coefficient of friction [-].

    Returns
    -------
    float or array or casadi
        Tractive force magnitude :math:`Q` [N].
    """
    stick = 1.0 - slip_fraction
    return mu * normal_force_N * (1.0 - stick * stick * stick)


# --------------------------------------------------------------------------------------
# Golden's load-dependent effective friction of a curved contact (eqs. 3.25-3.36)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GoldenCover:
    """Elastic constants of the belt cover as Golden's half-plane sees it (eqs. 3.26-3.27).

    Attributes
    ----------
    elastic_modulus_Pa : float
        Young's modulus :math:`E` of the cover [Pa].
    poisson_ratio : float
        Poisson's ratio :math:`\\nu`, in [0, 0.5) for any effect [-].
    """

    elastic_modulus_Pa: float
    poisson_ratio: float


def _atan(x):
    # _math has no arctangent; dispatch the same way it does.
    if _math._is_casadi(x):
        return _math._ca().atan(x)
    return np.arctan(x)


def golden_theta(mu, poisson_ratio):
    r"""Golden's exponent :math:`\theta` of the sliding-contact pressure (eqs. 3.26-3.36).

    With :math:`k_1 = 2(1-\nu^2)/E` (3.26), :math:`k_2 = (1+\nu)(1-2\nu)/E` (3.27) and
    :math:`g = -k_2\mu` (3.32), the thesis's corrected branch (3.36) is
    :math:`\theta = [\tan^{-1}(k_1/g) + \pi]/\pi \in [1/2, 1]`. Written here in the
    equivalent form :math:`\theta = 1/2 + \tan^{-1}(k_2\mu/k_1)/\pi`, which needs no
    division by :math:`g` and is continuous at :math:`\nu = 1/2` (:math:`\theta = 1/2`).
    :math:`k_2/k_1 = (1-2\nu)/(2(1-\nu))`, so :math:`E` drops out. Symbolic-safe.

    Parameters
    ----------
    mu : float or array or casadi
        Coulomb coefficient of friction of a flat contact (Table 3.1) [-], >= 0.
    poisson_ratio : float or array or casadi
        Poisson's ratio of the cover [-].

    Returns
    -------
    float or array or casadi
        :math:`\theta` [-].
    """
    k2_over_k1 = (1.0 - 2.0 * poisson_ratio) / (2.0 * (1.0 - poisson_ratio))
    return 0.5 + _atan(k2_over_k1 * mu) / np.pi


def golden_effective_friction(
    mu, normal_load_per_width_N_per_m, wheel_radius_m, elastic_modulus_Pa, poisson_ratio
):
    r"""Golden's load-dependent effective friction of a cylinder sliding on a cover (3.28-3.36).

    .. math::
        \mu_{eff} = \mu + \tfrac{4}{3} d_1 \gamma,\quad
        d_1 = \left(\frac{L k_1}{2\pi\theta(1-\theta) R}\right)^{1/2},\quad
        \gamma = 1 - 2\theta

    with :math:`\theta` from :func:`golden_theta` and :math:`L` the normal load per unit
    contact width. Since :math:`\theta \ge 1/2`, :math:`\gamma \le 0` and
    :math:`\mu_{eff}` falls as :math:`\sqrt{L/R}`: with load, and less for larger wheels
    (Figs. 3.13, 3.23).

    Re-derivation (the extracted equations are garbled): friction skews the pressure to
    :math:`P \propto (x-A)^\theta(B-x)^{1-\theta}` on a contact of length
    :math:`\ell = B - A = 2 R d_1` whose pressure centroid sits :math:`2\ell\gamma/3`
    from the axis; the normal pressure, tilted by the wheel's slope :math:`x/R`, then
    has a horizontal resultant :math:`-\tfrac{4}{3} d_1 |\gamma| L` that aids sliding.
    So :math:`d_1` is the contact half-length over the wheel radius, and :math:`L` must
    be a force per unit width (N/m) for :math:`d_1` to be dimensionless.

    The formula is unclamped: it turns negative for loads far beyond its range
    (:math:`d_1 \gg 1`, where the small-slope theory has long failed). Symbolic-safe.

    Parameters
    ----------
    mu : float or array or casadi
        Coulomb coefficient of friction of a flat contact (Table 3.1) [-].
    normal_load_per_width_N_per_m : float or array or casadi
        Normal load per unit contact width :math:`L = F/B` [N/m].
    wheel_radius_m : float or array or casadi
        Wheel radius :math:`R` [m].
    elastic_modulus_Pa : float or array or casadi
        Cover Young's modulus :math:`E` [Pa].
    poisson_ratio : float or array or casadi
        Cover Poisson's ratio :math:`\nu` [-].

    Returns
    -------
    float or array or casadi
        Effective coefficient of friction :math:`\mu_{eff}` [-].

    See Also
    --------
    GOLDEN_COVER_CALIBRATED : cover constants calibrated on the thesis's section 3.5.2.
    """
    theta = golden_theta(mu, poisson_ratio)
    gamma = 1.0 - 2.0 * theta
    k1 = 2.0 * (1.0 - poisson_ratio**2) / elastic_modulus_Pa
    d1 = _math.sqrt(
        normal_load_per_width_N_per_m * k1 / (2.0 * np.pi * theta * (1.0 - theta) * wheel_radius_m)
    )
    return mu + (4.0 / 3.0) * d1 * gamma


def golden_modulus_from_effective_friction_Pa(
    mu, mu_eff, normal_load_per_width_N_per_m, wheel_radius_m, poisson_ratio
):
    r"""Cover modulus :math:`E` that makes Golden's :math:`\mu_{eff}` hit a measured value.

    Inverts :func:`golden_effective_friction` in closed form:
    :math:`d_1 = (\mu - \mu_{eff})/(\tfrac{4}{3}|\gamma|)`,
    :math:`k_1 = 2\pi\theta(1-\theta) R d_1^2 / L`, :math:`E = 2(1-\nu^2)/k_1`.

    Parameters
    ----------
    mu : float
        Coulomb coefficient of friction [-].
    mu_eff : float
        Measured or quoted effective friction, < ``mu`` [-].
    normal_load_per_width_N_per_m : float
        Normal load per unit width at which ``mu_eff`` holds [N/m].
    wheel_radius_m : float
        Wheel radius [m].
    poisson_ratio : float
        Cover Poisson's ratio, < 0.5 [-].

    Returns
    -------
    float
        Cover Young's modulus [Pa].
    """
    if not poisson_ratio < 0.5:
        raise ValueError("Golden's correction vanishes at poisson_ratio >= 0.5; cannot calibrate")
    if not mu_eff < mu:
        raise ValueError("Golden's correction only lowers friction: need mu_eff < mu")
    theta = float(golden_theta(mu, poisson_ratio))
    gamma = 1.0 - 2.0 * theta
    d1 = (mu - mu_eff) / ((4.0 / 3.0) * abs(gamma))
    k1 = (
        2.0 * np.pi * theta * (1.0 - theta) * wheel_radius_m * d1**2
        / normal_load_per_width_N_per_m
    )
    return 2.0 * (1.0 - poisson_ratio**2) / k1


# assumed: nu = 0.3, the belt's Poisson's ratio in Table 6.2 (chapter 3 gives none);
# E calibrated on section 3.5.2, which quotes mu_eff = 0.438 at 2000 N for the Table 3.4
# wheel (D 200 mm, 50 mm wide, mu = 0.7). The result, E ~ 0.19 MPa, is far below a
# rubber cover's modulus and puts d1 = a/R near 1.6, outside Golden's small-slope
# theory: treat it as a fit in Golden's functional form, not as material data.
GOLDEN_COVER_CALIBRATED = GoldenCover(
    elastic_modulus_Pa=float(
        golden_modulus_from_effective_friction_Pa(
            mu=0.7,
            mu_eff=0.438,
            normal_load_per_width_N_per_m=2000.0 / 0.050,
            wheel_radius_m=0.100,
            poisson_ratio=0.3,
        )
    ),
    poisson_ratio=0.3,
)


# --------------------------------------------------------------------------------------
# Force-governed (3.5.1) and indentation-governed (3.5.2) drive contacts
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DriveContact:
    """State of a point-contact drive wheel on Johnson's static contact (sections 3.5.1-3.5.2).

    Attributes
    ----------
    traction_limit_N : float
        Sliding limit :math:`\\mu_{eff} F` [N].
    normal_force_N : float
        Normal force :math:`F` [N].
    indentation_m : float
        Peak indentation :math:`Z_0` [m].
    half_length_m : float
        Contact half-length :math:`a = \\sqrt{2RZ_0}` [m].
    mu_eff : float
        Effective coefficient of friction used for the limit [-].
    """

    traction_limit_N: float
    normal_force_N: float
    indentation_m: float
    half_length_m: float
    mu_eff: float

    def slip_fraction(self, traction_N, on_overload="raise"):
        """Slip fraction at ``traction_N`` [N] by the parabolic law (eq. 3.24) with ``mu_eff``.

        See :func:`slip_fraction`.
        """
        return slip_fraction(traction_N, self.normal_force_N, self.mu_eff, on_overload)


def _mu_eff(mu, normal_force_N, width_m, wheel_radius_m, golden):
    if golden is None:
        return float(mu)
    return float(
        golden_effective_friction(
            mu, normal_force_N / width_m, wheel_radius_m, golden.elastic_modulus_Pa,
            golden.poisson_ratio,
        )
    )


def _contact(normal_force_N, indentation_m, wheel_radius_m, width_m, mu, golden):
    mu_eff = _mu_eff(mu, normal_force_N, width_m, wheel_radius_m, golden)
    return DriveContact(
        traction_limit_N=mu_eff * float(normal_force_N),
        normal_force_N=float(normal_force_N),
        indentation_m=float(indentation_m),
        half_length_m=float(contact_half_length_m(indentation_m, wheel_radius_m)),
        mu_eff=mu_eff,
    )


def indentation_governed_contact(
    indentation_m, wheel_radius_m, width_m, foundation_modulus_Pa, cover_thickness_m, mu, *,
    golden=None,
):
    r"""Drive wheel held at a fixed indentation (clamping roller, section 3.5.2).

    The indentation is given; the normal force follows from Johnson's static pressure
    (eq. 3.16). The traction limit is :math:`\mu_{eff} F`, with :math:`\mu_{eff}` from
    Golden (eqs. 3.28-3.36) when ``golden`` is given, else ``mu``.

    Parameters
    ----------
    indentation_m : float
        Peak indentation :math:`Z_0` [m].
    wheel_radius_m : float
        Wheel radius :math:`R_1` [m].
    width_m : float
        Contact width :math:`B` [m].
    foundation_modulus_Pa : float
        Foundation modulus :math:`K_f` [Pa].
    cover_thickness_m : float
        Cover thickness :math:`h` [m].
    mu : float
        Coulomb coefficient of friction (Table 3.1) [-].
    golden : GoldenCover, optional
        Cover constants for Golden's load-dependent friction; None keeps ``mu``.

    Returns
    -------
    DriveContact
    """
    force = float(
        normal_force_from_indentation_N(
            indentation_m, wheel_radius_m, width_m, foundation_modulus_Pa, cover_thickness_m
        )
    )
    return _contact(force, indentation_m, wheel_radius_m, width_m, mu, golden)


def force_governed_contact(
    normal_force_N, wheel_radius_m, width_m, foundation_modulus_Pa, cover_thickness_m, mu, *,
    golden=None,
):
    r"""Drive wheel under a fixed normal load (dead weight or springs, section 3.5.1).

    The normal force is given; the indentation that carries it follows from Johnson's
    static pressure (eq. 3.16 inverted). The traction limit is :math:`\mu_{eff} F` and
    does not change with speed (the load, hence Golden's :math:`\mu_{eff}`, is fixed).

    Parameters
    ----------
    normal_force_N : float
        Normal force :math:`F` [N], > 0.
    wheel_radius_m : float
        Wheel radius :math:`R_1` [m].
    width_m : float
        Contact width :math:`B` [m].
    foundation_modulus_Pa : float
        Foundation modulus :math:`K_f` [Pa].
    cover_thickness_m : float
        Cover thickness :math:`h` [m].
    mu : float
        Coulomb coefficient of friction (Table 3.1) [-].
    golden : GoldenCover, optional
        Cover constants for Golden's load-dependent friction; None keeps ``mu``.

    Returns
    -------
    DriveContact
    """
    if not normal_force_N > 0.0:
        raise ValueError("normal_force_N must be positive")
    z = float(
        indentation_from_normal_force_m(
            normal_force_N, wheel_radius_m, width_m, foundation_modulus_Pa, cover_thickness_m
        )
    )
    return _contact(normal_force_N, z, wheel_radius_m, width_m, mu, golden)


# --------------------------------------------------------------------------------------
# Pulley drive: Euler-Eytelwein (eq. 4.89)
# --------------------------------------------------------------------------------------


def euler_eytelwein_ratio(mu, wrap_angle_rad):
    r"""Largest tension ratio a wrapped pulley transmits, :math:`e^{\mu\theta}` (eq. 4.89).

    Symbolic-safe.

    Parameters
    ----------
    mu : float or array or casadi
        Coefficient of friction between pulley (lagging) and belt [-].
    wrap_angle_rad : float or array or casadi
        Angle of wrap :math:`\theta` [rad].

    Returns
    -------
    float or array or casadi
        :math:`T_1/T_2` at the slip limit [-].
    """
    return _math.exp(mu * wrap_angle_rad)


def max_pulley_traction_N(slack_side_tension_N, mu, wrap_angle_rad):
    r"""Largest traction a pulley transmits, :math:`T_1 - T_2 = T_2(e^{\mu\theta} - 1)` (4.89).

    Symbolic-safe.

    Parameters
    ----------
    slack_side_tension_N : float or array or casadi
        Slack-side tension :math:`T_2` [N].
    mu : float or array or casadi
        Coefficient of friction [-].
    wrap_angle_rad : float or array or casadi
        Angle of wrap [rad].

    Returns
    -------
    float or array or casadi
        Largest effective pull :math:`T_1 - T_2` [N].
    """
    return slack_side_tension_N * (euler_eytelwein_ratio(mu, wrap_angle_rad) - 1.0)


