"""Argument types for the command line's numeric options (``seqopt`` and its
sub-commands): a bad value is argparse's one-line usage error."""

from __future__ import annotations

import argparse
import math


def bounded_float(low: float, high: float, bounds_text: str):
    """A parser of a finite number in (``low``, ``high``]; outside, the error says
    ``"{value} is not {bounds_text}"``."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
        if not (math.isfinite(value) and low < value <= high):
            raise argparse.ArgumentTypeError(f"{text} is not {bounds_text}")
        return value

    return parse
