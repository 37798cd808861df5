"""Tests of seqopt.physics.traction against its own algebra and the thesis's chapter 3."""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad

from seqopt.physics import traction as tr

# Table 3.4 (tractive-rolling study): D 200 mm, 50 mm wide, 2000 N, 1000 N, mu 0.7,
# 6.5 mm bottom cover. The thesis gives no cover modulus; K_F is an assumed value that
# only scales indentations (slip fractions do not depend on it).
R = 0.100
B = 0.050
F_TABLE_3_4 = 2000.0
Q_TABLE_3_4 = 1000.0
MU_TABLE_3_4 = 0.7
H = 0.0065
K_F = 5.0e6


# --- geometry and normal force --------------------------------------------------------


def test_normal_force_matches_eq_3_15_integral_form():
    z0 = 1.5e-3
    a = tr.contact_half_length_m(z0, R)
    assert a == pytest.approx(np.sqrt(2 * R * z0))
    eq_3_15 = 2 * B * K_F / H * (z0 * a - a**3 / (6 * R))
    assert tr.normal_force_from_indentation_N(z0, R, B, K_F, H) == pytest.approx(eq_3_15, rel=1e-12)


def test_indentation_force_round_trip():
    z0 = np.array([1e-5, 3e-4, 1e-3, 2.5e-3])
    f = tr.normal_force_from_indentation_N(z0, R, B, K_F, H)
    assert np.all(np.diff(f) > 0)
    np.testing.assert_allclose(tr.indentation_from_normal_force_m(f, R, B, K_F, H), z0, rtol=1e-12)


# --- pressure and shear distributions integrate to the forces ------------------------


def test_johnson_pressure_integrates_to_normal_force():
    z0 = 1.2e-3
    a = tr.contact_half_length_m(z0, R)
    per_width, _ = quad(lambda x: tr.pressure_johnson_Pa(x, z0, R, K_F, H), -a, a)
    expected = tr.normal_force_from_indentation_N(z0, R, B, K_F, H)
    assert B * per_width == pytest.approx(expected, rel=1e-10)
    assert tr.pressure_johnson_Pa(1.01 * a, z0, R, K_F, H) == 0.0
    assert tr.pressure_johnson_Pa(0.0, z0, R, K_F, H) == pytest.approx(K_F * z0 / H)


def test_shear_distribution_integrates_to_eq_3_24_traction():
    z0 = 1.2e-3
    a = tr.contact_half_length_m(z0, R)
    f = tr.normal_force_from_indentation_N(z0, R, B, K_F, H)
    c = 0.6 * a
    per_width, _ = quad(
        lambda x: tr.shear_traction_johnson_Pa(x, c, z0, R, K_F, H, MU_TABLE_3_4),
        -a,
        a,
        points=[-c, c],
    )
    expected = tr.traction_from_stick_half_length_N(c, a, f, MU_TABLE_3_4)
    assert B * per_width == pytest.approx(expected, rel=1e-9)
    # and equals eq. 3.24 as the thesis writes it (per width), times B
    eq_3_24 = (2 / 3) * MU_TABLE_3_4 * K_F * (a**3 - c**3) / (H * R) * B
    assert expected == pytest.approx(eq_3_24, rel=1e-12)


# --- slip fraction ---------------------------------------------------------------------


def test_slip_fraction_end_points_and_monotone():
    f, mu = 1500.0, 0.6
    assert tr.slip_fraction(0.0, f, mu) == 0.0
    assert tr.slip_fraction(mu * f, f, mu) == pytest.approx(1.0)
    q = np.linspace(0.0, mu * f, 201)
    s = tr.slip_fraction(q, f, mu)
    assert np.all(np.diff(s) > 0)
    # braking traction behaves like driving traction
    np.testing.assert_allclose(tr.slip_fraction(-q, f, mu), s)


def test_slip_fraction_traction_round_trip():
    f, mu = 1500.0, 0.6
    s = np.linspace(0.0, 1.0, 11)
    q = tr.traction_from_slip_fraction_N(s, f, mu)
    np.testing.assert_allclose(tr.slip_fraction(q, f, mu), s, atol=1e-12)
    # slip fraction is (a - c)/a with c from the stick half-length
    a = 0.02
    c = tr.stick_half_length_m(q, a, f, mu)
    np.testing.assert_allclose((a - c) / a, s, atol=1e-12)
    q_back = tr.traction_from_stick_half_length_N(c, a, f, mu)
    np.testing.assert_allclose(q_back, q, rtol=1e-12, atol=1e-9)


def test_overload_raises_or_saturates():
    f, mu = 1000.0, 0.5
    with pytest.raises(ValueError, match="sliding limit"):
        tr.slip_fraction(600.0, f, mu)
    assert tr.slip_fraction(600.0, f, mu, on_overload="saturate") == 1.0
    assert tr.stick_half_length_m(600.0, 0.01, f, mu, on_overload="saturate") == 0.0
    with pytest.raises(ValueError):
        tr.slip_fraction(100.0, f, mu, on_overload="clip")


def test_casadi_symbols_agree_with_numpy():
    q, f, mu, s = ca.SX.sym("q"), ca.SX.sym("f"), ca.SX.sym("mu"), ca.SX.sym("s")
    z, t2, wrap = ca.SX.sym("z"), ca.SX.sym("t2"), ca.SX.sym("wrap")
    outputs = [
        tr.traction_from_slip_fraction_N(s, f, mu),
        tr.normal_force_from_indentation_N(z, R, B, K_F, H),
        tr.indentation_from_normal_force_m(f, R, B, K_F, H),
        tr.golden_effective_friction(mu, f / B, R, 2e5, 0.3),
        tr.max_pulley_traction_N(t2, mu, wrap),
    ]
    fun = ca.Function("traction", [q, f, mu, s, z, t2, wrap], outputs)
    args = dict(q=-700.0, f=2000.0, mu=0.55, s=0.4, z=1.3e-3, t2=4.0e4, wrap=np.deg2rad(200))
    got = [float(v) for v in fun(*args.values())]
    want = [
        tr.traction_from_slip_fraction_N(args["s"], args["f"], args["mu"]),
        tr.normal_force_from_indentation_N(args["z"], R, B, K_F, H),
        tr.indentation_from_normal_force_m(args["f"], R, B, K_F, H),
        tr.golden_effective_friction(args["mu"], args["f"] / B, R, 2e5, 0.3),
        tr.max_pulley_traction_N(args["t2"], args["mu"], args["wrap"]),
    ]
    np.testing.assert_allclose(got, [float(w) for w in want], rtol=1e-12)


# --- Golden's effective friction (eqs. 3.28-3.36) -------------------------------------


def test_golden_theta_branch_and_no_effect_for_incompressible_cover():
    theta = tr.golden_theta(0.6, 0.3)
    assert 0.5 < theta < 1.0  # branch of eq. 3.36 (condition 3.34)
    # eq. 3.36 as printed: theta = (atan(k1/g) + pi)/pi with g = -k2 mu
    e, nu, mu = 7e6, 0.3, 0.6
    k1, k2 = 2 * (1 - nu**2) / e, (1 + nu) * (1 - 2 * nu) / e
    assert theta == pytest.approx((np.arctan(k1 / (-k2 * mu)) + np.pi) / np.pi, rel=1e-12)
    assert tr.golden_effective_friction(0.6, 3e4, R, 1e6, 0.5) == pytest.approx(0.6)


def test_golden_effective_friction_decreases_with_load_and_grows_with_diameter():
    cover = tr.GOLDEN_COVER_CALIBRATED
    loads = np.linspace(300.0, 1900.0, 9) / B
    e, nu = cover.elastic_modulus_Pa, cover.poisson_ratio
    mu_eff = tr.golden_effective_friction(0.6, loads, R, e, nu)
    assert np.all(np.diff(mu_eff) < 0)
    assert np.all(mu_eff < 0.6)
    radii = np.array([0.05, 0.075, 0.1, 0.125])
    by_size = tr.golden_effective_friction(0.6, 1300.0 / B, radii, e, nu)
    assert np.all(np.diff(by_size) > 0)


def test_golden_calibration_round_trip():
    # Machinery only: GOLDEN_COVER_CALIBRATED was fitted to this very number.
    cover = tr.GOLDEN_COVER_CALIBRATED
    assert tr.golden_effective_friction(
        0.7, F_TABLE_3_4 / B, R, cover.elastic_modulus_Pa, cover.poisson_ratio
    ) == pytest.approx(0.438, rel=1e-12)


def test_fig_3_23_steel_wheels_in_range_of_figure():
    # Fig. 3.23: effective friction of steel wheels D100-D250 at the 1300 N of Fig. 3.22,
    # on an axis 0.30-0.50, rising sharply from D100 to D150 then tapering off.
    # Calibrated on section 3.5.2 (mu = 0.7), evaluated for steel (Table 3.1, mu = 0.60);
    # assumed: test wheel width 50 mm (the rig takes samples up to 60 mm).
    cover = tr.GOLDEN_COVER_CALIBRATED
    diameters = np.array([0.100, 0.150, 0.200, 0.250])
    mu_eff = tr.golden_effective_friction(
        0.60, 1300.0 / B, diameters / 2, cover.elastic_modulus_Pa, cover.poisson_ratio
    )
    assert np.all((mu_eff > 0.30) & (mu_eff < 0.50))
    steps = np.diff(mu_eff)
    assert np.all(steps > 0) and np.all(np.diff(steps) < 0)


# --- drive contacts, sections 3.5.1 and 3.5.2 with Table 3.4 ---------------------------


def test_force_governed_table_3_4_slip_matches_thesis():
    # Section 3.5.1 (Fig. 3.24): ~35 % slip, roughly constant with speed; section 3.5.2
    # at rest: 34 %. The Winkler law of eq. 3.24 gives 34.1 %.
    contact = tr.force_governed_contact(F_TABLE_3_4, R, B, K_F, H, MU_TABLE_3_4)
    s = contact.slip_fraction(Q_TABLE_3_4)
    assert s == pytest.approx(0.34, abs=0.01)
    assert s == pytest.approx(0.35, abs=0.015)
    assert contact.traction_limit_N == pytest.approx(MU_TABLE_3_4 * F_TABLE_3_4)
    assert contact.normal_force_N == F_TABLE_3_4
    assert contact.half_length_m == pytest.approx(np.sqrt(2 * R * contact.indentation_m))


def test_indentation_governed_table_3_4_load_rise_lowers_slip_as_thesis():
    # Section 3.5.2: at fixed indentation the normal load rises 45 % from rest to 5 m/s
    # and the slip falls from 34 % to 21 %. With a 45 % higher load eq. 3.24 gives 20.2 %.
    z0 = tr.indentation_from_normal_force_m(F_TABLE_3_4, R, B, K_F, H)
    at_rest = tr.indentation_governed_contact(z0, R, B, K_F, H, MU_TABLE_3_4)
    assert at_rest.normal_force_N == pytest.approx(F_TABLE_3_4)
    assert at_rest.slip_fraction(Q_TABLE_3_4) == pytest.approx(0.34, abs=0.01)
    s_loaded = tr.slip_fraction(Q_TABLE_3_4, 1.45 * F_TABLE_3_4, MU_TABLE_3_4)
    assert s_loaded == pytest.approx(0.21, abs=0.015)


def test_fig_3_26_load_dependent_friction_stops_breakaway():
    # Section 3.5.2: mu_eff = 0.438 at 2000 N -> at most 876 N < 1000 N: 100 % slip at
    # breakaway. The 0.438 is the calibration point, so this checks the assembly only.
    z0 = tr.indentation_from_normal_force_m(F_TABLE_3_4, R, B, K_F, H)
    c = tr.indentation_governed_contact(
        z0, R, B, K_F, H, MU_TABLE_3_4, golden=tr.GOLDEN_COVER_CALIBRATED
    )
    assert c.traction_limit_N == pytest.approx(876.0, rel=1e-9)
    assert Q_TABLE_3_4 > c.traction_limit_N
    with pytest.raises(ValueError):
        c.slip_fraction(Q_TABLE_3_4)
    assert c.slip_fraction(Q_TABLE_3_4, on_overload="saturate") == 1.0
    # with 45 % more load (5 m/s) mu_eff falls further, yet the limit rises above 1000 N
    # ("the amount of slip gradually decays")
    f5 = 1.45 * F_TABLE_3_4
    cover = tr.GOLDEN_COVER_CALIBRATED
    mu5 = tr.golden_effective_friction(
        MU_TABLE_3_4, f5 / B, R, cover.elastic_modulus_Pa, cover.poisson_ratio
    )
    assert mu5 < 0.438
    assert mu5 * f5 > Q_TABLE_3_4


# --- Euler-Eytelwein (eq. 4.89) --------------------------------------------------------


def test_euler_eytelwein_200_degrees():
    wrap = np.deg2rad(200.0)
    ratio = tr.euler_eytelwein_ratio(0.35, wrap)
    assert ratio == pytest.approx(np.exp(0.35 * 200.0 * np.pi / 180.0), rel=1e-14)
    assert ratio == pytest.approx(3.393, abs=5e-4)
    t2 = 50e3
    assert tr.max_pulley_traction_N(t2, 0.35, wrap) == pytest.approx(t2 * (ratio - 1.0))
