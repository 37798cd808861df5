"""The ``[stop]`` table of a problem file: a controlled stop from steady running.

    [stop]
    duration_s = 30.0        # every drive at rest by then (the stop's horizon Ts)
    min_duration_s = 15.0    # optional: no drive at rest before (the duration is then free)
    speed_m_s = 4.0          # the running speed the stop begins from (default the model's)
    creep_speed_m_s = 0.0    # optional creep phase before the last ramp to rest
    shape = "harrison"
    max_delay_s = 10.0       # optional: every drive begins to slow down by then
    min_tension_N = 10000.0  # optional: the least tension anywhere during the stop
    overrun_allowance_m_s = 0.01  # how far above speed_m_s the belt may run (default)

A stop's profile is the start's breakpoint form mirrored in time and measured from the
stop command (:mod:`seqopt.schema.schedule`): each drive runs at ``speed_m_s`` until its
S-curve begins, slows on it to the creep speed, creeps, and ramps to rest. The
optimiser's decisions are those instants, per drive; every drive travels the same
distance from the command to standstill (equal displacement, eq 6.26 mirrored). The stop
begins in the steady running state (:func:`seqopt.simulate.running_state`).

The limits are the problem's ``[limits]`` (every one the start has), plus the stop's own
(:func:`seqopt.limits.path_limits`): no belt speed above ``speed_m_s`` by more than
``overrun_allowance_m_s`` (overrun, which gravity drives on a decline; the allowance, 1 cm/s
by default, keeps the rows off the running state itself, where every node is at the
limit), the least tension ``min_tension_N`` (default the start's
minimum tension, never below zero: a belt cannot push), and at standstill each drive's
holding traction within its brake's force where the model gives it one.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from seqopt.schema.model import Strict


class StopSpec(Strict):
    """The controlled stop every stop schedule of the problem makes: its horizon Ts
    (``duration_s``), an optional shortest stop (``min_duration_s``: the stop's duration
    is then free between the two), the running speed it begins from, the creep speed
    before rest and the S-curve's shape, the latest instant a drive may begin to slow
    down (``max_delay_s``, default half of ``duration_s``), the least tension during the
    stop (``min_tension_N``) and how far above the running speed the belt may run
    (``overrun_allowance_m_s``)."""

    duration_s: Annotated[float, Field(
        gt=0, le=3600, description="Stop horizon Ts: every drive is at rest by then, "
                                   "counted from the stop command.")]
    min_duration_s: Annotated[float, Field(
        gt=0, le=3600, description="No drive at rest before this; the stop's duration is "
                                   "then free up to duration_s. Unset: not bounded.")] | None = None
    creep_speed_m_s: Annotated[float, Field(
        ge=0, le=50, description="Creep speed before the last ramp to rest; 0: none.")] = 0.0
    speed_m_s: Annotated[float, Field(
        gt=0, le=50, description="Running speed the stop begins from; unset: the model's "
                                 "running speed.")] | None = None
    shape: Annotated[Literal["harrison", "nordell", "linear"], Field(
        description="S-curve shape of every drive.")] = "harrison"
    max_delay_s: Annotated[float, Field(
        ge=0, le=3600, description="Every drive begins to slow down by then; unset: half "
                                   "of duration_s.")] | None = None
    min_tension_N: Annotated[float, Field(
        ge=0, le=1e8, description="Least belt tension during the stop; unset: the start's "
                                  "(limits.min_tension_N or the sag limit), never below "
                                  "zero.")] | None = None
    overrun_allowance_m_s: Annotated[float, Field(
        ge=0, le=5, description="How far above speed_m_s the belt may run (overrun).")] = 0.01

    @property
    def latest_delay_s(self) -> float:
        """The latest instant a drive may begin to slow down, s."""
        return self.max_delay_s if self.max_delay_s is not None else 0.5 * self.duration_s


def check_stop(problem, source: str) -> None:
    """Refuse a problem whose ``[stop]`` cannot be met, or whose other tables ask a stop
    for what only a start has (an :class:`~seqopt.errors.InputError` naming the field):
    called by :class:`~seqopt.schema.problem.LoadedProblem` when the problem has a stop."""
    from seqopt.errors import InputError

    pb, st = problem.problem, problem.problem.stop
    if st.min_duration_s is not None and st.min_duration_s > st.duration_s:
        raise InputError(source, "stop.min_duration_s",
                         f"{st.min_duration_s} s exceeds stop.duration_s ({st.duration_s} s)")
    v = problem.model.running_speed_m_s
    if st.speed_m_s is not None and st.speed_m_s > v * (1 + 1e-9):
        raise InputError(source, "stop.speed_m_s",
                         f"{st.speed_m_s} m/s exceeds the running speed of model "
                         f"'{problem.model.meta.name}' ({v} m/s)")
    speed = st.speed_m_s or v
    if st.creep_speed_m_s >= speed:
        raise InputError(source, "stop.creep_speed_m_s",
                         f"{st.creep_speed_m_s} m/s is not below the running speed "
                         f"{speed} m/s")
    d = pb.decision
    if d.min_ramp_s * (st.creep_speed_m_s > 0) + d.min_s_curve_s > st.duration_s:
        raise InputError(source, "stop.duration_s",
                         f"{st.duration_s} s does not hold the shortest S-curve "
                         f"(decision.min_s_curve_s, {d.min_s_curve_s} s)"
                         + (f" and ramp ({d.min_ramp_s} s)" if st.creep_speed_m_s > 0 else ""))
    if st.max_delay_s is not None and st.max_delay_s + d.min_s_curve_s \
            + d.min_ramp_s * (st.creep_speed_m_s > 0) > st.duration_s:
        raise InputError(source, "stop.max_delay_s",
                         f"{st.max_delay_s} s plus the shortest S-curve "
                         f"({d.min_s_curve_s} s) and ramp leaves no time to stop within "
                         f"stop.duration_s ({st.duration_s} s)")
    if pb.start is None:
        # what only a start has
        for field, given in (("decision.min_duration_s", d.min_duration_s),
                             ("decision.max_T0_s", d.max_T0_s)):
            if given is not None:
                raise InputError(source, field, "applies to a start; a stop-only problem "
                                                "bounds its stop in [stop] (min_duration_s, "
                                                "max_delay_s)")
        if pb.objective.start_time > 0:
            raise InputError(source, "objective.start_time",
                             "a stop-only problem has no start: weigh its stopping time "
                             "with objective.stop_time")
