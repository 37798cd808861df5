"""Load sharing on the downhill controlled route: velocity-held drives against controlled
ones, and the optimiser choosing the shares (issue 17).

On ``models/example_downhill_controlled.toml`` (tail speed-controlled master, head drives
its slaves at ratio 0.3) and the same route with every drive velocity-held, per loading
case: the statics at rest and in steady running (least tension, each drive's share of
the running traction, its traction against its rating and its grip); then the start
optimum of ``problems/example_downhill_controlled.toml`` (shares held as the model sets
them) and of ``problems/example_downhill_controlled_shares.toml`` (the head drives'
ratios chosen in [0.1, 0.6]): its objective, peak and least tension of the forward runs
on the problem's mesh, the chosen ratios, IPOPT iterations and wall time, and the
statics of the model set as the optimum chose. The velocity-held route's start is tried
too (it is refused before solving: its rest state has negative tension).

    python benchmarks/bench_shares.py                # the tables of docs/benchmarks.md
    python benchmarks/bench_shares.py --elements 60 --json out.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MODEL = "example_downhill_controlled"
FIXED = "problems/example_downhill_controlled.toml"
CHOSEN = "problems/example_downhill_controlled_shares.toml"


def velocity_held():
    """The controlled route with every drive velocity-held (the thesis's drives)."""
    from seqopt.schema.load import read_toml, resolve_path, validate
    from seqopt.schema.model import ConveyorModel

    data = read_toml(resolve_path(MODEL, "models"))
    for d in data["drives"]:
        d["control"] = "velocity"
        d.pop("slave", None)
        d.pop("speed_control", None)
    return validate(ConveyorModel, data, "downhill, velocity-held")


def statics_rows(label: str, model, cases) -> list[dict]:
    """One row per loading case: least tension at rest and running, per drive its share,
    traction, and use of its rating and grip."""
    from seqopt.statics import static_state

    rows = []
    for case in cases:
        st = static_state(model, case)
        drives = {}
        for d in st.drives:
            drives[d.name] = {
                "share": d.share, "traction_N": d.traction_N, "rest_holding_N": d.rest_holding_N,
                "rating_use": (abs(d.traction_N) / d.rated_N if d.rated_N else None),
                "grip_use": abs(d.traction_N) / d.grip_limit_N}
        rows.append({"model": label, "case": case,
                     "rest_min_tension_N": float(st.rest_tension_N.min()),
                     "running_min_tension_N": float(st.min_tension_N),
                     "sag_limit_N": float(st.sag_limit_N.max()), "drives": drives})
    return rows


def optimum(path: str, elements: int | None, model=None) -> dict:
    """Optimise one start problem; its figures, or the one-line refusal."""
    from seqopt.errors import SeqoptError
    from seqopt.optimise.solve import optimise
    from seqopt.schema.problem import LoadedProblem, load_problem

    problem = load_problem(ROOT / path)
    if model is not None:
        problem = LoadedProblem(problem.problem, model, problem.source)
    t0 = time.perf_counter()
    try:
        res = optimise(problem, elements, log=lambda m: print(m, file=sys.stderr, flush=True))
    except SeqoptError as exc:
        return {"problem": path, "refused": str(exc)}
    wall = time.perf_counter() - t0
    runs = res.results
    return {"problem": path, "objective": res.objective_value,
            "verified": res.verification["passed"],
            "peak_tension_N": max(float(r.element_tension_N.max()) for r in runs),
            "min_tension_N": {r.mesh.loading: float(r.element_tension_N.min()) for r in runs},
            "shares": ({k: v.model_dump(exclude_none=True) for k, v in
                        res.schedule.shares.items()} if res.schedule.shares else None),
            "iterations": sum(r.iterations for r in res.rounds), "wall_s": wall,
            "elements": res.verification["elements"]}


def kn(x):
    return "-" if x is None else f"{x / 1e3:.1f}"


def pct(x):
    return "-" if x is None else f"{100 * x:.0f}"


def print_tables(out: dict) -> None:
    print("| drives | case | rest min kN | running min kN (sag limit) | "
          "tail / head_1 / head_2 share % | traction kN | use of rating % | use of grip % |")
    print("|---|---|---|---|---|---|---|---|")
    for row in out["statics"]:
        d = row["drives"]
        names = ("tail", "head_1", "head_2")
        print(f"| {row['model']} | {row['case']} | {kn(row['rest_min_tension_N'])} | "
              f"{kn(row['running_min_tension_N'])} ({kn(row['sag_limit_N'])}) | "
              + " / ".join(pct(d[n]["share"]) for n in names) + " | "
              + " / ".join(kn(d[n]["traction_N"]) for n in names) + " | "
              + " / ".join(pct(d[n]["rating_use"]) for n in names) + " | "
              + " / ".join(pct(d[n]["grip_use"]) for n in names) + " |")
    print()
    print("| start problem | objective | verified | peak kN | min kN full / empty | "
          "ratios head_1 / head_2 | IPOPT iterations | wall s |")
    print("|---|---|---|---|---|---|---|---|")
    for o in out["optima"]:
        label = o.get("label", o["problem"])
        if "refused" in o:
            print(f"| {label} | refused: {o['refused']} | | | | | | |")
            continue
        sh = o["shares"] or {}
        ratios = " / ".join(f"{sh[n]['ratio']:.3f}" if n in sh else "0.3 (held)"
                            for n in ("head_1", "head_2"))
        mins = " / ".join(kn(o["min_tension_N"].get(c)) for c in ("full", "empty"))
        print(f"| {label} | {o['objective']:.4f} | {'yes' if o['verified'] else 'no'} "
              f"| {kn(o['peak_tension_N'])} | {mins} | {ratios} | {o['iterations']} | "
              f"{o['wall_s']:.0f} |")


def main(argv=None) -> int:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, default=None, help="the problems' mesh")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    args = ap.parse_args(argv)
    from seqopt.model.control import model_with_shares
    from seqopt.schema import load_model

    model = load_model(MODEL)
    cases = ("full", "empty")
    out = {"statics": statics_rows("velocity-held", velocity_held(), cases)
           + statics_rows("controlled, ratios 0.3", model, cases), "optima": []}
    out["optima"].append({**optimum(FIXED, args.elements, velocity_held()),
                          "label": f"{FIXED} (velocity-held)"})
    out["optima"].append(optimum(FIXED, args.elements))
    chosen = optimum(CHOSEN, args.elements)
    out["optima"].append(chosen)
    if chosen.get("shares"):
        label = "controlled, ratios chosen"
        out["statics"] += statics_rows(label, model_with_shares(model, chosen["shares"]),
                                       cases)
    print_tables(out)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
