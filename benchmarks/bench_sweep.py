"""Speed of ``seqopt sweep``: two workers against one, and the cost per point over calling
the simulator directly.

The sweep varies the problem's start duration (``problem.start.duration_s``), so every
point runs the same model: a worker compiles it once per loading case and each point is
then its simulations. Measured, on ``--points`` points of ``--problem``:

* ``direct_s``: the simulator called in a loop in this process, each loading case
  compiled once (what a worker does), each point's schedule simulated on every case;
* ``sweep_s`` for each worker count: :func:`seqopt.sweep.run_sweep` on a LocalCluster
  of that many worker processes (:func:`seqopt.sweep.run.local_cluster`), from the submission of the points to the last record
  saved (the cluster started and its workers' imports done beforehand; each worker's
  compilation counted);
* ``worker_busy_s``: the points' own wall times on the workers, summed (what is left of
  ``sweep_s`` times the workers is dispatch, transfer and waiting);
* ``speedup``: ``sweep_s`` of one worker over that of two (goal at least 1.7);
* ``overhead_fraction``: one worker's ``sweep_s`` less ``direct_s``, over ``direct_s``:
  what the sweep adds per point (the point's model and problem built and validated from
  documents, its limit margins and metrics, the task's dispatch and result, the point's
  file written atomically) and, spread over the points, once per sweep (the client's
  connection, the work sent to the workers, the points folder), goal at most 0.05.

    python benchmarks/bench_sweep.py                # 1 km problem, 40 elements, 32 points
    python benchmarks/bench_sweep.py --problem tests/data/smoke_problem.toml \\
        --elements 8 --points 4 --json                        # the smoke version

Publish numbers measured on an otherwise idle machine only.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path


def sweep_text(problem: Path, elements: int, durations: list[float]) -> str:
    values = ", ".join(f"{d:.6g}" for d in durations)
    return (f'problem = "{problem}"\nelements = {elements}\n\n[[parameters]]\n'
            f'path = "problem.start.duration_s"\nvalues = [{values}]\n\n'
            f'[task]\nkind = "simulate"\nstrategy = "concurrent"\n')


def durations_for(lp, points: int) -> list[float]:
    """Start durations from the problem's own to 1.5 times it."""
    base = lp.problem.start.duration_s
    return [base * (1.0 + 0.5 * i / max(points - 1, 1)) for i in range(points)]


def direct(lp, durations: list[float], elements: int) -> float:
    """Seconds for the points' simulations called directly (cases compiled once)."""
    from seqopt.schema.problem import LoadedProblem
    from seqopt.simulate import compile_model, simulate

    t0 = time.perf_counter()
    compiled = {}
    settle = lp.problem.decision.settle_s
    for d in durations:
        problem = lp.problem.model_copy(update={
            "start": lp.problem.start.model_copy(update={"duration_s": d})})
        sched = LoadedProblem(problem, lp.model, lp.source).reference_schedule()
        shapes = tuple(p.shape for p in sched.drives)
        for case in lp.problem.loading:
            if case not in compiled:
                compiled[case] = compile_model(lp.model, case, elements, shapes)
            simulate(lp.model, sched, case, elements=elements, settle_s=settle,
                     compiled=compiled[case])
    return time.perf_counter() - t0


def _warm():
    """The imports a worker's first point would pay (the direct loop's process has them)."""
    import seqopt.limits  # noqa: F401
    import seqopt.schema.problem  # noqa: F401
    import seqopt.simulate  # noqa: F401
    import seqopt.statics  # noqa: F401
    import seqopt.strategies  # noqa: F401
    import seqopt.sweep.params  # noqa: F401
    import seqopt.sweep.worker  # noqa: F401


def swept(sweep_file: Path, workers: int) -> dict:
    """One sweep on a fresh LocalCluster of ``workers`` processes (see the docstring)."""
    from distributed import Client

    from seqopt.sweep import load_sweep, run_sweep
    from seqopt.sweep.run import local_cluster

    loaded = load_sweep(sweep_file)
    with local_cluster(workers) as cluster, Client(cluster) as client, \
            tempfile.TemporaryDirectory() as out:
        client.run(_warm)
        t0 = time.perf_counter()
        outcome = run_sweep(loaded, Path(out) / "sweep", scheduler=cluster.scheduler_address,
                            progress=False)
        wall = time.perf_counter() - t0
    bad = [r for r in outcome.records if r["status"] != "ok"]
    return {"workers": workers, "sweep_s": wall, "points_not_ok": len(bad),
            "per_point_s": wall / len(outcome.records),
            "worker_busy_s": sum(r["wall_time_s"] for r in outcome.records),
            "compiled": sum(r["compiled"] for r in outcome.records)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="robinson2016_pouch_1km")
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--points", type=int, default=32)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)

    from seqopt.schema.problem import load_problem

    lp = load_problem(args.problem)
    durations = durations_for(lp, args.points)
    with tempfile.TemporaryDirectory() as tmp:
        sweep_file = Path(tmp) / "bench_sweep.toml"
        sweep_file.write_text(sweep_text(Path(lp.source).resolve(), args.elements, durations))
        runs = [swept(sweep_file, n) for n in (1, 2)]
    direct_s = direct(lp, durations, args.elements)
    one, two = runs
    out = {"problem": lp.source, "elements": args.elements, "points": args.points,
           "loading": list(lp.problem.loading), "direct_s": direct_s,
           "direct_per_point_s": direct_s / args.points, "runs": runs,
           "speedup": one["sweep_s"] / two["sweep_s"],
           "overhead_per_point_s": (one["sweep_s"] - direct_s) / args.points,
           "overhead_fraction": (one["sweep_s"] - direct_s) / direct_s}
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{lp.source}: {args.points} points x {len(lp.problem.loading)} loading case(s), "
          f"{args.elements} elements")
    print(f"  direct: {direct_s:.2f} s ({out['direct_per_point_s']:.3f} s per point)")
    for r in runs:
        print(f"  sweep, {r['workers']} worker(s): {r['sweep_s']:.2f} s "
              f"({r['per_point_s']:.3f} s per point, {r['compiled']} model(s) compiled; "
              f"the workers busy with points for {r['worker_busy_s']:.2f} s in all)")
    print(f"  speed-up of two workers over one: {out['speedup']:.2f} (goal >= 1.7)")
    print(f"  overhead per point: {out['overhead_per_point_s'] * 1e3:.1f} ms, "
          f"{100 * out['overhead_fraction']:.1f} % of a direct point (goal <= 5 %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
