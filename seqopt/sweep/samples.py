"""The points of a sweep: parameter values by grid, one at a time, or a quasi-random
sample of :mod:`scipy.stats.qmc`.

The same sampling table and parameters give the same points in the same order (the
quasi-random samplers are scrambled from the table's ``seed``), so that a sweep can be
resumed and repeated.
"""

from __future__ import annotations

import itertools

import numpy as np

from seqopt.errors import InputError
from seqopt.schema.sweep import MAX_POINTS, Parameter, Sampling


def unit_sample(sampling: Sampling, dimensions: int) -> np.ndarray:
    """``sampling.samples`` points in the unit hypercube (points x dimensions) by Latin
    hypercube or by scrambled Sobol sequence, from ``sampling.seed``."""
    from scipy.stats import qmc

    if sampling.method == "latin_hypercube":
        return qmc.LatinHypercube(d=dimensions, seed=sampling.seed).random(sampling.samples)
    m = sampling.samples.bit_length() - 1  # a power of two (the schema checks)
    return qmc.Sobol(d=dimensions, scramble=True, seed=sampling.seed).random_base2(m)


def points(sampling: Sampling, parameters: list[Parameter], source: str = "") -> list[dict]:
    """The points: per point, column name -> value of the parameters it sets (a point of
    ``one_at_a_time`` sets one, its base point none)."""
    if sampling.method == "grid":
        count = int(np.prod([len(p.grid()) for p in parameters], dtype=float))
        _check_count(count, sampling, source)
        labels = [p.label for p in parameters]
        return [dict(zip(labels, combo))
                for combo in itertools.product(*(p.grid() for p in parameters))]
    if sampling.method == "one_at_a_time":
        out = [{}]
        for p in parameters:
            out += [{p.label: v} for v in p.grid()]
        _check_count(len(out), sampling, source)
        return out
    u = unit_sample(sampling, len(parameters))
    return [{p.label: _plain(p.at_fraction(float(x))) for p, x in zip(parameters, row)}
            for row in u]


def _plain(value):
    return value if isinstance(value, str) else float(value)


def _check_count(count: int, sampling: Sampling, source: str) -> None:
    if count > MAX_POINTS:
        raise InputError(source, "parameters",
                         f"the {sampling.method} has {count} points, more than {MAX_POINTS}; "
                         f"use fewer values or a latin_hypercube or sobol sample")
