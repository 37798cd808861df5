"""``seqopt sweep``: parameter paths, samples, bad sweep files, and small sweeps of the
two-drive smoke problem on a LocalCluster of two worker processes (determinism, a point
that fails, resume after an interruption, a worker's compiled-model cache, robustness
with a robust optimum)."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from seqopt.cli import main
from seqopt.errors import InputError
from seqopt.schema.sweep import Sampling, Parameter
from seqopt.sweep import load_sweep, read_table, run_sweep
from seqopt.sweep.params import build_point, point_documents
from seqopt.sweep.results import TIMING_COLUMNS
from seqopt.sweep.samples import points
from seqopt.sweep.worker import evaluate_point

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
SMOKE = DATA / "sweep_smoke.toml"
PROBLEM = DATA / "smoke_problem.toml"


@pytest.fixture(scope="module")
def scheduler():
    """A LocalCluster of two worker processes, one thread each, for the module."""
    from seqopt.sweep.run import local_cluster

    with local_cluster(2) as cluster:
        yield cluster.scheduler_address


def _base():
    loaded = load_sweep(SMOKE)
    return loaded.spec.model_doc, loaded.spec.problem_doc


def _result(rows):
    """The table without the columns that say how each point ran."""
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


# --------------------------------------------------------------------- paths, samples
def test_paths_set_model_and_problem_fields():
    model, problem = _base()
    params = [Parameter(path="drives[D1].distance_from_head_m", values=[120.0]),
              Parameter(path="drives[*].point_contact.friction_coefficient", low=0.5,
                        high=1.5, relative=True),
              Parameter(path="problem.limits.max_tension_N", values=[150000.0]),
              Parameter(path="belt.plies", values=[5.0])]
    values = {"D1_distance_from_head_m": 120.0, "all_friction_coefficient": 0.5,
              "max_tension_N": 150000.0, "plies": 5.0}
    lp = build_point(model, problem, params, values)
    assert lp.model.drives[0].name == "D1" and lp.model.drives[0].distance_from_head_m == 120.0
    assert [d.point_contact.friction_coefficient for d in lp.model.drives] == [0.3, 0.3]
    assert lp.problem.limits.max_tension_N == 150000.0
    assert lp.model.belt.plies == 5 and isinstance(lp.model.belt.plies, int)
    # the base documents are left as they were
    assert model["drives"][0]["distance_from_head_m"] == 100.0
    assert model["belt"]["plies"] == 4


def test_load_fraction_and_loading_case_set_the_point_case():
    model, problem = _base()
    p = Parameter(path="load_fraction", low=0.0, high=1.2)
    m, pr = point_documents(model, problem, [p], {"load_fraction": 0.6})
    lp = build_point(model, problem, [p], {"load_fraction": 0.6})
    assert lp.problem.loading == ["sweep_load"]
    assert lp.model.extra_loading[-1].fill_fraction == 0.6
    assert "extra_loading" not in model  # base untouched
    q = Parameter(path="problem.loading", values=["empty", "full"])
    assert build_point(model, problem, [q], {"loading": "empty"}).problem.loading == ["empty"]


def test_a_bad_value_of_a_point_is_a_one_line_error_naming_the_field():
    model, problem = _base()
    p = Parameter(path="drives[D1].distance_from_head_m", values=[500.0])
    with pytest.raises(InputError) as err:
        build_point(model, problem, [p], {"D1_distance_from_head_m": 500.0})
    assert "drives[0].distance_from_head_m" in str(err.value)
    assert "off the return side" in str(err.value)


def test_samples_are_the_same_for_the_same_seed():
    params = [Parameter(path="a.x", low=0.0, high=1.0), Parameter(path="a.y", low=5.0, high=6.0),
              Parameter(path="problem.loading", values=["full", "empty"])]
    for method, n in (("latin_hypercube", 7), ("sobol", 8)):
        s = Sampling(method=method, samples=n, seed=11)
        a, b = points(s, params), points(s, params)
        assert a == b and len(a) == n
        assert points(Sampling(method=method, samples=n, seed=12), params) != a
        x = np.array([p["x"] for p in a])
        assert np.all((0 <= x) & (x < 1)) and np.all([p["y"] >= 5 for p in a])
        assert {p["loading"] for p in a} <= {"full", "empty"}
    lhs = np.array([p["x"] for p in points(Sampling(method="latin_hypercube", samples=10,
                                                    seed=0), params)])
    assert sorted(np.floor(lhs * 10).astype(int).tolist()) == list(range(10))  # one per stratum
    grid = points(Sampling(), params[:2])
    assert len(grid) == 9 and grid[0] == {"x": 0.0, "y": 5.0} and grid[-1] == {"x": 1.0, "y": 6.0}
    oat = points(Sampling(method="one_at_a_time"), params[:2])
    assert oat[0] == {} and len(oat) == 7 and all(len(p) == 1 for p in oat[1:])


# ------------------------------------------------------------------- bad sweep files
def _bad(tmp_path, text, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(f'problem = "{PROBLEM}"\nelements = 8\n' + text)
    out = tmp_path / "out"
    code = main(["sweep", str(f), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists()
    return err


GOOD_PARAM = '[[parameters]]\npath = "takeup.counterweight_mass_kg"\nvalues = [15000.0]\n'
TASK = '[task]\nkind = "simulate"\nstrategy = "concurrent"\n'


@pytest.mark.parametrize("text, needles", [
    (GOOD_PARAM + TASK + "colour = 1\n", ["colour", "unknown key"]),
    (GOOD_PARAM + TASK.replace("strategy", "strategi"), ["task.strategi", "unknown key"]),
    ('[[parameters]]\npath = "takeup.counterweight_mas_kg"\nvalues = [1.0]\n' + TASK,
     ["parameters[0]", "counterweight_mas_kg", "did you mean 'counterweight_mass_kg'"]),
    ('[[parameters]]\npath = "drives[D9].distance_from_head_m"\nvalues = [1.0]\n' + TASK,
     ["parameters[0]", "no entry named 'D9'", "D1, D2"]),
    ('[[parameters]]\npath = "drives[7].distance_from_head_m"\nvalues = [1.0]\n' + TASK,
     ["parameters[0]", "2 entries"]),
    ('[[parameters]]\npath = "drives.distance_from_head_m"\nvalues = [1.0]\n' + TASK,
     ["parameters[0]", "'drives' is a list", "drives[*]"]),
    ('[[parameters]]\npath = "belt..width_m"\nvalues = [1.0]\n' + TASK,
     ["parameters[0].path"]),
    ('[[parameters]]\npath = "takeup.counterweight_mass_kg"\nvalues = [nan]\n' + TASK,
     ["parameters[0].values", "finite"]),
    ('[[parameters]]\npath = "takeup.counterweight_mass_kg"\nlow = 1.0\nhigh = inf\n' + TASK,
     ["parameters[0].high", "finite"]),
    ('[[parameters]]\npath = "takeup.counterweight_mass_kg"\nvalues = [-5.0]\n' + TASK,
     ["parameters[0]", "takeup.counterweight_mass_kg", "-5"]),
    ('[[parameters]]\npath = "takeup.counterweight_mass_kg"\nlow = 2.0\nhigh = 1.0\n' + TASK,
     ["parameters[0]", "low (2.0) must be below high"]),
    ('[sampling]\nmethod = "monte_carlo"\n' + GOOD_PARAM + TASK,
     ["sampling.method", "monte_carlo"]),
    ('[sampling]\nmethod = "sobol"\nsamples = 10\n' + GOOD_PARAM + TASK,
     ["sampling", "power of two", "8 or 16"]),
    ('[sampling]\nmethod = "latin_hypercube"\n' + GOOD_PARAM + TASK,
     ["sampling", "needs samples"]),
    (GOOD_PARAM + '[task]\nkind = "simulate"\n', ["task", "exactly one of strategy"]),
    (GOOD_PARAM + TASK + '[report]\nmetrics = ["peak_power_W"]\n',
     ["report.metrics[0]", "unknown metric"]),
    ('[[parameters]]\npath = "belt.rated_tension_N_per_mm"\nvalues = [0.5, 1.0]\n'
     'relative = true\n[[parameters]]\npath = "problem.limits.max_acceleration_m_s2"\n'
     'values = [1.0]\nrelative = true\n' + TASK,
     ["parameters[1]", "no number in the base problem file to scale"]),
    (GOOD_PARAM + TASK.replace('"concurrent"', '"concurrent"\nloading = ["wet"]'),
     ["task.loading", "unknown loading case 'wet'"]),
])
def test_bad_sweep_files_are_one_line_errors(tmp_path, capsys, text, needles):
    err = _bad(tmp_path, text, capsys)
    assert err.startswith("seqopt: error: ")
    for n in needles:
        assert n in err, err


STOP_PROBLEM = DATA / "smoke_stop_problem.toml"


def _sweep_on(tmp_path, problem, task: str):
    f = tmp_path / "sweep.toml"
    f.write_text(f'problem = "{problem}"\nelements = 8\n' + GOOD_PARAM + task)
    return f


@pytest.mark.parametrize("problem, task, needles", [
    (STOP_PROBLEM, TASK, ["task.strategy", "'concurrent' runs the problem's [start]"]),
    (PROBLEM, TASK.replace('"concurrent"', '"concurrent-stop"'),
     ["task.strategy", "'concurrent-stop' runs the problem's [stop]"]),
    (STOP_PROBLEM, TASK.replace('"concurrent"', '"sequenced-stop"\nevent = "estop"'),
     ["task.event", "'estop' does not run 'sequenced-stop'"]),
    (STOP_PROBLEM, TASK.replace('"concurrent"', '"concurrent-stop"\nevent = "start"'),
     ["task.event", "'start' does not run 'concurrent-stop'"]),
    (STOP_PROBLEM, TASK.replace('"concurrent"', '"concurrent-stop"\ndelays_s = [1.0]'),
     ["task", "delays_s times a sequenced strategy"]),
])
def test_a_strategy_of_the_wrong_motion_is_a_one_line_error(tmp_path, capsys, problem, task,
                                                            needles):
    code = main(["sweep", str(_sweep_on(tmp_path, problem, task)), "--out",
                 str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "o").exists()
    for n in needles:
        assert n in err, err


def test_a_start_strategy_runs_as_any_event(tmp_path):
    """A start schedule runs as event stop, estop or abort too (the start, then that
    event), as seqopt simulate --event does."""
    for event in ("stop", "estop", "abort"):
        loaded = load_sweep(_sweep_on(tmp_path, PROBLEM, TASK + f'event = "{event}"\n'))
        rec = evaluate_point(loaded.spec, 0, {"counterweight_mass_kg": 15000.0})
        assert rec["status"] == "ok", (event, rec["error"])


@pytest.mark.parametrize("strategy", ["concurrent-stop", "sequenced-stop"])
def test_a_stop_sweep_runs_the_stop_from_steady_running_with_its_limits(tmp_path, strategy):
    """A stop strategy's points simulate the stop (from steady running) and measure the
    stop's own limits (overrun) beside the start's, as seqopt compare does."""
    from seqopt.report import run_comparison, strategy_schedules
    from seqopt.schema.problem import load_problem

    # a wave front cannot be timed on 8 elements of this belt: the delay is given
    delays = [1.0] if strategy == "sequenced-stop" else None
    extra = "\ndelays_s = [1.0]" if delays else ""
    loaded = load_sweep(_sweep_on(tmp_path, STOP_PROBLEM, TASK.replace(
        '"concurrent"', f'"{strategy}"{extra}')))
    rec = evaluate_point(loaded.spec, 0, {"counterweight_mass_kg": 15000.0})
    assert rec["status"] == "ok", rec["error"]
    m = rec["metrics"]
    assert m["overrun_margin_fraction"] is not None
    from seqopt.limits import path_limits
    from seqopt.schema.sweep import LIMIT_NAMES

    for name in ("smoke_problem.toml", "smoke_stop_problem.toml"):  # a column for each limit
        lp = load_problem(DATA / name)
        mesh = run_comparison(lp, {"reference": lp.reference_schedule()}, elements=8,
                              progress=False).runs[0].result.mesh
        assert {pl.name for pl in path_limits(lp, mesh)} <= set(LIMIT_NAMES)
    lp = load_problem(STOP_PROBLEM)
    lp.model = lp.model.model_copy(update={"takeup": lp.model.takeup.model_copy(
        update={"counterweight_mass_kg": 15000.0})})
    scheds, _, _, _ = strategy_schedules(lp, [strategy], elements=8, delays_s=delays)
    comp = run_comparison(lp, scheds, elements=8, progress=False)
    peak = max(float(r.result.element_tension_N.max()) for r in comp.runs)
    assert m["peak_tension_N"] == pytest.approx(peak, rel=1e-9)
    assert m["broken_limits"] == sum(len(r.violations) for r in comp.runs)


def test_a_mesh_too_coarse_for_the_layout_is_refused_before_running(tmp_path, capsys):
    f = tmp_path / "coarse.toml"
    f.write_text(SMOKE.read_text().replace("elements = 8", "elements = 4")
                 .replace('"smoke_problem.toml"', f'"{PROBLEM}"'))
    code = main(["sweep", str(f), "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "elements: 4 elements put" in err, err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_scheduler_and_workers_together_are_refused(tmp_path, capsys):
    code = main(["sweep", str(SMOKE), "--out", str(tmp_path / "o"), "--scheduler",
                 "tcp://127.0.0.1:1", "--workers", "2"])
    err = capsys.readouterr().err
    assert code == 2 and "--workers" in err and len(err.strip().splitlines()) == 1


def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys):
    code = main(["sweep", str(SMOKE), "--out", str(tmp_path / "o"), "--quiet",
                 "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1"])
    err = capsys.readouterr().err
    assert code == 2 and "cannot connect to 'tcp://127.0.0.1:9'" in err
    assert len(err.strip().splitlines()) == 1


# ------------------------------------------------------------------- one point, here
def test_a_point_that_raises_or_is_invalid_is_recorded():
    loaded = load_sweep(SMOKE)
    # D1 at 50 m lands on the take-up's node of the 8-element mesh: the mesh refuses it
    rec = evaluate_point(loaded.spec, 0, {"counterweight_mass_kg": 15000.0,
                                          "D1_distance_from_head_m": 50.0})
    assert rec["status"] == "failed" and "take-up on the node of drive 'D1'" in rec["error"]
    assert rec["metrics"] == {} and rec["wall_time_s"] > 0
    rec = evaluate_point(loaded.spec, 1, {"D1_distance_from_head_m": 250.0})
    assert rec["status"] == "invalid" and "off the return side" in rec["error"]


def test_a_point_checks_its_limits_on_the_limits_it_built_for_its_margins():
    from seqopt.limits import check_limits, path_limits, signals_of_run
    from seqopt.sweep.worker import limit_margins, run_metrics, simulate_cases, \
        strategy_schedule

    loaded = load_sweep(SMOKE)
    # with the 1 km problem's traction-reversal floor the concurrent start breaks it
    params = [*loaded.sweep.parameters,
              Parameter(path="problem.limits.min_traction_fraction", values=[-0.05])]
    values = {"counterweight_mass_kg": 15000.0, "D1_distance_from_head_m": 100.0,
              "min_traction_fraction": -0.05}
    lp = build_point(loaded.spec.model_doc, loaded.spec.problem_doc, params, values)
    runs, _, _ = simulate_cases(loaded.spec, lp, strategy_schedule(loaded.spec, lp))
    counts = []
    for tol in (0.0, 1e3):
        broken = 0
        for r in runs:
            limits, sig = path_limits(lp, r.mesh), signals_of_run(r)
            assert check_limits(lp, r, tol, limits=limits, signals=sig) == \
                check_limits(lp, r, tol)
            assert limit_margins(limits, sig) == limit_margins(path_limits(lp, r.mesh),
                                                               signals_of_run(r))
            broken += len(check_limits(lp, r, tol))
        assert run_metrics(lp, runs, tol)["broken_limits"] == broken
        counts.append(broken)
    assert counts[0] > 0 and counts[1] == 0


def test_a_point_measures_a_windowed_limit_where_check_limits_does():
    """A limit that holds at standstill only (a brake's holding force) has the margin the
    limit check sees: a limit reported broken has a margin below -tolerance, and one
    with a margin below it is reported, on a stop whose braking drives pull above their
    brakes' force while the belt still moves."""
    from seqopt.limits import check_limits, path_limits, signals_of_run
    from seqopt.schema.problem import LoadedProblem, load_problem
    from seqopt.simulate import simulate
    from seqopt.sweep.worker import limit_margins

    base = load_problem("example_downhill_regenerative_stop")
    # brakes of 0.6 times the model's: above what holds the loaded belt at rest, below
    # what the braking drives pull while it slows down
    drives = [d.model_copy(update={"brake_force_N": 0.6 * d.brake_force_N})
              for d in base.model.drives]
    lp = LoadedProblem(base.problem, base.model.model_copy(update={"drives": drives}),
                       base.source)
    sched = lp.reference_schedule()
    tol = lp.problem.solver.limit_tolerance
    windowed = 0
    for case in lp.problem.loading:
        r = simulate(lp.model, sched, case, event=sched.kind, elements=12,
                     settle_s=lp.problem.decision.settle_s)
        limits, sig = path_limits(lp, r.mesh), signals_of_run(r)
        windowed += sum(pl.window != "all" for pl in limits)
        margins = limit_margins(limits, sig, r.t_s, r.start_end_s)
        broken = {v.limit for v in check_limits(lp, r, tol)}
        assert broken == {name for name, m in margins.items() if m < -tol}, (case, margins)
    assert windowed > 0


# ------------------------------------------------------------------- on the cluster
@pytest.fixture(scope="module")
def smoke_run(scheduler, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "out"
    code = main(["sweep", str(SMOKE), "--out", str(out), "--quiet", "--scheduler", scheduler])
    assert code == 0
    return out


def test_small_sweep_on_two_workers(smoke_run):
    rows = read_table(smoke_run / "results.parquet")
    assert [r["point"] for r in rows] == list(range(9))
    grid = [(r["counterweight_mass_kg"], r["D1_distance_from_head_m"]) for r in rows]
    assert grid == [(m, d) for m in (15000.0, 20000.0, 25000.0) for d in (50.0, 100.0, 150.0)]
    failed = [r for r in rows if r["status"] != "ok"]
    assert [r["D1_distance_from_head_m"] for r in failed] == [50.0] * 3
    assert all(r["status"] == "failed" and "take-up on the node" in r["error"] for r in failed)
    assert all(r["peak_tension_N"] is None for r in failed)
    ok = [r for r in rows if r["status"] == "ok"]
    assert len(ok) == 6 and all(r["error"] is None for r in ok)
    # a heavier counterweight tensions the whole loop: the peak rises with it
    for d in (100.0, 150.0):
        peaks = [r["peak_tension_N"] for r in ok if r["D1_distance_from_head_m"] == d]
        assert peaks == sorted(peaks) and peaks[-1] > 1.2 * peaks[0]
    for r in ok:
        assert 0 < r["min_tension_N"] < r["peak_tension_N"]
        assert r["limits_ok"] == (r["broken_limits"] == 0)
        assert r["limits_ok"] == (r["worst_margin_fraction"] >= 0)
        assert r["worst_margin_fraction"] == min(
            r[c] for c in r if c.endswith("_margin_fraction") and r[c] is not None)
        assert r["wall_time_s"] > 0 and r["worker"].startswith("tcp://")
    assert len({r["worker"] for r in ok}) == 2  # both workers took points
    text = (smoke_run / "summary.md").read_text()
    assert "9 points: 6 ran, 0 invalid" in text and "3 failed" in text
    assert "take-up on the node" in text and "Sensitivity of `peak_tension_N`" in text
    figs = sorted(p.name for p in smoke_run.glob("*.png"))
    assert figs == ["metric_peak_tension_N.png", "metric_takeup_excursion_m.png",
                    "tornado_peak_tension_N.png", "tornado_takeup_excursion_m.png"]
    assert all((smoke_run / f).read_bytes().startswith(b"\x89PNG") for f in figs)
    assert not [p for p in smoke_run.rglob(".*")]  # no staging folder left
    assert len(list((smoke_run / "points").glob("0*.json"))) == 9


def test_same_sweep_same_results_and_finished_points_are_not_rerun(smoke_run, tmp_path,
                                                                   scheduler):
    # a fresh folder, the default LocalCluster of this machine: the same table
    loaded = load_sweep(SMOKE)
    again = run_sweep(loaded, tmp_path / "again", workers=2, progress=False)
    assert again.computed == 9 and again.resumed == 0
    from seqopt.sweep.results import rows

    first = _result(read_table(smoke_run / "results.parquet"))
    assert _result(rows(loaded, again.records)) == first
    # the same folder again: nothing to compute
    before = {p.name: p.read_bytes() for p in (smoke_run / "points").iterdir()}
    rerun = run_sweep(loaded, smoke_run, scheduler=scheduler, progress=False)
    assert rerun.computed == 0 and rerun.resumed == 9
    assert {p.name: p.read_bytes() for p in (smoke_run / "points").iterdir()} == before
    # --retry-failed runs the three failed points again, and only them
    retried = run_sweep(loaded, smoke_run, scheduler=scheduler, progress=False,
                        retry_failed=True)
    assert retried.computed == 3 and retried.resumed == 6


def test_a_folder_of_another_sweep_is_refused(smoke_run, tmp_path, capsys):
    other = tmp_path / "other.toml"
    other.write_text(SMOKE.read_text().replace("points = 3", "points = 4")
                     .replace('"smoke_problem.toml"', f'"{PROBLEM}"'))
    code = main(["sweep", str(other), "--out", str(smoke_run), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "holds the points of another sweep" in err


def test_each_worker_compiles_a_shared_model_once(scheduler, tmp_path):
    loaded = load_sweep(DATA / "sweep_smoke_duration.toml")
    out = run_sweep(loaded, tmp_path / "d", scheduler=scheduler, progress=False)
    recs = out.records
    assert all(r["status"] == "ok" for r in recs)
    assert sum(r["compiled"] for r in recs) <= 2  # one model, two workers
    assert sum(r["compile_time_s"] == 0.0 for r in recs) >= 2
    # a longer start with the same speeds is gentler: the peak falls with the duration
    peaks = [r["metrics"]["peak_tension_N"] for r in recs]
    assert peaks == sorted(peaks, reverse=True)


def _worker_settings(dask_worker):
    import os

    import dask

    calls = {k: dask_worker.periodic_callbacks[k].callback_time
             for k in ("tick", "monitor", "memory_monitor")}
    return {"calls_ms": calls, "profile": dask.config.get("distributed.worker.profile.enabled"),
            "MALLOC_TRIM_THRESHOLD_": os.environ.get("MALLOC_TRIM_THRESHOLD_"),
            "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS")}


def test_the_local_cluster_workers_have_its_settings(scheduler):
    from distributed import Client

    with Client(scheduler) as client:
        got = list(client.run(_worker_settings).values())
    assert len(got) == 2
    for w in got:
        # LOCAL_CLUSTER_CONFIG: no profiler, callbacks every 1 s, 5 s and 1 s (Dask's
        # defaults: 20 ms, 500 ms, 100 ms); glibc's own trim threshold; the nanny's one
        # BLAS thread kept
        assert w == {"calls_ms": {"tick": 1000, "monitor": 5000, "memory_monitor": 1000},
                     "profile": False, "MALLOC_TRIM_THRESHOLD_": None,
                     "OPENBLAS_NUM_THREADS": "1"}


@pytest.mark.parametrize("sig, group", [(signal.SIGTERM, False), (signal.SIGINT, True)])
def test_an_interrupted_sweep_resumes_without_redoing_points(smoke_run, tmp_path, scheduler,
                                                             sig, group):
    """SIGTERM to the client, or SIGINT to its whole process group as a terminal's Ctrl-C
    sends it (the workers ignore it: one line from the client, no worker's traceback)."""
    sweep = tmp_path / "slow.toml"
    # the smoke sweep again, on one worker: points come one at a time
    sweep.write_text(SMOKE.read_text().replace('"smoke_problem.toml"', f'"{PROBLEM}"'))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "seqopt.cli", "sweep", str(sweep), "--out",
                             str(out), "--workers", "1", "--quiet"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if len(list((out / "points").glob("0*.json"))) >= 3:
                break
            time.sleep(0.02)
        assert proc.poll() is None, proc.communicate()
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 128 + sig, err
    assert f"interrupted by {signal.Signals(sig).name}" in err
    assert "run the same command again" in err
    assert len(err.strip().splitlines()) == 1, err
    saved = {p.name: p.read_bytes() for p in (out / "points").glob("0*.json")}
    assert 3 <= len(saved) < 9
    assert not (out / "results.parquet").exists()
    loaded = load_sweep(sweep)
    resumed = run_sweep(loaded, out, scheduler=scheduler, progress=False)
    assert resumed.resumed == len(saved) and resumed.computed == 9 - len(saved)
    for name, data in saved.items():  # not one finished point computed again
        assert (out / "points" / name).read_bytes() == data
    from seqopt.sweep.results import rows

    assert _result(rows(loaded, resumed.records)) == _result(
        read_table(smoke_run / "results.parquet"))


def test_robustness_of_a_robust_optimum(scheduler, tmp_path):
    out = tmp_path / "r"
    code = main(["sweep", str(DATA / "sweep_smoke_robust.toml"), "--out", str(out), "--quiet",
                 "--scheduler", scheduler])
    assert code == 0
    sched = json.loads((out / "points" / "schedule.json").read_text())
    assert sched["verified"] and sched["scenarios"] == ["stiff_wet"]
    assert "robust optimum" in sched["source"]
    rows = read_table(out / "results.parquet")
    assert len(rows) == 8 and all(r["status"] == "ok" for r in rows)
    loads = [r["load"] for r in rows]
    assert min(loads) < 0.15 and max(loads) > 1.05  # a Latin hypercube spans the range
    hold = sum(r["limits_ok"] for r in rows)
    text = (out / "summary.md").read_text()
    assert f"Every limit holds in **{hold} of 8** samples" in text
    assert "## Robustness" in text and "driven by" in text
    assert (out / "margins.png").read_bytes().startswith(b"\x89PNG")
    # the more load, the higher the peak: the rank correlation says so
    peaks = np.array([r["peak_tension_N"] for r in rows])
    assert np.corrcoef(np.argsort(np.argsort(loads)), np.argsort(np.argsort(peaks)))[0, 1] > 0.5
    for r in rows:
        assert math.isfinite(r["worst_margin_fraction"])


def test_each_point_optimised(scheduler, tmp_path):
    out = tmp_path / "o"
    code = main(["sweep", str(DATA / "sweep_smoke_optimise.toml"), "--out", str(out),
                 "--quiet", "--scheduler", scheduler])
    assert code == 0
    rows = read_table(out / "results.parquet")
    assert [r["counterweight_mass_kg"] for r in rows] == [17000.0, 22000.0]
    for r in rows:
        assert r["status"] == "ok" and r["verified"] and r["limits_ok"]
        assert r["iterations"] > 0 and r["objective"] > 0
        sched = json.loads(r["schedule_json"])
        assert [d["name"] for d in sched["drives"]] == ["D1", "D2"]
        assert all(d["Ts_s"] == 8.0 for d in sched["drives"])
    # a heavier counterweight raises the tension the start must carry
    assert rows[1]["peak_tension_N"] > rows[0]["peak_tension_N"]


def test_sensitivity_of_a_one_at_a_time_sweep(tmp_path):
    from seqopt.sweep.results import rank_correlations, sensitivity

    f = tmp_path / "oat.toml"
    f.write_text(f'problem = "{PROBLEM}"\n[sampling]\nmethod = "one_at_a_time"\n'
                 '[[parameters]]\npath = "takeup.counterweight_mass_kg"\nlow = 15000.0\n'
                 'high = 25000.0\npoints = 5\n[[parameters]]\nname = "modulus"\n'
                 'path = "belt.carcass_modulus_MPa"\nvalues = [0.9, 1.1]\nrelative = true\n'
                 '[task]\nkind = "simulate"\nstrategy = "concurrent"\n')
    loaded = load_sweep(f)
    assert len(loaded.points) == 1 + 5 + 2
    recs = []
    for i, v in enumerate(loaded.points):  # a metric of 2 N per kg, the modulus no effect
        m = v.get("counterweight_mass_kg", 19500.0)
        recs.append({"point": i, "values": v, "status": "ok", "error": None,
                     "metrics": {"peak_tension_N": 2.0 * m, "limits_ok": True}})
    from seqopt.sweep.results import rows

    table = rows(loaded, recs)
    assert table[0]["counterweight_mass_kg"] == 19500.0 and table[0]["modulus"] == 1.0
    sens = {s["parameter"]: s for s in sensitivity(loaded, table, "peak_tension_N")}
    # lowest and highest third of 15, 17.5, 19.5 (base), 20, 22.5, 25 t
    assert sens["counterweight_mass_kg"]["low"] == pytest.approx(2 * (15000 + 17500) / 2)
    assert sens["counterweight_mass_kg"]["high"] == pytest.approx(2 * (22500 + 25000) / 2)
    assert sens["modulus"]["swing"] == pytest.approx(0.0)
    rho = rank_correlations(loaded, table, "peak_tension_N")
    assert rho["counterweight_mass_kg"] == pytest.approx(1.0)
