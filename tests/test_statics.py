"""Steady running tensions: hand calculations and the thesis's systems."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from seqopt.physics.din22101 import din22101_main_resistance_N_per_m
from seqopt.schema import load_model
from seqopt.statics import static_state

DATA = Path(__file__).parent / "data"


def test_steady_incline_rise_is_gravity_plus_drag():
    model = load_model(DATA / "incline_troughed.toml")
    st = static_state(model, "full")
    mesh = st.mesh
    T = st.element_tension_N
    Le = mesh.element_length_m
    # carry side: tail (500 m) to head (1000 m); elements wholly on the 200 m incline
    s_mid = mesh.element_midpoints_m()
    incline = (s_mid > 800 + Le) & (s_mid < 1000 - Le)
    idx = np.nonzero(incline)[0]
    rise = T[idx[-1]] - T[idx[0]]
    length = (idx[-1] - idx[0]) * Le
    q = 20.0 + 100.0  # belt + load, kg/m
    sin_a = 20.0 / 200.0
    cos_a = math.sqrt(1 - sin_a**2)
    drag_per_m = din22101_main_resistance_N_per_m(0.02, 20.0 / 1.25, 20.0, 100.0, cos_a)
    expected = q * 9.81 * sin_a * length + drag_per_m * length
    assert rise == pytest.approx(expected, rel=1e-9)
    # over the whole 20 m rise the gravity part alone is q g H
    assert q * 9.81 * sin_a * 200.0 == pytest.approx(q * 9.81 * 20.0)


def test_single_drive_takes_all_drag_and_lift():
    model = load_model(DATA / "incline_troughed.toml")
    st = static_state(model, "full")
    (drive,) = st.drives
    mesh = st.mesh
    Le = mesh.element_length_m
    from seqopt.model.drag import total_running_drag_N_per_m

    drag = total_running_drag_N_per_m(mesh) * Le
    lift = mesh.physical_kg_per_m * 9.81 * mesh.sin_angle * Le
    # the take-up node carries none of either (its belt hangs on the take-up)
    expected = drag.sum() + lift.sum()
    assert drive.traction_N == pytest.approx(expected, rel=0.01)
    # the take-up sets its span tension
    assert st.element_tension_N[mesh.takeup_node] == pytest.approx(0.5 * 4500 * 9.81)
    # Euler-Eytelwein limit on the slack side
    mu_theta = 0.35 * math.radians(200)
    assert drive.limit_N == pytest.approx(min(80000.0, drive.slack_side_tension_N
                                              * (math.exp(mu_theta) - 1)), rel=1e-9)


def test_pouch_drives_share_drag_and_sections_keep_their_length():
    model = load_model("robinson2016_pouch_1km")
    st = static_state(model, "full")
    mesh = st.mesh
    from seqopt.model.drag import total_running_drag_N_per_m

    total_drag = (total_running_drag_N_per_m(mesh) * mesh.element_length_m).sum()
    assert sum(d.traction_N for d in st.drives) == pytest.approx(total_drag, rel=0.01)
    # every section without the take-up keeps its mean tension (flat pouch: no sag)
    from seqopt.model.mesh import section_elements, sections

    for a, b, first, count in sections(mesh):
        el = section_elements(first, count, mesh.n_elements)
        if mesh.takeup_node in el:
            continue
        assert st.element_tension_N[el].mean() == pytest.approx(st.rest_tension_N[el].mean(),
                                                              rel=1e-6)
    # point contacts report slip fraction between 0 and 1
    assert all(0 < d.slip_fraction < 1 for d in st.drives)


def test_static_json_cli():
    r = subprocess.run([sys.executable, "-m", "seqopt.cli", "static", "robinson2016_site_64m",
                        "--loading", "full", "--json"], capture_output=True, text=True, check=True)
    out = json.loads(r.stdout)
    assert len(out["nodes"]) == out["elements"]
    assert {"position_m", "tension_N"} <= set(out["nodes"][0])
    d = out["drives"][0]
    assert d["traction_demand_N"] > 0 and d["traction_limit_N"] > d["traction_demand_N"]
    assert out["belt"]["sag_ok"] is True


def test_sag_limit_flags_a_slack_belt(tmp_path):
    text = (DATA / "incline_troughed.toml").read_text()
    text = text.replace("counterweight_mass_kg = 4000.0", "counterweight_mass_kg = 50.0")
    p = tmp_path / "slack.toml"
    p.write_text(text)
    st = static_state(load_model(p), "full")
    assert st.sag_margin_N < 0
