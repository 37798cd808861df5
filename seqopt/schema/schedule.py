"""The schedule file (JSON): each drive's start profile as breakpoints (Fig. 6.21).

    {"model": "...", "strategy": "...", "drives": [
        {"name": "D1", "T0_s": 0, "T1_s": 2, "T2_s": 4, "Tf_s": 20, "Ts_s": 20,
         "creep_speed_m_s": 0.5, "speed_m_s": 5, "shape": "harrison"}, ...]}
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field, model_validator

from seqopt.errors import InputError
from seqopt.schema.model import ConveyorModel, Strict

Time = Annotated[float, Field(ge=0, le=1.0e5)]


class DriveProfile(Strict):
    """One drive's breakpoints T0 <= T1 <= T2 <= Tf <= Ts (s) and speeds (m/s)."""

    name: Annotated[str, Field(min_length=1, max_length=64)]
    T0_s: Time
    T1_s: Time
    T2_s: Time
    Tf_s: Time
    Ts_s: Time
    creep_speed_m_s: Annotated[float, Field(ge=0, le=50)]
    speed_m_s: Annotated[float, Field(gt=0, le=50)]
    shape: Literal["harrison", "nordell", "linear"] = "harrison"

    @model_validator(mode="after")
    def _ordered(self):
        seq = [("T0_s", self.T0_s), ("T1_s", self.T1_s), ("T2_s", self.T2_s),
               ("Tf_s", self.Tf_s), ("Ts_s", self.Ts_s)]
        for (a, va), (b, vb) in zip(seq, seq[1:]):
            if vb < va - 1e-9:
                raise ValueError(f"{b} = {vb} s comes before {a} = {va} s; breakpoints must be "
                                 f"in order T0 <= T1 <= T2 <= Tf <= Ts")
        if self.creep_speed_m_s > self.speed_m_s:
            raise ValueError("creep_speed_m_s exceeds speed_m_s")
        return self

    def distance_m(self) -> float:
        """Distance travelled by Ts (eq 6.26), m."""
        from seqopt.physics.profiles import start_distance_m

        return start_distance_m(self.T0_s, self.T1_s, self.T2_s, self.Tf_s, self.Ts_s,
                                self.creep_speed_m_s, self.speed_m_s, self.shape)


class Schedule(Strict):
    """A start schedule: one profile per drive."""

    model: Annotated[str, Field(max_length=500)] = ""
    strategy: Annotated[str, Field(max_length=100)] = "custom"
    drives: Annotated[list[DriveProfile], Field(min_length=1, max_length=100)]
    objective_value: float | None = None
    delays_s: list[float] | None = None

    def for_model(self, model: ConveyorModel, source: str = "") -> "Schedule":
        """Check the schedule names exactly the model's drives; return it in running order."""
        names = [d.name for d in model.drives_in_running_order()]
        given = {d.name: d for d in self.drives}
        unknown = [n for n in given if n not in names]
        if unknown:
            raise InputError(source, "drives", f"unknown drive '{unknown[0]}' (model has "
                                               f"{', '.join(names)})")
        missing = [n for n in names if n not in given]
        if missing:
            raise InputError(source, "drives", f"no profile for drive '{missing[0]}'")
        if len(given) != len(self.drives):
            raise InputError(source, "drives", "a drive is listed twice")
        return self.model_copy(update={"drives": [given[n] for n in names]})

    @property
    def duration_s(self) -> float:
        return max(d.Ts_s for d in self.drives)


def load_schedule(path: str | Path) -> Schedule:
    """Read and validate a schedule JSON file."""
    from seqopt.schema.load import validate

    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(str(p), "", "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(str(p), "", f"cannot read file ({exc.__class__.__name__})") from None
    except json.JSONDecodeError as exc:
        raise InputError(str(p), "", f"malformed JSON: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(str(p), "", "a schedule is a JSON object")
    return validate(Schedule, data, str(p))


def concurrent_schedule(model: ConveyorModel) -> Schedule:
    """Every drive on the model's reference start profile at once (section 6.5.1)."""
    ref = model.reference_start
    v = model.running_speed_m_s
    vc = ref.creep_speed_fraction * v
    drives = [DriveProfile(name=d.name, T0_s=0.0, T1_s=ref.ramp_s, T2_s=ref.ramp_s + ref.creep_s,
                           Tf_s=ref.duration_s, Ts_s=ref.duration_s, creep_speed_m_s=vc,
                           speed_m_s=v, shape=ref.shape)
              for d in model.drives_in_running_order()]
    return Schedule(model=model.meta.name, strategy="concurrent", drives=drives)


def schedule_of_breakpoints(model_name: str, drive_names, breakpoints_s, Ts_s: float,
                            creep_speed_m_s: float, speed_m_s: float, shape: str,
                            strategy: str = "optimised") -> Schedule:
    """A schedule of computed breakpoints (rows T0, T1, T2, Tf in s per drive), rounded to
    1 ms, the PLC's resolution, and made to hold the order T0 <= T1 <= T2 <= Tf <= Ts that
    a solver imposes only up to its tolerance."""
    drives = []
    for name, T in zip(drive_names, breakpoints_s):
        T0, T1, T2, Tf = (round(float(x), 3) for x in T)
        T0 = max(T0, 0.0)
        T1 = max(T1, T0)
        T2 = max(T2, T1)
        Tf = min(max(Tf, T2), Ts_s)
        drives.append(DriveProfile(name=name, T0_s=T0, T1_s=T1, T2_s=T2, Tf_s=Tf, Ts_s=Ts_s,
                                   creep_speed_m_s=creep_speed_m_s, speed_m_s=speed_m_s,
                                   shape=shape))
    return Schedule(model=model_name, strategy=strategy, drives=drives)
