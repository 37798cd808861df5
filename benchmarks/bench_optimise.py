"""Speed of the optimiser against the forward simulation of the same model.

For each mesh size, runs ``seqopt.optimise.solve.optimise`` on a problem and times, in
the same run, one forward simulation of the problem's concurrent start on the same mesh;
prints the optimiser's wall time, its IPOPT iterations per stage, and the ratio of the
two (the goal: at most 100 forward simulations). ``--solver-study`` also measures the
choices the optimiser makes on one NLP (SX-expanded against MX function evaluation,
MUMPS against SPRAL) for a fixed number of iterations.

    python benchmarks/bench_optimise.py                       # 1 km problem, 100 and 200 elements
    python benchmarks/bench_optimise.py --elements 400        # the slow one
    python benchmarks/bench_optimise.py --direct --elements 100,200  # NLP on each mesh
    python benchmarks/bench_optimise.py --problem tests/data/smoke_problem.toml --elements 16
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time


def forward_time_s(lp, elements) -> tuple[float, float]:
    """One forward run of the concurrent start per loading case: with building the model,
    and again on the built model (best of three)."""
    from seqopt.simulate import compile_model, simulate

    t0 = time.perf_counter()
    built = {}
    for case in lp.problem.loading:
        built[case] = compile_model(lp.model, case, elements)
        simulate(lp.model, lp.reference_schedule(), case, compiled=built[case],
                 settle_s=lp.problem.decision.settle_s)
    with_build = time.perf_counter() - t0
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        for case, c in built.items():
            simulate(lp.model, lp.reference_schedule(), case, compiled=c,
                     settle_s=lp.problem.decision.settle_s)
        runs.append(time.perf_counter() - t0)
    return with_build, min(runs)


def solver_study(lp, elements: int, iterations: int) -> list[dict]:
    """Wall time of ``iterations`` IPOPT iterations of one NLP under each set-up."""
    from seqopt.optimise.collocation import StartNLP
    from seqopt.optimise.solve import ipopt_options
    from seqopt.simulate import compile_model, simulate

    cases = [compile_model(lp.model, c, elements) for c in lp.problem.loading]
    sched = lp.reference_schedule()
    runs = [simulate(lp.model, sched, c.mesh.loading, compiled=c,
                     settle_s=lp.problem.decision.settle_s) for c in cases]
    rows = []
    for label, expand, solver, threads in (("SX (expand) + MUMPS", True, "mumps", 1),
                                           ("MX + MUMPS", False, "mumps", 1),
                                           ("MX, map over 2 threads + MUMPS", False, "mumps", 2),
                                           ("SX (expand) + SPRAL", True, "spral", 1)):
        nlp = StartNLP(lp, cases, interval_s=0.5, map_threads=threads)
        nlp.warm_start(sched, runs)
        opts = ipopt_options(solver, quiet=True, max_iter=iterations)
        nlp.opti.solver("ipopt", {"expand": expand, "print_time": False}, opts)
        t0 = time.perf_counter()
        try:
            nlp.opti.solve()
        except RuntimeError:
            pass  # max_iter reached: the point is the time per iteration
        wall = time.perf_counter() - t0
        st = nlp.opti.stats()
        rows.append({"setup": label, "iterations": int(st.get("iter_count", 0)),
                     "wall_s": wall, "variables": nlp.size()["variables"]})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="robinson2016_pouch_1km")
    ap.add_argument("--elements", default="100,200")
    ap.add_argument("--direct", action="store_true",
                    help="solve the NLP on each mesh itself (default: the optimiser's "
                         "40-element stage, verified on the mesh)")
    ap.add_argument("--solver-study", action="store_true")
    ap.add_argument("--study-iterations", type=int, default=10)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    # SPRAL reads these at start-up; harmless for the others
    os.environ.setdefault("OMP_CANCELLATION", "TRUE")
    os.environ.setdefault("OMP_PROC_BIND", "TRUE")
    from seqopt.optimise.solve import optimise
    from seqopt.schema.problem import load_problem

    lp = load_problem(args.problem)
    rows = []
    for n in [int(x) for x in args.elements.split(",")]:
        fwd, fwd_built = forward_time_s(lp, n)
        res = optimise(lp, n, coarse_elements=n if args.direct else 40)
        rows.append({"elements": n, "optimise_s": res.wall_time_s, "forward_s": fwd,
                     "forward_built_s": fwd_built,
                     "ratio_to_forward": res.wall_time_s / fwd,
                     "ratio_to_built_forward": res.wall_time_s / fwd_built,
                     "stages": [{"stage": s.stage, "elements": s.elements,
                                 "iterations": s.iterations, "wall_s": s.wall_time_s,
                                 "backoff_rounds": s.backoff_rounds,
                                 "formulation": s.formulation,
                                 "variables": s.size.get("variables")} for s in res.stages],
                     "peak_tension_kN": res.collocation_peak_N / 1e3,
                     "verified": res.verification["passed"]})
    out = {"problem": args.problem, "direct": args.direct, "runs": rows}
    if args.solver_study:
        out["solver_study"] = solver_study(lp, int(args.elements.split(",")[0]),
                                           args.study_iterations)
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{args.problem}: optimiser against one forward simulation (same mesh, same run)")
    for r in rows:
        stages = "; ".join(f"{s['stage']} {s['elements']} el: {s['iterations']} it, "
                           f"{s['wall_s']:.1f} s" for s in r["stages"])
        print(f"  {r['elements']:>4} elements: optimise {r['optimise_s']:.1f} s = "
              f"{r['ratio_to_forward']:.0f} forward runs ({r['forward_s']:.2f} s each with "
              f"the model's build), {r['ratio_to_built_forward']:.0f} on a built model "
              f"({r['forward_built_s']:.3f} s); {stages}; verified {r['verified']}")
    for r in out.get("solver_study", []):
        print(f"  {r['setup']:>22}: {r['iterations']} iterations in {r['wall_s']:.1f} s "
              f"({r['variables']} variables)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
