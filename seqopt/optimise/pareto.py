"""The trade-off when the targets cannot all hold: peak tension against traction reversal
and take-up travel, swept by the weight of the reversal term, with the strategies beside.

Every point is a verified optimum (``optimise``) or a strategy's forward run, measured on
the same mesh: peak belt tension, the worst traction reversal as a fraction of the drive's
running traction, and the largest take-up excursion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from seqopt.errors import ComputationError
from seqopt.schema.problem import LoadedProblem
from seqopt.simulate import SimulationResult


@dataclass(frozen=True)
class TradeOffPoint:
    label: str
    peak_tension_N: float
    worst_reversal_fraction: float   # min over drives of min traction / running traction
    takeup_excursion_m: float
    verified: bool | None            # None for strategies (no optimum to verify)


def measure(label: str, runs: list[SimulationResult], verified) -> TradeOffPoint:
    peak = max(float(r.element_tension_N.max()) for r in runs)
    worst = 0.0
    for r in runs:
        last = r.t_s >= r.t_s[-1] - 1.0
        running = np.abs(r.drive_traction_N[last].mean(axis=0))
        worst = min(worst, float(np.min(r.drive_traction_N.min(axis=0) / np.maximum(running, 1.0))))
    travel = max(float(np.abs(r.takeup_travel_m).max()) for r in runs)
    return TradeOffPoint(label, peak, worst, travel, verified)


def pareto_front(lp: LoadedProblem, reversal_weights=(0.0, 10.0, 100.0), elements=None,
                 log=None) -> list[TradeOffPoint]:
    """Optimise for each reversal weight (peak tension weight 1, no reversal limit) and
    measure each optimum and the three strategies on the same mesh."""
    from seqopt.optimise.solve import optimise
    from seqopt.report import strategy_schedules
    from seqopt.schema.problem import Objective
    from seqopt.simulate import simulate

    log = log or (lambda msg: None)
    settle = lp.problem.decision.settle_s
    points = []
    schedules, _delays, _src, _notes = strategy_schedules(lp, elements=elements)
    for name, sched in schedules.items():
        runs = [simulate(lp.model, sched, case, elements=elements, settle_s=settle)
                for case in lp.problem.loading]
        points.append(measure(name, runs, None))
        log(f"{name}: {points[-1]}")
    base = lp.problem
    for w in reversal_weights:
        # the weight trades reversal against peak tension, so the reversal limit is off
        lp.problem = base.model_copy(update={
            "objective": Objective(peak_tension=1.0, reversal=w),
            "limits": base.limits.model_copy(update={"min_traction_fraction": None})})
        try:
            res = optimise(lp, elements)
        except ComputationError as exc:
            log(f"reversal weight {w}: no optimum ({exc})")
            continue
        finally:
            lp.problem = base
        points.append(measure(f"optimised, reversal weight {w:g}", res.results,
                              res.verification["passed"]))
        log(f"weight {w:g}: {points[-1]}")
    return points


def front_figure(points: list[TradeOffPoint], title: str):
    """Peak tension against worst reversal and against take-up excursion."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for p in points:
        style = "o" if p.verified is None else ("s" if p.verified else "x")
        for ax, x in zip(axes, (100 * p.worst_reversal_fraction, p.takeup_excursion_m)):
            ax.plot(x, p.peak_tension_N / 1e3, style, ms=8, label=p.label)
    axes[0].set(xlabel="worst traction reversal (% of running traction)",
                ylabel="peak belt tension (kN)", title="Tension against traction reversal")
    axes[1].set(xlabel="largest take-up excursion (m)", ylabel="peak belt tension (kN)",
                title="Tension against take-up travel")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8, loc="best")
    fig.suptitle(title + "  (o strategy, s verified optimum, x not verified)")
    fig.tight_layout()
    return fig
