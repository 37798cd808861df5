"""A small version of benchmarks/bench_sweep.py, so that it keeps running (its numbers are
only meaningful at full size on an idle machine)."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_sweep_benchmark_smoke():
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_sweep.py"),
                        "--problem", str(ROOT / "tests" / "data" / "smoke_problem.toml"),
                        "--elements", "8", "--points", "4", "--repeat", "1", "--json"],
                       capture_output=True, text=True, check=True, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})  # this checkout's seqopt
    out = json.loads(r.stdout)
    assert out["points"] == 4 and [run["workers"] for run in out["runs"]] == [1, 2]
    for run in out["runs"]:
        assert run["points_not_ok"] == 0 and run["sweep_s"] > 0
        # one model: each worker that took a point compiled it once
        assert 1 <= run["compiled"] <= run["workers"]
        # the warm-up point imported what a point needs: no worker imports while timed
        assert run["workers_new_imports"] == []
    # the direct loop computes the points' metrics too, a part of its time
    assert 0 < out["direct_metrics_s"] < out["direct_s"] and out["direct_cpu_s"] > 0
    assert len(out["repeats"]) == 1 and set(out["repeats"][0]["load_average"]) == \
        {"direct", "1", "2"}
    for key in ("speedup", "overhead_per_point_s", "overhead_fraction",
                "overhead_over_simulator_fraction", "cpu_overhead_fraction"):
        assert math.isfinite(out[key])  # timing noise rules their size at this scale
