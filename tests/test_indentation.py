"""Tests of the indentation rolling resistance on a viscoelastic cover (chapter 2)."""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from seqopt.physics import indentation as ind

# Thesis test rig (section 2.4, Table 2.1): steel-cord belt, 6 mm bottom cover plus half
# of the 5 mm cords = 8.5 mm apparent cover; 400 mm wide belt; Ø125xR20 roll with 17 of
# its 24 profiles under the belt.
COVER_M = 0.0085
BELT_WIDTH_M = 0.4
PROFILES = 17
R20_M = 0.020


def bottom_cover() -> dict:
    """A low-loss steel-cord bottom cover near 30 °C (assumed: the thesis prints no Prony table).

    Chapter 2 fits a 20-arm Prony series to its own DMA master curve but gives neither the
    data nor the parameters; Fig. 2.5 only shows the span, about 1e6.5 Pa rubbery to
    1e9 Pa glassy. This series is built from typical bottom-cover properties, not fitted to
    any IRR figure: rubbery modulus 4 MPa; a filled-rubber loss tail with tan(delta) of
    about 0.08-0.11 over 10-1e5 rad/s (E_i ~ tau^-0.1, one arm per decade); a glass
    transition near 1e10 rad/s reaching about 1 GPa.
    """
    tail_tau = 10.0 ** np.arange(-7, 2)
    tail_e = 0.85e6 * (tail_tau / 1e-3) ** -0.1
    glass_tau = 10.0 ** np.arange(-11, -7)
    glass_e = np.array([800e6, 150e6, 30e6, 5e6])
    return dict(equilibrium_modulus_Pa=4e6, moduli_Pa=np.r_[glass_e, tail_e],
                relaxation_times_s=np.r_[glass_tau, tail_tau])


MAT = bottom_cover()
COVER = ind.prony_arrays(**MAT)


def strip_per_width(depth_m, speed_m_s, roll_radius_m, cover_thickness_m, **prony):
    """Load and drag per metre of width of a flat roll on a flat belt: a cylindrical
    profile 1 m wide, whose strips across the belt are all alike (N/m, N/m)."""
    prof = ind.irr_profile_by_depth(depth_m, speed_m_s, roll_radius_m, cover_thickness_m,
                                    **prony, half_width_m=0.5)
    return prof.normal_force_N, prof.drag_N


# ----------------------------------------------------------------- Winkler mechanics


def test_stress_solves_the_maxwell_ode_along_the_contact():
    # Integrate eq. 2.14 for each arm along the strip and compare with the closed form.
    a, v, r1 = 0.009, 3.0, 0.0625
    e_inf, e_i, tau = COVER
    lam = v * tau
    keep = (lam > 1e-4 * a) & (lam < 1e4 * a)  # arms that are neither glassy nor relaxed
    s = np.linspace(0.0, 2 * a, 81)
    sol = solve_ivp(
        lambda si, y: e_i[keep] * (a - si) / (r1 * COVER_M) - y / lam[keep],
        (0.0, 2 * a), np.zeros(keep.sum()), t_eval=s, method="Radau", rtol=1e-10, atol=1e-2,
    )
    strain = (2 * a * s - s**2) / (2 * r1 * COVER_M)
    glassy = lam >= 1e4 * a
    expected = (e_inf + e_i[glassy].sum()) * strain + sol.y.sum(axis=0)
    got = ind.winkler_stress_Pa(a - s, a, v, r1, COVER_M, **MAT)
    assert np.allclose(got, expected, rtol=1e-4, atol=1e-4 * expected.max())


def test_closed_form_load_and_drag_match_quadrature_of_the_stress():
    depth, v, r1 = 0.8e-3, 5.0, 0.0625
    load_N_per_m, drag_N_per_m = strip_per_width(depth, v, r1, COVER_M, **MAT)
    a = float(ind.contact_half_length_m(depth, r1))
    b = float(ind.rear_half_length_m(a, v, **MAT))
    assert 0.5 * a < b < a  # hysteresis moves the separation point forward
    stress = lambda x: float(ind.winkler_stress_Pa(x, a, v, r1, COVER_M, **MAT))  # noqa: E731
    load = quad(stress, -b, a, epsabs=0.0, epsrel=1e-10)[0]
    moment = quad(lambda x: x * stress(x), -b, a, epsabs=0.0, epsrel=1e-10)[0]
    assert load_N_per_m == pytest.approx(load, rel=1e-7)
    assert drag_N_per_m == pytest.approx(moment / r1, rel=1e-6)
    assert stress(-b) == pytest.approx(0.0, abs=1e-6 * stress(0.0))


def test_elastic_cover_gives_winkler_load_and_no_drag():
    e = 6e6
    depth, r1 = 1e-3, 0.0625
    load_N_per_m, drag_N_per_m = strip_per_width(depth, 5.0, r1, COVER_M,
                                                 equilibrium_modulus_Pa=e, moduli_Pa=[0.0],
                                                 relaxation_times_s=[1e-3])
    a = np.sqrt(2 * r1 * depth)
    assert load_N_per_m == pytest.approx(4.0 / 3.0 * e * a * depth / COVER_M, rel=1e-9)
    assert abs(drag_N_per_m) < 1e-9 * load_N_per_m
    # A spherical profile: elliptical contact, F = (pi/4) E a0^3 c / (R1 h).
    prof = ind.irr_profile_by_depth(depth, 5.0, r1, COVER_M, e, [0.0], [1e-3],
                                    roll_cross_radius_m=R20_M)
    c = ind.contact_half_width_m(depth, R20_M)
    assert prof.normal_force_N == pytest.approx(np.pi / 4 * e * a**3 * c / (r1 * COVER_M), rel=1e-9)


def test_drag_vanishes_at_rest_and_when_glassy():
    kw = dict(roll_cross_radius_m=R20_M, half_width_m=BELT_WIDTH_M / PROFILES / 2)
    running = ind.irr_profile_by_depth(1e-3, 5.0, 0.0625, COVER_M, **MAT, **kw)
    rest = ind.irr_profile_by_depth(1e-3, 0.0, 0.0625, COVER_M, **MAT, **kw)
    glassy = ind.irr_profile_by_depth(1e-3, 1e14, 0.0625, COVER_M, **MAT, **kw)
    assert running.drag_N > 0.0
    assert rest.drag_N == pytest.approx(0.0, abs=1e-12)
    def coefficient(r):
        return r.drag_N / r.normal_force_N

    assert coefficient(glassy) < 1e-3 * coefficient(running)
    # At rest the cover is elastic with the equilibrium modulus; glassy is far stiffer.
    assert rest.normal_force_N < running.normal_force_N < glassy.normal_force_N


def test_contact_geometry_closes_the_gap():
    depth, r1, r2, r3 = 1e-3, 0.0625, 0.02, -0.3  # convex belt on a spherical roll
    y = np.linspace(0.0, 0.9, 5) * ind.contact_half_width_m(depth, r2, r3)
    a = ind.contact_half_length_m(depth, r1, y, r2, r3)
    assert np.allclose(ind.indentation_m(a, y, depth, r1, r2, r3), 0.0, atol=1e-15)
    c = ind.contact_half_width_m(depth, r2, r3)
    assert ind.indentation_m(0.0, c, depth, r1, r2, r3) == pytest.approx(0.0, abs=1e-15)
    # A concave belt wraps the roll: wider contact than a flat belt.
    assert ind.contact_half_width_m(depth, r2, 0.05) > ind.contact_half_width_m(depth, r2)


def test_profile_without_cross_curvature_scales_with_its_width():
    load_N_per_m, drag_N_per_m = strip_per_width(1e-3, 4.0, 0.0625, COVER_M, **MAT)
    prof = ind.irr_profile_by_depth(1e-3, 4.0, 0.0625, COVER_M, **MAT, half_width_m=0.2)
    assert prof.normal_force_N == pytest.approx(0.4 * load_N_per_m, rel=1e-12)
    assert prof.drag_N == pytest.approx(0.4 * drag_N_per_m, rel=1e-12)
    with pytest.raises(ValueError, match="half_width_m"):
        ind.irr_profile_by_depth(1e-3, 4.0, 0.0625, COVER_M, **MAT)


def test_quadrature_across_the_profile_converges():
    kw = dict(roll_cross_radius_m=R20_M, belt_cross_radius_m=0.08, half_width_m=0.0118)
    coarse = ind.irr_profile_by_depth(1.2e-3, 5.0, 0.0625, COVER_M, **MAT, n_strips=6, **kw)
    fine = ind.irr_profile_by_depth(1.2e-3, 5.0, 0.0625, COVER_M, **MAT, n_strips=64, **kw)
    assert coarse.normal_force_N == pytest.approx(fine.normal_force_N, rel=1e-4)
    assert coarse.drag_N == pytest.approx(fine.drag_N, rel=1e-4)


def test_load_depth_load_round_trip():
    kw = dict(roll_cross_radius_m=R20_M, half_width_m=0.0118)
    by_load = ind.irr_profile_by_load(80.0, 5.0, 0.0625, COVER_M, **MAT, **kw)
    assert by_load.normal_force_N == pytest.approx(80.0, rel=1e-9)
    by_depth = ind.irr_profile_by_depth(by_load.depth_m, 5.0, 0.0625, COVER_M, **MAT, **kw)
    assert by_depth.normal_force_N == pytest.approx(80.0, rel=1e-9)
    assert by_depth.drag_N == pytest.approx(by_load.drag_N, rel=1e-12)
    with pytest.raises(ValueError, match="deeper than the cover"):
        ind.irr_profile_by_load(1e9, 5.0, 0.0625, COVER_M, **MAT, **kw)


def test_irr_rises_with_load_and_falls_with_roll_diameter():
    def per_profile(load, diameter):
        return ind.irr_idler_roll(load, 5.0, diameter / 2, COVER_M, BELT_WIDTH_M, **MAT,
                                  n_profiles=PROFILES, roll_cross_radius_m=R20_M)
    by_load = [per_profile(q, 0.125).drag_per_profile_N for q in (2000, 3500, 5000)]
    assert np.all(np.diff(by_load) > 0.0)
    by_diameter = [per_profile(4000, d).drag_per_profile_N for d in (0.075, 0.125, 0.175)]
    assert np.all(np.diff(by_diameter) < 0.0)  # section 2.5.1, Fig. 2.11


def test_fig_2_16_band_for_125_r20_roll():
    """Ø125xR20, 17 profiles, 2000-5000 N/m (Fig. 2.16; loads as Fig. 4.8).

    The thesis text gives no digitisable values, only: Fig. 2.16 plots IRR per profile on
    a 0-2.5 N axis; Fig. 4.8 (the Maxwell model for this 17-profile roll) plots the
    roll's total IRR on a 0-20 N axis for total loads 780-2245 N; IRR grows about as
    F^(4/3) (section 2.5.2) and by about 10 % from 1 to 5 m/s (section 2.7). The cover
    material is assumed (bottom_cover, not calibrated on these figures), so this checks
    that a typical cover lands in the thesis's range and trends.
    """
    def roll(load_N_per_m, speed=5.0):
        return ind.irr_idler_roll(load_N_per_m, speed, 0.0625, COVER_M, BELT_WIDTH_M, **MAT,
                                  n_profiles=PROFILES, roll_cross_radius_m=R20_M)
    loads = np.array([2000.0, 5000.0])
    res = [roll(q) for q in loads]
    per_profile = np.array([r.drag_per_profile_N for r in res])
    force = np.array([r.normal_force_per_profile_N for r in res])
    assert np.allclose(force, loads * BELT_WIDTH_M / PROFILES)
    assert np.all((per_profile > 0.1) & (per_profile < 2.5))
    exponent = np.log(per_profile[1] / per_profile[0]) / np.log(force[1] / force[0])
    assert 1.1 < exponent < 1.5
    heaviest = roll(2245.0 / BELT_WIDTH_M)  # Fig. 4.8's largest total load
    assert heaviest.drag_N < 20.0
    slow = roll(4000.0, speed=1.0).drag_N / roll(4000.0).drag_N
    assert 0.75 < slow < 1.0


# ------------------------------------------------------------------ eq. 4.63 velocity form


def test_velocity_factor_4_63_numpy():
    assert ind.irr_velocity_factor(5.0) == pytest.approx(1.0)
    assert ind.irr_velocity_factor(0.0) == pytest.approx(0.9)
    assert ind.irr_velocity_factor(1e-9) == pytest.approx(0.9)
    assert ind.irr_velocity_factor(1.0) == pytest.approx(0.92)
    assert ind.irr_velocity_factor(-2.5) == pytest.approx(0.95)
    v = np.array([0.01, 1.0, 2.5, 7.0])
    np.testing.assert_allclose(ind.irr_velocity_factor(-v), ind.irr_velocity_factor(v))


def test_velocity_factor_4_63_casadi():
    v = ca.SX.sym("v")
    f = ca.Function("f_irr", [v], [ind.irr_velocity_factor(v, 4.0)])
    for speed in (-3.0, 0.0, 0.4, 5.0):
        assert float(f(speed)) == pytest.approx(float(ind.irr_velocity_factor(speed, 4.0)))
    grad = ca.Function("g", [v], [ca.jacobian(ind.irr_velocity_factor(v, 4.0), v)])
    assert float(grad(2.0)) == pytest.approx(0.02 / (0.02 * 4.0 + 0.9))


def test_prony_series_checked():
    e_inf, e_i, tau = ind.prony_arrays(4e6, [1e6, 2e6], [1e-3, 1e-2])
    assert e_inf == 4e6 and e_i.shape == tau.shape == (2,)
    with pytest.raises(ValueError, match="each Maxwell arm"):
        ind.prony_arrays(4e6, [1e6, 2e6], [1e-3])
    with pytest.raises(ValueError, match="relaxation_times_s"):
        ind.prony_arrays(4e6, [1e6], [0.0])
    with pytest.raises(ValueError, match="moduli_Pa"):
        ind.prony_arrays(4e6, [-1e6], [1e-3])
