"""The optimiser against a black-box baseline and against the forward simulation.

For each mesh size, in one process: seqopt's optimiser
(:func:`seqopt.optimise.solve.optimise`), the single-stage Nelder-Mead baseline on that
mesh (``benchmarks/baseline.py``, ``--budget`` objective evaluations) and, on meshes
finer than 40 elements, the two-stage baseline (``--budget`` evaluations on 40 elements,
then ``--second-budget`` on the mesh). Prints a markdown table with, for each: wall time,
forward runs, verified peak tension, worst drive traction as a percentage of its running
traction, the largest take-up travel, whether every limit holds (no limit broken by more
than 1 % of its size in any loading case, drive distances equal within the problem's
``solver.displacement_tolerance``), and the time to its best verified point (seqopt
returns one point: its wall time when that point is verified). Under the table, per
mesh: the baseline variant with the lowest verified peak and the ratio of its time to
that point over seqopt's wall time (or which variants reached no verified point), and
seqopt's wall time in forward runs of the concurrent start on the same built model
(one run per loading case, best of three, timed in the process) with its IPOPT
iterations and rounds.

    python benchmarks/bench_optimise.py                    # 1 km problem, 40 and 200 elements
    python benchmarks/bench_optimise.py --elements 40 --budget 200 --skip-baseline
    python benchmarks/bench_optimise.py --problem tests/data/smoke_problem.toml --elements 16
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import baseline  # noqa: E402  (benchmarks/baseline.py)

COARSE_ELEMENTS = 40  # the two-stage baseline's first mesh


def forward_time_s(problem, elements) -> float:
    """Wall time of one forward run of the concurrent start per loading case on models
    built beforehand (with the optimiser's S-curve shape), best of three, s."""
    from seqopt.simulate import compile_model, simulate

    shapes = (problem.problem.start.shape,) * len(problem.model.drives)
    built = {case: compile_model(problem.model, case, elements, shapes=shapes)
             for case in problem.problem.loading}
    sched = problem.reference_schedule()
    settle = problem.problem.decision.settle_s
    for case, c in built.items():  # a first run builds the integrators
        simulate(problem.model, sched, case, compiled=c, settle_s=settle)
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for case, c in built.items():
            simulate(problem.model, sched, case, compiled=c, settle_s=settle)
        best = min(best, time.perf_counter() - t0)
    return best


def seqopt_row(problem, elements: int, log) -> dict:
    """seqopt's optimiser on ``elements``, with its time in forward runs."""
    from seqopt.optimise.solve import optimise

    fwd = forward_time_s(problem, elements)
    row = {"method": "seqopt", "elements": elements, "forward_run_s": fwd}
    t0 = time.perf_counter()
    try:
        res = optimise(problem, elements, log=log)
    except Exception as exc:  # the table still shows the baselines
        row.update(error=f"{type(exc).__name__}: {exc}", wall_time_s=time.perf_counter() - t0)
        return row
    ver = res.verification
    row.update(baseline.point_metrics(problem, res.results))
    row.update(wall_time_s=res.wall_time_s, forward_runs=res.forward_runs,
               iterations=res.solver.get("iterations"),
               rounds=len(res.solver.get("rounds", [])),
               verified=bool(ver["passed"]),
               forward_peak_tension_N=ver.get("forward_peak_tension_N"),
               mismatches=ver.get("mismatches", []),
               ratio_to_forward=res.wall_time_s / fwd)
    row["best_verified_peak_N"] = row["forward_peak_tension_N"] if row["verified"] else None
    row["time_to_best_verified_s"] = res.wall_time_s if row["verified"] else None
    return row


def baseline_rows(problem, elements: int, budget: int, second_budget: int, log) -> list[dict]:
    """The single-stage baseline on ``elements`` and, above 40 elements, the two-stage."""
    rows = [baseline.nelder_mead_baseline(problem, elements, budget, log=log)]
    if elements > COARSE_ELEMENTS:
        rows.append(baseline.two_stage_baseline(problem, elements, budget, second_budget,
                                                coarse_elements=COARSE_ELEMENTS, log=log))
    for r in rows:
        r["method"] = r["variant"]
    return rows


def compare(rows: list[dict]) -> None:
    """Add to each baseline row of one mesh its time to best verified over seqopt's time
    and the time at which it first reached a verified peak at or below seqopt's
    (``time_to_seqopt_peak_s``, None if never), and to the seqopt row the best baseline
    (lowest verified peak) and its ratio."""
    seq = next((r for r in rows if r["method"] == "seqopt"), None)
    base = [r for r in rows if r["method"] != "seqopt"]
    t_seq = seq.get("wall_time_s") if seq is not None and "error" not in seq else None
    seq_peak = seq.get("best_verified_peak_N") if seq is not None else None
    for r in base:
        t = r.get("time_to_best_verified_s")
        r["time_to_best_verified_over_seqopt"] = (None if t is None or not t_seq
                                                  else t / t_seq)
        # the first verified point at least as good as seqopt's verified peak
        match = next((i for i in r.get("improvements", [])
                      if seq_peak is not None and i["peak_tension_N"] <= seq_peak), None)
        r["time_to_seqopt_peak_s"] = None if match is None else match["time_s"]
    reached = [r for r in base if r.get("best_verified_peak_N") is not None]
    best = min(reached, key=lambda r: (r["best_verified_peak_N"], r["time_to_best_verified_s"]),
               default=None)
    if seq is not None:
        seq["best_baseline"] = None if best is None else best["method"]
        seq["best_baseline_ratio"] = (None if best is None
                                      else best["time_to_best_verified_over_seqopt"])
        seq["baselines_without_verified_point"] = [r["method"] for r in base
                                                   if r.get("best_verified_peak_N") is None]


def _f(x, fmt, none="none"):
    return none if x is None else format(x, fmt)


def table(rows: list[dict]) -> str:
    """The markdown table and the notes under it."""
    head = ("| elements | method | wall s | forward runs | verified peak kN | worst traction "
            "% of running | take-up travel m | all limits hold | time to best verified s "
            "| that / seqopt time |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    notes = []
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['elements']} | {r['method']} | {r['wall_time_s']:.1f} | "
                         f"| failed | | | | | |")
            notes.append(f"{r['elements']} elements, {r['method']}: {r['error']}")
            continue
        peak = r.get("best_verified_peak_N")
        ratio = r.get("time_to_best_verified_over_seqopt")
        lines.append(
            f"| {r['elements']} | {r['method']} | {r['wall_time_s']:.1f} | {r['forward_runs']} "
            f"| {_f(None if peak is None else peak / 1e3, '.1f')} "
            f"| {r['worst_traction_pct_of_running']:.0f} "
            f"| {r['takeup_travel_max_abs_m']:.3f} "
            f"| {'yes' if r['all_limits_hold'] else 'no'} "
            f"| {_f(r.get('time_to_best_verified_s'), '.1f')} "
            f"| {_f(ratio, '.2f', '' if r['method'] == 'seqopt' else 'n/a')} |")
    by_mesh: dict[int, list[dict]] = {}
    for r in rows:
        by_mesh.setdefault(r["elements"], []).append(r)
    for n, group in by_mesh.items():
        seq = next((r for r in group if r["method"] == "seqopt"), None)
        for r in group:
            if r["method"] == "seqopt" or "error" in r:
                continue
            if r.get("best_verified_peak_N") is None:
                notes.append(f"{n} elements, {r['method']}: no verified point in "
                             f"{r['evaluations']} evaluations (its columns describe its best "
                             f"penalised point)")
            elif seq is not None and seq.get("best_verified_peak_N") is not None:
                t = r.get("time_to_seqopt_peak_s")
                notes.append(f"{n} elements, {r['method']}: "
                             + ("never reached seqopt's verified peak" if t is None else
                                f"reached seqopt's verified peak after {t:.1f} s"))
        if seq is None or "error" in seq:
            continue
        if not seq["verified"]:
            notes.append(f"{n} elements, seqopt: its optimum failed verification "
                         f"(forward peak {seq['forward_peak_tension_N'] / 1e3:.1f} kN)")
        has_baseline = any(r["method"] != "seqopt" for r in group)
        if has_baseline and seq.get("best_baseline") is None:
            notes.append(f"{n} elements: no baseline variant reached a verified point")
        elif has_baseline and seq["best_baseline_ratio"] is not None:
            notes.append(f"{n} elements: best baseline ({seq['best_baseline']}) time to its best "
                         f"verified point / seqopt time = {seq['best_baseline_ratio']:.2f}")
        notes.append(f"{n} elements, seqopt: {seq['wall_time_s']:.1f} s = "
                     f"{seq['ratio_to_forward']:.0f} forward runs of the concurrent start on "
                     f"the built model ({seq['forward_run_s']:.3f} s each); "
                     f"{seq['iterations']} IPOPT iterations in {seq['rounds']} rounds")
    return "\n".join(lines + [""] + [f"- {x}" for x in notes])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="robinson2016_pouch_1km")
    ap.add_argument("--elements", default="40,200", help="comma-separated mesh sizes")
    ap.add_argument("--budget", type=int, default=500,
                    help="objective evaluations of the single-stage baseline and of the "
                         "two-stage baseline's first stage")
    ap.add_argument("--second-budget", type=int, default=300,
                    help="objective evaluations of the two-stage baseline's second stage")
    ap.add_argument("--skip-seqopt", action="store_true")
    ap.add_argument("--skip-baseline", action="store_true")
    ap.add_argument("--json", action="store_true", help='print {"runs": [...]} instead')
    args = ap.parse_args(argv)
    # SPRAL reads these at start-up, should a problem choose it; harmless for the others
    os.environ.setdefault("OMP_CANCELLATION", "TRUE")
    os.environ.setdefault("OMP_PROC_BIND", "TRUE")
    from seqopt.api import limit_blas_threads
    from seqopt.schema.problem import load_problem

    problem = load_problem(args.problem)
    with limit_blas_threads(1):  # reproducible IPOPT iterates, as the seqopt command has
        return _run(args, problem)


def _run(args, problem) -> int:
    def log(msg):
        if not args.json:
            print(msg, file=sys.stderr, flush=True)

    rows = []
    for n in [int(x) for x in args.elements.split(",") if x.strip()]:
        group = []
        if not args.skip_seqopt:
            log(f"seqopt on {n} elements")
            group.append(seqopt_row(problem, n, log))
        if not args.skip_baseline:
            group += baseline_rows(problem, n, args.budget, args.second_budget, log)
        compare(group)
        for r in group:
            r["problem"] = args.problem
        rows += group
    if args.json:
        print(json.dumps({"runs": rows}, indent=1))
        return 0
    print(f"{args.problem}: seqopt against Nelder-Mead on the forward simulator "
          f"(budget {args.budget}, second stage {args.second_budget})\n")
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
