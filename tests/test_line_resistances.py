"""Tests of the resistances along the belt line: gravity (eq 4.60), flexure (4.62), idler
skew after CEMA (4.79-4.81) and DIN 22101's lumped main resistance."""

import math

import numpy as np
import pytest

from seqopt.physics.din22101 import din22101_main_resistance_N_per_m
from seqopt.physics.flexure import flexure_force_weight_fraction_N
from seqopt.physics.gravity import GRAVITY_M_S2, gravity_force_N
from seqopt.physics.skew import cema_skew_resistance_from_angle_N


def test_gravity_sum_over_a_flight_is_q_g_H():
    q, L, H = 50.0, 100.0, 10.0
    rng = np.random.default_rng(1)
    # uneven mesh and uneven profile, same total length and rise
    lengths = rng.uniform(0.5, 1.5, 37)
    lengths *= L / lengths.sum()
    rises = rng.uniform(-0.05, 0.25, 37) * lengths
    rises *= H / rises.sum()
    total = np.sum(gravity_force_N(q * lengths, rises / lengths))
    assert total == pytest.approx(q * 9.81 * H, rel=1e-12)
    assert GRAVITY_M_S2 == 9.81


def test_flexure_is_the_weight_fraction():
    assert flexure_force_weight_fraction_N(1500.0, 0.012) == pytest.approx(18.0)


def test_skew_hand_calculation_of_4_79_to_4_81():
    L, wb, wm, mu = 1000.0, 250.0, 1200.0, 0.5
    alpha = math.radians(0.4)
    hand = mu * math.tan(alpha) * L * (wb + wm)
    assert cema_skew_resistance_from_angle_N(L, wb, wm, alpha, mu) == pytest.approx(hand)
    assert cema_skew_resistance_from_angle_N(L, wb, wm, alpha, mu, r_rim=0.5) == (
        pytest.approx(0.5 * hand))


def test_din22101_main_resistance_hand_calculation():
    qr, qb, qg, delta, f = 20.0, 30.0, 100.0, 0.05, 0.02
    hand = f * 9.81 * (qr + (qb + qg) * math.cos(delta))
    got = din22101_main_resistance_N_per_m(f, qr, qb, qg, math.cos(delta))
    assert got == pytest.approx(hand)
    # horizontal, 500 m: 0.02*500*9.81*(20+130) = 14715 N
    assert 500.0 * din22101_main_resistance_N_per_m(f, qr, qb, qg, 1.0) == pytest.approx(14715.0)
