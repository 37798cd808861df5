"""The limits of a problem, checked on a simulated run.

Used by ``seqopt compare`` (which limits each strategy breaks) and by the optimiser's
verification (an optimum passes only if the forward simulation keeps every limit).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from seqopt.physics.belt import sag_limited_tension_N
from seqopt.schema.problem import LoadedProblem
from seqopt.simulate import SimulationResult


@dataclass(frozen=True)
class Violation:
    """One broken limit: what, where, the worst value and the limit, and when."""

    limit: str
    where: str
    value: float
    bound: float
    time_s: float
    unit: str

    def as_dict(self) -> dict:
        return asdict(self)

    def __str__(self) -> str:
        return (f"{self.limit} at {self.where}: {self.value:.4g} {self.unit} against "
                f"{self.bound:.4g} {self.unit} (t = {self.time_s:.2f} s)")


def min_tension_limit_N(problem: LoadedProblem, result: SimulationResult) -> np.ndarray:
    """Least allowed tension per element of a run's mesh, N."""
    return min_tension_on_mesh_N(problem, result.mesh)


def min_tension_on_mesh_N(problem: LoadedProblem, mesh) -> np.ndarray:
    """Least allowed tension per element: the problem's, or the model's sag limit (the
    tension that keeps the sag between idlers within its fraction, section 2.7), N."""
    if problem.problem.limits.min_tension_N is not None:
        return np.full(mesh.n_elements, problem.problem.limits.min_tension_N)
    return sag_limited_tension_N(mesh.weight_N_per_m, mesh.idler_spacing_m,
                                 mesh.model.sag_limit_fraction)


def check_limits(problem: LoadedProblem, result: SimulationResult,
                 tolerance: float = 0.0) -> list[Violation]:
    """Every limit of ``problem`` that ``result`` breaks by more than ``tolerance`` (a
    fraction of the limit; 0.01 forgives 1 %)."""
    lim = problem.problem.limits
    out: list[Violation] = []
    t = result.t_s
    T = result.element_tension_N
    tol = 1.0 + tolerance

    # belt tension between its minimum and its rating
    tmax = problem.max_tension_N
    j = np.unravel_index(np.argmax(T), T.shape)
    if T[j] > tmax * tol:
        out.append(Violation("max_tension", f"element {j[1]} ({result.mesh.position_m[j[1]]:.0f} m)",
                             float(T[j]), tmax, float(t[j[0]]), "N"))
    tmin = min_tension_limit_N(problem, result)
    slack = T - tmin[None, :]
    j = np.unravel_index(np.argmin(slack), T.shape)
    if slack[j] < -abs(tmin[j[1]]) * tolerance:
        out.append(Violation("min_tension", f"element {j[1]} ({result.mesh.position_m[j[1]]:.0f} m)",
                             float(T[j]), float(tmin[j[1]]), float(t[j[0]]), "N"))

    # take-up inside its stops less the margin
    lo, hi = problem.travel_bounds_m
    x = result.takeup_travel_m
    span = hi - lo
    if x.max() > hi + span * tolerance:
        i = int(np.argmax(x))
        out.append(Violation("takeup_travel", "take-up (down)", float(x[i]), hi, float(t[i]), "m"))
    if x.min() < lo - span * tolerance:
        i = int(np.argmin(x))
        out.append(Violation("takeup_travel", "take-up (up)", float(x[i]), lo, float(t[i]), "m"))

    # traction within the contact's limit, slip fraction within its bound, no reversal
    Q = result.drive_traction_N
    last = t >= t[-1] - 1.0
    for k, name in enumerate(result.drive_names):
        cap = lim.traction_utilisation * result.drive_limit_N[:, k]
        excess = np.abs(Q[:, k]) - cap
        i = int(np.argmax(excess))
        if excess[i] > abs(cap[i]) * tolerance:
            out.append(Violation("traction", name, float(Q[i, k]), float(cap[i]), float(t[i]),
                                 "N"))
        slip = result.drive_slip_fraction[:, k]
        if not np.all(np.isnan(slip)):
            i = int(np.nanargmax(slip))
            if slip[i] > lim.max_slip_fraction * tol:
                out.append(Violation("slip_fraction", name, float(slip[i]), lim.max_slip_fraction,
                                     float(t[i]), "-"))
        if lim.min_traction_fraction is not None:
            running = float(Q[last, k].mean())
            floor = lim.min_traction_fraction * abs(running)
            i = int(np.argmin(Q[:, k]))
            if Q[i, k] < floor - abs(running) * tolerance:
                out.append(Violation("traction_reversal", name, float(Q[i, k]), floor,
                                     float(t[i]), "N"))
    return out


def drive_distance_spread(result: SimulationResult) -> float:
    """Largest relative difference between drives' distances at the end of the start."""
    i = min(int(np.searchsorted(result.t_s, result.start_end_s - 1e-9)), len(result.t_s) - 1)
    d = result.drive_distance_m[i]
    return float((d.max() - d.min()) / max(abs(d).max(), 1e-12))
