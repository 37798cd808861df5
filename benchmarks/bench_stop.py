"""Controlled stops: the optimised stop against the two stop strategies, per loading case.

For each stop problem: seqopt's optimiser (:func:`seqopt.optimise.solve.optimise`) on the
problem's mesh (or ``--elements``), then the concurrent stop, the sequenced stop and the
optimum simulated from the steady running state on every loading case
(:func:`seqopt.report.compare.run_comparison`). Prints, per problem, the solver's rounds
and a markdown table with, per loading case and schedule: the peak and the least belt
tension, the highest belt speed and its overrun above the running speed, the take-up's
travel, the stopping time (the latest standstill after the stop command) and the limits
the run breaks by more than the problem's ``solver.limit_tolerance``.

    python benchmarks/bench_stop.py                      # both shipped stop problems
    python benchmarks/bench_stop.py --problem problems/robinson2016_pouch_1km_stop.toml
    python benchmarks/bench_stop.py --elements 16 --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ("problems/example_downhill_regenerative_stop.toml",
            "problems/robinson2016_pouch_1km_stop.toml")


def stopping_time_s(schedule) -> float:
    """The latest standstill after the stop command, max over drives of Ts - T0, s."""
    return max(d.Ts_s - d.T0_s for d in schedule.drives)


def run_problem(path: str, elements: int | None) -> dict:
    """Optimise one stop problem and compare the optimum with the stop strategies."""
    from seqopt.errors import SeqoptError
    from seqopt.limits import check_limits
    from seqopt.optimise.solve import optimise
    from seqopt.report.compare import run_comparison, strategy_schedules
    from seqopt.schema.problem import load_problem

    problem = load_problem(ROOT / path if not Path(path).is_absolute() else path)
    if problem.kind != "stop":
        problem = problem.for_stop()
    t0 = time.perf_counter()
    res = optimise(problem, elements)
    wall = time.perf_counter() - t0
    notes = []
    try:
        schedules, _delays, _source, notes = strategy_schedules(problem, elements=elements)
    except SeqoptError as exc:  # the wave delays cannot be measured on this mesh
        schedules, _d, _s, notes = strategy_schedules(problem, ["concurrent-stop"],
                                                      elements=elements)
        notes = [*notes, f"sequenced-stop left out: {exc}"]
    comp = run_comparison(problem, {**schedules, "optimised": res.schedule}, elements,
                          progress=False)
    tol = problem.problem.solver.limit_tolerance
    v = problem.speed_m_s
    rows = []
    for case in comp.loadings:
        for run in comp.runs_for(case):
            r = run.result
            broken = check_limits(problem, r, tolerance=tol)
            rows.append({"case": case, "schedule": run.label,
                         "peak_tension_kN": float(r.element_tension_N.max() / 1e3),
                         "min_tension_kN": float(r.element_tension_N.min() / 1e3),
                         "max_speed_m_s": float(r.node_speed_m_s.max()),
                         "overrun_m_s": float(max(r.node_speed_m_s.max() - v, 0.0)),
                         "takeup_min_m": float(r.takeup_travel_m.min()),
                         "takeup_max_m": float(r.takeup_travel_m.max()),
                         "stop_s": stopping_time_s(run.schedule),
                         "slack": bool(r.slack["occurred"]),
                         "broken": [f"{b.limit} {b.where}".strip() for b in broken]})
    return {"problem": path, "elements": comp.elements, "wall_time_s": wall,
            "verified": bool(res.verification["passed"]),
            "objective": float(res.objective_value),
            "iterations": [r.iterations for r in res.rounds],
            "warm_start": res.warm_start, "notes": notes, "rows": rows,
            "schedule": res.schedule.model_dump(mode="json", exclude_none=True)}


def markdown(out: dict) -> str:
    lines = [f"### {out['problem']} ({out['elements']} elements)", "",
             f"Optimiser: {' + '.join(str(i) for i in out['iterations'])} IPOPT iterations, "
             f"{out['wall_time_s']:.0f} s, objective {out['objective']:.5g}, warm start "
             f"{out['warm_start']}, verification {'passed' if out['verified'] else 'FAILED'}.",
             ""]
    lines += [f"> {n}" for n in out["notes"]]
    lines += ["| case | schedule | peak tension (kN) | min tension (kN) | max belt speed (m/s) "
              "| overrun (m/s) | take-up travel (m) | stopping time (s) | limits broken |",
              "|---|---|---:|---:|---:|---:|---|---:|---|"]
    for r in out["rows"]:
        lines.append(f"| {r['case']} | {r['schedule']} | {r['peak_tension_kN']:.1f} | "
                     f"{r['min_tension_kN']:.1f} | {r['max_speed_m_s']:.4f} | "
                     f"{r['overrun_m_s']:.4f} | {r['takeup_min_m']:.3f} .. "
                     f"{r['takeup_max_m']:.3f} | {r['stop_s']:.2f} | "
                     f"{', '.join(r['broken']) or 'none'} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", action="append", default=None,
                    help="stop problem file (repeatable; default both shipped stop problems)")
    ap.add_argument("--elements", type=int, default=None,
                    help="the mesh (default each problem's or its model's)")
    ap.add_argument("--json", default=None, help="also write the results as JSON here")
    args = ap.parse_args(argv)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    outs = []
    for path in args.problem or PROBLEMS:
        out = run_problem(path, args.elements)
        print(markdown(out) + "\n", flush=True)
        outs.append(out)
    if args.json:
        Path(args.json).write_text(json.dumps(outs, indent=1))
    return 0 if all(o["verified"] for o in outs) else 1


if __name__ == "__main__":
    sys.exit(main())
