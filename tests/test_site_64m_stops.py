"""Robinson (2016) sections 5.4 and 5.5 on the 64 m site conveyor, as trends.

Section 5.4 (controlled stops, the starts mirrored, velocity held): "the drive torque for
the loaded cases decays to a non-zero value, once the system has come to a halt ... the
motor acting as a brake to prevent rollback of the belt and bulk material", while "the
torque on the motor decays to zero" empty (the loop's weight balances). Section 5.5:
the site has no brake, "an emergency stop simply sees the power cut to the motor, and
the system comes to rest under its own weight and friction", and "a stopping time of
4.5 s for a fully loaded belt is longer than required".

What the code computes (128 elements, the problem's 9 s S-curve, 5 to 15 s at speed):
the loaded belt's controlled stop ends holding 1082 N (the load's downhill pull; 542 N
half loaded), the empty one 2-4 N; after a power failure the loaded belt is at rest
(every node below 0.05 m/s) 4.7-5.0 s later, by the phase of the counterweight's
oscillation at the failure (the drive node 4.3 s), the half-loaded 5.9-6.1 s, and the
anti-rollback then holds the same 1080 N (541 N half loaded). So the power-fail stop is shorter than the
9 s controlled stop; against the 4.5 s stop it is about as long (the drive node a little
shorter, the furthest node a little longer), which these tests do not claim. Empty, the
belt coasts on its drag alone for 10.1 s, longer than either.
"""

import os
from pathlib import Path

import numpy as np
import pytest

from seqopt.limits import running_traction_N
from seqopt.optimise.estop import estop_metrics
from seqopt.schema.problem import load_problem
from seqopt.simulate import simulate

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
REST_M_S = 0.05


def _runs(elements, cases=("full", "empty")):
    problem = load_problem(ROOT / "problems" / "robinson2016_site_64m.toml")
    schedule = problem.reference_schedule()
    hold = {}
    out = {}
    for case in cases:
        stop = simulate(problem.model, schedule, case, event="stop", settle_s=5.0,
                        elements=elements)
        estop = simulate(problem.model, schedule, case, event="estop", settle_s=10.0,
                         elements=elements)
        hold[case] = float(stop.compiled.dyn.rest_drive_forces_N()[0])
        out[case] = (stop, estop)
    return problem, schedule, hold, out


def _check(elements, cases):
    problem, schedule, hold, out = _runs(elements, cases)
    Ts = schedule.duration_s
    ends = {}
    for case, (stop, estop) in out.items():
        end = float(stop.drive_traction_N[-1, 0])
        ends[case] = end
        m = estop_metrics(estop, REST_M_S)
        if case == "empty":
            continue
        # 5.4: the loaded belt's torque decays to a non-zero value, the load's pull
        assert end > 0.3 * float(running_traction_N(stop.mesh)[0])
        assert end == pytest.approx(hold[case], rel=0.05)
        # 5.5: the power-fail stop is shorter than the controlled stop, and the loaded
        # belt is then held (by the anti-rollback) with the same non-zero force
        assert m["time_to_rest_s"] is not None and m["time_to_rest_s"] < Ts
        i0 = int(np.searchsorted(estop.t_s, estop.power_fail_s - 1e-9))
        assert float(estop.drive_traction_N[i0 + 1, 0]) == pytest.approx(0.0, abs=1.0)
        assert m["end_traction_N"][0] == pytest.approx(hold[case], rel=0.05)
    if "empty" in ends:
        # empty, the loop's weight balances: the torque decays to (nearly) zero
        assert abs(ends["empty"]) < 0.02 * ends["full"]
    return ends


def test_site_64m_stop_trends_smoke():
    """On 32 elements, loaded and empty."""
    _check(32, ("full", "empty"))


@pytest.mark.slow
def test_site_64m_stop_trends_on_the_models_mesh():
    ends = _check(None, ("full", "half", "empty"))
    assert ends["empty"] < ends["half"] < ends["full"]
