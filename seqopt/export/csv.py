"""CSV tables: a ``t_s`` column at the fixed step, then one speed column per drive.

With stop tables (an export with a stop schedule) one more column per drive follows,
``<drive>_stop_speed_<unit>``, on the same ``t_s`` (for the stop, the time since the stop
began). The start and the stop tables may differ in length: the file runs to the longer,
and the shorter's column holds its final value on, the reference the block holds there
(the running speed after a start, 0 after a stop). Each value is thus the block's
reference at that time.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from seqopt.export.tables import SampledSchedule


def column_name(drive: str, sampled: SampledSchedule, stop: bool = False) -> str:
    """``<drive>_speed_m_s`` (or ``_speed_percent``, ``_speed_rpm``); for a stop table
    ``<drive>_stop_speed_m_s``."""
    return f"{drive}{'_stop' if stop else ''}_speed_{sampled.column_suffix}"


def to_csv(sampled: SampledSchedule) -> str:
    """The tables as CSV text (comma separated, ``\\n`` line ends, RFC 4180 quoting)."""
    columns = [column_name(t.name, sampled) for t in sampled.tables]
    tables = [t.values for t in sampled.tables]
    n = sampled.n_steps + 1
    if sampled.stop is not None:
        columns += [column_name(t.name, sampled, stop=True) for t in sampled.stop.tables]
        tables += [t.values for t in sampled.stop.tables]
        n = max(n, sampled.stop.n_steps + 1)
    t_s = np.round(np.arange(n) * sampled.dt_s, 12)
    held = [np.concatenate([v, np.full(n - len(v), v[-1])]) for v in tables]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["t_s"] + columns)
    for i, t in enumerate(t_s):
        w.writerow([f"{t:.10g}"] + [f"{v[i]:.9g}" for v in held])
    return buf.getvalue()
