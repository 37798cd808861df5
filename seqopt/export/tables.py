"""Sampling a schedule into time -> speed tables at a fixed step.

A PLC runs a start profile as a table of speed references at a fixed time step and
interpolates linearly between samples (Beckhoff's FB_CTRL_LIN_INTERPOLATION style). This
module turns a :class:`~seqopt.schema.schedule.Schedule` into such tables, evaluating the
profile itself (:func:`seqopt.physics.profiles.start_speed_m_s`) at every sample.

The step rule, what a PLC engineer expects from a fixed-step table:

* the step must be a positive, finite number of seconds no longer than the schedule;
* a table holds at most :data:`MAX_SAMPLES` samples (finer steps are refused, not thinned);
* every table starts at t = 0 and runs to the first whole step at or after the schedule's
  end. When the step does not divide the duration, the last sample lies up to one step past
  the end: the step stays uniform (the PLC indexes the table by ``t / dt``) and nothing is
  approximated, because every drive holds its running speed after its ``Tf`` <= ``Ts``, so
  the extra samples are the profile's exact final speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from seqopt.errors import InputError
from seqopt.physics.profiles import start_speed_m_s
from seqopt.schema.schedule import DriveProfile, Schedule

MAX_SAMPLES = 100_000
"""Most samples per table: 100 000 REALs is 400 kB per drive, already a large PLC array."""

UNITS = ("m/s", "percent", "rpm")
_SUFFIX = {"m/s": "m_s", "percent": "percent", "rpm": "rpm"}
_WHOLE_TOL = 1e-9  # relative slack for "the step divides the duration" in floating point


@dataclass(frozen=True)
class DriveTable:
    """One drive's speed table: ``values[i]`` is the reference at ``i * dt_s``."""

    drive: DriveProfile
    values: np.ndarray
    per_m_s: float  # table units per m/s of belt speed (1, percent of speed_m_s, or rpm)
    max_error: float = 0.0  # largest linear-interpolation error found, table units

    @property
    def name(self) -> str:
        return self.drive.name


@dataclass(frozen=True)
class SampledSchedule:
    """A schedule's tables on one shared time base ``t_s = i * dt_s``, i = 0..n_steps."""

    schedule: Schedule
    source: str
    dt_s: float
    n_steps: int
    unit: str
    tables: list[DriveTable] = field(default_factory=list)

    @property
    def t_s(self) -> np.ndarray:
        """Sample times, s (rounded so that 3 * 0.1 prints as 0.3)."""
        return np.round(np.arange(self.n_steps + 1) * self.dt_s, 12)

    @property
    def end_s(self) -> float:
        """Time of the last sample, s: the schedule's end, or up to one step after it."""
        return round(self.n_steps * self.dt_s, 12)

    @property
    def padded(self) -> bool:
        """Whether the step does not divide the duration and the table runs past the end."""
        return self.end_s > self.schedule.duration_s + _WHOLE_TOL * self.end_s

    @property
    def column_suffix(self) -> str:
        """``m_s``, ``percent`` or ``rpm``: the unit as it appears in names."""
        return _SUFFIX[self.unit]

    def default_decel(self) -> float:
        """Abort deceleration, table units per second: the fastest drive's full speed over
        the schedule's duration, the mean rate of a start run backwards."""
        top = max(t.drive.speed_m_s * t.per_m_s for t in self.tables)
        return top / self.schedule.duration_s


def step_count(dt_s: float, duration_s: float, field_name: str = "--dt", source: str = "") -> int:
    """Number of steps of ``dt_s`` covering ``duration_s`` (see the module's step rule)."""
    if not isinstance(dt_s, (int, float)) or not math.isfinite(dt_s):
        raise InputError(source, field_name, f"the sample step must be a finite number of "
                                             f"seconds, got {dt_s!r}")
    if dt_s <= 0:
        raise InputError(source, field_name, f"the sample step must be positive, got {dt_s:g} s")
    if duration_s <= 0:
        raise InputError(source, "drives", "the schedule lasts 0 s; there is nothing to sample")
    if dt_s > duration_s * (1 + _WHOLE_TOL):
        raise InputError(source, field_name, f"the sample step {dt_s:g} s is longer than the "
                                             f"schedule ({duration_s:g} s)")
    ratio = duration_s / dt_s
    if not ratio < MAX_SAMPLES:  # also a step so small that the ratio overflows
        raise InputError(source, field_name, f"a step of {dt_s:g} s over {duration_s:g} s gives "
                                             f"more than {MAX_SAMPLES} samples per table; "
                                             f"choose a larger step")
    whole = round(ratio)
    n = whole if abs(ratio - whole) <= _WHOLE_TOL * max(1.0, ratio) else math.ceil(ratio)
    if n + 1 > MAX_SAMPLES:
        raise InputError(source, field_name, f"a step of {dt_s:g} s over {duration_s:g} s gives "
                                             f"{n + 1} samples per table, more than "
                                             f"{MAX_SAMPLES}; choose a larger step")
    return n


def select_drives(schedule: Schedule, names: list[str] | None, source: str = "",
                  field_name: str = "--drives") -> list[DriveProfile]:
    """The schedule's drives named in ``names`` (in that order), or all of them."""
    if not names:
        return list(schedule.drives)
    by_name = {d.name: d for d in schedule.drives}
    picked = []
    for name in names:
        if name not in by_name:
            raise InputError(source, field_name, f"unknown drive '{name}' (the schedule has "
                                                 f"{', '.join(by_name)})")
        if by_name[name] in picked:
            raise InputError(source, field_name, f"drive '{name}' is listed twice")
        picked.append(by_name[name])
    return picked


def unit_factors(drives: list[DriveProfile], unit: str, model=None,
                 source: str = "") -> dict[str, float]:
    """Table units per m/s for each drive.

    ``percent`` is of the drive's own running speed (``speed_m_s``); ``rpm`` is of the
    pulley or wheel that meets the belt, so it needs the model for the drive radius.
    """
    if unit not in UNITS:
        raise InputError(source, "--units", f"unknown unit '{unit}' (one of {', '.join(UNITS)})")
    if unit == "rpm" and model is None:
        raise InputError(source, "--units", "rpm needs the drive radii: give --model")
    radii = {}
    if model is not None:
        radii = {d.name: d.radius_m for d in model.drives}
        missing = [d.name for d in drives if d.name not in radii]
        if missing:
            raise InputError(source, "--model", f"drive '{missing[0]}' is not in model "
                                                f"'{model.meta.name}' (it has "
                                                f"{', '.join(radii)})")
    if unit == "m/s":
        return {d.name: 1.0 for d in drives}
    if unit == "percent":
        return {d.name: 100.0 / d.speed_m_s for d in drives}
    return {d.name: 60.0 / (2.0 * math.pi * radii[d.name]) for d in drives}


def profile_speed(drive: DriveProfile, t_s) -> np.ndarray:
    """The drive's start-profile speed at ``t_s``, m/s."""
    return start_speed_m_s(np.asarray(t_s, dtype=float), drive.T0_s, drive.T1_s, drive.T2_s,
                           drive.Tf_s, drive.creep_speed_m_s, drive.speed_m_s, drive.shape)


def interpolation_error(drive: DriveProfile, dt_s: float, values_m_s: np.ndarray) -> float:
    """Largest ``|table interpolation - profile|``, m/s, checked at every interval's quarter
    points and at the profile's breakpoints (where a kink between samples errs most)."""
    n = len(values_m_s) - 1
    t_grid = np.arange(n + 1) * dt_s
    probes = (np.arange(n)[:, None] + np.array([0.25, 0.5, 0.75])[None, :]).ravel() * dt_s
    kinks = np.array([drive.T0_s, drive.T1_s, drive.T2_s, drive.Tf_s])
    probes = np.concatenate([probes, kinks[kinks <= t_grid[-1]]])
    table = np.interp(probes, t_grid, values_m_s)
    return float(np.max(np.abs(table - profile_speed(drive, probes))))


def sample_schedule(schedule: Schedule, dt_s: float, unit: str = "m/s", model=None,
                    drives: list[str] | None = None, source: str = "") -> SampledSchedule:
    """Tables of the chosen drives' speed references at step ``dt_s`` in ``unit``.

    Raises :class:`~seqopt.errors.InputError` (one line) for an unknown drive, a step that
    does not fit the schedule (see the module docstring), or rpm without a model.
    """
    picked = select_drives(schedule, drives, source)
    n = step_count(dt_s, schedule.duration_s, source=source)
    factors = unit_factors(picked, unit, model, source)
    if model is not None:
        schedule.check_speeds(model, source, [d.name for d in picked])
    t = np.arange(n + 1) * dt_s
    tables = []
    for d in picked:
        v = profile_speed(d, t)
        k = factors[d.name]
        tables.append(DriveTable(drive=d, values=v * k, per_m_s=k,
                                 max_error=interpolation_error(d, dt_s, v) * k))
    return SampledSchedule(schedule=schedule, source=source, dt_s=float(dt_s), n_steps=n,
                           unit=unit, tables=tables)
