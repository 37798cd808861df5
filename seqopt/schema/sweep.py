"""The sweep file (TOML): a design study or an uncertainty set over a base problem.

A sweep names a base problem (or a model alone), the parameters to vary by their path in
the model or problem file, how to sample them, and the task each point runs::

    problem = "robinson2016_pouch_1km"
    elements = 40

    [sampling]
    method = "grid"                      # grid, one_at_a_time, latin_hypercube, sobol

    [[parameters]]
    path = "takeup.counterweight_mass_kg"
    low = 15000.0
    high = 25000.0
    points = 5

    [[parameters]]
    name = "D5_position"
    path = "drives[D5].distance_from_head_m"
    values = [0.0, 50.0, 100.0]

    [task]
    kind = "simulate"                    # simulate, optimise, robustness
    strategy = "concurrent"

Parameter paths (:mod:`seqopt.sweep.params` applies them):

* a path into the model file: ``belt.carcass_modulus_MPa``, ``takeup.counterweight_mass_kg``,
  ``drives[2].distance_from_head_m`` (index from 0), ``drives[D5].distance_from_head_m``
  (the entry whose ``name`` is D5), ``drives[*].point_contact.friction_coefficient``
  (every drive);
* ``problem.`` and a path into the problem file: ``problem.limits.max_tension_N``,
  ``problem.start.duration_s``; ``problem.loading`` takes loading-case names and runs each
  point on the one case named;
* ``load_fraction``: the point runs on one loading case with this fraction of the
  design load on the whole carry side (0 to 2; the model's ``extra_loading`` gains a case
  named :data:`SWEEP_LOADING`).

Values: ``values`` (numbers, or names for ``problem.loading``), or a range ``low`` ..
``high`` (``points`` of them on a grid); with ``relative = true`` the numbers are factors
of the base file's value (0.8 .. 1.2 is +-20 %).
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Literal

from pydantic import Field, model_validator

from seqopt.schema.model import MAX_ELEMENTS, Strict

SWEEP_LOADING = "sweep_load"
"""Name of the loading case a ``load_fraction`` parameter adds to each point's model."""

LOAD_FRACTION = "load_fraction"
"""The parameter path of the load on the carry side, a fraction of the design load."""

MAX_POINTS = 100000
"""Most points one sweep may have."""

LIMIT_NAMES = ("max_tension", "min_tension", "takeup_travel", "traction", "slip_fraction",
               "traction_reversal", "overrun", "brake_holding")
"""The limits of :func:`seqopt.limits.path_limits` (a stop's ``overrun`` and
``brake_holding`` too), each with a margin column."""

RUN_METRICS = ("peak_tension_N", "min_tension_N", "max_takeup_travel_m",
               "min_takeup_travel_m", "takeup_excursion_m", "max_traction_N",
               "max_slip_fraction", "worst_margin_fraction")
"""Metrics of every simulated point (over its loading cases)."""

OPTIMISE_METRICS = ("objective", "iterations", "optimise_wall_time_s")
"""Metrics the optimise task adds."""

_PATH = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[([0-9]+|\*|[A-Za-z0-9_.\-]+)\])?"
                   r"(\.[A-Za-z_][A-Za-z0-9_]*(\[([0-9]+|\*|[A-Za-z0-9_.\-]+)\])?)*$")
_NAME = r"^[A-Za-z][A-Za-z0-9_]*$"

Number = Annotated[float, Field(ge=-1e12, le=1e12)]


def metric_names(kind: str) -> tuple[str, ...]:
    """The numeric columns a task of ``kind`` writes per point (besides the parameters)."""
    margins = tuple(f"{n}_margin_fraction" for n in LIMIT_NAMES)
    extra = OPTIMISE_METRICS if kind == "optimise" else ()
    return RUN_METRICS + margins + extra


def default_name(path: str) -> str:
    """A column name for a parameter path: its last field, with the entry it selects
    (``drives[D5].distance_from_head_m`` -> ``D5_distance_from_head_m``)."""
    parts = path.split(".")
    last = parts[-1]
    for part in reversed(parts[:-1]):
        m = re.match(r"^\w+\[([^\]]+)\]$", part)
        if m:
            sel = m.group(1)
            return f"{'all' if sel == '*' else sel}_{last}".replace("-", "_").replace(".", "_")
    return last


class Parameter(Strict):
    """One parameter: its path, its column name, its values or range."""

    path: Annotated[str, Field(min_length=1, max_length=200, pattern=_PATH.pattern)]
    name: Annotated[str, Field(min_length=1, max_length=64, pattern=_NAME)] | None = None
    values: Annotated[list[Number] | list[Annotated[str, Field(min_length=1, max_length=64)]],
                      Field(min_length=1, max_length=10000)] | None = None
    low: Number | None = None
    high: Number | None = None
    points: Annotated[int, Field(ge=2, le=10000)] | None = None
    relative: bool = False

    @model_validator(mode="after")
    def _values_or_range(self):
        if self.values is not None:
            if self.low is not None or self.high is not None or self.points is not None:
                raise ValueError("give values, or low and high (and points), not both")
            if len(set(self.values)) != len(self.values):
                raise ValueError("values: a value is listed twice")
            if isinstance(self.values[0], str):
                if self.path != "problem.loading":
                    raise ValueError(f"names are values of problem.loading only; "
                                     f"'{self.path}' takes numbers")
                if self.relative:
                    raise ValueError("relative applies to numbers, not loading-case names")
        else:
            if self.low is None or self.high is None:
                raise ValueError("give values, or both low and high")
            if not self.low < self.high:
                raise ValueError(f"low ({self.low}) must be below high ({self.high})")
        if self.path == "problem.loading" and (self.values is None
                                              or not isinstance(self.values[0], str)):
            raise ValueError("problem.loading takes values: a list of loading-case names")
        if self.path == LOAD_FRACTION and self.relative:
            raise ValueError("load_fraction is already a fraction of the design load; "
                             "relative does not apply")
        return self

    @property
    def label(self) -> str:
        return self.name or default_name(self.path)

    @property
    def categorical(self) -> bool:
        return self.values is not None and isinstance(self.values[0], str)

    def grid(self) -> list:
        """The values of a grid: ``values``, or ``points`` (default 3) from low to high."""
        if self.values is not None:
            return list(self.values)
        n = self.points or 3
        return [self.low + (self.high - self.low) * i / (n - 1) for i in range(n)]

    def at_fraction(self, u: float):
        """The value at ``u`` in [0, 1) of a sample: along the range, or one of the
        listed values (each an equal share of [0, 1))."""
        if self.values is not None:
            return self.values[min(int(u * len(self.values)), len(self.values) - 1)]
        return self.low + (self.high - self.low) * u


class Sampling(Strict):
    """How the parameters' values combine into points.

    * ``grid``: every combination of every parameter's grid values;
    * ``one_at_a_time``: the base point, then each parameter's grid values with the
      others at their base values (the classic tornado study);
    * ``latin_hypercube``, ``sobol``: ``samples`` points of :mod:`scipy.stats.qmc`
      (scrambled, from ``seed``) over the parameters' ranges; ``sobol`` takes a power of
      two, which keeps the sequence's balance.
    """

    method: Literal["grid", "one_at_a_time", "latin_hypercube", "sobol"] = "grid"
    samples: Annotated[int, Field(ge=1, le=MAX_POINTS)] | None = None
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0

    @model_validator(mode="after")
    def _samples(self):
        if self.method in ("latin_hypercube", "sobol"):
            if self.samples is None:
                raise ValueError(f"method '{self.method}' needs samples")
            if self.method == "sobol" and self.samples & (self.samples - 1):
                raise ValueError(f"sobol takes a power of two samples (got {self.samples}); "
                                 f"e.g. {1 << (self.samples.bit_length() - 1)} or "
                                 f"{1 << self.samples.bit_length()}")
        elif self.samples is not None:
            raise ValueError(f"samples applies to latin_hypercube and sobol, not "
                             f"'{self.method}'")
        return self


class Scenario(Strict):
    """A parameter scenario a robust optimum must serve: values of some parameters (by
    their column name; the others at their base values)."""

    name: Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_\-]+$")]
    values: dict[Annotated[str, Field(pattern=_NAME)], Number | str]


class Task(Strict):
    """What each point runs.

    * ``simulate``: the schedule of ``strategy`` (made on each point's model, the
      sequenced strategies timed by ``delays_s`` or by the point's own wave delays) or
      the ``schedule`` file, on each of the point's loading cases;
    * ``optimise``: the point's problem optimised (its ``[solver]`` options) and its
      optimum's forward runs;
    * ``robustness``: one schedule for every point: a ``schedule`` file, a ``strategy``
      made on the base model, or with ``optimise = true`` the base problem's optimum;
      with ``scenarios`` as well, the optimum serves those scenarios at once (robust
      optimisation). The report gives the fraction of points where every limit holds,
      each limit's worst case and the parameters that drive the failures.

    A stop strategy (``concurrent-stop``, ``sequenced-stop``) or a stop schedule file runs
    the problem's ``[stop]`` from steady running, with the stop's limits; the others its
    ``[start]``. ``event``: what the run simulates (as ``seqopt simulate --event``),
    default the schedule's own motion (``start`` or ``stop``).

    ``loading``: the loading cases of each point (default the problem's); ``settle_s``:
    time simulated after the start (default the problem's ``decision.settle_s``);
    ``limit_tolerance``: how far a limit may be exceeded, a fraction of its size, before
    it counts as broken (default 0); ``compiled_cache``: compiled models each worker keeps
    (least recently used dropped), default 8.
    """

    kind: Literal["simulate", "optimise", "robustness"]
    strategy: Literal["concurrent", "sequenced-accel", "sequenced-breakaway",
                      "concurrent-stop", "sequenced-stop"] | None = None
    schedule: Annotated[str, Field(min_length=1, max_length=500)] | None = None
    optimise: bool = False
    delays_s: Annotated[list[Annotated[float, Field(ge=0, le=1e5)]],
                        Field(min_length=1, max_length=100)] | None = None
    scenarios: Annotated[list[Scenario], Field(max_length=50)] = []
    loading: Annotated[list[Annotated[str, Field(min_length=1, max_length=64)]],
                       Field(min_length=1, max_length=20)] | None = None
    event: Literal["start", "stop", "estop", "abort"] | None = None
    settle_s: Annotated[float, Field(ge=0, le=600)] | None = None
    limit_tolerance: Annotated[float, Field(ge=0, le=0.5)] = 0.0
    compiled_cache: Annotated[int, Field(ge=1, le=1000)] = 8

    @model_validator(mode="after")
    def _one_schedule(self):
        given = [n for n, v in (("strategy", self.strategy), ("schedule", self.schedule),
                                ("optimise", self.optimise or None)) if v is not None]
        if self.kind == "optimise":
            if given:
                raise ValueError(f"kind 'optimise' makes its own schedule; {given[0]} does not "
                                 f"apply")
        elif self.kind == "simulate":
            if self.optimise:
                raise ValueError("optimise = true is for kind 'robustness' (kind 'optimise' "
                                 "optimises every point)")
            if len(given) != 1:
                raise ValueError("kind 'simulate' needs exactly one of strategy, schedule")
        elif len(given) != 1:
            raise ValueError("kind 'robustness' needs exactly one of strategy, schedule, "
                             "optimise = true")
        if self.scenarios and not self.optimise:
            raise ValueError("scenarios are for a robust optimum: kind 'robustness' with "
                             "optimise = true")
        if self.delays_s is not None and (self.strategy or "concurrent") in (
                "concurrent", "concurrent-stop"):
            raise ValueError("delays_s times a sequenced strategy")
        names = [s.name for s in self.scenarios]
        if len(set(names)) != len(names):
            raise ValueError("scenarios: a name is used twice")
        if self.loading is not None and len(set(self.loading)) != len(self.loading):
            raise ValueError("loading: a case is listed twice")
        return self


class Report(Strict):
    """What ``summary.md`` and the figures show: ``metrics`` against each parameter and
    in the tornado chart (default the peak tension and the take-up's largest travel
    either way)."""

    metrics: Annotated[list[str], Field(min_length=1, max_length=20)] = [
        "peak_tension_N", "takeup_excursion_m"]


class Sweep(Strict):
    """A whole sweep file."""

    problem: Annotated[str, Field(min_length=1, max_length=500)] | None = None
    model: Annotated[str, Field(min_length=1, max_length=500)] | None = None
    elements: Annotated[int, Field(ge=4, le=MAX_ELEMENTS)] | None = None
    sampling: Sampling = Sampling()
    parameters: Annotated[list[Parameter], Field(min_length=1, max_length=50)]
    task: Task
    report: Report = Report()

    @model_validator(mode="after")
    def _consistent(self):
        if (self.problem is None) == (self.model is None):
            raise ValueError("give exactly one of problem, model")
        if self.model is not None and (self.task.kind == "optimise" or self.task.optimise):
            raise ValueError("an optimisation needs a problem (its limits, objective and "
                             "decision bounds): give problem instead of model")
        labels = [p.label for p in self.parameters]
        for i, label in enumerate(labels):
            if label in labels[:i]:
                raise ValueError(f"parameters[{i}]: the column name '{label}' is taken; give "
                                 f"the parameter a name")
        paths = [p.path for p in self.parameters]
        for i, path in enumerate(paths):
            if path in paths[:i]:
                raise ValueError(f"parameters[{i}]: path '{path}' is listed twice")
        load = [p.path for p in self.parameters if p.path in (LOAD_FRACTION, "problem.loading")]
        if len(load) > 1:
            raise ValueError("load_fraction and problem.loading both set the loading case: "
                             "give one")
        if self.sampling.method in ("latin_hypercube", "sobol"):
            for i, p in enumerate(self.parameters):
                if p.values is None and p.points is not None:
                    raise ValueError(f"parameters[{i}].points: a grid's count; "
                                     f"'{self.sampling.method}' samples the range")
        known = metric_names(self.task.kind)
        for i, m in enumerate(self.report.metrics):
            if m not in known:
                raise ValueError(f"report.metrics[{i}]: unknown metric '{m}' (one of "
                                 f"{', '.join(known)})")
        for j, s in enumerate(self.task.scenarios):
            for key, value in s.values.items():
                if key not in labels:
                    raise ValueError(f"task.scenarios[{j}].values: '{key}' is not a "
                                     f"parameter (one of {', '.join(labels)})")
                p = self.parameters[labels.index(key)]
                if p.path.startswith("problem."):
                    raise ValueError(f"task.scenarios[{j}].values.{key}: a scenario varies "
                                     f"the model, not the problem")
                if isinstance(value, str) or (isinstance(value, float)
                                              and not math.isfinite(value)):
                    raise ValueError(f"task.scenarios[{j}].values.{key}: a number")
        return self


__all__ = ["LIMIT_NAMES", "LOAD_FRACTION", "MAX_POINTS", "Parameter", "Report", "RUN_METRICS",
           "SWEEP_LOADING", "Sampling", "Scenario", "Sweep", "Task", "default_name",
           "metric_names"]
