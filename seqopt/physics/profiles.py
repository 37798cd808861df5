"""Drive speed profiles for starting and stopping (section 4.3, Figs. 4.15, 6.16, 6.21).

The breakpoint form of Fig. 6.21: breakpoints T0 <= T1 <= T2 <= Tf (s), creep speed v_c
and running speed v (m/s)::

    t < T0          : 0
    T0 <= t < T1    : linear ramp 0 -> v_c             (breakaway to the inspection speed)
    T1 <= t < T2    : v_c                                (creep / inspection period)
    T2 <= t < Tf    : S-curve v_c -> v                  (Harrison eq 4.84, Nordell 4.85-4.86,
                                                          or a linear ramp)
    t >= Tf         : v

Written with :mod:`seqopt.physics._math` only, so the same functions evaluate on numbers
and on CasADi symbols (the breakpoints may themselves be decision variables).
"""

from __future__ import annotations

from seqopt.physics import _math as m

SHAPES = ("harrison", "nordell", "linear")
_EPS_S = 1e-9  # guards the division of zero-length phases


def s_curve_fraction(tau, shape: str = "harrison"):
    """Fraction of the speed change reached at normalised time tau in [0, 1], -.

    Harrison (eq 4.84): (1 - cos(pi tau)) / 2. Nordell (eqs 4.85-4.86): 2 tau^2 for
    tau <= 1/2, -1 + 4 tau - 2 tau^2 after. ``linear``: tau.
    """
    if shape == "harrison":
        return 0.5 * (1.0 - m.cos(3.141592653589793 * tau))
    if shape == "nordell":
        return m.if_else(tau <= 0.5, 2.0 * tau**2, -1.0 + 4.0 * tau - 2.0 * tau**2)
    if shape == "linear":
        return tau
    raise ValueError(f"unknown S-curve shape '{shape}' (one of {', '.join(SHAPES)})")


def s_curve_rate(tau, shape: str = "harrison"):
    """d(fraction)/d(tau) of :func:`s_curve_fraction`, -."""
    if shape == "harrison":
        return 0.5 * 3.141592653589793 * m.sin(3.141592653589793 * tau)
    if shape == "nordell":
        return m.if_else(tau <= 0.5, 4.0 * tau, 4.0 - 4.0 * tau)
    if shape == "linear":
        return 1.0 + 0.0 * tau
    raise ValueError(f"unknown S-curve shape '{shape}' (one of {', '.join(SHAPES)})")


def s_curve_peak_rate(shape: str = "harrison") -> float:
    """Largest d(fraction)/d(tau) of :func:`s_curve_fraction`, -: Harrison (eq 4.84) pi/2
    and Nordell (eqs 4.85-4.86) 2, both at tau = 1/2; linear 1. The S-curve's peak acceleration is this times
    (v - v_c) / (Tf - T2)."""
    peaks = {"harrison": 0.5 * 3.141592653589793, "nordell": 2.0, "linear": 1.0}
    if shape not in peaks:
        raise ValueError(f"unknown S-curve shape '{shape}' (one of {', '.join(SHAPES)})")
    return peaks[shape]


def s_curve_peak_jerk_rate(shape: str = "harrison") -> float:
    """Largest magnitude of d^2(fraction)/d(tau)^2 of :func:`s_curve_fraction`, -:
    Harrison (eq 4.84) pi^2/2 at tau = 0 and 1, Nordell (eqs 4.85-4.86) 4 throughout; the linear shape steps its
    acceleration, so its jerk is unbounded (inf). The S-curve's peak jerk is this times
    (v - v_c) / (Tf - T2)^2."""
    peaks = {"harrison": 0.5 * 3.141592653589793**2, "nordell": 4.0, "linear": float("inf")}
    if shape not in peaks:
        raise ValueError(f"unknown S-curve shape '{shape}' (one of {', '.join(SHAPES)})")
    return peaks[shape]


def ramp_acceleration_m_s2(T0_s, T1_s, creep_speed_m_s) -> float:
    """Acceleration of the linear ramp to the creep speed, v_c / (T1 - T0), m/s^2 (0
    without a creep speed)."""
    return creep_speed_m_s / max(T1_s - T0_s, _EPS_S) if creep_speed_m_s > 0 else 0.0


def peak_s_curve_acceleration_m_s2(T2_s, Tf_s, creep_speed_m_s, speed_m_s,
                                   shape="harrison") -> float:
    """Highest acceleration of the profile's S-curve, (v - v_c) r / (Tf - T2) with r the
    shape's :func:`s_curve_peak_rate`, m/s^2; at mid-curve for Harrison and Nordell."""
    return (speed_m_s - creep_speed_m_s) * s_curve_peak_rate(shape) / max(Tf_s - T2_s, _EPS_S)


def peak_s_curve_jerk_m_s3(T2_s, Tf_s, creep_speed_m_s, speed_m_s, shape="harrison") -> float:
    """Highest jerk of the profile's S-curve, m/s^3 (:func:`s_curve_peak_jerk_rate`). The
    linear ramp to the creep speed steps its acceleration by the profile's definition
    (Fig. 6.21) and is not included."""
    return ((speed_m_s - creep_speed_m_s) * s_curve_peak_jerk_rate(shape)
            / max(Tf_s - T2_s, _EPS_S) ** 2)


def shortest_ramp_s(creep_speed_m_s: float, max_acceleration_m_s2: float | None) -> float:
    """Shortest ramp to the creep speed within an acceleration limit, s: v_c / a_max (0
    without a limit)."""
    if max_acceleration_m_s2 is None or creep_speed_m_s <= 0:
        return 0.0
    return creep_speed_m_s / max_acceleration_m_s2


def shortest_s_curve_s(creep_speed_m_s: float, speed_m_s: float, shape: str,
                       max_acceleration_m_s2: float | None = None,
                       max_jerk_m_s3: float | None = None) -> float:
    """Shortest S-curve from v_c to v within an acceleration and a jerk limit, s: the peak
    acceleration (v - v_c) r / d <= a_max and the peak jerk (v - v_c) j / d^2 <= j_max
    give d >= (v - v_c) r / a_max and d >= sqrt((v - v_c) j / j_max), with r and j the
    shape's :func:`s_curve_peak_rate` and :func:`s_curve_peak_jerk_rate`."""
    dv = speed_m_s - creep_speed_m_s
    d = 0.0
    if max_acceleration_m_s2 is not None:
        d = max(d, dv * s_curve_peak_rate(shape) / max_acceleration_m_s2)
    if max_jerk_m_s3 is not None:
        d = max(d, (dv * s_curve_peak_jerk_rate(shape) / max_jerk_m_s3) ** 0.5)
    return d


def _clip01(x):
    return m.fmin(m.fmax(x, 0.0), 1.0)


def start_speed_m_s(t_s, T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s, speed_m_s, shape="harrison"):
    """Drive speed of the breakpoint start profile (Fig. 6.21), m/s."""
    ramp = creep_speed_m_s * _clip01((t_s - T0_s) / m.fmax(T1_s - T0_s, _EPS_S))
    tau = _clip01((t_s - T2_s) / m.fmax(Tf_s - T2_s, _EPS_S))
    s = (speed_m_s - creep_speed_m_s) * s_curve_fraction(tau, shape)
    return m.if_else(t_s < T2_s, ramp, creep_speed_m_s + s)


def start_acceleration_m_s2(t_s, T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s, speed_m_s,
                            shape="harrison"):
    """Drive acceleration of the breakpoint start profile (derivative of
    :func:`start_speed_m_s`), m/s^2."""
    d1 = m.fmax(T1_s - T0_s, _EPS_S)
    d2 = m.fmax(Tf_s - T2_s, _EPS_S)
    in_ramp = m.if_else(t_s >= T0_s, 1.0, 0.0) * m.if_else(t_s < T1_s, 1.0, 0.0)
    in_s = m.if_else(t_s >= T2_s, 1.0, 0.0) * m.if_else(t_s < Tf_s, 1.0, 0.0)
    tau = _clip01((t_s - T2_s) / d2)
    return (in_ramp * creep_speed_m_s / d1
            + in_s * (speed_m_s - creep_speed_m_s) * s_curve_rate(tau, shape) / d2)


def s_curve_integral(tau, shape: str = "harrison"):
    """Integral of :func:`s_curve_fraction` from 0 to tau, -.

    Harrison: tau/2 - sin(pi tau) / (2 pi); Nordell: 2 tau^3 / 3 for tau <= 1/2, then
    -tau + 2 tau^2 - 2 tau^3 / 3 + 1/6; linear: tau^2 / 2. All reach 1/2 at tau = 1.
    """
    if shape == "harrison":
        return 0.5 * tau - m.sin(3.141592653589793 * tau) / (2.0 * 3.141592653589793)
    if shape == "nordell":
        return m.if_else(tau <= 0.5, 2.0 * tau**3 / 3.0,
                         -tau + 2.0 * tau**2 - 2.0 * tau**3 / 3.0 + 1.0 / 6.0)
    if shape == "linear":
        return 0.5 * tau**2
    raise ValueError(f"unknown S-curve shape '{shape}' (one of {', '.join(SHAPES)})")


def start_position_m(t_s, T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s, speed_m_s, shape="harrison"):
    """Distance travelled by time t on the breakpoint start profile (the integral of
    :func:`start_speed_m_s`; at t = Ts it is eq 6.26), m."""
    d1 = m.fmax(T1_s - T0_s, _EPS_S)
    d2 = m.fmax(Tf_s - T2_s, _EPS_S)
    v_creep, v_run = creep_speed_m_s, speed_m_s
    u = m.fmin(m.fmax(t_s - T0_s, 0.0), T1_s - T0_s)  # time into the ramp
    ramp = v_creep * u**2 / (2.0 * d1)
    creep = v_creep * m.fmin(m.fmax(t_s - T1_s, 0.0), T2_s - T1_s)
    tau = _clip01((t_s - T2_s) / d2)
    s_part = v_creep * tau * d2 + (v_run - v_creep) * d2 * s_curve_integral(tau, shape)
    run = v_run * m.fmax(t_s - Tf_s, 0.0)
    return ramp + creep + s_part + run


PROFILE_SEGMENTS = ("rest", "ramp", "creep", "s_curve", "run")


def segment_motion(segment: str, t_s, T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s, speed_m_s,
                   shape="harrison"):
    """Position (m), speed (m/s) and acceleration (m/s^2) of the breakpoint start profile
    (Fig. 6.21) at times ``t_s`` known to lie in one of its segments, without the
    clipping and switching of :func:`start_speed_m_s`.

    ``segment`` is one of :data:`PROFILE_SEGMENTS`: ``rest`` (t <= T0), ``ramp``
    (T0..T1), ``creep`` (T1..T2), ``s_curve`` (T2..Tf), ``run`` (t >= Tf). Inside its
    segment each expression is smooth in t and in the breakpoints, which is what a mesh
    whose interval boundaries follow the breakpoints needs. The position is the integral
    of the speed (eq 6.26 at t = Ts); the S-curve is Harrison's (eq 4.84), Nordell's
    (eqs 4.85-4.86) or linear.
    """
    v_creep, v_run = creep_speed_m_s, speed_m_s
    zero = 0.0 * t_s
    if segment == "rest":
        return zero, zero, zero
    ramp_end_m = v_creep * (T1_s - T0_s) / 2.0
    if segment == "ramp":
        if v_creep == 0:  # no creep speed: the ramp has no length and moves nothing
            return zero, zero, zero
        u = t_s - T0_s
        d1 = T1_s - T0_s
        return v_creep * u**2 / (2.0 * d1), v_creep * u / d1, v_creep / d1 + zero
    creep_end_m = ramp_end_m + v_creep * (T2_s - T1_s)
    if segment == "creep":
        return ramp_end_m + v_creep * (t_s - T1_s), v_creep + zero, zero
    d2 = Tf_s - T2_s
    if segment == "s_curve":
        tau = (t_s - T2_s) / d2
        x = creep_end_m + v_creep * tau * d2 + (v_run - v_creep) * d2 * s_curve_integral(tau, shape)
        return (x, v_creep + (v_run - v_creep) * s_curve_fraction(tau, shape),
                (v_run - v_creep) * s_curve_rate(tau, shape) / d2)
    if segment == "run":
        return creep_end_m + (v_creep + v_run) * d2 / 2.0 + v_run * (t_s - Tf_s), v_run + zero, zero
    raise ValueError(f"unknown profile segment '{segment}' (one of "
                     f"{', '.join(PROFILE_SEGMENTS)})")


def start_distance_m(T0_s, T1_s, T2_s, Tf_s, Ts_s, creep_speed_m_s, speed_m_s, shape="harrison"):
    """Distance a drive travels by Ts on the breakpoint profile (eq 6.26), m.

    x = v_c (T1 - T0)/2 + v_c (T2 - T1) + (v_c + v)(Tf - T2)/2 + v (Ts - Tf).
    The S-curve term is exact for the three shapes, which are all point-symmetric about
    their midpoint. With v = 5, v_c = 0.5, T0 = 0, T1 = 2, T2 = 4, Tf = Ts = 20 this is
    45.5 m, the figure of section 6.5.2.
    """
    del shape  # all shapes here are point-symmetric, so the mean speed is (v_c + v) / 2
    return (creep_speed_m_s * (T1_s - T0_s) / 2.0 + creep_speed_m_s * (T2_s - T1_s)
            + (creep_speed_m_s + speed_m_s) * (Tf_s - T2_s) / 2.0 + speed_m_s * (Ts_s - Tf_s))


def stop_speed_m_s(t_s, t_stop_s, duration_s, T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s, speed_m_s,
                   shape="harrison"):
    """A controlled stop as the start profile mirrored in time, m/s.

    The stop begins at ``t_stop_s`` and lasts ``duration_s`` (= the start's Ts); its speed at
    t is the start's speed at Ts - (t - t_stop), and the full speed before t_stop.
    """
    t_mirror = duration_s - (t_s - t_stop_s)
    v = start_speed_m_s(t_mirror, T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s, speed_m_s, shape)
    return m.if_else(t_s < t_stop_s, speed_m_s, v)


def stop_position_m(t_s, t_stop_s, duration_s, T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s,
                    speed_m_s, shape="harrison"):
    """Distance travelled by time t on a start followed by a controlled stop at
    ``t_stop_s`` (the integral of :func:`start_speed_m_s`, then of
    :func:`stop_speed_m_s`), m. The stop's distance is the start's (eq 6.26) by symmetry."""
    args = (T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s, speed_m_s, shape)
    before = start_position_m(t_s, *args)
    at_stop = start_position_m(t_stop_s, *args)
    t_mirror = duration_s - (t_s - t_stop_s)
    after = at_stop + start_position_m(duration_s, *args) - start_position_m(t_mirror, *args)
    return m.if_else(t_s < t_stop_s, before, after)


def stop_acceleration_m_s2(t_s, t_stop_s, duration_s, T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s,
                           speed_m_s, shape="harrison"):
    """Acceleration of :func:`stop_speed_m_s`, m/s^2."""
    t_mirror = duration_s - (t_s - t_stop_s)
    a = start_acceleration_m_s2(t_mirror, T0_s, T1_s, T2_s, Tf_s, creep_speed_m_s, speed_m_s, shape)
    return m.if_else(t_s < t_stop_s, 0.0, -a)
