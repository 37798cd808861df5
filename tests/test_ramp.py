"""Tests of seqopt.physics.ramp: the velocity ramp of the drag forces (eq 4.61)."""

import math

import casadi as ca
import numpy as np
import pytest

from seqopt.physics.ramp import velocity_ramp
from seqopt.schema.model import DragRamp

# the model file's default ramp (thesis Fig. 4.7)
X_F = DragRamp().speed_m_s
N = DragRamp().exponent


def test_default_ramp_is_the_thesis_ramp():
    assert (X_F, N) == (0.1, 20.0)


def test_ramp_zero_at_rest_and_one_at_ramp_speed():
    assert velocity_ramp(0.0, X_F, N) == 0.0
    assert velocity_ramp(X_F, X_F, N) == pytest.approx(1.0, abs=1e-15)
    assert velocity_ramp(-X_F, X_F, N) == pytest.approx(-1.0, abs=1e-15)
    assert abs(velocity_ramp(2 * X_F, X_F, N) - 1.0) < 1e-3
    assert abs(velocity_ramp(5.0, X_F, N) - 1.0) < 1e-12


def test_ramp_is_odd():
    v = np.linspace(-1.0, 1.0, 2001)
    np.testing.assert_allclose(velocity_ramp(-v, X_F, N), -velocity_ramp(v, X_F, N), atol=1e-15)


def test_ramp_continuous():
    v = np.linspace(-0.5, 0.5, 200001)
    R = velocity_ramp(v, X_F, N)
    # steepest slope is ~1/x_f near 0 and ~n/(4 x_f) at x_f: steps of dv must stay small
    assert np.max(np.abs(np.diff(R))) < 60 * (v[1] - v[0]) / X_F


def test_ramp_monotone_to_ramp_speed_then_bounded_overshoot():
    v = np.linspace(0.0, X_F, 5001)
    assert np.all(np.diff(velocity_ramp(v, X_F, N)) > 0)
    # documented: not monotone on [0, 2 x_f]; overshoot above x_f is at most ~1.4 %
    v2 = np.linspace(X_F, 2 * X_F, 5001)
    R2 = velocity_ramp(v2, X_F, N)
    assert 1.0 < R2.max() < 1.015
    assert np.all(R2 >= 1.0 - 1e-12)


def test_ramp_casadi_and_finite_jacobian_at_zero():
    v = ca.SX.sym("v")
    R = velocity_ramp(v, X_F, N)
    J = ca.Function("J", [v], [ca.jacobian(R, v)])
    f = ca.Function("f", [v], [R])
    for x in (0.0, 1e-9, X_F, -0.05, 3.0):
        assert float(f(x)) == pytest.approx(float(velocity_ramp(x, X_F, N)), abs=1e-14)
    j0 = float(J(0.0))
    assert math.isfinite(j0)
    assert j0 == pytest.approx(1.0 / X_F)  # dR/dv at rest = 1/x_f
    assert math.isfinite(float(J(X_F)))
