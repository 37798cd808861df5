"""The ``[estop]`` table of a problem file: an emergency stop whose brakes are optimised.

The power fails ``running_s`` after the problem's start has brought the belt to speed;
with the power gone the drives follow no profile, and what can be set is each braked
drive's brake timing (its delay after the failure and its force ramp) and, where the
problem asks, its force, within the bounds given here. ``seqopt optimise`` chooses them
(:mod:`seqopt.optimise.estop`) so that in every loading case the belt comes to rest
within ``max_stopping_distance_m`` and the problem's ``[limits]`` hold throughout (no
slack below ``limits.min_tension_N``, the take-up inside its stops, the drives' grip),
and no belt node runs faster than ``max_speed_m_s`` (default the running speed). Of the
settings that meet the limits the optimiser takes the one with the lowest peak belt
tension after the failure:

    [estop]
    max_stopping_distance_m = 30.0
    running_s = 8.0

    [[estop.brakes]]
    drive = "tail"
    delay_s = [0.0, 2.0]
    ramp_s = [0.2, 6.0]
    force_N = [100000.0, 250000.0]
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from seqopt.schema.model import MAX_FORCE_N, MAX_LENGTH_M, Strict

Bound = Annotated[list[Annotated[float, Field(ge=0, le=600.0)]],
                  Field(min_length=2, max_length=2)]


def _ordered(name: str, bounds) -> None:
    if bounds is not None and bounds[0] > bounds[1]:
        raise ValueError(f"{name}: the lower bound {bounds[0]} exceeds the upper {bounds[1]}")


class BrakeBounds(Strict):
    """One braked drive's decision variables, each as ``[lower, upper]`` (equal bounds fix
    it): the brake's delay after the power failure and its ramp to full force
    (:mod:`seqopt.physics.brake`), and its full force at the belt line, which stays the
    model's ``brake_force_N`` where ``force_N`` is not given. The ramp's lower bound must
    be positive: a ramp of zero is a step in force, whose sensitivity to the ramp is
    unbounded."""

    drive: Annotated[str, Field(min_length=1, max_length=64,
                                description="The drive (its name in the model).")]
    delay_s: Annotated[Bound, Field(description="Bounds of the brake's delay after the "
                                                "power fails.")]
    ramp_s: Annotated[Bound, Field(description="Bounds of the time from the brake touching "
                                               "to its full force.")]
    force_N: Annotated[list[Annotated[float, Field(gt=0, le=MAX_FORCE_N)]] | None, Field(
        min_length=2, max_length=2,
        description="Bounds of the brake's full force at the belt line; unset: the "
                    "model's `brake_force_N`.")] = None

    @model_validator(mode="after")
    def _bounds(self):
        _ordered("delay_s", self.delay_s)
        _ordered("ramp_s", self.ramp_s)
        _ordered("force_N", self.force_N)
        if self.ramp_s[0] <= 0:
            raise ValueError("ramp_s: the lower bound must be positive (a ramp of zero is a "
                             "step whose sensitivity to the ramp is unbounded)")
        return self


class EstopSpec(Strict):
    """The emergency stop: the power fails ``running_s`` after the start ends, and the run
    is checked for ``horizon_s`` after the failure. The limits are imposed at instants ``sample_dt_s`` apart and checked again on the
    forward simulation. The stopping distance is the longest distance a belt node moves
    from the failure to the end of the horizon (the smooth brake's creep counts, so it is
    never shorter than the distance to rest); the belt is at rest at the end of the
    horizon when no node moves faster than ``rest_speed_m_s``. The optimiser's settings
    (its trust region, stopping tests, starts and the shortfall's price against the peak;
    :func:`seqopt.optimise.estop._slp`) default to those the benchmarks were measured
    with."""

    max_stopping_distance_m: Annotated[float, Field(
        gt=0, le=MAX_LENGTH_M, description="Longest distance the belt may travel after "
                                           "the power fails.")]
    running_s: Annotated[float, Field(ge=0, le=600.0, description="Time at running speed "
                                      "from the end of the start to the power failure.")] = 5.0
    horizon_s: Annotated[float, Field(gt=0, le=3600.0, description="Time after the failure "
                                      "that is simulated and checked.")] = 30.0
    max_speed_m_s: Annotated[float, Field(gt=0, le=50.0, description="Fastest a belt node "
                                          "may run after the failure (overrun); unset: the "
                                          "running speed.")] | None = None
    rest_speed_m_s: Annotated[float, Field(gt=0, le=1.0, description="Speed below which "
                                           "the belt counts as at rest.")] = 0.05
    sample_dt_s: Annotated[float, Field(gt=0, le=1.0, description="Spacing of the instants "
                                        "at which the optimiser imposes the limits.")] = 0.1
    fine_s: Annotated[float, Field(ge=0, le=60.0, description="Time after the failure over "
                                   "which the optimiser imposes the limits every 0.02 s "
                                   "(where a released drive surges).")] = 2.0
    brakes: Annotated[list[BrakeBounds], Field(min_length=1, max_length=100,
                                               description="The braked drives' bounds.")]
    trust_radius_percent: Annotated[float, Field(
        gt=0, le=100.0, description="The optimiser's first trust region, per cent of each "
                                    "bound's span.")] = 20.0
    min_step_percent: Annotated[float, Field(
        gt=0, le=10.0, description="The optimiser stops when its trust region is smaller "
                                   "than this, per cent of each bound's span.")] = 0.1
    tol: Annotated[float, Field(gt=0, le=1.0, description="The optimiser stops when the "
                                "linearised merit would fall by less than this (shortfalls "
                                "in units of the limits' sizes, the peak tension in units "
                                "of the take-up's span tension at rest).")] = 1e-4
    max_iter: Annotated[int, Field(ge=1, le=10000, description="Most iterations of one "
                                   "optimiser run.")] = 200
    samples: Annotated[int, Field(ge=0, le=10000, description="Quasi-random brake "
                                  "settings (a Halton sequence) whose shortfall is "
                                  "evaluated to choose the optimiser's further starts.")] = 64
    starts: Annotated[int, Field(ge=0, le=100, description="Optimiser runs of the first "
                                 "phase from the sampled settings with the least "
                                 "shortfall, after the runs from the model's settings and "
                                 "from the middle of the bounds.")] = 3
    elastic_weight: Annotated[float, Field(
        gt=0, le=1e6, description="Price of a limit's shortfall (per unit of its size) "
                                  "against the peak tension while the peak is "
                                  "minimised.")] = 100.0

    @model_validator(mode="after")
    def _distinct(self):
        names = [b.drive for b in self.brakes]
        if len(set(names)) != len(names):
            raise ValueError("brakes: a drive is listed twice")
        return self
