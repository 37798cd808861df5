"""Speed control and load sharing of variable-speed belt conveyor drives.

The thesis holds every drive on its speed profile (section 4.2.6). An installed drive is
a variable-speed drive whose speed controller has a finite bandwidth; several drives on
one belt share the load by droop or by master-slave torque following. These are the
controller's pure functions; :mod:`seqopt.model.control` joins them to the model file
and :class:`seqopt.model.dynamics.BeltDynamics` puts them in the one right-hand side.

Forces are at the belt line (N), speeds at the belt (m/s): a drive of radius R with
torque T pulls with F = T / R.

PI speed controller on a mass (Astrom and Murray, *Feedback Systems*, 2008, sections
10.3 and 11.3; Astrom and Hagglund, *Advanced PID Control*, 2006, section 3.5 for the
anti-windup): a drive accelerating a rigid mass M with the force

    F = K_p e + K_i z,    dz/dt = e,    e = v_ref - v

closes the loop

    V / V_ref = (K_p s + K_i) / (M s^2 + K_p s + K_i)
              = (2 zeta w_n s + w_n^2) / (s^2 + 2 zeta w_n s + w_n^2)        (1)

with w_n = sqrt(K_i / M) and zeta = K_p / (2 sqrt(K_i M)). Its -3 dB bandwidth is

    w_b = w_n sqrt(1 + 2 zeta^2 + sqrt((1 + 2 zeta^2)^2 + 1))                 (2)

(``|G(j w_b)|^2 = 1/2`` solved for w_b), and its response to a unit step of reference is

    y(t) = 1 - exp(-zeta w_n t) (cos(w_d t) - zeta w_n sin(w_d t) / w_d)      (3)

with w_d = w_n sqrt(1 - zeta^2) (the zero of (1) adds the derivative of the plain
second-order response, scaled by 2 zeta / w_n, to it).

RHS-safe functions use only arithmetic from :mod:`seqopt.physics._math`, so they take
floats, numpy arrays and CasADi symbols.
"""

from __future__ import annotations

import math

import numpy as np

from seqopt.physics import _math as m

# --------------------------------------------------------------------------- PI design
def bandwidth_factor(damping_ratio: float) -> float:
    """Ratio w_b / w_n of the PI loop's -3 dB bandwidth to its natural frequency, eq (2).

    Parameters
    ----------
    damping_ratio : float
        zeta of the closed loop (dimensionless), > 0.

    Returns
    -------
    float
        sqrt(1 + 2 zeta^2 + sqrt((1 + 2 zeta^2)^2 + 1)) (dimensionless); 2.05 at
        zeta = 0.7, 2.48 at zeta = 1.
    """
    a = 1.0 + 2.0 * damping_ratio**2
    return math.sqrt(a + math.sqrt(a * a + 1.0))


def natural_frequency_rad_s(bandwidth_rad_s: float, damping_ratio: float) -> float:
    """Natural frequency w_n of the PI loop with the -3 dB bandwidth w_b, eq (2), rad/s."""
    return bandwidth_rad_s / bandwidth_factor(damping_ratio)


def pi_gains(bandwidth_rad_s: float, damping_ratio: float, mass_kg: float
             ) -> tuple[float, float]:
    """PI gains that give a mass the closed-loop bandwidth and damping asked for, eq (1).

    K_p = 2 zeta w_n M, K_i = w_n^2 M, with w_n from the bandwidth by eq (2).

    Parameters
    ----------
    bandwidth_rad_s : float
        -3 dB bandwidth w_b of the speed loop (rad/s), > 0.
    damping_ratio : float
        zeta (dimensionless), > 0.
    mass_kg : float
        Mass the drive accelerates, at the belt line (kg), > 0.

    Returns
    -------
    (float, float)
        K_p (N s/m, force per speed error) and K_i (N/m, force per integrated speed
        error, i.e. per metre of position error).
    """
    wn = natural_frequency_rad_s(bandwidth_rad_s, damping_ratio)
    return 2.0 * damping_ratio * wn * mass_kg, wn * wn * mass_kg


def closed_loop_of_gains(kp_N_s_per_m: float, ki_N_per_m: float, mass_kg: float
                         ) -> tuple[float, float]:
    """(w_n rad/s, zeta) of the PI loop on a mass M, eq (1): w_n = sqrt(K_i / M),
    zeta = K_p / (2 sqrt(K_i M))."""
    return math.sqrt(ki_N_per_m / mass_kg), kp_N_s_per_m / (2.0 * math.sqrt(ki_N_per_m * mass_kg))


def pi_step_response(t_s, natural_frequency_rad_s: float, damping_ratio: float):
    """Speed response of the PI loop (1) to a unit step of reference, eq (3).

    Parameters
    ----------
    t_s : float or numpy.ndarray
        Time after the step (s), >= 0.
    natural_frequency_rad_s, damping_ratio : float
        w_n (rad/s) and zeta (dimensionless) of the loop.

    Returns
    -------
    numpy.ndarray
        y(t) (dimensionless, speed over the step's size); underdamped, critically and
        overdamped loops alike (the cosine and sine of an imaginary w_d are cosh, sinh).
    """
    t = np.asarray(t_s, float)
    wn, z = natural_frequency_rad_s, damping_ratio
    sigma = z * wn
    wd = wn * np.sqrt(complex(1.0 - z * z))
    if abs(wd) < 1e-12 * wn:  # critically damped: sin(w_d t) / w_d -> t
        osc = 1.0 - sigma * t
    else:
        osc = (np.cos(wd * t) - sigma * np.sin(wd * t) / wd).real
    return 1.0 - np.exp(-sigma * t) * osc


def pi_peak(natural_frequency_rad_s: float, damping_ratio: float) -> tuple[float, float]:
    """(time of the first peak s, overshoot as a fraction of the step) of eq (3), zeta < 1.

    dy/dt = exp(-sigma t) (2 sigma cos(w_d t) + (w_d - sigma^2 / w_d) sin(w_d t)) vanishes
    first at w_d t_p = pi - atan2(2 sigma w_d, w_d^2 - sigma^2), sigma = zeta w_n.
    """
    if not 0.0 < damping_ratio < 1.0:
        raise ValueError("the PI loop has a first peak only for 0 < damping_ratio < 1")
    wn, z = natural_frequency_rad_s, damping_ratio
    sigma, wd = z * wn, wn * math.sqrt(1.0 - z * z)
    tp = (math.pi - math.atan2(2.0 * sigma * wd, wd * wd - sigma * sigma)) / wd
    return tp, float(pi_step_response(tp, wn, z)) - 1.0


def default_tracking_time_s(kp_N_s_per_m: float, ki_N_per_m: float) -> float:
    """Anti-windup tracking time T_t = T_i / 2, with T_i = K_p / K_i the integral time, s.

    Astrom and Hagglund (2006, section 3.5) advise T_d < T_t < T_i; a PI has no T_d, and
    half the integral time lets the integrator follow the saturation promptly without
    fighting the proportional part.
    """
    return 0.5 * kp_N_s_per_m / ki_N_per_m


# --------------------------------------------------------------------------- RHS-safe
def droop_slope_m_s_per_N(droop_percent: float, running_speed_m_s: float,
                          rated_traction_N: float) -> float:
    """Droop slope delta: the fall of the speed reference per newton of drive force, s/kg.

    A droop of D % lowers the reference by D % of the running speed at rated traction:
    delta = (D / 100) v_run / F_rated ((m/s) per N).
    """
    return 0.01 * droop_percent * running_speed_m_s / rated_traction_N


def torque_limited_N(force_N, limit_N):
    """The force clipped to +-limit, as a drive's current limit clips its torque, N.
    RHS-safe.

    A hard clip, so that below the limit the loop is exactly the linear one of eq (1) and
    a steady state shares the load exactly by the droop lines or ratios; the kink at the
    limit is what the integrator and the optimiser see only where the limit is reached.
    """
    return m.fmin(m.fmax(force_N, -limit_N), limit_N)


def pi_demand_N(speed_error_m_s, integral_m, kp_N_s_per_m, ki_N_per_m, droop_m_s_per_N):
    """Force the PI speed controller asks for before its limit, with droop, N. RHS-safe.

    The controller acts on e = v_ref - delta F - v, its reference lowered by the droop
    of its own demand F = K_p e + K_i z; solved for F (the droop loop has no lag):

        F = (K_p (v_ref - v) + K_i z) / (1 + K_p delta)

    Parameters
    ----------
    speed_error_m_s : float or symbol
        v_ref - v (m/s).
    integral_m : float or symbol
        The integrator's state z (m), the integral of e.
    kp_N_s_per_m, ki_N_per_m : float
        Gains K_p (N s/m) and K_i (N/m).
    droop_m_s_per_N : float
        Droop slope delta (s/kg, (m/s) per N); 0 for an isochronous drive.
    """
    return ((kp_N_s_per_m * speed_error_m_s + ki_N_per_m * integral_m)
            / (1.0 + kp_N_s_per_m * droop_m_s_per_N))


def pi_integral_rate_m_s(speed_error_m_s, demand_N, applied_N, droop_m_s_per_N, ki_N_per_m,
                         tracking_time_s):
    """dz/dt of the PI's integrator with back-calculation anti-windup, m/s. RHS-safe.

    dz/dt = (v_ref - v - delta F) + (F_applied - F) / (K_i T_t): the error after droop,
    and, while the limit holds the applied force below the demand, a pull back at the
    rate 1 / T_t (Astrom and Hagglund 2006, eq 3.9, with the integral K_i z).
    """
    return (speed_error_m_s - droop_m_s_per_N * demand_N
            + (applied_N - demand_N) / (ki_N_per_m * tracking_time_s))


def slave_demand_N(master_force_N, master_rated_N: float, slave_rated_N: float,
                   ratio: float):
    """Force a slave drive asks for when it follows its master, N. RHS-safe.

    The master's torque reference is passed in per unit of its rating and the slave
    applies ``ratio`` times that per unit of its own: F_s = r F_m F_rated,s / F_rated,m.
    """
    return ratio * master_force_N * (slave_rated_N / master_rated_N)


def first_order_lag_rate(state, target, time_constant_s: float):
    """d(state)/dt of a first-order lag, (target - state) / tau. RHS-safe."""
    return (target - state) / time_constant_s
