"""Indentation rolling resistance (IRR): a rigid roll on a viscoelastic Winkler cover.

Robinson (2016), chapter 2 (after Rudolphi & Reicks and Nuttall). The bottom cover of
thickness ``h`` is a one-dimensional Winkler foundation: independent fibres, each a
generalised Maxwell (Prony) solid strained by ``eps = w / h``: an equilibrium spring
``E_inf`` (the thesis's ``E0``) in parallel with Maxwell arms, arm ``i`` a spring
``E_i`` in series with a dashpot of relaxation time ``tau_i`` (Fig. 2.1, eqs 2.2-2.4). A
rigid roll indents the cover by ``Z0`` at its centreline while the belt runs at speed
``v``. Because the cover stiffens while it is being compressed and has not recovered
when the roll surface leaves it, the pressure ahead of the axle exceeds the pressure
behind it; the forward shift of the load is a retarding moment, and with the roll free
to spin the belt feels the drag ``F_drag = M / R1`` (eq. 2.19).

Geometry and sign conventions
-----------------------------
``x`` runs along the belt with the roll axle at ``x = 0``; the belt enters the contact at
the leading edge ``x = +a`` and moves toward ``-x``. ``y`` runs across the belt from the
centre of the profile. Three radii (Fig. 2.7, eq. 2.5):

- ``R1`` (``roll_radius_m``): the roll's radius, half its diameter (the thesis names
  rolls by diameter: Ø125 means ``R1 = 62.5 mm``). A flat (cylindrical) roll on a flat
  belt has only this radius.
- ``R2`` (``roll_cross_radius_m``): the cross radius of a spherical (convex, barrel)
  roll or of one profile of a corrugated roll, measured in the ``y-z`` plane; ``inf``
  for a cylinder. "Ø125xR20" is a Ø125 mm roll whose profiles have ``R2 = 20 mm``
  (Table 2.1: cross radius column).
- ``R3`` (``belt_cross_radius_m``): the cross radius of the belt's running surface;
  positive for a concave belt (curving toward the roll, wrapping it), negative for a
  convex belt, ``inf`` for a flat belt (eq. 2.5 note).

The undeformed gap closes as (eq. 2.5)

    w(x, y) = Z0 - x^2 / (2 R1) - y^2 / (2 R2) + y^2 / (2 R3)

and the leading half length is (eq. 2.16) ``a(y) = sqrt(2 R1 Z0 + R1 y^2 (1/R3 - 1/R2))``.
With ``k = 1/R2 - 1/R3 > 0`` the contact is elliptical and ends across the belt at
``c = sqrt(2 Z0 / k)``; otherwise it spans the whole profile width, which must then be
given. Setting ``R2 = R3 = inf`` is the ordinary cylindrical idler.

Stress in one strip (eqs. 2.6-2.15), derived here because the extracted text is garbled
---------------------------------------------------------------------------------------
Let ``s = a - x`` be the distance a cover fibre has travelled since entering the contact.
Its strain is ``eps(s) = (2 a s - s^2) / (2 R1 h)``, so ``d eps/ds = (a - s)/(R1 h)``. Each
Maxwell arm obeys eq. 2.14, ``d sigma_i/dt + sigma_i / tau_i = E_i d eps/dt``, which with
``dt = ds / v`` and ``lambda_i = v tau_i`` (the arm's relaxation length) and
``sigma_i(0) = 0`` integrates to

    sigma_i(s) = E_i / (R1 h) * [a s phi1(-s/lambda_i) - s^2 phi2(-s/lambda_i)]

which is eq. 2.15 term by term,
``(E_i lambda_i/(R1 h)) [(a + lambda_i)(1 - exp(-s/lambda_i)) - s]``,
written with the exponential-integrator functions ``phi_k(z) = sum_j z^j / (j + k)!``
(``phi1(-u) = (1 - e^-u)/u``, ``phi2(-u) = (u - 1 + e^-u)/u^2``). That form does not
cancel catastrophically when ``lambda_i >> a`` (glassy arms) or ``lambda_i << a``
(relaxed arms), which eq. 2.15 as printed does. The equilibrium spring gives
``sigma_0 = E_inf (a s - s^2/2) / (R1 h)`` (eq. 2.8). The fibre leaves the roll at
``x = -b`` where the total stress first falls to zero (between ``s = a`` and ``s = 2a``:
the strain is then falling and the arms have gone into tension), after which the roll
no longer touches it; negative stress is never integrated (section 2.3).

Integrating by parts with ``d/ds [s^k phi_k(-s/lambda)] = s^(k-1) phi_(k-1)(-s/lambda)``
gives the strip's load and moment about the axle per unit width over ``0 <= s <= L``,
``L = a + b`` (eqs. 2.17-2.18 inner integrals), in closed form::

    R1 h q = E_inf (a L^2/2 - L^3/6) + sum_i E_i [a L^2 phi2 - L^3 phi3]
    R1 h m = E_inf (a^2 L^2/2 - a L^3/2 + L^4/8)
             + sum_i E_i [a L^2 (a - L) phi2 + L^4 (phi3 - phi4)]

with ``phi_k`` at ``-L/lambda_i``. The elastic limit is symmetric (``L = 2a``, ``m = 0``)
and gives ``q = (4/3) E a Z0 / h``, the Winkler result of section 3. Because the stress
vanishes at ``s = L``, ``q`` and ``m`` are stationary in ``L``, so the separation point
need only be found roughly. Across the belt, eqs. 2.17-2.18 are integrated by
Gauss-Legendre quadrature (in ``y = c sin(theta)`` for elliptical contacts, which removes
the square-root end point of ``a(y)``).

Speed enters only through ``lambda_i = |v| tau_i``: at ``v = 0`` every arm has relaxed and
the drag is zero (static indentation is elastic with ``E_inf``); the drag returned is a
magnitude that opposes the belt's motion.

SI units throughout. Function names and argument names carry units.
"""

from __future__ import annotations

from math import factorial
from typing import NamedTuple

import numpy as np

from seqopt.physics import _math
from seqopt.physics._math import brentq


_SERIES_TERMS = 18  # phi_k(-u) series for u < 1: remainder below 1/18! ~ 2e-16
_SEPARATION_GRID = 48  # coarse scan of (a, 2a] for the first zero of the stress
_SEPARATION_BISECTIONS = 24  # q and m are stationary in L: a rough root is enough
_INV_FACTORIAL = [1.0 / factorial(j) for j in range(_SERIES_TERMS + 6)]


class ProfileIRR(NamedTuple):
    """Result for one roll profile (or one spherical roll)."""

    normal_force_N: float
    drag_N: float
    depth_m: float


class IdlerRollIRR(NamedTuple):
    """Result for a whole idler roll made of identical profiles across the belt."""

    drag_N: float
    drag_per_profile_N: float
    normal_force_per_profile_N: float
    depth_m: float


# ----------------------------------------------------------------- the cover


def prony_arrays(equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s):
    """Validate a Prony series and return it as ``(float, 1-D array, 1-D array)``.

    Parameters
    ----------
    equilibrium_modulus_Pa : float
        ``E_inf`` in Pa, finite and >= 0.
    moduli_Pa : array_like
        ``E_i`` in Pa, finite and >= 0.
    relaxation_times_s : array_like
        ``tau_i`` in s, finite and > 0, same length as ``moduli_Pa``.

    Returns
    -------
    tuple of (float, numpy.ndarray, numpy.ndarray)
        ``E_inf`` [Pa], ``E_i`` [Pa], ``tau_i`` [s].

    Raises
    ------
    ValueError
        On negative moduli, non-positive relaxation times, or mismatched lengths.
    """
    e_inf = float(equilibrium_modulus_Pa)
    e_i = np.atleast_1d(np.asarray(moduli_Pa, dtype=float))
    tau = np.atleast_1d(np.asarray(relaxation_times_s, dtype=float))
    if e_i.ndim != 1 or tau.ndim != 1:
        raise ValueError("moduli_Pa and relaxation_times_s must be one-dimensional")
    if e_i.shape != tau.shape:
        raise ValueError(
            f"moduli_Pa has {e_i.size} entries but relaxation_times_s has {tau.size}; "
            "each Maxwell arm needs one modulus and one relaxation time"
        )
    if not np.isfinite(e_inf) or e_inf < 0.0:
        raise ValueError(f"equilibrium_modulus_Pa must be finite and >= 0, got {e_inf!r}")
    if not np.all(np.isfinite(e_i)) or np.any(e_i < 0.0):
        raise ValueError("moduli_Pa must be finite and >= 0")
    if not np.all(np.isfinite(tau)) or np.any(tau <= 0.0):
        raise ValueError("relaxation_times_s must be finite and > 0")
    return e_inf, e_i, tau


# --------------------------------------------------------------------------- geometry


def _inverse_radius(radius_m):
    r = float(radius_m)
    if r == 0.0 or np.isnan(r):
        raise ValueError("a cross radius must be non-zero (use inf for a straight line)")
    return 0.0 if np.isinf(r) else 1.0 / r


def _check_positive(name, value):
    v = float(value)
    if not np.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return v


def indentation_m(
    position_m, lateral_position_m, depth_m, roll_radius_m,
    roll_cross_radius_m=np.inf, belt_cross_radius_m=np.inf,
):
    """Parabolic indentation of the cover under the roll, eq. 2.5.

    ``w(x, y) = Z0 - x^2/(2 R1) - y^2/(2 R2) + y^2/(2 R3)``; negative values mean no
    contact (a gap).

    Parameters
    ----------
    position_m : array_like
        ``x``, along the belt from the roll axle, in m (positive toward the leading edge).
    lateral_position_m : array_like
        ``y``, across the belt from the profile centre, in m.
    depth_m : float
        Peak indentation ``Z0`` at ``x = y = 0``, in m.
    roll_radius_m : float
        ``R1``, roll radius in m.
    roll_cross_radius_m : float, default inf
        ``R2``, cross radius of the spherical roll or profile, in m.
    belt_cross_radius_m : float, default inf
        ``R3``, belt cross radius in m (positive concave, negative convex).

    Returns
    -------
    numpy.ndarray or float
        ``w`` in m.
    """
    r1 = _check_positive("roll_radius_m", roll_radius_m)
    x = np.asarray(position_m, dtype=float)
    y = np.asarray(lateral_position_m, dtype=float)
    k = _inverse_radius(roll_cross_radius_m) - _inverse_radius(belt_cross_radius_m)
    return depth_m - x**2 / (2.0 * r1) - 0.5 * k * y**2


def contact_half_length_m(
    depth_m, roll_radius_m, lateral_position_m=0.0,
    roll_cross_radius_m=np.inf, belt_cross_radius_m=np.inf,
):
    """Leading-edge half length ``a(y)`` of the contact, eq. 2.16.

    ``a(y) = sqrt(2 R1 Z0 + R1 y^2 (1/R3 - 1/R2))``, zero where the roll does not touch.

    Parameters
    ----------
    depth_m : float
        Peak indentation ``Z0`` in m, >= 0.
    roll_radius_m : float
        ``R1`` in m.
    lateral_position_m : array_like, default 0
        ``y`` in m.
    roll_cross_radius_m, belt_cross_radius_m : float, default inf
        ``R2`` and ``R3`` in m (see module docstring).

    Returns
    -------
    numpy.ndarray or float
        ``a`` in m.
    """
    r1 = _check_positive("roll_radius_m", roll_radius_m)
    if depth_m < 0.0:
        raise ValueError("depth_m must be >= 0")
    y = np.asarray(lateral_position_m, dtype=float)
    k = _inverse_radius(roll_cross_radius_m) - _inverse_radius(belt_cross_radius_m)
    return np.sqrt(np.maximum(2.0 * r1 * depth_m - r1 * k * y**2, 0.0))


def contact_half_width_m(depth_m, roll_cross_radius_m=np.inf, belt_cross_radius_m=np.inf):
    """Half width ``c`` of the contact across the belt, from ``w(0, c) = 0`` (eq. 2.5).

    ``c = sqrt(2 Z0 / (1/R2 - 1/R3))`` when the roll is more curved across than the belt;
    ``inf`` otherwise (the contact then spans the whole roll or profile width).

    Parameters
    ----------
    depth_m : float
        Peak indentation ``Z0`` in m, >= 0.
    roll_cross_radius_m, belt_cross_radius_m : float, default inf
        ``R2`` and ``R3`` in m.

    Returns
    -------
    float
        ``c`` in m.
    """
    if depth_m < 0.0:
        raise ValueError("depth_m must be >= 0")
    k = _inverse_radius(roll_cross_radius_m) - _inverse_radius(belt_cross_radius_m)
    return float(np.sqrt(2.0 * depth_m / k)) if k > 0.0 else float(np.inf)


# ------------------------------------------------------------------- strip mechanics


def _phi_functions(u, orders=(1, 2, 3, 4)):
    """``phi_k(-u)`` for ``k`` in ``orders`` and ``u >= 0`` (``u = inf`` gives 0).

    Taylor series below ``u = 1`` (where the recurrence would cancel), the recurrence
    ``phi_k = (1/(k-1)! - phi_(k-1)) / u`` from ``phi_0 = exp(-u)`` above it.
    """
    small = u < 1.0
    us = np.where(small, -u, 0.0)
    ub = np.where(small, 1.0, u)
    big = {}
    prev = np.exp(-ub)
    for k in range(1, max(orders) + 1):
        prev = (_INV_FACTORIAL[k - 1] - prev) / ub
        big[k] = prev
    out = []
    for k in orders:
        acc = np.full_like(us, _INV_FACTORIAL[_SERIES_TERMS + k])
        for j in range(_SERIES_TERMS - 1, -1, -1):
            acc = acc * us + _INV_FACTORIAL[j + k]
        out.append(np.where(small, acc, big[k]))
    return out


def _length_ratio(length_m, relaxation_length_m):
    """``s / lambda``, with ``lambda = 0`` (fully relaxed arm) giving ``inf``."""
    s = np.asarray(length_m, dtype=float)
    lam = np.broadcast_to(relaxation_length_m, np.broadcast(s, relaxation_length_m).shape)
    out = np.full(lam.shape, np.inf)
    return np.divide(s, lam, out=out, where=lam > 0.0)


def _stress_scaled(s, a, lam, e_inf, e_i):
    """``R1 h sigma`` at travel ``s`` (shape (n, k)) for strips of half length ``a`` (n,)."""
    p1, p2 = _phi_functions(_length_ratio(s[..., None], lam), orders=(1, 2))
    ss = s[..., None]
    arms = np.sum(e_i[:, None, :] * (a[:, None, None] * ss * p1 - ss**2 * p2), axis=-1)
    return e_inf[:, None] * (a[:, None] * s - 0.5 * s**2) + arms


def _contact_length(a, lam, e_inf, e_i):
    """Contact length ``L = a + b`` per strip: first zero of the stress in ``(a, 2a]``."""
    n = a.size
    frac = np.arange(1, _SEPARATION_GRID + 1) / _SEPARATION_GRID
    s = a[:, None] * (1.0 + frac[None, :])
    nonpositive = _stress_scaled(s, a, lam, e_inf, e_i) <= 0.0
    crosses = nonpositive.any(axis=1)
    first = np.argmax(nonpositive, axis=1)
    hi = np.where(crosses, s[np.arange(n), first], 2.0 * a)
    lo = np.where(crosses, a * (1.0 + first / _SEPARATION_GRID), 2.0 * a)
    for _ in range(_SEPARATION_BISECTIONS):
        mid = 0.5 * (lo + hi)
        positive = _stress_scaled(mid[:, None], a, lam, e_inf, e_i)[:, 0] > 0.0
        lo = np.where(positive, mid, lo)
        hi = np.where(positive, hi, mid)
    return 0.5 * (lo + hi)


def _strip_integrals(a, lam, e_inf, e_i):
    """``(R1 h q, R1 h m, L)`` per strip: closed forms of eqs. 2.17-2.18 along x."""
    length = _contact_length(a, lam, e_inf, e_i)
    p2, p3, p4 = _phi_functions(_length_ratio(length[:, None], lam), orders=(2, 3, 4))
    a2, L = a[:, None], length[:, None]
    q = e_inf * (0.5 * a * length**2 - length**3 / 6.0) + np.sum(
        e_i * (a2 * L**2 * p2 - L**3 * p3), axis=-1
    )
    m = e_inf * (0.5 * a**2 * length**2 - 0.5 * a * length**3 + length**4 / 8.0) + np.sum(
        e_i * (a2 * L**2 * (a2 - L) * p2 + L**4 * (p3 - p4)), axis=-1
    )
    return q, m, length


def _material(n_strips, prony):
    """Per-strip ``(E_inf, E_i)`` of the cover's Prony series."""
    e_inf, e_i, _tau = prony
    return np.full(n_strips, e_inf), np.broadcast_to(e_i, (n_strips, e_i.size))


def winkler_stress_Pa(
    position_m, half_length_m, speed_m_s, roll_radius_m, cover_thickness_m,
    equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s,
):
    """Stress in the cover along one strip of the contact, eq. 2.15 (re-derived).

    ``R1 h sigma = E_inf (a s - s^2/2) + sum_i E_i (a s phi1(-s/l_i) - s^2 phi2(-s/l_i))``
    with ``s = a - x`` and ``l_i = |v| tau_i`` (see the module docstring). This is the
    stress the fibre would carry if it followed the roll surface; the contact ends at the
    first point behind the axle where it falls to zero (:func:`rear_half_length_m`).

    Parameters
    ----------
    position_m : array_like
        ``x`` in m, within ``[-a, a]`` (positive toward the leading edge).
    half_length_m : float
        Leading half length ``a`` of this strip (eq. 2.16), in m, >= 0.
    speed_m_s : float
        Belt speed ``v`` in m/s.
    roll_radius_m : float
        ``R1`` in m.
    cover_thickness_m : float
        Bottom-cover thickness ``h`` in m (for a steel-cord belt the apparent thickness,
        cover plus half the cord diameter, section 2.4).
    equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s
        Prony series of the cover: ``E_inf`` [Pa], ``E_i`` [Pa], ``tau_i`` [s].

    Returns
    -------
    numpy.ndarray or float
        Compressive stress ``sigma`` in Pa (positive pushing on the roll).
    """
    e_inf, e_i, tau = prony_arrays(equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s)
    r1 = _check_positive("roll_radius_m", roll_radius_m)
    h = _check_positive("cover_thickness_m", cover_thickness_m)
    a = float(half_length_m)
    if a < 0.0:
        raise ValueError("half_length_m must be >= 0")
    x = np.asarray(position_m, dtype=float)
    s = (a - x).reshape(1, -1)
    sigma = _stress_scaled(s, np.array([a]), abs(speed_m_s) * tau, np.array([e_inf]), e_i[None, :])
    return (sigma[0] / (r1 * h)).reshape(x.shape)


def rear_half_length_m(
    half_length_m, speed_m_s, equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s,
):
    """Rear half length ``b`` of one strip, where the stress of eq. 2.15 first reaches zero.

    The ratio ``b/a`` (the thesis's ``zeta``, section 2.3) depends only on ``a``, the
    relaxation lengths ``|v| tau_i`` and the moduli; ``b = a`` for an elastic cover and
    ``b < a`` once the arms dissipate.

    Parameters
    ----------
    half_length_m : array_like
        Leading half length ``a`` in m, >= 0.
    speed_m_s : float
        Belt speed in m/s.
    equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s
        Prony series: ``E_inf`` [Pa], ``E_i`` [Pa], ``tau_i`` [s].

    Returns
    -------
    numpy.ndarray or float
        ``b`` in m.
    """
    e_inf, e_i, tau = prony_arrays(equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s)
    a = np.asarray(half_length_m, dtype=float)
    if np.any(a < 0.0):
        raise ValueError("half_length_m must be >= 0")
    flat = a.reshape(-1)
    length = _contact_length(
        flat, abs(speed_m_s) * tau, np.full(flat.size, e_inf),
        np.broadcast_to(e_i, (flat.size, e_i.size)),
    )
    return (length - flat).reshape(a.shape)


# ----------------------------------------------------------------- flat roll per width


def _depth_for_load(load_of_depth, target, cover_thickness_m, name):
    """Indentation at which ``load_of_depth`` equals ``target`` (brentq in log depth)."""
    target = float(target)
    if not np.isfinite(target) or target < 0.0:
        raise ValueError(f"{name} must be finite and >= 0, got {target!r}")
    if target == 0.0:
        return 0.0
    lo, hi = 1e-9 * cover_thickness_m, cover_thickness_m
    f_hi = load_of_depth(hi)
    if f_hi < target:
        raise ValueError(
            f"{name} = {target:g} needs an indentation deeper than the cover "
            f"({cover_thickness_m:g} m; at that depth it carries only {f_hi:g})"
        )
    f_lo = load_of_depth(lo)
    if f_lo >= target:
        raise ValueError(f"{name} = {target:g} is too small to resolve (below {f_lo:g})")
    # The load grows like a power of the depth: the root is well conditioned in logs.
    log_target = np.log(target)
    # exp(log(hi)) can round above hi: clip so the depth check never trips.
    log_root = brentq(
        lambda log_z: np.log(load_of_depth(min(np.exp(log_z), hi))) - log_target,
        np.log(lo), np.log(hi), xtol=1e-12, rtol=1e-12,
    )
    return float(min(np.exp(log_root), hi))


# ---------------------------------------------------------------- profile / spherical


def irr_profile_by_depth(
    depth_m, speed_m_s, roll_radius_m, cover_thickness_m,
    equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s,
    roll_cross_radius_m=np.inf, belt_cross_radius_m=np.inf, half_width_m=None,
    n_strips=16,
) -> ProfileIRR:
    """IRR of one roll profile (or a spherical roll, or a roll on a curved belt), given ``Z0``.

    Eqs. 2.5-2.19: the strips ``y`` across the contact each carry load ``q(a(y))`` and
    moment ``m(a(y))`` (module docstring); ``F_N = 2 int_0^Y q dy`` (eq. 2.17),
    ``M = 2 int_0^Y m dy`` (eq. 2.18), ``F_drag = M / R1`` (eq. 2.19). ``Y`` is the smaller
    of the contact half width ``c`` (:func:`contact_half_width_m`) and ``half_width_m``.

    Parameters
    ----------
    depth_m : float
        Peak indentation ``Z0`` at the profile centre, in m, ``0 <= Z0 <= h``.
    speed_m_s : float
        Belt speed in m/s (sign ignored; the drag opposes the motion).
    roll_radius_m : float
        ``R1``, roll radius in m (half the diameter).
    cover_thickness_m : float
        ``h``, bottom-cover (apparent) thickness in m.
    equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s
        Prony series of the cover: ``E_inf`` [Pa], ``E_i`` [Pa], ``tau_i`` [s].
    roll_cross_radius_m : float, default inf
        ``R2``, cross radius of the spherical roll or profile, in m.
    belt_cross_radius_m : float, default inf
        ``R3``, belt cross radius in m (positive concave, negative convex).
    half_width_m : float, optional
        Half of the profile's width (its pitch along the roll), in m: caps the contact
        across the belt. Required when ``1/R2 - 1/R3 <= 0`` (contact not closed).
    n_strips : int, default 16
        Gauss-Legendre points across the half contact.

    Returns
    -------
    ProfileIRR
        ``normal_force_N`` on the profile, ``drag_N`` (force on the belt opposing its
        motion), ``depth_m``.
    """
    r1 = _check_positive("roll_radius_m", roll_radius_m)
    h = _check_positive("cover_thickness_m", cover_thickness_m)
    prony = prony_arrays(equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s)
    z0 = float(depth_m)
    if not 0.0 <= z0 <= h:
        raise ValueError(f"depth_m must lie in [0, cover_thickness_m = {h}], got {z0!r}")
    k = _inverse_radius(roll_cross_radius_m) - _inverse_radius(belt_cross_radius_m)
    if half_width_m is not None:
        half_width_m = _check_positive("half_width_m", half_width_m)
    elif k <= 0.0:
        raise ValueError(
            "the contact does not close across the belt (1/R2 - 1/R3 <= 0): give half_width_m"
        )
    if int(n_strips) < 1:
        raise ValueError("n_strips must be >= 1")
    if z0 == 0.0:
        return ProfileIRR(0.0, 0.0, 0.0)

    a0 = np.sqrt(2.0 * r1 * z0)
    nodes, weights = np.polynomial.legendre.leggauss(int(n_strips))
    if k > 0.0:
        c = contact_half_width_m(z0, roll_cross_radius_m, belt_cross_radius_m)
        theta_max = np.pi / 2 if half_width_m is None else np.arcsin(min(half_width_m / c, 1.0))
        theta = 0.5 * theta_max * (nodes + 1.0)
        a = a0 * np.cos(theta)
        dy = 0.5 * theta_max * weights * c * np.cos(theta)
    else:
        y = 0.5 * half_width_m * (nodes + 1.0)
        a = np.sqrt(a0**2 - r1 * k * y**2)
        dy = 0.5 * half_width_m * weights
    e_inf_s, e_i_s = _material(a.size, prony)
    q, m, _ = _strip_integrals(a, abs(speed_m_s) * prony[2], e_inf_s, e_i_s)
    normal = 2.0 * np.sum(q * dy) / (r1 * h)
    moment = 2.0 * np.sum(m * dy) / (r1 * h)
    return ProfileIRR(float(normal), float(moment / r1), z0)


def irr_profile_by_load(
    normal_force_N, speed_m_s, roll_radius_m, cover_thickness_m,
    equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s,
    roll_cross_radius_m=np.inf, belt_cross_radius_m=np.inf, half_width_m=None,
    n_strips=16,
) -> ProfileIRR:
    """IRR of one roll profile given its normal force (root-finds ``Z0`` with brentq).

    Parameters
    ----------
    normal_force_N : float
        Normal force on the profile in N, >= 0.
    speed_m_s, roll_radius_m, cover_thickness_m, equilibrium_modulus_Pa, moduli_Pa,
    relaxation_times_s, roll_cross_radius_m, belt_cross_radius_m, half_width_m, n_strips
        As :func:`irr_profile_by_depth`.

    Returns
    -------
    ProfileIRR
    """
    args = (speed_m_s, roll_radius_m, cover_thickness_m,
            equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s,
            roll_cross_radius_m, belt_cross_radius_m, half_width_m, n_strips)
    h = _check_positive("cover_thickness_m", cover_thickness_m)
    depth = _depth_for_load(
        lambda z: irr_profile_by_depth(z, *args).normal_force_N, normal_force_N, h,
        "normal_force_N",
    )
    return irr_profile_by_depth(depth, *args)


def irr_idler_roll(
    load_N_per_m, speed_m_s, roll_radius_m, cover_thickness_m, contact_width_m,
    equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s,
    n_profiles=1, roll_cross_radius_m=np.inf, belt_cross_radius_m=np.inf,
    n_strips=16,
) -> IdlerRollIRR:
    """Total IRR of an idler roll made of identical profiles across the belt.

    The thesis's test rolls (Table 2.1) are corrugated: e.g. the Ø125xR20 roll has 24
    profiles of cross radius 20 mm, 17 of them under the 400 mm test belt. A load per
    unit length of roll ``q`` over a contact width ``B`` is shared equally by the
    ``n`` profiles in contact (section 2.5.3: "converted to a normal force on each
    individual profile"): ``F_profile = q B / n``, each profile ``B / n`` wide. The
    roll's drag is ``n`` times the profile's (:func:`irr_profile_by_load`). A plain
    cylindrical idler is ``n_profiles = 1`` with ``R2 = inf``.

    Parameters
    ----------
    load_N_per_m : float
        Normal load per metre of roll (belt) width in contact, in N/m.
    speed_m_s : float
        Belt speed in m/s.
    roll_radius_m : float
        ``R1`` in m.
    cover_thickness_m : float
        ``h`` in m.
    contact_width_m : float
        Width ``B`` of belt in contact with the roll, in m.
    equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s
        Prony series: ``E_inf`` [Pa], ``E_i`` [Pa], ``tau_i`` [s].
    n_profiles : int, default 1
        Number of profiles in contact with the belt.
    roll_cross_radius_m, belt_cross_radius_m : float, default inf
        ``R2`` and ``R3`` in m.
    n_strips : int, default 16
        Quadrature points across each half profile.

    Returns
    -------
    IdlerRollIRR
        ``drag_N`` (whole roll), ``drag_per_profile_N``, ``normal_force_per_profile_N``,
        ``depth_m``.
    """
    width = _check_positive("contact_width_m", contact_width_m)
    n = int(n_profiles)
    if n < 1 or n != n_profiles:
        raise ValueError("n_profiles must be a positive integer")
    force = float(load_N_per_m) * width / n
    profile = irr_profile_by_load(
        force, speed_m_s, roll_radius_m, cover_thickness_m,
        equilibrium_modulus_Pa, moduli_Pa, relaxation_times_s,
        roll_cross_radius_m, belt_cross_radius_m, 0.5 * width / n, n_strips,
    )
    return IdlerRollIRR(n * profile.drag_N, profile.drag_N, force, profile.depth_m)


# ------------------------------------------------------------------ velocity form 4.63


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
    is ``breakaway_share / (slope v_ref + breakaway_share)`` at rest, not 0: the dynamic
    model multiplies it by the velocity ramp (:func:`seqopt.physics.ramp.velocity_ramp`)
    for a continuous signed force. RHS-safe.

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
    return (slope_s_per_m * _math.fabs(speed_m_s) + breakaway_share) / at_reference
