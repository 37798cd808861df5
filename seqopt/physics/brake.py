"""Holding brakes after a power failure: when they set and how fast their force rises.

Robinson (2016) section 5.5 names the emergency stop of a long conveyor as "a power
failure at the motor, and sometimes a brake applied at an appropriate location"; the
thesis gives no brake law (its site conveyor has none). The law here is ours: a
fail-safe (spring-applied) brake sets ``delay_s`` after the power fails (its release
magnets' decay, or a timer in its control), then its force rises to ``force_N`` over
``ramp_s`` (the hydraulic or thruster ramp) along a cubic smoothstep, which is
continuous with a continuous first derivative in time and in both timing parameters, so
the right-hand side stays smooth for the integrator's sensitivities and for IPOPT.

On the belt the brake acts as a smooth Coulomb force against the drive node's speed
(:func:`brake_force_on_belt_N`). A delay and a ramp of zero are a brake at full force
from the instant the power fails.

Arithmetic only (:mod:`seqopt.physics._math`): floats, numpy arrays and CasADi symbols;
the times may be decision variables.
"""

from __future__ import annotations

from seqopt.physics import _math as m

BRAKE_SLIP_SPEED_M_S = 0.01
"""Speed over which the brake's Coulomb force reverses, m/s: F tanh(v / 0.01)."""


def brake_engagement(t_since_failure_s, delay_s, ramp_s):
    """Fraction of its full force a brake applies, ``t_since_failure_s`` after the power
    fails (dimensionless, 0 to 1).

    0 until ``delay_s``; then the smoothstep 3 s^2 - 2 s^3 of s = (t - delay) / ramp; 1
    from ``delay_s + ramp_s`` on. A ramp of zero sets the brake fully at the delay (a
    step); a negative time (before the failure) gives 0.

    Parameters
    ----------
    t_since_failure_s : float, array or CasADi symbol
        Time since the power failed, s.
    delay_s : float or CasADi symbol
        The brake's delay after the failure, s (>= 0).
    ramp_s : float or CasADi symbol
        Time from the brake touching to its full force, s (>= 0).
    """
    s = (t_since_failure_s - delay_s) / m.fmax(ramp_s, 1e-12)
    s = m.fmin(m.fmax(s, 0.0), 1.0)
    smooth = s * s * (3.0 - 2.0 * s)
    return m.if_else(t_since_failure_s >= delay_s + ramp_s, 1.0,
                     m.if_else(t_since_failure_s <= delay_s, 0.0, smooth))


def applied_brake_force_N(t_since_failure_s, delay_s, ramp_s, force_N):
    """The brake force applied ``t_since_failure_s`` after the power fails, N: the full
    force ``force_N`` (at the belt line) times :func:`brake_engagement`."""
    return force_N * brake_engagement(t_since_failure_s, delay_s, ramp_s)


def brake_force_on_belt_N(applied_N, speed_m_s, slip_speed_m_s=BRAKE_SLIP_SPEED_M_S):
    """The applied brake force on the drive node moving at ``speed_m_s``: a smooth
    Coulomb force -F tanh(v / slip speed) against the motion, N."""
    return -applied_N * m.tanh(speed_m_s / slip_speed_m_s)
