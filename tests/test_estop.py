"""Emergency stops: the brake law, its fields' faults, and the [estop] optimisation.

The optimisation runs on the downhill regenerative example route at 12 elements, loaded,
with the top drive's brake alone (delay, ramp and force free): small enough for the
default run. The full problem (problems/example_downhill_regenerative_estop.toml, both
loading cases, both brakes) is the slow test.
"""

import json
import math
import os
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from seqopt.cli import ESTOP_FINDING_EXIT, main
from seqopt.errors import InputError
from seqopt.optimise.estop import (decision_variables, model_with_brakes, optimise_estop,
                                   verify_estop)
from seqopt.physics.brake import (applied_brake_force_N, brake_engagement,
                                  brake_force_on_belt_N)
from seqopt.schema.load import load_model
from seqopt.schema.problem import load_problem
from seqopt.simulate import compile_model

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
DOWNHILL = ROOT / "models" / "example_downhill_regenerative.toml"

SMALL = f"""
model = "{DOWNHILL}"
loading = ["full"]
elements = 12

[start]
duration_s = 40.0
speed_m_s = 4.0

[limits]
traction_utilisation = 1.0
takeup_margin_m = 0.2
min_tension_N = 5000.0
max_tension_N = 360000.0

[estop]
max_stopping_distance_m = {{distance}}
running_s = 4.0
horizon_s = 20.0
max_speed_m_s = 4.4
sample_dt_s = 0.25

[[estop.brakes]]
drive = "tail"
delay_s = [0.1, 2.0]
ramp_s = [0.2, 6.0]
force_N = [60000.0, 250000.0]
"""


def _problem(tmp_path, text, name="p.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# ------------------------------------------------------------------------ brake law
def test_brake_engagement_is_zero_then_smooth_then_full():
    t = np.array([-1.0, 0.0, 0.5, 0.75, 1.0, 1.25, 1.5, 3.0])
    f = brake_engagement(t, 0.5, 1.0)
    assert f[0] == f[1] == f[2] == 0.0
    assert f[4] == pytest.approx(0.5)                       # the smoothstep's midpoint
    assert f[-1] == f[-2] == 1.0
    assert np.all(np.diff(f) >= 0)
    # continuous slope at both ends of the ramp (C1): one-sided slopes vanish there
    h = 1e-6
    for edge in (0.5, 1.5):
        left = (brake_engagement(edge, 0.5, 1.0) - brake_engagement(edge - h, 0.5, 1.0)) / h
        right = (brake_engagement(edge + h, 0.5, 1.0) - brake_engagement(edge, 0.5, 1.0)) / h
        assert abs(left) < 1e-4 and abs(right) < 1e-4
    # peak slope of the smoothstep: 1.5 / ramp
    tt = np.linspace(0.5, 1.5, 2001)
    assert np.max(np.gradient(brake_engagement(tt, 0.5, 1.0), tt)) == pytest.approx(1.5, rel=1e-3)


def test_zero_delay_and_ramp_is_full_force_at_the_failure():
    assert brake_engagement(0.0, 0.0, 0.0) == 1.0
    assert brake_engagement(-1e-9, 0.0, 0.0) == 0.0
    assert applied_brake_force_N(2.0, 0.3, 0.0, 5e4) == 5e4
    assert applied_brake_force_N(0.29, 0.3, 0.0, 5e4) == 0.0


def test_brake_law_on_casadi_symbols_agrees_and_has_finite_sensitivities():
    t, d, r = ca.SX.sym("t"), ca.SX.sym("d"), ca.SX.sym("r")
    f = applied_brake_force_N(t, d, r, 1e5)
    fun = ca.Function("f", [t, d, r], [f, ca.jacobian(f, ca.vertcat(d, r))])
    for tv in (0.2, 0.8, 1.3, 2.0):
        val, jac = fun(tv, 0.5, 1.0)
        assert float(val) == pytest.approx(applied_brake_force_N(tv, 0.5, 1.0, 1e5))
        assert np.all(np.isfinite(np.array(jac)))
    # inside the ramp a later brake gives less force (dF/ddelay < 0)
    _v, jac = fun(1.0, 0.5, 1.0)
    assert float(jac[0]) < 0 and float(jac[1]) < 0


def test_brake_force_on_belt_opposes_motion():
    assert brake_force_on_belt_N(1e4, 1.0) == pytest.approx(-1e4)
    assert brake_force_on_belt_N(1e4, -1.0) == pytest.approx(1e4)
    assert brake_force_on_belt_N(1e4, 0.0) == 0.0


def test_default_timing_is_full_force_from_the_failure():
    """A model without brake timing applies each brake's full force from the instant the
    power fails (the behaviour before the timing fields existed)."""
    model = load_model(DOWNHILL)
    plain = model.model_copy(update={"drives": [
        d.model_copy(update={"brake_delay_s": 0.0, "brake_ramp_s": 0.0}) for d in model.drives]})
    c = compile_model(plain, "full", 12)
    p = np.zeros(c.dyn.n_params)
    p[-1] = 10.0
    for t in (10.0, 10.5, 30.0):
        assert [float(f) for f in c.dyn.applied_brakes_N(t, p)] == list(c.dyn.brake_force_N)
    assert all(float(f) == 0.0 for f in c.dyn.applied_brakes_N(9.99, p))


def test_a_later_softer_brake_lets_the_loaded_decline_run_further(tmp_path):
    """The model's brake timing reaches the simulator: delayed and ramped, the top brake
    lets the loaded regenerative belt run further and faster after the power fails."""
    problem = load_problem(_problem(tmp_path, SMALL.format(distance=40.0)))
    variables = decision_variables(problem)
    quick = verify_estop(problem, variables, np.array([0.1, 0.2, 250000.0]), 12)[0]
    slow = verify_estop(problem, variables, np.array([1.5, 4.0, 250000.0]), 12)[0]
    assert slow["full"]["stopping_distance_m"] > quick["full"]["stopping_distance_m"] + 3.0
    assert slow["full"]["max_speed_m_s"] > quick["full"]["max_speed_m_s"]


# ------------------------------------------------------------------------ faults
TAIL_DELAY = "brake_delay_s = 0.3              # assumed: as the booster's brake"
TAIL_RAMP = "brake_ramp_s = 0.5               # assumed: as the booster's brake"
TAIL_FORCE = "brake_force_N = 250000.0"


def _model_fault(tmp_path, key, value):
    """The downhill model with one of the top (tail, drives[1]) drive's brake fields
    replaced."""
    text = DOWNHILL.read_text()
    line = {"brake_delay_s": TAIL_DELAY, "brake_ramp_s": TAIL_RAMP,
            "brake_force_N": TAIL_FORCE}[key]
    assert text.count(line) == 1
    path = tmp_path / "m.toml"
    path.write_text(text.replace(line, f"{key} = {value}"))
    return path


@pytest.mark.parametrize("key,value,reason", [
    ("brake_delay_s", "-0.1", "greater than or equal to 0"),
    ("brake_delay_s", "nan", ""),
    ("brake_ramp_s", "-1.0", "greater than or equal to 0"),
    ("brake_ramp_s", "inf", ""),
    ("brake_force_N", "0.0", "without a brake"),
])
def test_brake_field_faults_are_one_line_errors_naming_the_field(tmp_path, key, value, reason):
    path = _model_fault(tmp_path, key, value)
    with pytest.raises(InputError) as err:
        load_model(path)
    msg = str(err.value)
    assert "\n" not in msg
    field = "brake_delay_s" if key == "brake_force_N" else key
    assert field in msg and "drives[1]" in msg
    assert reason in msg


@pytest.mark.parametrize("old,new,field,reason", [
    ("ramp_s = [0.2, 6.0]", "ramp_s = [0.0, 6.0]", "estop.brakes[0]", "must be positive"),
    ("delay_s = [0.1, 2.0]", "delay_s = [2.0, 0.1]", "estop.brakes[0]", "exceeds the upper"),
    ("delay_s = [0.1, 2.0]", "delay_s = [-0.1, 2.0]", "estop.brakes[0].delay_s", ""),
    ("delay_s = [0.1, 2.0]", "delay_s = [0.1]", "estop.brakes[0].delay_s", ""),
    ("delay_s = [0.1, 2.0]", "delay_s = [nan, 2.0]", "estop.brakes[0].delay_s", ""),
    ("max_stopping_distance_m = 40.0", "max_stopping_distance_m = -1.0",
     "estop.max_stopping_distance_m", ""),
    ("max_speed_m_s = 4.4", "max_speed_m_s = 4.4\nbrake = 1", "estop", ""),
    ('drive = "tail"', 'drive = "nowhere"', "estop.brakes[0].drive", "no drive 'nowhere'"),
])
def test_estop_table_faults_are_one_line_errors_naming_the_field(tmp_path, old, new, field,
                                                                 reason):
    text = SMALL.format(distance=40.0)
    assert old in text
    path = _problem(tmp_path, text.replace(old, new))
    with pytest.raises(InputError) as err:
        decision_variables(load_problem(path))
    msg = str(err.value)
    assert "\n" not in msg and field in msg and reason in msg


def test_a_drive_without_a_brake_needs_force_bounds(tmp_path):
    text = SMALL.format(distance=40.0).replace('force_N = [60000.0, 250000.0]', '')
    text = text.replace(f'model = "{DOWNHILL}"', 'model = "m.toml"')
    model_text = DOWNHILL.read_text().replace(TAIL_FORCE, "brake_force_N = 0.0").replace(
        TAIL_DELAY, "").replace(TAIL_RAMP, "")
    (tmp_path / "m.toml").write_text(model_text)
    path = _problem(tmp_path, text)
    with pytest.raises(InputError, match=r"estop.brakes\[0\].force_N: drive 'tail' has no brake"):
        decision_variables(load_problem(path))


def test_an_estop_needs_a_start(tmp_path):
    text = SMALL.format(distance=40.0).replace("[start]\nduration_s = 40.0\nspeed_m_s = 4.0\n", "")
    with pytest.raises(InputError, match=r"\[estop\] needs the \[start\]"):
        load_problem(_problem(tmp_path, text))


# ------------------------------------------------------------------------ optimisation
def test_small_estop_optimum_converges_and_verifies(tmp_path):
    problem = load_problem(_problem(tmp_path, SMALL.format(distance=40.0)))
    res = optimise_estop(problem)
    assert res.feasible and res.verified, res.violations
    (tail,) = res.settings()
    assert 0.1 - 1e-6 <= tail["delay_s"] <= 2.0 + 1e-6
    assert 60000.0 - 1 <= tail["force_N"] <= 250000.0 + 1
    m = res.verification["full"]
    assert m["stopping_distance_m"] <= 40.0 * 1.01
    assert m["min_tension_N"] >= 5000.0 * 0.99 - 0.01 * 360000.0
    assert m["max_tension_N"] <= 360000.0 * 1.01
    assert m["max_speed_m_s"] <= 4.4 + 0.04
    # the optimum is no worse than the installed brake at once (all force, no delay)
    installed = verify_estop(problem, res.variables, np.array([0.1, 0.2, 250000.0]))[0]
    assert m["max_tension_N"] <= installed["full"]["max_tension_N"] + 1.0
    # verified on the model the settings were written into
    written = model_with_brakes(problem, res.variables, res.values)
    (top,) = [d for d in written.drives if d.name == "tail"]
    assert top.brake_force_N == pytest.approx(tail["force_N"])


def test_infeasible_estop_is_a_design_finding_naming_the_limit(tmp_path):
    """Loaded, the belt cannot stop within 10 m with the top brake alone: the result says
    so (the stopping distance, and by how much), deterministically, and the command
    exits with the finding's status, having written the result."""
    path = _problem(tmp_path, SMALL.format(distance=10.0))
    problem = load_problem(path)
    first = optimise_estop(problem)
    assert not first.feasible and not first.verified
    limits = {s["limit"]: s for s in first.shortfalls}
    assert "stopping_distance" in limits
    run = first.verification["full"]["stopping_distance_m"]
    assert run > 10.0
    assert limits["stopping_distance"]["shortfall"] == pytest.approx(run - 10.0, rel=0.1)
    assert "stopping_distance short by" in first.finding()

    out = tmp_path / "out"
    code = main(["optimise", str(path), "--out", str(out), "--quiet"])
    assert code == ESTOP_FINDING_EXIT
    doc = json.loads((out / "estop.json").read_text())
    assert doc["feasible"] is False and doc["verified"] is False
    assert any(s["limit"] == "stopping_distance" for s in doc["shortfalls"])
    assert doc["brakes"][0]["drive"] == "tail" and math.isfinite(doc["brakes"][0]["force_N"])
    # deterministic: the command's run chose exactly what the first run chose
    assert doc["brakes"] == first.settings()
    assert doc["shortfalls"] == first.shortfalls


@pytest.mark.slow
def test_downhill_estop_problem_is_a_verified_optimum_or_a_finding():
    problem = load_problem(ROOT / "problems" / "example_downhill_regenerative_estop.toml")
    res = optimise_estop(problem)
    if res.feasible:
        assert res.verified, res.violations
    else:
        assert res.shortfalls and res.finding()
    assert set(res.verification) == {"full", "empty"}
