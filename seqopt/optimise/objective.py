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
  (``decision.min_duration_s``), else the latest T0 over Ts;
* ``stop_time`` (a stop): the latest standstill after the stop command over the stop's Ts.

A stop's terms are the same on its own run from the stop command: its peaks include the
running state it begins in, and its settle window after Ts measures the tensions'
deviation from those at rest, where a stopped belt settles (:func:`settle_tension_N`).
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


def settle_tension_N(problem, mesh) -> np.ndarray:
    """The element tensions the ``oscillation`` term measures deviations from after Ts, N:
    in steady running after a start (the statics); at rest after a stop (equal
    displacement leaves every section its length at rest, and at standstill the drag is
    gone, so the belt settles to its state at rest, :func:`seqopt.model.rest.rest_tensions_N`)."""
    if problem.kind == "stop":
        from seqopt.model.rest import rest_tensions_N

        return rest_tensions_N(mesh)
    from seqopt.statics import steady_state

    return steady_state(mesh).element_tension_N


def objective_terms(problem, running_tension_N: dict[str, np.ndarray] | None = None
                    ) -> list[ObjectiveTerm]:
    """The problem's weighted terms (only those with a positive weight).

    ``running_tension_N``: per loading case, the element tensions at running speed (the
    statics), which ``oscillation`` measures deviations from; the signal of that term then
    takes the loading case as a second argument."""
    w = problem.problem.objective
    Tr = reference_tension_N(problem)
    Ts = problem.motion.duration_s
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
    if w.start_time > 0 and problem.kind == "start":
        column = 3 if duration_free else 0
        terms.append(ObjectiveTerm("start_time", w.start_time, "breakpoints", "all",
                                   lambda T, case=None: T[column] / Ts))
    if w.stop_time > 0 and problem.kind == "stop":
        # a stop's breakpoint rows are its instants from the stop command: S3 is standstill
        terms.append(ObjectiveTerm("stop_time", w.stop_time, "breakpoints", "all",
                                   lambda T, case=None: T[3] / Ts))
    return terms


def objective_of_runs(problem, runs, breakpoints_s) -> float:
    """The objective evaluated on forward runs (one per loading case) of a schedule whose
    breakpoint rows are ``breakpoints_s`` (drives x [T0, T1, T2, Tf])."""
    running = {r.mesh.loading: settle_tension_N(problem, r.mesh) for r in runs}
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
                              sig.takeup_travel_m[:, keep], sig.speed_m_s[:, keep])
            values.append(np.asarray(term.signal(sig, r.mesh.loading), float))
        if term.kind == "peak":
            total += term.weight * max(float(v.max(initial=-np.inf)) for v in values)
        else:
            total += term.weight * float(np.mean([np.mean(v**2) if v.size else 0.0
                                                  for v in values]))
    return total
