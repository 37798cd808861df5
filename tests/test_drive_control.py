"""Speed-controlled drives and load sharing (issue 17): the PI loop against its
closed-loop formulas, droop and master-slave sharing on a rigid belt (dynamics and
statics), the rest state shared by the controls, and the 1 km pouch start with stiff
speed controllers against the velocity-held one."""

import copy

import numpy as np
import pytest

from seqopt.errors import InputError
from seqopt.model.control import control_plan
from seqopt.physics import drive_control as dc
from seqopt.schema import load_model
from seqopt.schema.load import read_toml, resolve_path, validate
from seqopt.schema.model import ConveyorModel
from seqopt.schema.schedule import concurrent_schedule
from seqopt.simulate import compile_model, parameter_vector, simulate
from seqopt.statics import static_state

RIGID_LOOP = """
kind = "pouch"
running_speed_m_s = 2.0
[meta]
name = "rigid test loop"
[discretisation]
elements = 10
[reference_start]
s_curve_s = 4.0
[head]
diameter_m = 1.0
[tail]
diameter_m = 1.0
[belt]
width_m = 1.0
mass_kg_per_m = 20.0
carcass_thickness_m = 0.01
top_cover_thickness_m = 0.005
bottom_cover_thickness_m = 0.005
carcass_modulus_MPa = 1.0e6
cover_E1_Pa = 1.0e6
cover_E2_Pa = 1.0e6
cover_damping_H_N_s_per_m = 1.0e6
damping_reference_length_m = 10.0
rated_tension_N_per_mm = 1000.0
[material]
mass_kg_per_m = {load}
[pouch]
height_m = 0.4
poisson_ratio = 0.3
[[carry_side.flights]]
length_m = 100.0
rise_m = {rise}
[carry_side.idlers]
spacing_m = 1.5
roll_diameter_m = 0.1
{carry_drag}
[[return_side.flights]]
length_m = 100.0
rise_m = {fall}
[return_side.idlers]
spacing_m = 1.5
roll_diameter_m = 0.1
[takeup]
kind = "winch_displacement"
side = "return"
distance_from_head_m = 50.0
pretension_N = 20000.0
pulley_diameter_m = 1.0
travel_min_m = -1.0
travel_max_m = 1.0
"""
"""A 200 m loop of a belt 500 times stiffer than the thesis's (EA = 1e10 N, no sag, a
fixed take-up): its first longitudinal mode is above 500 rad/s, so at the speed loops'
few rad/s it moves as one rigid mass."""


def drive(name, side, distance_m, control, rated_N=50000.0, mass_kg=100.0):
    """A pulley drive table with the control table ``control`` (TOML text)."""
    kind = control.split("\n")[0].strip()
    return (f'[[drives]]\nname = "{name}"\nside = "{side}"\ndistance_from_head_m = '
            f'{distance_m}\nkind = "pulley"\nreduced_mass_kg = {mass_kg}\nrated_traction_N = '
            f'{rated_N}\ncontrol = "{kind}"\n[drives.pulley]\ndiameter_m = 1.0\n'
            f'wrap_angle_deg = 200.0\nfriction_coefficient = 0.35\n'
            + "\n".join(control.split("\n")[1:]) + "\n")


def speed(droop_percent=0.0, bandwidth_rad_s=2.0, damping_ratio=0.7, extra=""):
    return (f'speed\n[drives.speed_control]\nbandwidth_rad_s = {bandwidth_rad_s}\n'
            f'damping_ratio = {damping_ratio}\ndroop_percent = {droop_percent}\n{extra}')


def slave(master, ratio, delay_s=0.0):
    return (f'slave\n[drives.slave]\nmaster = "{master}"\nratio = {ratio}\n'
            f'delay_s = {delay_s}')


def rigid_model(tmp_path, drives, drag=True, rise_m=0.0, load_kg_per_m=20.0):
    text = RIGID_LOOP.format(
        rise=rise_m, fall=-rise_m, load=load_kg_per_m,
        carry_drag="[carry_side.drag]\nspecial_N_per_m = 300.0" if drag else "")
    path = tmp_path / "rigid.toml"
    path.write_text(text + "".join(drives))
    return load_model(path)


def rigid_mass_kg(dyn):
    """The loop's mass as one rigid body: every node, the take-up pulley's rotation."""
    mass = dyn.mass_kg.copy()
    mass[dyn.takeup_node] = dyn.takeup_rot_mass_kg
    return float(mass.sum())


# --------------------------------------------------------------------------- formulas
@pytest.mark.parametrize("zeta", [0.4, 0.7, 1.0, 1.5])
def test_bandwidth_formula_is_the_minus_3_dB_point(zeta):
    """|G(j w_b)| = 1/sqrt(2) for G = (2 zeta w_n s + w_n^2) / (s^2 + 2 zeta w_n s + w_n^2)
    at w_b = w_n bandwidth_factor(zeta), and |G| falls through it."""
    wn = 3.0
    for w, expect in ((dc.bandwidth_factor(zeta) * wn, 1.0 / np.sqrt(2.0)),):
        s = 1j * w
        g = abs((2 * zeta * wn * s + wn**2) / (s**2 + 2 * zeta * wn * s + wn**2))
        assert g == pytest.approx(expect, rel=1e-12)
    kp, ki = dc.pi_gains(dc.bandwidth_factor(zeta) * wn, zeta, 500.0)
    assert dc.closed_loop_of_gains(kp, ki, 500.0) == pytest.approx((wn, zeta), rel=1e-12)


def test_step_response_formula_solves_the_loop():
    """Eq (3) against a numerical step response of the closed loop (1) (scipy.signal)."""
    from scipy import signal

    wn = 2.0
    t = np.linspace(0.0, 8.0, 801)
    for zeta in (0.3, 0.7, 1.0, 2.0):
        loop = signal.lti([2 * zeta * wn, wn**2], [1.0, 2 * zeta * wn, wn**2])
        _t, y = signal.step(loop, T=t)
        assert np.abs(dc.pi_step_response(t, wn, zeta) - y).max() < 1e-9
    tp, overshoot = dc.pi_peak(wn, 0.7)
    yy = dc.pi_step_response(np.linspace(0, 5, 500001), wn, 0.7)
    assert overshoot == pytest.approx(yy.max() - 1.0, rel=1e-6)


# --------------------------------------------------------------------------- PI on a rigid belt
def test_pi_drive_tracks_a_step_with_the_bandwidth_and_overshoot_of_its_gains(tmp_path):
    """One speed-controlled drive, tuned by bandwidth for the loop's mass (its default,
    the whole loop at the design load), on the rigid loop without drag: its speed after
    a 0.1 m/s step of reference is eq (3) of its closed loop, so it peaks when and by
    how much the gains imply (21 % overshoot at zeta = 0.7, the zero of the PI loop)."""
    import casadi as ca

    bandwidth, zeta = 2.0, 0.7
    model = rigid_model(tmp_path, [drive("D1", "carry", 0.0, speed(0.0, bandwidth, zeta))],
                        drag=False)
    c = compile_model(model, "full")
    dyn = c.dyn
    plan = dyn.control
    mass = rigid_mass_kg(dyn)
    wn, z = dc.closed_loop_of_gains(plan.kp_N_s_per_m[0], plan.ki_N_per_m[0], mass)
    assert z == pytest.approx(zeta, rel=1e-3)  # the default tuning mass is the loop's
    assert wn * dc.bandwidth_factor(z) == pytest.approx(bandwidth, rel=1e-3)

    step = 0.1
    y, vr = ca.SX.sym("y", dyn.n_states), ca.SX.sym("vr")
    t = np.linspace(0.0, 6.0, 601)
    integ = ca.integrator("step", "cvodes", {"x": y, "p": vr,
                                             "ode": c.ode_held(y, vr, 0.0)},
                          0.0, t[1:].tolist(), {"reltol": 1e-10, "abstol": 1e-10})
    X = np.array(integ(x0=dyn.initial_state(), p=step)["xf"])
    v = np.hstack([np.zeros((dyn.n_nodes, 1)), X[dyn.slices()["v"], :]]) / step
    mass = dyn.mass_kg.copy()
    mass[dyn.takeup_node] = dyn.takeup_rot_mass_kg
    v_loop = mass @ v / mass.sum()  # the loop's rigid-body speed (its momentum over mass)
    expect = dc.pi_step_response(t, wn, z)
    assert np.abs(v_loop - expect).max() < 1e-3
    tp, overshoot = dc.pi_peak(wn, z)
    assert overshoot == pytest.approx(0.21, abs=0.005)
    assert v_loop.max() - 1.0 == pytest.approx(overshoot, rel=0.01)
    assert t[np.argmax(v_loop)] == pytest.approx(tp, abs=0.02)
    # the drive's own node carries, besides, the belt's wave of the step in force,
    # F / (2 m c) = K_p 0.1 m/s / (2 m c), 0.9 % of the step, which the belt damps
    v_drive = v[dyn.drive_nodes[0]]
    wave = np.abs(v_drive - expect)
    assert wave.max() < 0.012
    assert wave[t > 3.0].max() < 0.2 * wave[t < 1.0].max()


# --------------------------------------------------------------------------- sharing
def _steady_tractions(model, names, settle_s=30.0):
    """Running tractions of the drives ``names`` in a simulated start, the mean of its
    last second, and in the statics (N, arrays in the order of ``names``). Droop
    sharing settles with the time constant 1 / (K_i delta) of the drives' integrators
    against their droop, here 3 to 5 s."""
    r = simulate(model, concurrent_schedule(model), "full", settle_s=settle_s)
    dynamic = {d["name"]: d["running_traction_N"] for d in r.metrics()["drives"]}
    static = {d.name: d.traction_N for d in static_state(model, "full").drives}
    return (np.array([dynamic[n] for n in names]), np.array([static[n] for n in names]))


@pytest.mark.parametrize("droops,shares", [((3.0, 3.0), (1.0, 1.0)), ((4.0, 2.0), (1.0, 2.0))])
def test_droop_shares_inversely_to_the_droop(tmp_path, droops, shares):
    """Two drives of equal rating on the rigid loop with drag: equal droop shares equally,
    droop 2 : 1 shares 1 : 2; the statics share the same."""
    model = rigid_model(tmp_path, [drive("D1", "carry", 0.0, speed(droops[0], 10.0)),
                                   drive("D2", "return", 100.0, speed(droops[1], 10.0))],
                        load_kg_per_m=200.0)
    dynamic, static = _steady_tractions(model, ["D1", "D2"])
    resistance = 300.0 * 100.0  # special_N_per_m on the 100 m carry side
    assert dynamic.sum() == pytest.approx(resistance, rel=1e-3)
    expect = resistance * np.array(shares) / sum(shares)
    assert dynamic == pytest.approx(expect, rel=2e-3)
    assert static == pytest.approx(expect, rel=1e-9)


@pytest.mark.parametrize("ratio,slave_rating_N,delay_s", [(0.5, 50000.0, 0.0),
                                                          (1.0, 100000.0, 0.2)])
def test_slave_follows_its_master_in_its_ratio(tmp_path, ratio, slave_rating_N, delay_s):
    """An isochronous master and a slave: the slave's traction is ratio times the
    master's per unit of the ratings, with or without a lag; the statics agree."""
    model = rigid_model(tmp_path, [drive("M", "carry", 0.0, speed(0.0)),
                                   drive("S", "return", 100.0, slave("M", ratio, delay_s),
                                         rated_N=slave_rating_N)])
    dynamic, static = _steady_tractions(model, ["M", "S"], settle_s=15.0)
    gain = ratio * slave_rating_N / 50000.0
    assert dynamic[1] == pytest.approx(gain * dynamic[0], rel=2e-3)
    assert static[1] == pytest.approx(gain * static[0], rel=1e-9)
    assert static.sum() == pytest.approx(30000.0, rel=1e-9)
    assert dynamic == pytest.approx(static, rel=2e-3)


def test_droop_masters_with_slaves_share_by_lines_and_ratios(tmp_path):
    """Two droop masters (3 % each, equal ratings) share equally; the first has a slave at
    ratio 0.5, so the drives take 2 : 1 : 2 of the resistance."""
    model = rigid_model(tmp_path, [drive("A", "carry", 0.0, speed(3.0, 10.0)),
                                   drive("B", "return", 100.0, speed(3.0, 10.0)),
                                   drive("S", "carry", 50.0, slave("A", 0.5))],
                        load_kg_per_m=200.0)
    dynamic, static = _steady_tractions(model, ["A", "S", "B"])
    assert static / 30000.0 == pytest.approx([0.4, 0.2, 0.4], rel=1e-9)
    assert dynamic == pytest.approx(static, rel=2e-3)


def test_rest_state_is_shared_and_in_equilibrium(tmp_path):
    """On an inclined rigid loop with isochronous drives, the rest state splits the
    loop's pull by rating and the controllers start holding it: every derivative is zero
    before the start."""
    model = rigid_model(tmp_path, [drive("D1", "carry", 0.0, speed(0.0), rated_N=60000.0),
                                   drive("D2", "return", 100.0, speed(0.0), rated_N=30000.0)],
                        rise_m=10.0)
    c = compile_model(model, "full")
    hold = dict(zip(c.mesh.drive_names, c.dyn.rest_drive_forces_N()))
    assert sum(hold.values()) == pytest.approx(float(c.dyn.gravity_N.sum()), rel=1e-9)
    assert hold["D1"] / hold["D2"] == pytest.approx(2.0, rel=1e-9)
    p = parameter_vector(c.dyn, concurrent_schedule(model))
    p[:-1].reshape(-1, 8)[:, :5] += 1.0  # the start one second later
    dy = np.array(c.ode(0.5, c.dyn.initial_state(), p)).ravel()
    assert np.abs(dy).max() < 1e-6


# --------------------------------------------------------------------------- 1 km pouch
def pouch_data():
    """The 1 km pouch model file's tables."""
    return read_toml(resolve_path("robinson2016_pouch_1km", "models"))


def _pouch_controlled(bandwidth_rad_s):
    data = pouch_data()
    for d in data["drives"]:
        d["control"] = "speed"
        d["speed_control"] = {"bandwidth_rad_s": bandwidth_rad_s, "damping_ratio": 1.0,
                              "torque_limit_fraction": 3.0}
    return validate(ConveyorModel, data, "pouch, speed-controlled")


def test_pouch_with_stiff_speed_controllers_converges_to_velocity_held():
    """The 1 km pouch start (its reference start, loaded, 100 elements) with isochronous
    speed-controlled drives approaches the velocity-held start as the controllers
    stiffen. A controlled drive lags its reference by F / K_i, and K_i grows as the
    bandwidth squared: 1.7e7 N/m per drive at 50 rad/s, 1.7e9 N/m at 500 rad/s, against
    the elements' 4.5e5 N/m. Measured, the peak tension differs by 3e-4 and 9e-6, the
    drives' peak tractions by at most 2.5e-3 and 5e-4 (then about the integrator's
    tolerance on a traction); the test asks 1e-4 and 2e-3 at 500 rad/s and the fall from
    50 rad/s, far inside the model's own accuracy (the start's wave peaks move by a few
    per cent between meshes). At a realistic 5 rad/s the peak is 7 % lower."""
    held_model = load_model("robinson2016_pouch_1km")
    sched = concurrent_schedule(held_model)
    held = simulate(held_model, sched, "full", elements=100).metrics()
    errors = []
    for bandwidth in (50.0, 500.0):
        ctrl = simulate(_pouch_controlled(bandwidth), sched, "full", elements=100).metrics()
        peak = abs(ctrl["belt"]["max_tension_N"] / held["belt"]["max_tension_N"] - 1.0)
        traction = max(abs(c["max_traction_N"] / h["max_traction_N"] - 1.0)
                       for c, h in zip(ctrl["drives"], held["drives"]))
        errors.append((peak, traction))
        for c in ctrl["drives"]:
            assert c["distance_m"] == pytest.approx(45.5, abs=1e-3)
    (peak50, traction50), (peak500, traction500) = errors
    assert peak500 < 1e-4 and traction500 < 2e-3
    assert peak500 < peak50 / 20 and traction500 < traction50 / 3


def test_isochronous_statics_equal_velocity_held_statics():
    """Speed-controlled drives without droop hold their reference in steady running, so
    the statics close the same sections as for velocity-held drives."""
    held = static_state(load_model("robinson2016_pouch_1km"), "full")
    ctrl = static_state(_pouch_controlled(5.0), "full")
    assert ctrl.element_tension_N == pytest.approx(held.element_tension_N, rel=1e-12)
    assert sum(d.share for d in ctrl.drives) == pytest.approx(1.0)


# --------------------------------------------------------------------------- inputs
@pytest.mark.parametrize("edit,field,reason", [
    (lambda d: d[1]["slave"].update(master="D9"), "drives[1].slave.master", "no drive"),
    (lambda d: d[1]["slave"].update(master="D2"), "drives[1].slave.master", "its own master"),
    (lambda d: d[2].update(control="slave", speed_control=None,
                           slave={"master": "D2"}), "drives[2].slave.master", "itself a slave"),
    (lambda d: d[1]["slave"].update(ratio=0.0), "drives[1].slave.ratio", "greater than 0"),
    (lambda d: d[1]["slave"].update(ratio=-1.0), "drives[1].slave.ratio", "greater than 0"),
    (lambda d: d[1]["slave"].update(ratio=float("nan")), "drives[1].slave.ratio", "finite"),
    (lambda d: d[0]["speed_control"].update(droop_percent=float("nan")),
     "drives[0].speed_control.droop_percent", "finite"),
    (lambda d: d[0].update(speed_control=None), "drives[0]", "needs a [speed_control]"),
    (lambda d: d[0]["speed_control"].update(proportional_gain_N_s_per_m=1e4),
     "drives[0].speed_control", "together"),
    (lambda d: d[0]["speed_control"].update(proportional_gain_N_s_per_m=1e4,
                                            integral_gain_N_per_m=1e4),
     "drives[0].speed_control", "either the gains"),
    (lambda d: d[0].update(control="velocity", speed_control=None),
     "drives[1].slave.master", "velocity-held"),
])
def test_bad_drive_control_is_one_line_naming_the_field(edit, field, reason):
    data = pouch_data()
    drives = data["drives"]
    for d in drives:
        d["control"] = "speed"
        d["speed_control"] = {"bandwidth_rad_s": 2.0}
    drives[1].update(control="slave", slave={"master": "D1"})
    del drives[1]["speed_control"]
    edit(drives)
    for d in drives:
        if d.get("speed_control", 0) is None:
            del d["speed_control"]
    with pytest.raises(InputError) as exc:
        validate(ConveyorModel, copy.deepcopy(data), "m.toml")
    text = str(exc.value)
    assert f"m.toml: {field}:" in text and reason in text and "\n" not in text


def test_default_gains_follow_the_share_of_the_loop_mass():
    """Without tuning_mass_kg, a drive's gains are tuned for its rating's share of the
    loop's moving mass at the design load: five equal drives, a fifth each."""
    from seqopt.model.control import loop_moving_mass_kg
    from seqopt.model.mesh import build_mesh

    model = _pouch_controlled(4.0)
    order = model.drives_in_running_order()
    total = loop_moving_mass_kg(model)
    mesh = build_mesh(model, "full", 200)  # the same mass element by element (the
    # pouch's terminal pulleys have no inertia)
    assert total == pytest.approx(float(mesh.moving_kg_per_m.sum()) * mesh.element_length_m
                                  + sum(d.reduced_mass_at_belt_kg for d in model.drives),
                                  rel=1e-12)
    plan = control_plan(model, order, total)
    kp, ki = dc.pi_gains(4.0, 1.0, total / 5.0)
    assert plan.kp_N_s_per_m == pytest.approx(np.full(5, kp))
    assert plan.ki_N_per_m == pytest.approx(np.full(5, ki))


# --------------------------------------------------------------------------- export
def test_plc_export_carries_the_share_settings(tmp_path):
    """The ST and PLCopen blocks for the controlled downhill route hold a parameter block
    (REAL outputs) with each controlled drive's settings (the master's gains and droop, the slaves'
    ratios and lags, every torque limit), which blark parses and TC6 validates; without
    the model, or for velocity-held drives, there is none."""
    import re

    import xmlschema
    from lxml import etree
    from test_export import TC6_XSD, blark_parse, declared, elide_tables

    from seqopt.export import render, sample_schedule
    from seqopt.model.control import share_settings

    model = load_model("example_downhill_controlled")
    sched = concurrent_schedule(model)
    src = render(sample_schedule(sched, 1.0, model=model), "st")
    outputs = declared(blark_parse(elide_tables(src)).items[0])["VAR_OUTPUT"]
    tail = next(s for s in share_settings(model) if s.drive == "tail")
    for name in ("rKp_tail", "rKi_tail", "rDroopPercent_tail", "rTorqueLimit_tail",
                 "rRatio_head_1", "rDelay_s_head_1", "rRatio_head_2"):
        assert name in outputs
    value = {k: float(v) for k, v in
             re.findall(r"(r(?:Kp|Ki|DroopPercent|TorqueLimit|Ratio|Delay_s)_\w+) : REAL := "
                        r"([-0-9.E+]+);", src)}
    assert value["rKp_tail"] == pytest.approx(tail.kp_N_s_per_m, rel=1e-8)
    assert value["rKi_tail"] == pytest.approx(tail.ki_N_per_m, rel=1e-8)
    assert value["rRatio_head_1"] == 0.3 and value["rDelay_s_head_2"] == 0.05
    assert "follows drive 'tail'" in src

    xml = render(sample_schedule(sched, 1.0, model=model), "plcopen").encode("utf-8")
    xmlschema.XMLSchema(str(TC6_XSD)).validate(xml)
    ns = {"p": "http://www.plcopen.org/xml/tc6_0201"}
    names = [v.get("name") for v in etree.fromstring(xml).iterfind(".//p:variable", ns)]
    assert "rRatio_head_1" in names and "rKp_tail" in names

    assert "rRatio_" not in render(sample_schedule(sched, 1.0), "st")
    pouch = load_model("robinson2016_pouch_1km")
    assert "rKp_" not in render(sample_schedule(concurrent_schedule(pouch), 1.0,
                                                 model=pouch), "st")


# --------------------------------------------------------------------------- downhill
def _downhill_velocity_held():
    data = read_toml(resolve_path("example_downhill_controlled", "models"))
    for d in data["drives"]:
        d["control"] = "velocity"
        d.pop("slave", None)
        d.pop("speed_control", None)
    return validate(ConveyorModel, data, "downhill, velocity-held")


def test_downhill_shares_keep_the_belt_tight_where_velocity_held_drives_cannot():
    """The three-drive downhill route, loaded: velocity-held, the drive beside the
    take-up holds the whole 164 kN at rest (the belt would hang at -116 kN) and the
    tail brakes only 61 % in running (2 kN onto the head, under the 17.8 kN the sag
    limit needs); with the tail as master and the head drives its slaves at 0.3, the tail
    brakes 1 / (1 + 2 x 0.3 x 90/250) = 82 % at rest and running, every limit holds, and
    the simulated start stays tight."""
    held = static_state(_downhill_velocity_held(), "full")
    assert held.rest_tension_N.min() < -100e3
    assert held.min_tension_N < 0.2 * held.sag_limit_N.max()
    model = load_model("example_downhill_controlled")
    ctrl = static_state(model, "full")
    assert all(v.ok for v in ctrl.verdicts)
    assert ctrl.rest_tension_N.min() > 20e3 and ctrl.min_tension_N > ctrl.sag_limit_N.max()
    tail = next(d for d in ctrl.drives if d.name == "tail")
    assert tail.share == pytest.approx(1.0 / (1.0 + 2 * 0.3 * 90.0 / 250.0), rel=1e-9)
    assert tail.rest_holding_N / sum(d.rest_holding_N for d in ctrl.drives) == pytest.approx(
        tail.share, rel=1e-9)
    run = simulate(model, concurrent_schedule(model), "full", settle_s=10.0).metrics()
    assert not run["slack"]["occurred"]
    assert run["belt"]["min_tension_N"] > 20e3


def test_downhill_statics_share_by_any_ratio():
    """Over the slaves' ratios an optimiser may choose (0.1-0.6, both head drives alike),
    loaded and empty, on two meshes, the statics converge and the tail takes
    1 / (1 + 2 r 90/250) of the running traction (the isochronous master holds the
    speed, its slaves follow it by the ratio)."""
    from seqopt.model.control import model_with_shares

    model = load_model("example_downhill_controlled")
    for r in np.linspace(0.1, 0.6, 6):
        shared = model_with_shares(model, {"head_1": {"ratio": r}, "head_2": {"ratio": r}})
        for case in ("full", "empty"):
            for elements in (40, 60):
                st = static_state(shared, case, elements=elements)
                tail = next(d for d in st.drives if d.name == "tail")
                assert tail.share == pytest.approx(1.0 / (1.0 + 2 * r * 90.0 / 250.0),
                                                   rel=1e-6), (r, case, elements)
