"""Speed of ``seqopt sweep``: two workers against one, and the cost per point over calling
the simulator directly.

The sweep varies the problem's start duration (``problem.start.duration_s``), so every
point runs the same model: a worker compiles it once per loading case and each point is
then its simulations and its metrics. Measured, on ``--points`` points of ``--problem``:

* ``direct_s``: a loop in this process over the same points doing what a point does with
  its runs: each loading case compiled once (what a worker does), each point's schedule
  simulated on every case, the point's metrics and limit margins computed from its runs
  (:func:`seqopt.sweep.worker.run_metrics`, the sweep's own); ``direct_metrics_s`` is the
  metrics' part of it, so ``direct_s - direct_metrics_s`` is the simulator alone;
* ``sweep_s`` for each worker count: :func:`seqopt.sweep.run_sweep` on a LocalCluster of
  that many worker processes (:func:`seqopt.sweep.run.local_cluster`), from the
  submission of the points to the last record saved (the cluster started beforehand;
  each worker's compilation counted);
* ``worker_busy_s``: the points' own wall times on the workers, summed (what is left of
  ``sweep_s`` times the workers is dispatch, transfer and waiting); ``workers_cpu_s``:
  the CPU time the worker processes used during the sweep (all their threads), beside
  ``direct_cpu_s``, this process's during the direct loop;
* ``speedup``: ``sweep_s`` of one worker over that of two (goal at least 1.7);
* ``overhead_fraction``: one worker's ``sweep_s`` less ``direct_s``, over ``direct_s``:
  what the sweep adds per point (the point's model and problem built and validated from
  documents, the task's dispatch and result, the point's file written atomically) and,
  spread over the points, once per sweep (the client's connection, the work sent to the
  workers, the points folder), goal at most 0.05; ``overhead_over_simulator_fraction``:
  the same over the simulator alone (the metrics counted as overhead too).

Before anything is timed, this process and every worker run the same untimed point of
another problem (``tests/data/smoke_problem.toml`` on 8 elements with the 1 km problem's
traction-reversal limit, ``min_traction_fraction = -0.05``, through
:func:`seqopt.sweep.worker.evaluate_point`): the imports a point needs (scipy.optimize,
imported on first use by the statics of the traction-reversal limit: 0.5-1.1 s), CasADi's
integrator plugin and the schemas' first use are then paid by neither side, and no model
the measurement uses is compiled in advance. Until this version the warm-up point had no
traction-reversal limit, so it imported nothing of scipy.optimize: every fresh worker paid
that import on its first timed point, in every repeat, while the direct loop paid it at
most once, in the first repeat; that was unfair to the sweep by 4-8 % of a 32-point sweep.
``direct_new_imports`` (from the second repeat on) and each run's ``workers_new_imports``
name the modules imported while timed, so that a warm-up that misses one shows.

On Linux, ``direct_waited_s`` and each run's ``workers_waited_s`` are how long the thread
that runs the points (the direct loop's, the workers' task threads) waited runnable for a
core (``/proc/self/task/TID/schedstat``): the share of the wall time that another job
took. ``unwaited_overhead_fraction`` is the overhead with these waits taken from both
sides, ``(sweep_s - workers_waited_s) - (direct_s - direct_waited_s)`` over the latter: a
diagnostic that a loaded machine moves far less than ``overhead_fraction``; the goal is
``overhead_fraction``'s, on an idle machine. Under Linux's autogroup scheduling
(``/proc/sys/kernel/sched_autogroup_enabled``), the processes started from one terminal
session share one session's weight against the other sessions' jobs: where other
sessions keep the cores busy, two workers get far less than twice the CPU time one gets,
and the speed-up is not measurable.

The three measurements are repeated ``--repeat`` times, in an order that rotates from one
repeat to the next (direct, 1 worker, 2 workers; then 1, 2, direct; ...), so that a change
in the machine's load falls on all of them alike; the results are the medians over the
repeats of each repeat's numbers. The load average is recorded before and after each
measurement.

    python benchmarks/bench_sweep.py                # 1 km problem, 40 elements, 32 points, 3 repeats
    python benchmarks/bench_sweep.py --problem tests/data/smoke_problem.toml \\
        --elements 8 --points 4 --repeat 1 --json             # the smoke version

Publish numbers measured on an otherwise idle machine, or say what the load was.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WARM_PROBLEM = ROOT / "tests" / "data" / "smoke_problem.toml"
# the warm-up point also has the traction-reversal limit (see warm_sweep)
WARM_EXTRA = ('[[parameters]]\npath = "problem.limits.min_traction_fraction"\n'
              'values = [-0.05]\n\n')


def sweep_text(problem: Path, elements: int, durations: list[float], extra: str = "") -> str:
    """A sweep file of ``problem``'s start durations (``extra``: further parameters)."""
    values = ", ".join(repr(d) for d in durations)
    return (f'problem = "{problem}"\nelements = {elements}\n\n[[parameters]]\n'
            f'path = "problem.start.duration_s"\nvalues = [{values}]\n\n{extra}'
            f'[task]\nkind = "simulate"\nstrategy = "concurrent"\n')


def durations_for(problem, points: int) -> list[float]:
    """Start durations from the problem's own to 1.5 times it (6 significant digits: the
    sweep file and the direct loop run the very same values)."""
    base = problem.problem.start.duration_s
    return [float(f"{base * (1.0 + 0.5 * i / max(points - 1, 1)):.6g}") for i in range(points)]


def direct(problem, durations: list[float], elements: int, tolerance: float) -> dict:
    """The points' simulations and metrics called directly (cases compiled once): wall
    seconds in all, of them the metrics', and this process's CPU seconds."""
    from seqopt.schema.problem import LoadedProblem
    from seqopt.simulate import compile_model, simulate
    from seqopt.sweep.worker import run_metrics

    c0, t0 = time.process_time(), time.perf_counter()
    compiled = {}
    metrics_s = 0.0
    settle = problem.problem.decision.settle_s
    for d in durations:
        p = problem.problem.model_copy(update={
            "start": problem.problem.start.model_copy(update={"duration_s": d})})
        point = LoadedProblem(p, problem.model, problem.source)
        sched = point.reference_schedule()
        shapes = tuple(s.shape for s in sched.drives)
        runs = []
        for case in p.loading:
            if case not in compiled:
                compiled[case] = compile_model(problem.model, case, elements, shapes)
            runs.append(simulate(problem.model, sched, case, elements=elements,
                                 settle_s=settle, compiled=compiled[case]))
        t_m = time.perf_counter()
        run_metrics(point, runs, tolerance)
        metrics_s += time.perf_counter() - t_m
    return {"direct_s": time.perf_counter() - t0, "direct_metrics_s": metrics_s,
            "direct_cpu_s": time.process_time() - c0}


def warm_point(spec, values: dict) -> str:
    """One untimed point of the warm-up sweep, then the worker's compiled models
    forgotten (see the module docstring); its status."""
    from seqopt.sweep.worker import clear_compiled, evaluate_point

    rec = evaluate_point(spec, 0, values)
    clear_compiled()
    return rec["status"]


def warm_sweep(tmp: Path):
    """The warm-up sweep: one point of :data:`WARM_PROBLEM` with the traction-reversal
    limit of the benchmark's problem (``min_traction_fraction``), whose statics import
    scipy.optimize, and a limit broken, so that the limits' check runs too."""
    from seqopt.sweep import load_sweep

    f = tmp / "warm.toml"
    f.write_text(sweep_text(WARM_PROBLEM, 8, [8.0], WARM_EXTRA))
    return load_sweep(f)


def _cpu_s() -> float:
    return time.process_time()


def _waited_s(threads) -> float | None:
    """Seconds ``threads`` of this process have waited runnable for a core (Linux's
    /proc/self/task/TID/schedstat, second field); None without it."""
    import threading

    def waited(tid):
        return int(Path(f"/proc/self/task/{tid}/schedstat").read_text().split()[1]) / 1e9

    try:
        waited(threading.main_thread().native_id)
        return sum(waited(t.native_id) for t in threads)
    except (OSError, IndexError, ValueError):
        return None


def _main_waited_s() -> float | None:
    """The run-queue wait of this process's main thread (the direct loop's)."""
    import threading

    return _waited_s([threading.main_thread()])


def _worker_waited_s() -> float | None:
    """The run-queue wait of a Dask worker's task threads (named
    ``<n>-Dask-Default-Threads-<pid>-<k>``, made on its first task)."""
    import threading

    return _waited_s([t for t in threading.enumerate() if "-Dask-Default-Threads-" in t.name])


def _modules() -> list[str]:
    return list(sys.modules)


def swept(sweep_file: Path, workers: int, warm) -> dict:
    """One sweep on a fresh LocalCluster of ``workers`` processes (see the docstring)."""
    from distributed import Client

    from seqopt.sweep import load_sweep, run_sweep
    from seqopt.sweep.run import local_cluster

    loaded = load_sweep(sweep_file)
    with local_cluster(workers) as cluster, Client(cluster) as client, \
            tempfile.TemporaryDirectory() as out:
        status = client.run(warm_point, warm.spec, warm.points[0])
        assert set(status.values()) == {"ok"}, status
        mods0, waited0 = client.run(_modules), client.run(_worker_waited_s)
        cpu0 = client.run(_cpu_s)
        t0 = time.perf_counter()
        outcome = run_sweep(loaded, Path(out) / "sweep", scheduler=cluster.scheduler_address,
                            progress=False)
        wall = time.perf_counter() - t0
        cpu1 = client.run(_cpu_s)
        mods1, waited1 = client.run(_modules), client.run(_worker_waited_s)
    bad = [r for r in outcome.records if r["status"] != "ok"]
    waits = [waited1[w] - waited0[w] for w in waited1
             if waited1[w] is not None and waited0.get(w) is not None]
    return {"workers": workers, "sweep_s": wall, "points_not_ok": len(bad),
            "per_point_s": wall / len(outcome.records),
            "worker_busy_s": sum(r["wall_time_s"] for r in outcome.records),
            "workers_cpu_s": sum(cpu1[w] - cpu0[w] for w in cpu1),
            "workers_waited_s": sum(waits) if len(waits) == len(waited1) else None,
            "workers_new_imports": sorted(set().union(*(set(mods1[w]) - set(mods0[w])
                                                        for w in mods1))),
            "compiled": sum(r["compiled"] for r in outcome.records)}


def _median(rows: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in rows)


def _median_or_none(values) -> float | None:
    values = list(values)
    return None if any(v is None for v in values) else statistics.median(values)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="robinson2016_pouch_1km")
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--points", type=int, default=32)
    ap.add_argument("--repeat", type=int, default=3,
                    help="measurements of each kind, interleaved (default 3)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)

    from seqopt.schema.problem import load_problem
    from seqopt.schema.sweep import Task

    problem = load_problem(args.problem)
    durations = durations_for(problem, args.points)
    tolerance = Task.model_fields["limit_tolerance"].default
    repeats = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        warm = warm_sweep(tmp)
        assert warm_point(warm.spec, warm.points[0]) == "ok"
        sweep_file = tmp / "bench_sweep.toml"
        sweep_file.write_text(sweep_text(Path(problem.source).resolve(), args.elements,
                                         durations))
        kinds = ["direct", 1, 2]
        for r in range(args.repeat):
            rep, load = {}, {}
            for kind in kinds[r % 3:] + kinds[:r % 3]:
                before = os.getloadavg()[0]
                if kind == "direct":
                    mods, waited = set(sys.modules), _main_waited_s()
                    rep.update(direct(problem, durations, args.elements, tolerance))
                    after = _main_waited_s()
                    rep["direct_waited_s"] = None if waited is None else after - waited
                    rep["direct_new_imports"] = sorted(set(sys.modules) - mods)
                else:
                    rep[kind] = swept(sweep_file, kind, warm)
                load[str(kind)] = [before, os.getloadavg()[0]]
            one, two = rep[1], rep[2]
            simulator_s = rep["direct_s"] - rep["direct_metrics_s"]
            unwaited = None
            if rep["direct_waited_s"] is not None and one["workers_waited_s"] is not None:
                d_s = rep["direct_s"] - rep["direct_waited_s"]
                unwaited = (one["sweep_s"] - one["workers_waited_s"] - d_s) / d_s
            repeats.append({
                "direct_s": rep["direct_s"], "direct_metrics_s": rep["direct_metrics_s"],
                "direct_cpu_s": rep["direct_cpu_s"], "direct_waited_s": rep["direct_waited_s"],
                "direct_new_imports": rep["direct_new_imports"], "runs": [one, two],
                "unwaited_overhead_fraction": unwaited,
                "speedup": one["sweep_s"] / two["sweep_s"],
                "overhead_per_point_s": (one["sweep_s"] - rep["direct_s"]) / args.points,
                "overhead_fraction": (one["sweep_s"] - rep["direct_s"]) / rep["direct_s"],
                "overhead_over_simulator_fraction": (one["sweep_s"] - simulator_s) / simulator_s,
                "cpu_overhead_fraction": (one["workers_cpu_s"] - rep["direct_cpu_s"])
                / rep["direct_cpu_s"],
                "load_average": load})
    runs = [{"workers": n, **{k: statistics.median(rp["runs"][n - 1][k] for rp in repeats)
                              for k in ("sweep_s", "per_point_s", "worker_busy_s",
                                        "workers_cpu_s")},
             "workers_waited_s": _median_or_none(rp["runs"][n - 1]["workers_waited_s"]
                                                 for rp in repeats),
             "workers_new_imports": sorted(set().union(*(rp["runs"][n - 1]["workers_new_imports"]
                                                         for rp in repeats))),
             "points_not_ok": max(rp["runs"][n - 1]["points_not_ok"] for rp in repeats),
             "compiled": max(rp["runs"][n - 1]["compiled"] for rp in repeats)}
            for n in (1, 2)]
    loads = [x for rp in repeats for pair in rp["load_average"].values() for x in pair]
    out = {"problem": problem.source, "elements": args.elements, "points": args.points,
           "loading": list(problem.problem.loading), "repeat": args.repeat,
           "direct_s": _median(repeats, "direct_s"),
           "direct_metrics_s": _median(repeats, "direct_metrics_s"),
           "direct_cpu_s": _median(repeats, "direct_cpu_s"),
           "direct_waited_s": _median_or_none(rp["direct_waited_s"] for rp in repeats),
           # repeat 1's direct loop may be the first in this process to run a point: the
           # later repeats' imports are what counts
           "direct_new_imports": sorted(set().union(*(rp["direct_new_imports"]
                                                      for rp in repeats[1:]))),
           "direct_per_point_s": _median(repeats, "direct_s") / args.points, "runs": runs,
           **{k: _median(repeats, k) for k in (
               "speedup", "overhead_per_point_s", "overhead_fraction",
               "overhead_over_simulator_fraction", "cpu_overhead_fraction")},
           "unwaited_overhead_fraction": _median_or_none(rp["unwaited_overhead_fraction"]
                                                         for rp in repeats),
           "load_average_range": [min(loads), max(loads)], "repeats": repeats}
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{problem.source}: {args.points} points x {len(problem.problem.loading)} loading "
          f"case(s), {args.elements} elements; medians of {args.repeat} interleaved repeats "
          f"(load average {min(loads):.2f} to {max(loads):.2f})")
    print(f"  direct: {out['direct_s']:.2f} s ({out['direct_per_point_s']:.3f} s per point; "
          f"of it the metrics {out['direct_metrics_s']:.2f} s; CPU {out['direct_cpu_s']:.2f} s)")
    for r in runs:
        print(f"  sweep, {r['workers']} worker(s): {r['sweep_s']:.2f} s "
              f"({r['per_point_s']:.3f} s per point, {r['compiled']} model(s) compiled; "
              f"the workers busy with points for {r['worker_busy_s']:.2f} s in all, "
              f"CPU {r['workers_cpu_s']:.2f} s)")
    print(f"  speed-up of two workers over one: {out['speedup']:.2f} (goal >= 1.7)")
    print(f"  overhead per point: {out['overhead_per_point_s'] * 1e3:.1f} ms, "
          f"{100 * out['overhead_fraction']:.1f} % of a direct point (goal <= 5 %); "
          f"{100 * out['overhead_over_simulator_fraction']:.1f} % over the simulator alone; "
          f"CPU {100 * out['cpu_overhead_fraction']:.1f} %")
    if out["unwaited_overhead_fraction"] is not None:
        print(f"  waiting for a core: the direct loop {out['direct_waited_s']:.2f} s, one "
              f"worker's task thread {runs[0]['workers_waited_s']:.2f} s; overhead less "
              f"these waits {100 * out['unwaited_overhead_fraction']:.1f} %")
    for side, names in (("the direct loop", out["direct_new_imports"]),
                        ("one worker", runs[0]["workers_new_imports"]),
                        ("two workers", runs[1]["workers_new_imports"])):
        if names:
            print(f"  modules imported while timed, {side}: {', '.join(names)}")
    for i, rp in enumerate(repeats):
        print(f"  repeat {i + 1}: direct {rp['direct_s']:.2f} s, 1 worker "
              f"{rp['runs'][0]['sweep_s']:.2f} s, 2 workers {rp['runs'][1]['sweep_s']:.2f} s; "
              f"speed-up {rp['speedup']:.2f}, overhead {100 * rp['overhead_fraction']:.1f} %; "
              f"load {min(x for p in rp['load_average'].values() for x in p):.2f}-"
              f"{max(x for p in rp['load_average'].values() for x in p):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
