"""JSON: the schedule together with its sampled tables.

    {"format": "seqopt-tables", "version": 1, "source": "...", "schedule": {...},
     "dt_s": 0.05, "samples": 401, "end_s": 20.0, "padded": false, "units": "m/s",
     "abort_deceleration_per_s": 0.25, "crc32": 1234567890,
     "t_s": [...], "tables": [{"drive": "D1", "identifier": "D1", "table": "aTab_D1",
     "column": "D1_speed_m_s", "max_interpolation_error": 2.7e-05, "values": [...]}],
     "stop": null}

``identifier`` is the IEC 61131-3 name the drive gets in the ST and PLCopen exports,
``table`` its table there; ``crc32`` is :func:`seqopt.export.st.tables_crc32` of all the
tables (start, then stop), the block's ``dwTablesCrc``. ``stop`` is null when the export
had no stop schedule (the block's stop then plays the start tables mirrored in time), else
the stop schedule and its tables in the same form: ``source``, ``schedule``, ``samples``,
``end_s``, ``padded``, ``t_s`` (time since the stop began) and ``tables`` (``table``
``aStop_<identifier>``, ``column`` ``<drive>_stop_speed_<unit>``).
"""

from __future__ import annotations

import json

from seqopt.export.csv import column_name
from seqopt.export.st import STOP_TABLE_PREFIX, TABLE_PREFIX, iec_identifiers, tables_crc32
from seqopt.export.tables import SampledSchedule


def _tables(sampled: SampledSchedule, idents: list[str], stop: bool) -> dict:
    """One schedule's part: its source, schedule, time base and tables."""
    part = sampled.stop if stop else sampled
    prefix = STOP_TABLE_PREFIX if stop else TABLE_PREFIX
    return {
        "source": part.source,
        "schedule": part.schedule.model_dump(mode="json"),
        "samples": part.n_steps + 1,
        "end_s": part.end_s,
        "padded": part.padded,
        "t_s": [float(t) for t in part.t_s],
        "tables": [{"drive": t.name, "identifier": ident, "table": prefix + ident,
                    "column": column_name(t.name, sampled, stop),
                    "max_interpolation_error": t.max_error,
                    "values": [float(v) for v in t.values]}
                   for t, ident in zip(part.tables, idents)],
    }


def to_json(sampled: SampledSchedule) -> dict:
    """The schedule and its tables (and its stop's) as a JSON-ready dict."""
    idents = iec_identifiers([t.name for t in sampled.tables])
    start = _tables(sampled, idents, stop=False)
    return {
        "format": "seqopt-tables",
        "version": 1,
        "source": start["source"],
        "schedule": start["schedule"],
        "dt_s": sampled.dt_s,
        "samples": start["samples"],
        "end_s": start["end_s"],
        "padded": start["padded"],
        "units": sampled.unit,
        "abort_deceleration_per_s": sampled.default_decel(),
        "crc32": tables_crc32([t.values for t in sampled.handover_tables]),
        "t_s": start["t_s"],
        "tables": start["tables"],
        "stop": _tables(sampled, idents, stop=True) if sampled.stop is not None else None,
    }


def to_json_text(sampled: SampledSchedule) -> str:
    """:func:`to_json` as indented text (NaN is refused, never written)."""
    return json.dumps(to_json(sampled), indent=1, allow_nan=False) + "\n"
