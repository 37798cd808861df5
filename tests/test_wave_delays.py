"""Wave delays (issue 13): the first passage of the front from each drive to the next.

The loops here are built in the test, so the expected travel time is d / c with
c = sqrt(EA_eff / m) computed from the model's own parameters (physics notes sections 2
and 9): EA_eff the carcass and cover stiffness (E0 A0 + (E1 + E2) A_c: the covers' Maxwell
arm is stiff at these dashpots) with the sag compliance (q a)^2 / (12 T^3) in series, m
the belt, load and reduced idler mass per metre. The take-up is a winch at fixed
displacement with a pulley of negligible inertia, so it adds no mass to the path.
"""

from __future__ import annotations

import numpy as np
import pytest

from seqopt.errors import ComputationError, InputError
from seqopt.physics.gravity import GRAVITY_M_S2
from seqopt.schema import load_model
from seqopt.schema.model import ConveyorModel
from seqopt.strategies import (WaveDelay, _first_crossing_s, make_schedule,
                               sequenced_schedule, wave_delays)

SIDE_M = 300.0
FOUR_DRIVES = (("head", "carry", 0.0), ("rb", "return", 150.0), ("tail", "return", 300.0),
               ("cb", "carry", 150.0))


def loop_model(*, drives=FOUR_DRIVES, damping_H_N_s_per_m=1.0e9, load_kg_per_m=1.0,
               carry_spacing_m=1.2, return_spacing_m=3.0, pretension_N=20000.0,
               elements=60) -> ConveyorModel:
    """A level, drag-free troughed loop (300 m centres) with pulley drives held on their
    speed and a displacement winch take-up 20 m behind the head."""
    pulley = {"diameter_m": 0.8, "wrap_angle_deg": 210.0, "friction_coefficient": 0.35}
    return ConveyorModel.model_validate({
        "kind": "troughed", "running_speed_m_s": 3.0,
        "meta": {"name": "test: level drag-free loop"},
        "discretisation": {"elements": elements},
        "reference_start": {"s_curve_s": 8.0},
        "head": {"diameter_m": 0.8}, "tail": {"diameter_m": 0.8},
        "belt": {"width_m": 1.0, "mass_kg_per_m": 12.0, "plies": 3,
                 "carcass_thickness_m": 0.004, "top_cover_thickness_m": 0.005,
                 "bottom_cover_thickness_m": 0.002, "carcass_modulus_MPa": 2500.0,
                 "cover_E1_Pa": 9.16e6, "cover_E2_Pa": 12.8e6,
                 "cover_damping_H_N_s_per_m": damping_H_N_s_per_m,
                 "damping_reference_length_m": 10.0, "rated_tension_N_per_mm": 200.0},
        "material": {"mass_kg_per_m": load_kg_per_m, "density_kg_per_m3": 1600.0},
        "carry_side": {"flights": [{"length_m": SIDE_M, "rise_m": 0.0}],
                       "idlers": {"spacing_m": carry_spacing_m, "roll_diameter_m": 0.127,
                                  "rolls_per_set": 3, "reduced_mass_kg": 10.0}},
        "return_side": {"flights": [{"length_m": SIDE_M, "rise_m": 0.0}],
                        "idlers": {"spacing_m": return_spacing_m, "roll_diameter_m": 0.127,
                                   "reduced_mass_kg": 7.0}},
        "takeup": {"kind": "winch_displacement", "side": "return", "distance_from_head_m": 20.0,
                   "pretension_N": pretension_N, "pulley_diameter_m": 0.6,
                   "pulley_inertia_kg_m2": 0.01, "travel_min_m": -0.5, "travel_max_m": 1.0},
        "drives": [{"name": name, "side": side, "distance_from_head_m": x, "kind": "pulley",
                    "reduced_mass_kg": 500.0, "rated_traction_N": 40000.0, "pulley": pulley}
                   for name, side, x in drives],
    })


def side_wave_speed_m_s(model: ConveyorModel, side: str, loading: str) -> float:
    """c = sqrt(EA_eff / m) of one side from the model's parameters (eqs 4.13, 4.59)."""
    b = model.belt
    EA = (b.carcass_modulus_Pa * b.carcass_area_m2
          + (b.cover_E1_Pa + b.cover_E2_Pa) * b.cover_area_m2)
    T = model.takeup.pretension_N  # level and drag-free: the same tension all round
    s = model.side(side)
    load = model.design_load_kg_per_m if (side == "carry" and loading == "full") else 0.0
    qa = (b.mass_kg_per_m + load) * GRAVITY_M_S2 * s.idlers.spacing_m
    EA_eff = 1.0 / (1.0 / EA + qa**2 / (12.0 * T**3))
    return float(np.sqrt(EA_eff / (b.mass_kg_per_m + load + s.idlers.reduced_mass_kg_per_m)))


def expected_s(model: ConveyorModel, delay: WaveDelay, loading: str) -> float:
    """d / c over the drives' path, side by side (loop coordinate 0 at the head, return
    side first)."""
    L = model.loop_length_m
    ret = model.return_side.length_m
    pos = {d.name: model.loop_position_m(d.side, d.distance_from_head_m) for d in model.drives}
    a = pos[delay.source]
    b = a + ((pos[delay.target] - a) % L or L)
    t = 0.0
    for lo, hi, side in ((0.0, ret, "return"), (ret, L, "carry"),
                         (L, L + ret, "return"), (L + ret, 2 * L, "carry")):
        d = max(0.0, min(b, hi) - max(a, lo))
        t += d / side_wave_speed_m_s(model, side, loading)
    return t


def check_against_physics(model, loading, elements, rel):
    got = wave_delays(model, loading, elements)
    assert [d.source for d in got] == [d.name for d in model.drives_in_running_order()]
    for d in got:
        want = expected_s(model, d, loading)
        assert np.isfinite(d.travel_time_s) and d.travel_time_s > 0, d
        assert d.travel_time_s == pytest.approx(want, rel=rel), (d, want)
    return np.array([d.travel_time_s for d in got])


# --------------------------------------------------------------------------- the fault
def test_level_drag_free_lightly_damped_loop_is_positive_and_physical():
    """Issue 13's first case: every pair was negative except the one through the take-up.
    Each delay is within 2 % of d / c and moves by less than 2 % when the mesh doubles."""
    model = loop_model()
    coarse = check_against_physics(model, "empty", 40, 0.02)
    fine = check_against_physics(model, "empty", 80, 0.02)
    assert np.max(np.abs(fine / coarse - 1.0)) < 0.02


def test_lightly_damped_with_a_relaxed_maxwell_arm():
    """The other light-damping limit (a small dashpot: the Maxwell arm relaxes at once, so
    the stiffness is E0 A0 + E1 A_c, within 1 % of the test's E0 A0 + (E1 + E2) A_c)."""
    check_against_physics(loop_model(damping_H_N_s_per_m=100.0), "empty", 40, 0.025)


def test_loaded_loop_with_a_soft_sag_governed_belt():
    """Issue 13's second case: a loaded carry side on 6 m idler spacing at 10 kN, where the
    sag compliance governs (EA_eff about 3 % of EA) and the front takes about 3 s; the
    return side stays fast. Within 2 % of d / c, and stable when the mesh doubles."""
    model = loop_model(load_kg_per_m=100.0, carry_spacing_m=6.0, return_spacing_m=6.0,
                       pretension_N=10000.0)
    b = model.belt
    c_carry = side_wave_speed_m_s(model, "carry", "full")
    assert c_carry**2 * (b.mass_kg_per_m + 100.0 + 10.0 / 6.0) < 0.05 * (
        b.carcass_modulus_Pa * b.carcass_area_m2)  # sag governs
    coarse = check_against_physics(model, "full", 60, 0.02)
    assert coarse.max() > 2.5  # the slow carry side, well past the old 3.2 s window's reach
    fine = check_against_physics(model, "full", 120, 0.02)
    assert np.max(np.abs(fine / coarse - 1.0)) < 0.02


def test_unequal_drive_spacings():
    """Sections of 70, 90, 210 and 230 m: each within 2 % of its own d / c."""
    drives = (("head", "carry", 0.0), ("rb", "return", 90.0), ("tail", "return", 300.0),
              ("cb", "carry", 230.0))
    got = check_against_physics(loop_model(drives=drives), "empty", 60, 0.02)
    assert len(set(np.round(got, 3))) == 4


def test_pouch_1km_table_6_4():
    """The thesis's 1 km pouch system (Table 6.2, 200 elements): each delay within 15 % of
    Table 6.4 (the belt mass was chosen from that table, so this checks the machinery) and
    within 5 % of d / c from the model's parameters (pouch: no sag; the drives pass part
    of the front, so the arrival lies up to half an element before the drive)."""
    model = load_model("robinson2016_pouch_1km")
    thesis = [1.009, 1.374, 1.626, 1.626, 1.009]
    got = wave_delays(model, "full")
    b = model.belt
    EA = (b.carcass_modulus_Pa * b.carcass_area_m2
          + (b.cover_E1_Pa + b.cover_E2_Pa) * b.cover_area_m2)
    c = {side: np.sqrt(EA / (b.mass_kg_per_m + (model.design_load_kg_per_m if side == "carry"
                                                else 0.0)
                             + model.side(side).idlers.reduced_mass_kg_per_m))
         for side in ("carry", "return")}
    # D1->D2 return, D2->D3 200 m return + 200 m carry round the tail, D3->D4 and D4->D5
    # carry, D5->D1 return (through the take-up's pulley, 10 m after the head)
    physics = [400 / c["return"], 200 / c["return"] + 200 / c["carry"], 400 / c["carry"],
               400 / c["carry"], 400 / c["return"]]
    for d, want, phys in zip(got, thesis, physics):
        assert d.travel_time_s > 0
        assert d.travel_time_s == pytest.approx(want, rel=0.15), d
        assert d.travel_time_s == pytest.approx(phys, rel=0.05), d


# --------------------------------------------------------------------------- refusals
def test_a_mesh_too_coarse_for_a_section_is_refused():
    """Two elements between drives cannot carry a resolved front: an error, not a number."""
    model = loop_model()
    with pytest.raises((InputError, ComputationError), match="elements"):
        wave_delays(model, "empty", 8)


def test_a_pulse_the_mesh_or_section_cannot_carry_is_refused():
    model = loop_model()
    with pytest.raises(InputError, match="pulse_s: .*too short a pulse for the mesh"):
        wave_delays(model, "empty", 40, pulse_s=0.01)
    with pytest.raises(InputError, match="pulse_s: .*outlasts the echo time"):
        wave_delays(model, "empty", 40, pulse_s=2.0)
    with pytest.raises(InputError, match="pulse_s"):
        wave_delays(model, "empty", 40, pulse_s=float("nan"))


def test_first_crossing():
    t = np.linspace(0.0, 1.0, 11)
    assert _first_crossing_s(t, -t, 0.25) == pytest.approx(0.25)
    assert _first_crossing_s(t, t, 2.0) is None


# --------------------------------------------------------------------------- schedules
@pytest.fixture(scope="module")
def pouch():
    return load_model("robinson2016_pouch_1km")


@pytest.mark.parametrize("strategy", ["sequenced-accel", "sequenced-breakaway"])
@pytest.mark.parametrize("delays,message", [
    ([5.0, 5.0, 5.0, 5.0], r"delays D1->D2, D2->D3, D3->D4, D4->D5 add up to 20 s"),
    ([1.0, 1.0, 1.0, "a"], r"delay D4->D5 = 'a' is not a number"),
    ([1.0, 1.0, 1.0, None], r"delay D4->D5 = None is not a number"),
    ([1.0, 1.0, 1.0, True], r"delay D4->D5 = True is not a number"),
    ([1.0, 0.0004, 1.0, 1.0], r"delay D2->D3 = 0.0004 s is shorter than the PLC's"),
    ([1.0, float("nan"), 1.0, 1.0], r"delay D2->D3 = nan s: delays must be finite"),
    ([1.0, -1.0, 1.0, 1.0], r"delay D2->D3 = -1.0 s: delays must be finite and not negative"),
    ([1.0, 1.0], r"2 delays given for 5 drives"),
    (1.0, r"is not a list of delays"),
    ("1,1,1,1", r"is not a list of delays"),
])
def test_sequenced_schedules_refuse_delays_they_cannot_use(pouch, strategy, delays, message):
    with pytest.raises(InputError, match=message) as err:
        make_schedule(pouch, strategy, delays)
    assert len(str(err.value).splitlines()) == 1


def test_sequenced_schedules_check_the_order_of_measured_delays(pouch):
    order = [d.name for d in pouch.drives_in_running_order()]
    good = [WaveDelay(a, b, 400.0, 1.0) for a, b in zip(order, order[1:] + order[:1])]
    sched = sequenced_schedule(pouch, "sequenced-accel", good)
    assert sched.delays_s == [1.0] * 5
    assert [d.name for d in sched.drives] == order
    with pytest.raises(InputError, match="delay 1 is D2->D3, but in running order it must "
                                         "be D1->D2"):
        sequenced_schedule(pouch, "sequenced-accel", good[1:] + good[:1])


def test_delays_that_cannot_close_name_the_delay(pouch):
    """Delays that fit T2 before Ts but leave equal displacement no S-curve: the message
    names the drive and its delay."""
    with pytest.raises(InputError, match=r"drive D1 \(delayed .* s by the delays\)"):
        make_schedule(pouch, "sequenced-accel", [4.0, 4.0, 4.0, 3.9])
