"""The free-form acceleration table: the same model, run by the simulator."""

import numpy as np
import pytest

from seqopt.schema.load import load_model
from seqopt.schema.schedule import DriveProfile, Schedule
from seqopt.simulate import compile_model, simulate

SMOKE_MODEL = "tests/data/smoke_pouch_2drive.toml"


def linear_start_table(T1_s, T2_s, Ts_s, creep_m_s, speed_m_s, interval_s, n_intervals):
    """Accelerations per interval of the linear-shape breakpoint start (T0 = 0, Tf = Ts)
    when every breakpoint falls on the grid, m/s^2."""
    mid = (np.arange(n_intervals) + 0.5) * interval_s
    return np.select([mid < T1_s, mid < T2_s, mid < Ts_s],
                     [creep_m_s / T1_s, 0.0, (speed_m_s - creep_m_s) / (Ts_s - T2_s)], 0.0)


def test_acceleration_table_reproduces_the_breakpoint_profile():
    """A linear-shape breakpoint start is piecewise constant in acceleration, so as a
    table it must run the same: tensions within 0.1 % of the peak (integrator
    tolerance) and the same distance."""
    model = load_model(SMOKE_MODEL)
    Ts, settle, h = 8.0, 2.0, 0.5
    n = int((Ts + settle) / h)
    drives = [DriveProfile(name=d.name, T0_s=0.0, T1_s=1.0, T2_s=2.0, Tf_s=Ts, Ts_s=Ts,
                           creep_speed_m_s=0.5, speed_m_s=5.0, shape="linear")
              for d in model.drives]
    sched = Schedule(drives=drives)
    table = np.tile(linear_start_table(1.0, 2.0, Ts, 0.5, 5.0, h, n), (len(drives), 1))
    ref = simulate(model, sched, "full", settle_s=settle,
                   compiled=compile_model(model, "full", shapes=("linear",) * len(drives)))
    run = simulate(model, sched, "full", settle_s=settle, acceleration_table_m_s2=table,
                   compiled=compile_model(model, "full", table=(n, h)))
    peak = ref.element_tension_N.max()
    assert np.abs(run.element_tension_N - ref.element_tension_N).max() < 1e-3 * peak
    assert run.drive_distance_m[-1] == pytest.approx(ref.drive_distance_m[-1], rel=1e-5)
    assert run.drive_speed_m_s[-1] == pytest.approx(5.0, rel=1e-3)


def test_table_of_the_wrong_shape_is_refused():
    model = load_model(SMOKE_MODEL)
    sched = Schedule(drives=[DriveProfile(name=d.name, T0_s=0.0, T1_s=1.0, T2_s=2.0, Tf_s=8.0,
                                          Ts_s=8.0, creep_speed_m_s=0.5, speed_m_s=5.0)
                             for d in model.drives])
    with pytest.raises(ValueError, match="acceleration table of shape"):
        simulate(model, sched, "full", settle_s=2.0, acceleration_table_m_s2=np.zeros((2, 3)),
                 compiled=compile_model(model, "full", table=(20, 0.5)))
