"""The optimiser choosing the drives' load-share settings (issue 17, ``[[decision.shares]]``):
the NLP's rest under chosen shares is the rebuilt model's rest, the optimum on a small
controlled route converges, verifies, records its shares and does at least as well as
the fixed shares; the schedule's shares are what the simulator and the export use; bad
share tables are one-line errors naming the field."""

from pathlib import Path

import numpy as np
import pytest

from seqopt import api
from seqopt.cli import main
from seqopt.errors import InputError
from seqopt.model.control import model_with_shares
from seqopt.optimise.shares import ShareDecision, initial_state, share_functions
from seqopt.schema.load import read_toml, validate
from seqopt.schema.model import ConveyorModel
from seqopt.simulate import compile_model

DATA = Path(__file__).resolve().parent / "data"
ROOT = Path(__file__).resolve().parents[1]


def small_controlled(ratio=0.5):
    """tests/data/small_downhill_regenerative.toml (400 m, 16 elements) with the tail as a
    speed-controlled master and the booster its slave at ``ratio``: every drive shares the
    belt's pull at rest, so the rest tensions move with the ratio."""
    data = read_toml(DATA / "small_downhill_regenerative.toml")
    for d in data["drives"]:
        if d["name"] == "tail":
            d["control"] = "speed"
            d["speed_control"] = {"bandwidth_rad_s": 3.0, "damping_ratio": 0.8}
        else:
            d["control"] = "slave"
            d["slave"] = {"master": "tail", "ratio": ratio}
    return validate(ConveyorModel, data, "small controlled")


def small_problem(model, shares=None):
    data = read_toml(DATA / "small_downhill_regenerative_problem.toml")
    data.pop("model")
    data["loading"] = ["full"]
    if shares is not None:
        data["decision"]["shares"] = shares
    return api.load_problem(data, model)


def test_rest_under_chosen_shares_is_the_rebuilt_models_rest():
    """The NLP's state at t = 0 under a chosen ratio is a steady state of the compiled
    model's right-hand side with that ratio, and its element forces are the rest
    tensions of the model rebuilt with the ratio; at the model's own ratio it is the
    compiled model's rest."""
    import casadi as ca

    model = small_controlled(0.5)
    dyn = compile_model(model, "full", 16).dyn
    k = list(dyn.mesh.drive_names).index("booster")
    dec = [ShareDecision(("booster",), (k,), "ratio", 0.1, 2.0)]
    ode, _out = share_functions(dyn, dec)
    s = ca.SX.sym("s")
    y0 = ca.Function("y0", [s], [initial_state(dyn, dec, s)])
    assert np.abs(np.array(y0(0.5)).ravel() - dyn.initial_state()).max() < 1e-6
    sl = dyn.slices()
    for ratio in (0.2, 1.5):
        y = np.array(y0(ratio)).ravel()
        rate = np.array(ode(y, np.zeros(dyn.n_drives), np.zeros(dyn.n_drives), ratio)).ravel()
        assert np.abs(rate[sl["v"]]).max() < 1e-9 and np.abs(rate[sl["F"]]).max() < 1e-6
        assert np.abs(rate[sl["z"]]).max() < 1e-12 and abs(rate[sl["vc"]][0]) < 1e-9
        rebuilt = compile_model(model_with_shares(model, {"booster": {"ratio": ratio}}),
                                "full", 16).dyn
        moved = np.abs(rebuilt.rest_tension_N - dyn.rest_tension_N).max()
        assert moved > 1e3  # the ratio moves the rest tensions by kilonewtons
        assert np.abs(y[sl["F"]] - rebuilt.rest_tension_N).max() < 1e-6 * moved


@pytest.fixture(scope="module")
def fixed_and_chosen():
    model = small_controlled(0.5)
    fixed = api.optimise_schedule(small_problem(model))
    chosen = api.optimise_schedule(small_problem(model, [{"drive": "booster",
                                                           "ratio": [0.1, 2.0]}]))
    return model, fixed, chosen


def test_optimiser_choosing_the_shares_converges_verifies_and_does_no_worse(fixed_and_chosen):
    """On the small controlled route, loaded: with the booster's ratio a decision in
    [0.1, 2] the optimum converges, passes the forward check (run with the chosen ratio)
    and is no worse than the optimum with the model's ratio 0.5 held; the schedule
    records the ratio inside its bounds."""
    _model, fixed, chosen = fixed_and_chosen
    assert fixed.verified and chosen.verified
    shares = chosen.result.schedule.shares
    assert set(shares) == {"booster"} and 0.1 <= shares["booster"].ratio <= 2.0
    assert shares["booster"].ratio != pytest.approx(0.5, abs=1e-3)  # it moved
    assert chosen.objective_value <= fixed.objective_value * (1 + 1e-6)
    print(f"fixed ratio 0.5: {fixed.objective_value:.5f}; chosen ratio "
          f"{shares['booster'].ratio:.4f}: {chosen.objective_value:.5f}")
    assert fixed.result.schedule.shares is None


def test_the_chosen_shares_are_what_is_simulated_and_exported(fixed_and_chosen, tmp_path):
    """The schedule's shares go with it: simulated (API), its forward peak is the
    verification's; exported with the model, the block's rRatio_booster is the chosen
    ratio; through a schedule file too."""
    import re

    model, _fixed, chosen = fixed_and_chosen
    sched = chosen.result.schedule
    ratio = sched.shares["booster"].ratio
    run = api.simulate_schedule(model, sched, "full", elements=16, settle_s=2.0)
    forward = chosen.verification["forward_peak_tension_N"]
    assert run.result.element_tension_N.max() == pytest.approx(forward, rel=1e-6)
    held = api.simulate_schedule(model, sched.model_copy(update={"shares": None}), "full",
                                 elements=16, settle_s=2.0)
    assert abs(held.result.element_tension_N.max() - forward) > 1e-4 * forward
    st = api.export_tables(sched, 0.5, model=model).render("st")
    value = float(re.search(r"rRatio_booster : REAL := ([-0-9.E+]+);", st).group(1))
    assert value == pytest.approx(ratio, rel=1e-8)
    path = tmp_path / "schedule.json"
    path.write_text(sched.model_dump_json(indent=1, exclude_none=True))
    again = api.load_schedule(path).schedule
    assert again.shares["booster"].ratio == ratio


@pytest.mark.parametrize("shares, field, words", [
    ([{"drive": "nowhere", "ratio": [0.1, 1.0]}], "decision.shares[0].drive",
     "unknown drive 'nowhere'"),
    ([{"drive": "booster", "ratio": [1.0, 0.2]}], "decision.shares[0]",
     "the lower bound 1.0 exceeds the upper 0.2"),
    ([{"drive": "booster", "droop_percent": [0.5, 5.0]}], "decision.shares[0].droop_percent",
     "drive 'booster' is a slave: its setting is ratio"),
    ([{"drive": "booster", "ratio": [0.1, 0.4]}], "decision.shares[0].ratio",
     "the model's ratio of drive 'booster' (0.5) lies outside [0.1, 0.4]"),
    ([{"drive": "booster", "ratio": [0.1, 1.0]}, {"drive": "booster", "ratio": [0.1, 1.0]}],
     "decision.shares[1].drive", "listed twice"),
    ([{"drive": "booster"}], "decision.shares[0]", "give one of ratio"),
    ([{"drive": "tail", "droop_percent": [0.0, 2.0]}], "decision.shares[0].droop_percent",
     "greater than 0"),
    ([{"drives": ["booster", "tail"], "ratio": [0.1, 1.0]}], "decision.shares[0].ratio",
     "drive 'tail' is a speed loop: its setting is droop_percent"),
])
def test_bad_share_tables_are_one_line_errors_naming_the_field(shares, field, words):
    with pytest.raises(InputError) as err:
        small_problem(small_controlled(0.5), shares)
    text = str(err.value)
    assert field in text and words in text and "\n" not in text


def test_a_share_on_a_velocity_held_drive_is_refused():
    """The velocity-held booster of the original small route has no share setting."""
    data = read_toml(DATA / "small_downhill_regenerative_problem.toml")
    data["model"] = str(DATA / "small_downhill_regenerative.toml")
    data["decision"]["shares"] = [{"drive": "booster", "ratio": [0.1, 1.0]}]
    with pytest.raises(InputError) as err:
        api.load_problem(data)
    text = str(err.value)
    assert "decision.shares[0].ratio" in text and "velocity-held" in text
    assert "\n" not in text


def test_cli_refuses_a_bad_share_table_in_one_line(tmp_path, capsys):
    text = (ROOT / "problems" / "example_downhill_controlled.toml").read_text()
    text += '\n[[decision.shares]]\ndrive = "head_9"\nratio = [0.1, 0.5]\n'
    path = tmp_path / "p.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["optimise", str(path), "--out", str(out)]) != 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "decision.shares[0].drive" in err and "head_9" in err
    assert not out.exists()


def test_schedule_shares_that_do_not_fit_the_model_are_refused():
    model = small_controlled(0.5)
    with pytest.raises(InputError, match=r"shares.nowhere: unknown drive"):
        model_with_shares(model, {"nowhere": {"ratio": 0.3}})
    with pytest.raises(InputError, match=r"shares.tail: drive 'tail' is 'speed'-controlled"):
        model_with_shares(model, {"tail": {"ratio": 0.3}})


def test_drives_given_one_setting_together():
    """A list of drives gets one setting: the downhill route's two head slaves share one
    ratio decision (recorded for both), and drives the model sets differently cannot."""
    from seqopt.optimise.shares import recorded, share_decisions
    from seqopt.schema.load import resolve_path

    problem = api.load_problem(ROOT / "problems" / "example_downhill_controlled_shares.toml")
    (dec,) = share_decisions(problem, problem.model)
    assert dec.drives == ("head_1", "head_2") and dec.field == "ratio"
    got = recorded([dec], [0.45])
    assert {k: v.ratio for k, v in got.items()} == {"head_1": 0.45, "head_2": 0.45}
    data = read_toml(resolve_path("example_downhill_controlled", "models"))
    data["drives"][1]["slave"]["ratio"] = 0.4
    model = validate(ConveyorModel, data, "downhill, unequal ratios")
    with pytest.raises(InputError, match=r"decision.shares\[0\].drives: the drives head_1, "
                                         r"head_2 get one ratio together, but the model sets "
                                         r"them differently \(0.3, 0.4\)"):
        api.load_problem(ROOT / "problems" / "example_downhill_controlled_shares.toml", model)
