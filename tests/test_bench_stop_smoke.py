"""Smoke test of benchmarks/bench_stop.py on a small stop problem."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_stop_benchmark_smoke(tmp_path):
    out = tmp_path / "stop.json"
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_stop.py"),
                        "--problem", str(ROOT / "tests" / "data" / "smoke_stop_problem.toml"),
                        "--elements", "16", "--json", str(out)],
                       capture_output=True, text=True, check=True)
    assert "| full | optimised |" in r.stdout
    (result,) = json.loads(out.read_text())
    assert result["verified"] and result["elements"] == 16
    rows = {row["schedule"]: row for row in result["rows"]}
    assert set(rows) == {"concurrent-stop", "sequenced-stop", "optimised"}
    opt = rows["optimised"]
    assert not opt["broken"] and not opt["slack"] and opt["overrun_m_s"] < 0.01
    # the optimum's peak is no higher than a strategy's that meets every limit
    for row in rows.values():
        if not row["broken"]:
            assert opt["peak_tension_kN"] <= row["peak_tension_kN"] * 1.002
