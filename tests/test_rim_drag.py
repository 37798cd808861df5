"""Tests of seqopt.physics.rim_drag: idler rim drag (Robinson 2016, eqs 4.64-4.72)."""

import math

import pytest

from seqopt.physics import rim_drag as rd

# A typical Ø127 mm idler roll on two 6204 bearings (d = 20 mm, D = 47 mm,
# C0 = 6550 N), triple axial labyrinth, lithium grease on ISO VG 100 mineral base oil.
ROLL_D_M = 0.127
DM_6204_M = 0.5 * (0.020 + 0.047)
C0_6204_N = 6550.0
# kinematic viscosity of the ISO VG 100 base oil (100 cSt at 40 degC, 11.1 cSt at
# 100 degC) by Walther's relation (ASTM D341), m^2/s, by temperature in degC
OIL_VISCOSITY_M2_S = {0.0: 1824.1e-6, 10.0: 738.4e-6, 20.0: 341.8e-6, 30.0: 176.7e-6,
                      40.0: 100.0e-6}
OIL_DENSITY_KG_M3 = 880.0
LAB = dict(
    labyrinth_lengths_m=[0.004, 0.004, 0.004],
    labyrinth_inner_radii_m=[0.014, 0.018, 0.022],
    labyrinth_outer_radii_m=[0.0145, 0.0185, 0.0225],
)


def _idler_drag_N(speed_m_s, temperature_C, load_N=rd.DIN22112_TEST_LOAD_N, lip_seal=None):
    nu = OIL_VISCOSITY_M2_S[temperature_C]
    return rd.idler_rim_drag_N(
        speed_m_s,
        ROLL_D_M,
        load_N,
        bearing_mean_diameter_m=DM_6204_M,
        bearing_static_rating_N=C0_6204_N,
        oil_kinematic_viscosity_m2_s=nu,
        labyrinth_viscosity_Pa_s=nu * OIL_DENSITY_KG_M3,  # eq 4.67
        lip_seal_diameter_m=lip_seal,
        **LAB,
    )


def _din_speed_m_s():
    return rd.DIN22112_TEST_SPEED_RPM * 2 * math.pi / 60 * ROLL_D_M / 2


def test_labyrinth_linear_in_viscosity_and_speed():
    geo = ([0.004, 0.004], [0.014, 0.018], [0.0145, 0.0185])
    base = rd.labyrinth_moment_axial_N_m(0.3, 50.0, *geo)
    assert rd.labyrinth_moment_axial_N_m(0.6, 50.0, *geo) == pytest.approx(2 * base)
    assert rd.labyrinth_moment_axial_N_m(0.3, 150.0, *geo) == pytest.approx(3 * base)
    rad = ([0.0005, 0.0005], [0.012, 0.016], [0.015, 0.020])
    base_r = rd.labyrinth_moment_radial_N_m(0.3, 50.0, *rad)
    assert rd.labyrinth_moment_radial_N_m(0.9, 50.0, *rad) == pytest.approx(3 * base_r)
    assert rd.labyrinth_moment_radial_N_m(0.3, 25.0, *rad) == pytest.approx(0.5 * base_r)


def test_labyrinth_thin_gap_limit_matches_plane_couette():
    # thin gap h << R: moment -> mu (Omega R / h) (2 pi R L) R
    mu, om, L, R, h = 0.3, 60.0, 0.005, 0.02, 1e-5
    exact = rd.labyrinth_moment_axial_N_m(mu, om, [L], [R], [R + h])
    assert exact == pytest.approx(mu * om * R / h * 2 * math.pi * R * L * R, rel=1e-3)
    # radial disc: integral of mu Omega r / h * 2 pi r^2 dr over [0, R]
    disc = rd.labyrinth_moment_radial_N_m(mu, om, [h], [0.0], [R])
    assert disc == pytest.approx(math.pi * mu * om * R**4 / (2 * h))


def test_palmgren_m0_scales_two_thirds_and_matches_thesis_si_form():
    nu, om, dm = 300e-6, 70.0, DM_6204_M
    m_a = rd.palmgren_no_load_moment_N_m(nu, om, dm)
    assert rd.palmgren_no_load_moment_N_m(2 * nu, om, dm) == pytest.approx(m_a * 2 ** (2 / 3))
    assert rd.palmgren_no_load_moment_N_m(nu, 8 * om, dm) == pytest.approx(m_a * 4.0)
    # thesis's eq 4.66 coefficient 0.1 with dm in m and M in N m
    nu_n = nu * 1e6 * om * 60 / (2 * math.pi)
    assert m_a == pytest.approx(0.1 * 1.75 * nu_n ** (2 / 3) * dm**3, rel=1e-12)
    # below nu n = 2000 held at its threshold value (continuous)
    low = rd.palmgren_no_load_moment_N_m(1e-6, 0.1, dm)
    assert low == pytest.approx(0.1 * 1.75 * 2000 ** (2 / 3) * dm**3)


def test_palmgren_load_moment():
    f1 = rd.palmgren_f1(125.0, C0_6204_N, 0.0008)  # 62-series factor
    assert f1 == pytest.approx(0.0008 * (0.6 * 125.0 / C0_6204_N) ** 0.55)
    m1 = rd.palmgren_load_moment_N_m(125.0, C0_6204_N, DM_6204_M)
    assert m1 == pytest.approx(f1 * 125.0 * DM_6204_M)
    assert rd.palmgren_load_moment_N_m(250.0, C0_6204_N, DM_6204_M) == pytest.approx(m1 * 2**1.55)


def test_rim_drag_total_and_moment_conversion():
    assert rd.moment_to_belt_force_N(0.05, 0.0635) == pytest.approx(0.05 / 0.0635)
    # eq 4.72 literally: 4 (M_lab + M_brg) / D + F_ls
    assert rd.rim_drag_force_N(0.02, 0.03, 0.127, 1.2) == pytest.approx(4 * 0.05 / 0.127 + 1.2)


def test_typical_idler_rim_drag_in_measured_range():
    """Ø127 roll, two 6204, DIN 22112 test condition (650 rpm, 250 N, 20 °C).

    The thesis's Fig. 4.10 (Wheeler & Madden's measurements) survives the text
    extraction only as a caption, without numbers, and Fig. 4.11 is temperatures.
    The band therefore comes from outside the thesis: peripheral running resistances
    of about 1-3 N per roll are usual for such idlers, and idler specifications cap
    the average at about 130 gf (1.3 N) for rolls up to 153 mm. Band 0.5-3 N.
    """
    v = _din_speed_m_s()
    f_lab_only = _idler_drag_N(v, 20.0)
    f_with_lip = _idler_drag_N(v, 20.0, lip_seal=0.020)
    assert 0.5 < f_lab_only < 3.0
    assert 0.5 < f_with_lip < 3.0
    assert f_with_lip > f_lab_only


def test_rim_drag_rises_as_grease_cools():
    # Fig. 4.10: resistance falls with grease temperature; viscosity drives it
    v = _din_speed_m_s()
    drags = [_idler_drag_N(v, T) for T in (0.0, 10.0, 20.0, 30.0, 40.0)]
    assert all(a > b for a, b in zip(drags, drags[1:]))


def test_din22112_scaling_identity_and_laws():
    om_test = rd.DIN22112_TEST_SPEED_RPM * 2 * math.pi / 60
    assert rd.din22112_scaled_rim_drag_N(1.5, om_test) == pytest.approx(1.5)
    assert rd.din22112_scaled_rim_drag_N(1.5, 8 * om_test) == pytest.approx(1.5 * 4)
    assert rd.din22112_scaled_rim_drag_N(1.5, om_test, 500.0, load_share=1.0) == pytest.approx(
        1.5 * 2**1.55
    )
    assert rd.din22112_scaled_rim_drag_N(1.5, om_test, viscosity_ratio=2.0, speed_exponent=1.0) == (
        pytest.approx(3.0)
    )
    # the default 2/3 exponent tracks the physical model's speed dependence (M0-dominated
    # bearing plus viscous labyrinth) within a factor that stays near 1 over 2-6 m/s
    v0 = _din_speed_m_s()
    f0 = _idler_drag_N(v0, 20.0)
    for v in (2.0, 6.0):
        scaled = rd.din22112_scaled_rim_drag_N(f0, rd.roll_angular_speed_rad_s(v, ROLL_D_M))
        assert scaled == pytest.approx(_idler_drag_N(v, 20.0), rel=0.2)
