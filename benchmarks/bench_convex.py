"""Does the convex warm start pay? The optimiser from the strategies against the QP.

For each objective (``peak``: peak tension only, reversal weight 0; ``default``: the
problem's own weights; ``reversal100``: reversal weight 100 without the reversal limit), runs ``seqopt.optimise.solve.optimise`` twice in the same
process on the same mesh (``--elements``, fine = coarse, as the main job at 40), once
warm-started from the best of the three strategies and once from the convex stage
(``seqopt.optimise.convex``), and prints IPOPT iterations, wall time (the warm start and
the QP included), final objective and whether the forward verification passed.
``--fatrop`` also tries CasADi's fatrop on the same collocation NLP, against IPOPT +
MUMPS for the same number of iterations.

    python benchmarks/bench_convex.py                        # 1 km problem, 40 elements
    python benchmarks/bench_convex.py --fatrop --skip-optimise
    python benchmarks/bench_convex.py --problem tests/data/smoke_problem.toml --elements 16
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time


def with_objective(lp, which: str):
    """The problem with the objective ``which``: ``peak`` (reversal weight 0),
    ``default`` (the problem's own), ``reversal100`` (reversal weight 100 and no reversal
    limit: the 1 km problem's defaults before the -5 % limit replaced the weight)."""
    obj, lim = lp.problem.objective, lp.problem.limits
    if which == "peak":
        obj = obj.model_copy(update={"reversal": 0.0})
    elif which == "reversal100":
        obj = obj.model_copy(update={"reversal": 100.0})
        lim = lim.model_copy(update={"min_traction_fraction": None})
    elif which != "default":
        raise SystemExit(f"unknown objective '{which}' (peak, default, reversal100)")
    lp.problem = lp.problem.model_copy(update={"objective": obj, "limits": lim})
    return lp


def run_optimise(problem: str, which: str, warm_start: str, elements: int) -> dict:
    """One optimisation; the warm start's share of the wall time from the log's clock."""
    from seqopt.optimise.solve import optimise
    from seqopt.schema.problem import load_problem

    lp = with_objective(load_problem(problem), which)
    stamps = []
    t0 = time.perf_counter()
    res = optimise(lp, elements, coarse_elements=elements, warm_start=warm_start,
                   log=lambda msg: stamps.append((time.perf_counter() - t0, msg)))
    coarse = res.stages[0]
    t_coarse_end = next(t for t, m in stamps if m.strip().startswith("coarse:"))
    return {"objective_weights": which, "warm_start": warm_start, "warm_from": res.warm_start,
            "iterations": sum(s.iterations for s in res.stages),
            "backoff_rounds": sum(getattr(s, "backoff_rounds", 0) for s in res.stages),
            "wall_s": res.wall_time_s,
            "before_nlp_s": t_coarse_end - coarse.wall_time_s,   # warm start + NLP build
            "nlp_s": coarse.wall_time_s,
            "objective": res.objective_value,
            "forward_peak_N": res.verification["forward_peak_tension_N"],
            "verified": res.verification["passed"],
            "log": [f"{t:7.1f} s {m}" for t, m in stamps]}


def convex_stage_alone(problem: str, which: str, elements: int) -> dict:
    """The convex stage's own timings and its forward-simulated warm start."""
    from seqopt.optimise.convex import convex_warm_start
    from seqopt.optimise.solve import _objective_of_runs
    from seqopt.schema.problem import load_problem
    from seqopt.simulate import compile_model, simulate

    lp = with_objective(load_problem(problem), which)
    settle = lp.problem.decision.settle_s
    compiled = {c: compile_model(lp.model, c, elements) for c in lp.problem.loading}
    cs = convex_warm_start(lp, compiled, settle_s=settle)
    runs = [simulate(lp.model, cs.schedule, c, compiled=m, settle_s=settle)
            for c, m in compiled.items()]
    ref = [simulate(lp.model, lp.reference_schedule(), c, compiled=m, settle_s=settle)
           for c, m in compiled.items()]
    return {"objective_weights": which, "status": cs.status,
            "linearise_s": cs.linearise_time_s, "qp_s": cs.qp_time_s, "fit_s": cs.fit_time_s,
            "qp_peak_N": cs.qp_peak_tension_N, "fit_rms_m_s": cs.fit_rms_m_s,
            "forward_peak_N": max(float(r.element_tension_N.max()) for r in runs),
            "objective_of_warm_start": _objective_of_runs(lp, runs),
            "objective_of_concurrent": _objective_of_runs(lp, ref)}


FATROP_CHILD = r"""
import sys, time, json
from seqopt.schema.problem import load_problem
from seqopt.simulate import compile_model, simulate
from seqopt.optimise.collocation import StartNLP
from seqopt.optimise.solve import ipopt_options
problem, elements, detection, iters = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
lp = load_problem(problem)
cases = [compile_model(lp.model, c, elements) for c in lp.problem.loading]
sched = lp.reference_schedule()
runs = [simulate(lp.model, sched, c.mesh.loading, compiled=c,
                 settle_s=lp.problem.decision.settle_s) for c in cases]
nlp = StartNLP(lp, cases, interval_s=0.5)
nlp.warm_start(sched, runs)
if detection == "ipopt":
    nlp.opti.solver("ipopt", {"expand": True, "print_time": False},
                    ipopt_options("mumps", quiet=True, max_iter=iters))
else:
    nlp.opti.solver("fatrop", {"structure_detection": detection, "expand": True,
                               "print_time": False}, {"max_iter": iters, "print_level": 0})
t0 = time.perf_counter()
out = {"setup": detection}
try:
    nlp.opti.solve()
except RuntimeError as exc:
    out["error"] = str(exc).strip().splitlines()[-1][:300]
out["wall_s"] = time.perf_counter() - t0
try:
    st = nlp.opti.stats()
    out["iterations"] = int(st.get("iter_count", 0))
    out["status"] = st.get("return_status")
except RuntimeError:
    out["iterations"] = 0
print("RESULT " + json.dumps(out))
"""


def fatrop_study(problem: str, elements: int, iterations: int, timeout_s: float) -> list[dict]:
    """fatrop (structure detection auto, and none) against IPOPT + MUMPS on one NLP, each
    in its own process with a time-out (fatrop without structure may not come back)."""
    rows = []
    for setup in ("ipopt", "auto", "none"):
        t0 = time.perf_counter()
        try:
            p = subprocess.run([sys.executable, "-c", FATROP_CHILD, problem, str(elements),
                                setup, str(iterations)], capture_output=True, text=True,
                               timeout=timeout_s)
            line = next((ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")), None)
            row = json.loads(line[7:]) if line else {
                "setup": setup, "error": (p.stderr.strip().splitlines() or ["no output"])[-1]}
        except subprocess.TimeoutExpired:
            row = {"setup": setup, "error": f"no answer within {timeout_s:.0f} s"}
        row["process_s"] = time.perf_counter() - t0
        if row.get("iterations"):
            row["s_per_iteration"] = row["wall_s"] / row["iterations"]
        rows.append(row)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="robinson2016_pouch_1km")
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--objectives", default="peak,default")
    ap.add_argument("--warm-starts", default="strategies,convex")
    ap.add_argument("--skip-optimise", action="store_true")
    ap.add_argument("--fatrop", action="store_true")
    ap.add_argument("--fatrop-iterations", type=int, default=10)
    ap.add_argument("--fatrop-timeout-s", type=float, default=300.0)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--json-out", default=None, help="also write the results to this file")
    args = ap.parse_args(argv)
    out = {"problem": args.problem, "elements": args.elements, "runs": [], "convex_stage": []}
    if not args.skip_optimise:
        for which in args.objectives.split(","):
            out["convex_stage"].append(convex_stage_alone(args.problem, which, args.elements))
            for ws in args.warm_starts.split(","):
                out["runs"].append(run_optimise(args.problem, which, ws, args.elements))
                print(f"  done: {which} / {ws} ({out['runs'][-1]['wall_s']:.0f} s)",
                      file=sys.stderr, flush=True)
    if args.fatrop:
        out["fatrop"] = fatrop_study(args.problem, args.elements, args.fatrop_iterations,
                                     args.fatrop_timeout_s)
    if args.json_out:
        with open(args.json_out, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=1)
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{args.problem}, {args.elements} elements: warm start from the strategies or the "
          f"convex stage (same run)")
    print(f"  {'objective':>9} {'warm start':>10} {'from':>10} {'IPOPT it':>8} {'wall s':>7} "
          f"{'pre-NLP s':>9} {'NLP s':>7} {'objective':>9} {'fwd peak kN':>11} verified")
    for r in out["runs"]:
        print(f"  {r['objective_weights']:>9} {r['warm_start']:>10} {r['warm_from']:>10} "
              f"{r['iterations']:>8} {r['wall_s']:>7.1f} {r['before_nlp_s']:>9.1f} "
              f"{r['nlp_s']:>7.1f} {r['objective']:>9.4f} {r['forward_peak_N'] / 1e3:>11.1f} "
              f"{r['verified']}")
    for c in out["convex_stage"]:
        print(f"  convex stage ({c['objective_weights']}): {c['status']}; linearise "
              f"{c['linearise_s']:.2f} s, QP {c['qp_s']:.1f} s, fit {c['fit_s']:.1f} s "
              f"(RMS {c['fit_rms_m_s']:.2f} m/s); QP peak {c['qp_peak_N'] / 1e3:.1f} kN, "
              f"warm start forward peak {c['forward_peak_N'] / 1e3:.1f} kN, objective "
              f"{c['objective_of_warm_start']:.4f} (concurrent {c['objective_of_concurrent']:.4f})")
    for r in out.get("fatrop", []):
        desc = (f"{r.get('iterations', 0)} iterations in {r['wall_s']:.1f} s "
                f"({r['s_per_iteration']:.2f} s/it)" if r.get("s_per_iteration") else "")
        err = f" error: {r['error']}" if r.get("error") else ""
        print(f"  {r['setup']:>6}: {desc}{err} [process {r['process_s']:.0f} s]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
