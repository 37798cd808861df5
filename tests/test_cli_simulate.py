"""The simulate, delays and schedule commands: outputs and contracts."""

import json
import subprocess
import sys

import numpy as np
import pytest


def run(*args, check=True):
    return subprocess.run([sys.executable, "-m", "seqopt.cli", *args], capture_output=True,
                          text=True, check=check)


def test_simulate_writes_contract(tmp_path):
    out = tmp_path / "run"
    run("simulate", "robinson2016_site_64m", "--loading", "half", "--settle-s", "2",
        "--out", str(out), "--quiet")
    met = json.loads((out / "metrics.json").read_text())
    for key in ("simulated_time_s", "wall_time_s", "belt", "sections", "drives", "takeup"):
        assert key in met
    assert {"max_tension_N", "min_tension_N"} <= set(met["belt"])
    assert {"name", "max_tension_N", "min_tension_N"} <= set(met["sections"][0])
    assert {"name", "max_traction_N", "min_traction_N", "running_traction_N",
            "max_slip_fraction", "distance_m"} <= set(met["drives"][0])
    assert {"min_travel_m", "max_travel_m", "hit_stop"} <= set(met["takeup"])
    assert met["simulated_time_s"] == pytest.approx(11.0)
    ts = np.load(out / "timeseries.npz")
    assert ts["element_tension_N"].shape == (ts["t_s"].size, 128)
    assert ts["drive_traction_N"].shape[1] == 1
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary left


def test_simulate_bad_schedule_is_one_line(tmp_path):
    bad = tmp_path / "s.json"
    bad.write_text(json.dumps({"drives": [{"name": "D9", "T0_s": 0, "T1_s": 1, "T2_s": 2,
                                           "Tf_s": 3, "Ts_s": 3, "creep_speed_m_s": 0,
                                           "speed_m_s": 5}]}))
    r = run("simulate", "--schedule", str(bad), "--out", str(tmp_path / "o"), check=False)
    assert r.returncode != 0 and len(r.stderr.strip().splitlines()) == 1
    assert "unknown drive 'D9'" in r.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", ["simulate", "compare"])
def test_a_stop_schedule_is_not_run_as_a_start(tmp_path, command):
    start = json.loads(run("schedule", "robinson2016_site_64m", "--strategy", "concurrent",
                           "--json").stdout)
    stop = tmp_path / "stop.json"
    stop.write_text(json.dumps({**start, "kind": "stop"}))
    out = tmp_path / "o"
    if command == "simulate":
        args = ["simulate", "robinson2016_site_64m", "--schedule", str(stop)]
    else:
        args = ["compare", "robinson2016_site_64m", "--strategies", "concurrent",
                "--schedule", str(stop)]
    r = run(*args, "--out", str(out), check=False)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "kind" in r.stderr and "stop" in r.stderr
    assert not out.exists()


def test_delays_json():
    r = run("delays", "robinson2016_pouch_1km", "--elements", "100", "--json")
    d = json.loads(r.stdout)["delays"]
    assert [(x["from"], x["to"]) for x in d] == [("D1", "D2"), ("D2", "D3"), ("D3", "D4"),
                                                 ("D4", "D5"), ("D5", "D1")]
    assert all(x["travel_time_s"] > 0 and x["wave_speed_m_s"] > 100 for x in d)


def test_a_stop_is_commanded_at_the_given_time(tmp_path):
    """--event stop --at S: the drives' references hold the running speed until S and
    fall from it after; the run lasts the stop's duration and the settle after S."""
    starts = {}
    for at in (12.0, 15.0):
        out = tmp_path / f"at{at:g}"
        run("simulate", "robinson2016_site_64m", "--event", "stop", "--at", str(at),
            "--settle-s", "2", "--elements", "32", "--out", str(out), "--quiet")
        ts = np.load(out / "timeseries.npz")
        t, ref = ts["t_s"], ts["drive_reference_speed_m_s"][:, 0]
        met = json.loads((out / "metrics.json").read_text())
        assert met["simulated_time_s"] == pytest.approx(at + met["start_duration_s"] + 2.0)
        running = ref[(t > met["start_duration_s"]) & (t <= at)]
        assert running.size and np.allclose(running, running[0])
        after = np.flatnonzero((t > at) & (ref < running[0] * (1 - 1e-6)))
        starts[at] = t[after[0]]
        assert at < starts[at] < at + 0.5
    assert starts[15.0] - starts[12.0] == pytest.approx(3.0, abs=0.05)


def test_a_stop_schedule_takes_no_stop_time(tmp_path):
    start = json.loads(run("schedule", "robinson2016_site_64m", "--strategy", "concurrent",
                           "--json").stdout)
    stop = tmp_path / "stop.json"
    stop.write_text(json.dumps({**start, "kind": "stop"}))
    out = tmp_path / "o"
    r = run("simulate", "robinson2016_site_64m", "--schedule", str(stop), "--event", "stop",
            "--at", "3", "--out", str(out), check=False)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "at" in r.stderr and "t = 0" in r.stderr
    assert not out.exists()
