"""What a Dask worker runs: one point of a sweep, or the schedule a robustness sweep
evaluates everywhere.

Each function takes the sweep's :class:`WorkSpec` (plain documents and schemas, no
files: a worker need not see the client's file system) and returns a record (a plain
dict of numbers and text) that the client persists. Any error of a point becomes its
record's ``status`` and ``error``; it never reaches the scheduler.

Compiled models are cached per worker process (:func:`compiled_model`), keyed by the
model's content, loading case, mesh and S-curve shapes, so that the points that share a
model compile it once per worker, not once per point.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from seqopt.errors import InputError, SeqoptError
from seqopt.schema.sweep import LIMIT_NAMES, Sweep

# compiled models of this worker process, least recently used first (process state)
_COMPILED: OrderedDict = OrderedDict()


@dataclass(frozen=True)
class WorkSpec:
    """What every task of a sweep needs: the validated sweep and the base documents (the
    model's and the problem's as read from their files, the schedule file's when there
    is one), and the sweep's digest."""

    sweep: Sweep
    model_doc: dict
    problem_doc: dict
    schedule_doc: dict | None
    digest: str


def model_key(model) -> str:
    """A digest of a validated model's content (the cache's key)."""
    return hashlib.sha256(model.model_dump_json().encode("utf-8")).hexdigest()


def compiled_model(model, loading: str, elements: int | None, shapes: tuple[str, ...],
                   cache_size: int, key: str | None = None):
    """(the compiled model, seconds spent compiling it here: 0 when it was cached).

    ``key``: the model's :func:`model_key` where the caller has it (a point asks once
    for each loading case of one model). The worker keeps ``cache_size`` compiled models,
    dropping the least recently used."""
    from seqopt.simulate import compile_model

    key = (key or model_key(model), loading, elements, shapes)
    if key in _COMPILED:
        _COMPILED.move_to_end(key)
        return _COMPILED[key], 0.0
    t0 = time.perf_counter()
    compiled = compile_model(model, loading, elements, shapes)
    _COMPILED[key] = compiled
    while len(_COMPILED) > cache_size:
        _COMPILED.popitem(last=False)
    return compiled, time.perf_counter() - t0


def clear_compiled() -> None:
    """Forget this process's compiled models."""
    _COMPILED.clear()


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return "local"


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def limit_margins(limits, signals, t_s=None, end_s: float | None = None) -> dict[str, float]:
    """The smallest margin of each of ``limits`` (:func:`seqopt.limits.path_limits`) over
    the rows and instants of a run's ``signals`` (:func:`seqopt.limits.signals_of_run`),
    in units of each row's size (>= 0: it holds; -0.05: broken by 5 % of its size).

    With the run's instants ``t_s`` and the end of its motion ``end_s``, a limit that
    holds in a window only (a brake's holding force, at standstill) is measured there
    (:func:`seqopt.limits.scaled_margin`, as :func:`seqopt.limits.check_limits` measures
    it); a limit with no instant in its window has no margin."""
    from seqopt.limits import scaled_margin

    out: dict[str, float] = {}
    for pl in limits:
        if t_s is None:
            margin = np.asarray(pl.margin(signals), float) / pl.size[:, None]
        else:
            margin = scaled_margin(pl, signals, t_s, end_s)
        m = float(np.min(margin, initial=math.inf))
        if math.isfinite(m):
            out[pl.name] = min(out.get(pl.name, math.inf), m)
    return out


def run_metrics(lp, results, tolerance: float) -> dict:
    """A point's metrics over its runs (one per loading case): extremes of tension,
    take-up travel (and its largest either way), traction and slip; each limit's least
    margin (``<limit>_margin_fraction``) and the worst of them; the number of limits
    broken by more than ``tolerance`` (:func:`seqopt.limits.check_limits`); whether the
    belt went slack. The limits and signals of each run are built once, for its margins
    and its check alike."""
    from seqopt.limits import check_limits, path_limits, signals_of_run

    margins: dict[str, float] = {}
    broken = 0
    for r in results:
        limits, sig = path_limits(lp, r.mesh), signals_of_run(r)
        run = limit_margins(limits, sig, r.t_s, r.start_end_s)
        for name, m in run.items():
            margins[name] = min(margins.get(name, math.inf), m)
        # check_limits breaks a limit where its least margin is below -tolerance, the
        # same margins: a run whose margins all pass has none to count
        if run and min(run.values()) < -tolerance:
            broken += len(check_limits(lp, r, tolerance, limits=limits, signals=sig))
    slips = [np.nanmax(r.drive_slip_fraction) for r in results
             if not np.all(np.isnan(r.drive_slip_fraction))]
    out = {
        "peak_tension_N": max(float(r.element_tension_N.max()) for r in results),
        "min_tension_N": min(float(r.element_tension_N.min()) for r in results),
        "max_takeup_travel_m": max(float(r.takeup_travel_m.max()) for r in results),
        "min_takeup_travel_m": min(float(r.takeup_travel_m.min()) for r in results),
        "takeup_excursion_m": max(float(np.abs(r.takeup_travel_m).max()) for r in results),
        "max_traction_N": max(float(np.abs(r.drive_traction_N).max()) for r in results),
        "max_slip_fraction": max(slips) if slips else None,
        "worst_margin_fraction": min(margins.values()) if margins else None,
    }
    for name in LIMIT_NAMES:
        out[f"{name}_margin_fraction"] = margins.get(name)
    out = {k: (None if v is None else _finite(v)) for k, v in out.items()}
    out["broken_limits"] = broken
    out["limits_ok"] = broken == 0
    out["slack"] = any(r.slack["occurred"] for r in results)
    return out


def _settle_s(spec: WorkSpec, lp) -> float:
    task = spec.sweep.task
    return task.settle_s if task.settle_s is not None else lp.problem.decision.settle_s


def _elements(spec: WorkSpec, lp) -> int | None:
    return spec.sweep.elements if spec.sweep.elements is not None else lp.problem.elements


def simulate_cases(spec: WorkSpec, lp, schedule) -> tuple[list, float, int]:
    """``schedule`` simulated on each loading case of ``lp`` (compiled models from the
    worker's cache); returns (runs, seconds compiling, models compiled)."""
    from seqopt.simulate import simulate

    task = spec.sweep.task
    schedule = schedule.for_model(lp.model)
    shapes = tuple(d.shape for d in schedule.drives)
    n_el = _elements(spec, lp)
    key = model_key(lp.model)
    runs, compile_s, compiled_n = [], 0.0, 0
    for case in lp.problem.loading:
        compiled, dt = compiled_model(lp.model, case, n_el, shapes, task.compiled_cache, key)
        compile_s += dt
        compiled_n += dt > 0
        runs.append(simulate(lp.model, schedule, case, task.event or schedule.kind, None, n_el,
                             _settle_s(spec, lp), compiled=compiled))
    return runs, compile_s, compiled_n


def strategy_schedule(spec: WorkSpec, lp):
    """The task's strategy on the point's (or the base) problem: ``concurrent`` is the
    problem's reference start and ``concurrent-stop`` its reference stop; a sequenced one
    is timed by ``delays_s`` or by the wave delays of the problem's model on its first
    loading case."""
    from seqopt.strategies import make_schedule, sequenced_stop_schedule, wave_delays

    task = spec.sweep.task
    if task.strategy == "concurrent":
        return lp.reference_schedule()
    if task.strategy == "concurrent-stop":
        return for_motion(lp, "stop").reference_schedule()
    if task.strategy == "sequenced-stop":
        delays = task.delays_s or [d.travel_time_s for d in wave_delays(
            lp.model, lp.problem.loading[0], _elements(spec, lp))]
        return sequenced_stop_schedule(for_motion(lp, "stop").reference_schedule(), delays)
    return make_schedule(lp.model, task.strategy, task.delays_s, lp.problem.start.duration_s,
                         _elements(spec, lp), loading=lp.problem.loading[0])


def for_motion(lp, kind: str):
    """The point's problem making ``kind`` (a problem with a ``[start]`` and a ``[stop]``
    is a start problem until a stop schedule runs on it: its stop's limits then apply)."""
    if kind == "stop" and lp.kind != "stop":
        return lp.for_stop()
    return lp


def _schedule_doc(schedule) -> dict:
    return json.loads(schedule.model_dump_json(exclude_none=True))


def base_problem(spec: WorkSpec):
    from seqopt.sweep.params import build_point

    return build_point(spec.model_doc, spec.problem_doc, spec.sweep.parameters, {})


def scenario_problems(spec: WorkSpec) -> dict:
    """The robust optimum's scenarios: name -> (model, loading cases) of each."""
    from seqopt.sweep.params import build_point

    out = {}
    for s in spec.sweep.task.scenarios:
        lp = build_point(spec.model_doc, spec.problem_doc, spec.sweep.parameters, s.values)
        out[s.name] = (lp.model, list(lp.problem.loading))
    return out


def reference_schedule(spec: WorkSpec) -> dict:
    """The one schedule of a robustness sweep: the schedule file, the strategy on the
    base model, or the base problem's optimum (robust against the task's scenarios when
    there are some). A record with the schedule (``schedule``) and, for an optimum, its
    objective and verification."""
    from seqopt.schema.load import validate
    from seqopt.schema.schedule import Schedule

    t0 = time.perf_counter()
    task = spec.sweep.task
    rec = {"digest": spec.digest, "worker": _worker_name()}
    lp = base_problem(spec)
    if spec.schedule_doc is not None:
        sched = validate(Schedule, spec.schedule_doc, task.schedule)
        rec["source"] = f"schedule file {task.schedule}"
    elif task.strategy is not None:
        sched = strategy_schedule(spec, lp)
        rec["source"] = f"strategy {task.strategy} on the base model"
    else:
        from seqopt.api import limit_blas_threads
        from seqopt.optimise.solve import optimise

        scenarios = scenario_problems(spec) or None
        with limit_blas_threads(1):  # reproducible iterates on any worker, as the command has
            res = optimise(lp, spec.sweep.elements, scenarios=scenarios)
        sched = res.schedule
        v = res.verification
        rec.update(objective=_finite(res.objective_value), verified=bool(v["passed"]),
                   iterations=int(res.solver["iterations"]),
                   mismatches=[{k: m[k] for k in ("case", "limit", "where")}
                               for m in v["mismatches"]],
                   scenarios=list(scenarios or {}),
                   source="robust optimum of the base problem over "
                          f"{len(scenarios)} scenario(s)" if scenarios
                          else "optimum of the base problem")
    rec["schedule"] = _schedule_doc(sched)
    rec["wall_time_s"] = time.perf_counter() - t0
    return rec


def evaluate_point(spec: WorkSpec, index: int, values: dict, schedule_doc: dict | None = None
                   ) -> dict:
    """One point: its problem built from the base documents and ``values``, its task run.

    ``schedule_doc``: the schedule of a robustness sweep (every point runs it). The record
    has the point's index and values, ``status`` (``ok``; ``invalid``: the values make no
    valid model or problem; ``failed``: the computation raised), ``error`` (one line),
    its metrics, and ``wall_time_s``, ``compile_time_s``, ``compiled`` (models compiled
    for it) and ``worker``."""
    from seqopt.schema.load import validate
    from seqopt.schema.schedule import Schedule
    from seqopt.sweep.params import build_point

    t0 = time.perf_counter()
    task = spec.sweep.task
    rec = {"point": index, "digest": spec.digest, "values": values, "worker": _worker_name(),
           "status": "ok", "error": None, "metrics": {}, "compile_time_s": 0.0, "compiled": 0}
    try:
        lp = build_point(spec.model_doc, spec.problem_doc, spec.sweep.parameters, values)
    except InputError as exc:
        rec.update(status="invalid", error=str(exc))
        rec["wall_time_s"] = time.perf_counter() - t0
        return rec
    try:
        if task.kind == "optimise":
            rec.update(_optimise_point(spec, lp))
        else:
            if task.kind == "robustness":
                sched = validate(Schedule, schedule_doc, "schedule")
            elif spec.schedule_doc is not None:
                sched = validate(Schedule, spec.schedule_doc, task.schedule)
            else:
                sched = strategy_schedule(spec, lp)
            lp = for_motion(lp, sched.kind)
            runs, compile_s, n = simulate_cases(spec, lp, sched)
            rec.update(metrics=run_metrics(lp, runs, task.limit_tolerance),
                       compile_time_s=compile_s, compiled=n)
    except SeqoptError as exc:
        rec.update(status="failed", error=" ".join(str(exc).split()))
    except Exception as exc:  # noqa: BLE001 - a point's failure is recorded, never raised
        text = " ".join(str(exc).split())
        rec.update(status="failed", error=f"{type(exc).__name__}: {text}"[:2000])
    rec["wall_time_s"] = time.perf_counter() - t0
    return rec


def _optimise_point(spec: WorkSpec, lp) -> dict:
    from seqopt.api import limit_blas_threads
    from seqopt.optimise.solve import optimise

    t0 = time.perf_counter()
    with limit_blas_threads(1):  # reproducible iterates on any worker, as the command has
        res = optimise(lp, spec.sweep.elements)
    metrics = run_metrics(lp, res.results, spec.sweep.task.limit_tolerance)
    metrics.update(objective=_finite(res.objective_value),
                   iterations=int(res.solver["iterations"]),
                   optimise_wall_time_s=time.perf_counter() - t0,
                   verified=bool(res.verification["passed"]))
    return {"metrics": metrics, "schedule": _schedule_doc(res.schedule)}
