"""The optimiser's objective, declared once: each term as a named expression on the
signals of a run (:class:`seqopt.limits.Signals`) or on the breakpoints.

The NLP (:mod:`seqopt.optimise.transcription`) transcribes the terms on its collocation
mesh (a ``peak`` term as an epigraph variable above every point); the warm-start ranking
and the report evaluate the same terms on forward runs (:func:`objective_of_runs`).

Terms (problem file, ``[objective]``; weights combine):

* ``peak_tension``: the highest belt tension over the start and its settle window, over
  the reference tension (:func:`reference_tension_N`);
* ``peak_traction``: the highest drive traction, over the reference tension;
* ``oscillation``: mean squared deviation of the element tensions from their running
  values in the settle window after Ts, over the reference tension squared;
* ``reversal``: mean squared traction below zero, over the reference tension squared;
* ``start_time``: the latest Tf over Ts when the duration is free
  (``decision.min_duration_s``), else the latest T0 over Ts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from seqopt.limits import Signals, signals_of_run
from seqopt.physics import _math as m


def reference_tension_N(problem) -> float:
    """The tension the objective and the NLP's force rows are normalised by: the take-up's
    span tension at rest, N."""
    return float(problem.model.takeup.span_tension_at_rest_N)


@dataclass(frozen=True)
class ObjectiveTerm:
    """One weighted term. ``kind``: ``peak`` (the maximum of ``signal`` over its rows and
    instants), ``mean_square`` (the mean of its square), or ``breakpoints`` (``signal``
    maps the drives' breakpoint rows [T0, T1, T2, Tf] to the values whose maximum is the
    term). ``window``: ``all`` instants or only those after Ts (``settle``)."""

    name: str
    weight: float
    kind: str
    window: str
    signal: Callable


def objective_terms(problem, running_tension_N: dict[str, np.ndarray] | None = None
                    ) -> list[ObjectiveTerm]:
    """The problem's weighted terms (only those with a positive weight).

    ``running_tension_N``: per loading case, the element tensions at running speed (the
    statics), which ``oscillation`` measures deviations from; the signal of that term then
    takes the loading case as a second argument."""
    w = problem.problem.objective
    Tr = reference_tension_N(problem)
    Ts = problem.problem.start.duration_s
    duration_free = problem.problem.decision.min_duration_s is not None
    terms = []
    if w.peak_tension > 0:
        terms.append(ObjectiveTerm("peak_tension", w.peak_tension, "peak", "all",
                                   lambda s, case=None: s.tension_N / Tr))
    if w.peak_traction > 0:
        terms.append(ObjectiveTerm("peak_traction", w.peak_traction, "peak", "all",
                                   lambda s, case=None: s.traction_N / Tr))
    if w.oscillation > 0:
        running = running_tension_N or {}

        def deviation(s, case=None):
            ref = np.asarray(running[case], float).reshape(-1, 1)
            return (s.tension_N - ref) / Tr
        terms.append(ObjectiveTerm("oscillation", w.oscillation, "mean_square", "settle",
                                   deviation))
    if w.reversal > 0:
        terms.append(ObjectiveTerm("reversal", w.reversal, "mean_square", "all",
                                   lambda s, case=None: m.fmin(s.traction_N, 0.0) / Tr))
    if w.start_time > 0:
        column = 3 if duration_free else 0
        terms.append(ObjectiveTerm("start_time", w.start_time, "breakpoints", "all",
                                   lambda T, case=None: T[column] / Ts))
    return terms


def objective_of_runs(problem, runs, breakpoints_s) -> float:
    """The objective evaluated on forward runs (one per loading case) of a schedule whose
    breakpoint rows are ``breakpoints_s`` (drives x [T0, T1, T2, Tf])."""
    from seqopt.statics import steady_tensions

    running = {r.mesh.loading: steady_tensions(r.mesh).element_tension_N for r in runs}
    total = 0.0
    for term in objective_terms(problem, running):
        if term.kind == "breakpoints":
            total += term.weight * max(float(term.signal(np.asarray(T, float)))
                                       for T in breakpoints_s)
            continue
        values = []
        for r in runs:
            sig = signals_of_run(r)
            if term.window == "settle":
                keep = r.t_s > r.schedule.duration_s
                sig = Signals(sig.tension_N[:, keep], sig.traction_N[:, keep],
                              sig.takeup_travel_m[:, keep])
            values.append(np.asarray(term.signal(sig, r.mesh.loading), float))
        if term.kind == "peak":
            total += term.weight * max(float(v.max(initial=-np.inf)) for v in values)
        else:
            total += term.weight * float(np.mean([np.mean(v**2) if v.size else 0.0
                                                  for v in values]))
    return total
