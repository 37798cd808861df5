"""Start strategies of section 6.5 and the wave delays they are timed by (section 6.4).

* ``concurrent`` (6.5.1): every drive on the reference profile at once.
* ``sequenced-accel`` (6.5.2): all drives break away together; their S-curves start one
  after another, from the drive next to the take-up against the belt's travel, each
  delayed by the wave travel time from the drive before; Tf from equal displacement.
* ``sequenced-breakaway`` (6.5.3): each drive's whole profile is delayed the same way,
  T2 - T0 as in the reference; Tf from equal displacement.

Equal displacement (eq 6.26): every drive travels the reference profile's distance by Ts,
so no tension is locked in between drives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import ValidationError

from seqopt.errors import InputError
from seqopt.model.dynamics import NEVER_S
from seqopt.physics.profiles import start_distance_m
from seqopt.schema.load import format_validation_error
from seqopt.schema.model import PLC_RESOLUTION_S, ConveyorModel
from seqopt.schema.schedule import DriveProfile, Schedule, concurrent_schedule

STRATEGIES = ("concurrent", "sequenced-accel", "sequenced-breakaway")


def reference_profile(model: ConveyorModel, duration_s: float | None = None) -> DriveProfile:
    """The model's reference start (its ``reference_start``), optionally stretched to a
    different start duration by lengthening the S-curve."""
    ref = concurrent_schedule(model).drives[0]
    if duration_s is None:
        return ref
    if not duration_s >= ref.T2_s + PLC_RESOLUTION_S:  # also NaN
        raise InputError("", "duration_s", f"{duration_s} s leaves no time for the S-curve after "
                                           f"the ramp and creep ({ref.T2_s} s; it needs at "
                                           f"least {PLC_RESOLUTION_S} s)")
    try:
        return DriveProfile.model_validate(ref.model_dump() | {"Tf_s": duration_s,
                                                               "Ts_s": duration_s})
    except ValidationError as err:
        _, reason = format_validation_error(DriveProfile, err)
        raise InputError("", "duration_s", reason) from None


def tf_for_distance_s(distance_m, T0_s, T1_s, T2_s, Ts_s, creep_speed_m_s, speed_m_s) -> float:
    """The S-curve end Tf that makes a profile travel ``distance_m`` by Ts (eq 6.26 solved
    for Tf), s."""
    vc, v = creep_speed_m_s, speed_m_s
    before = vc * (T1_s - T0_s) / 2.0 + vc * (T2_s - T1_s)
    # x = before + (vc + v)/2 (Tf - T2) + v (Ts - Tf), linear in Tf
    return (distance_m - before + 0.5 * (vc + v) * T2_s - v * Ts_s) / (0.5 * (vc - v))


def _closing(name: str, prof: DriveProfile) -> DriveProfile:
    if prof.Tf_s < prof.T2_s - 1e-9:
        raise InputError("", "delays", f"drive {name}: the schedule cannot close: equal "
                                       f"displacement needs Tf = {prof.Tf_s:.3f} s before "
                                       f"T2 = {prof.T2_s:.3f} s")
    if prof.Tf_s < prof.T2_s + PLC_RESOLUTION_S - 1e-9:
        raise InputError("", "delays", f"drive {name}: the schedule cannot close: equal "
                                       f"displacement needs Tf = {prof.Tf_s:.4f} s, an S-curve "
                                       f"from T2 = {prof.T2_s:.4f} s shorter than "
                                       f"{PLC_RESOLUTION_S} s")
    if prof.Tf_s > prof.Ts_s + 1e-9:
        raise InputError("", "delays", f"drive {name}: Tf = {prof.Tf_s:.3f} s falls after "
                                       f"Ts = {prof.Ts_s:.3f} s")
    return prof


def _offsets_s(delays_s: list[float], n_drives: int) -> list[float]:
    """Delay of each drive (running order) after the last one, which is next to the
    take-up: the S-curves start against the belt's travel."""
    need = n_drives - 1
    if not need <= len(delays_s) <= n_drives:
        raise InputError("", "delays", f"{len(delays_s)} delays given for {n_drives} drives: "
                                       f"give {need} (D1->D2, D2->D3, ...), or {n_drives} with "
                                       f"the last back to the first, as 'seqopt delays' lists "
                                       f"them")
    if any((not np.isfinite(d)) or d < 0 for d in delays_s):
        raise InputError("", "delays", "delays must be finite and not negative")
    off = [0.0] * n_drives
    for k in range(n_drives - 2, -1, -1):
        off[k] = off[k + 1] + delays_s[k]
    return off


def sequenced_schedule(model: ConveyorModel, strategy: str, delays_s: list[float],
                       duration_s: float | None = None) -> Schedule:
    """The sequenced schedules of sections 6.5.2 and 6.5.3 (Tables 6.5 and 6.7)."""
    ref = reference_profile(model, duration_s)
    order = model.drives_in_running_order()
    distance = start_distance_m(ref.T0_s, ref.T1_s, ref.T2_s, ref.Tf_s, ref.Ts_s,
                                ref.creep_speed_m_s, ref.speed_m_s)
    off = _offsets_s(list(delays_s), len(order))
    drives = []
    for d, o in zip(order, off):
        if strategy == "sequenced-accel":
            T0, T1, T2 = ref.T0_s, ref.T1_s, ref.T2_s + o
        elif strategy == "sequenced-breakaway":
            T0, T1, T2 = ref.T0_s + o, ref.T1_s + o, ref.T2_s + o
        else:
            raise InputError("", "strategy", f"unknown strategy '{strategy}' "
                                             f"(one of {', '.join(STRATEGIES)})")
        Tf = tf_for_distance_s(distance, T0, T1, T2, ref.Ts_s, ref.creep_speed_m_s, ref.speed_m_s)
        prof = DriveProfile.model_construct(
            name=d.name, T0_s=T0, T1_s=T1, T2_s=T2, Tf_s=Tf, Ts_s=ref.Ts_s,
            creep_speed_m_s=ref.creep_speed_m_s, speed_m_s=ref.speed_m_s, shape=ref.shape)
        _closing(d.name, prof)
        try:
            drives.append(DriveProfile.model_validate(prof.model_dump()))
        except ValidationError as err:
            _, reason = format_validation_error(DriveProfile, err)
            raise InputError("", "delays", f"drive {d.name}: {reason}") from None
    return Schedule(model=model.meta.name, strategy=strategy, drives=drives,
                    delays_s=list(delays_s))


def make_schedule(model: ConveyorModel, strategy: str, delays_s: list[float] | None = None,
                  duration_s: float | None = None, elements: int | None = None,
                  loading: str = "full") -> Schedule:
    """A schedule by strategy name; sequenced ones measure the delays when not given."""
    if strategy == "concurrent":
        ref = reference_profile(model, duration_s)
        drives = [ref.model_copy(update={"name": d.name}) for d in model.drives_in_running_order()]
        return Schedule(model=model.meta.name, strategy="concurrent", drives=drives)
    if strategy not in STRATEGIES:
        raise InputError("", "strategy", f"unknown strategy '{strategy}' "
                                         f"(one of {', '.join(STRATEGIES)})")
    if len(model.drives) < 2:
        raise InputError("", "strategy", f"'{strategy}' needs at least two drives")
    if delays_s is None:
        delays_s = [d.travel_time_s for d in wave_delays(model, loading, elements)]
    return sequenced_schedule(model, strategy, delays_s, duration_s)


# ---------------------------------------------------------------------- wave delays
@dataclass(frozen=True)
class WaveDelay:
    source: str
    target: str
    distance_m: float
    travel_time_s: float

    @property
    def wave_speed_m_s(self) -> float:
        return self.distance_m / self.travel_time_s

    def as_dict(self) -> dict:
        return {"from": self.source, "to": self.target, "distance_m": self.distance_m,
                "travel_time_s": self.travel_time_s, "wave_speed_m_s": self.wave_speed_m_s}


def _first_crossing_s(t, signal, fraction=0.5):
    """First time |signal| reaches ``fraction`` of its largest value, linearly interpolated."""
    a = np.abs(signal)
    level = fraction * a.max()
    j = int(np.argmax(a >= level))
    if j == 0:
        return float(t[0])
    return float(t[j - 1] + (level - a[j - 1]) / (a[j] - a[j - 1]) * (t[j] - t[j - 1]))


def wave_delays(model: ConveyorModel, loading: str = "full", elements: int | None = None,
                pulse_s: float = 0.2, pulse_speed_m_s: float = 1.0) -> list[WaveDelay]:
    """Wave travel time between consecutive drives by impulse response (section 6.4).

    For each drive in running order, a velocity pulse (a Harrison S up to
    ``pulse_speed_m_s`` and back, ``pulse_s`` long; Table 6.2: 0.2 s to 1 m/s) is given to
    it while every other drive holds still. The travel time to the next drive is the time
    between the tension change of the element leaving the pulsed drive and that of the
    element arriving at the next drive each reaching half their first peak.
    """
    from seqopt.simulate import compile_model, integrate

    compiled = compile_model(model, loading, elements)
    dyn, mesh = compiled.dyn, compiled.mesh
    n, K = mesh.n_elements, dyn.n_drives
    out = []
    for k in range(K):
        j = (k + 1) % K
        src_node, dst_node = mesh.drive_nodes[k], mesh.drive_nodes[j]
        dist = ((dst_node - src_node) % n or n) * mesh.element_length_m
        # generous window: the wave at the slowest plausible speed, but before it can
        # come round again
        guess = dist / 100.0
        t_end = min(max(4.0 * guess, 1.0), 3.0) + pulse_s
        p = []
        for i in range(K):
            if i == k:
                half = 0.5 * pulse_s
                p += [0.0, 0.0, 0.0, half, half, 0.0, pulse_speed_m_s, half]
            else:
                p += [NEVER_S] * 5 + [0.0, 1.0, NEVER_S]
        p.append(NEVER_S)
        p = np.asarray(p, float)
        t, X, _ = integrate(compiled, p, t_end, 0.002, [0.5 * pulse_s, pulse_s])
        tension = np.array(compiled.out.map(len(t))(t[None, :], X, np.tile(p[:, None],
                                                                           (1, len(t))))[0]).T
        rest = tension[0]
        leave = tension[:, src_node] - rest[src_node]
        arrive = tension[:, (dst_node - 1) % n] - rest[(dst_node - 1) % n]
        # only the first passage: cut the arrival window before the reflection returns
        travel = _first_crossing_s(t, arrive) - _first_crossing_s(t, leave)
        out.append(WaveDelay(mesh.drive_names[k], mesh.drive_names[j], float(dist), float(travel)))
    return out
