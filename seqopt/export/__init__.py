"""PLC export: a schedule's speed profiles as tables a controller can run.

:mod:`~seqopt.export.tables` samples the profiles at a fixed step, a start schedule's and,
when one is given, its stop schedule's; the writers render them as CSV, IEC 61131-3
Structured Text (a function block that runs the start and the stop), a PLCopen TC6 XML
project or JSON, and :mod:`~seqopt.export.push` writes them to a running controller over
OPC UA.
"""

from seqopt.export.csv import to_csv
from seqopt.export.json_tables import to_json_text
from seqopt.export.plcopen import to_plcopen
from seqopt.export.st import to_st
from seqopt.export.tables import MAX_SAMPLES, UNITS, SampledSchedule, sample_schedule

FORMATS = ("csv", "st", "plcopen", "json")

__all__ = ["FORMATS", "MAX_SAMPLES", "UNITS", "SampledSchedule", "render", "sample_schedule"]


def render(sampled: SampledSchedule, fmt: str) -> str:
    """The tables in format ``fmt`` (one of :data:`FORMATS`) as text."""
    if fmt == "csv":
        return to_csv(sampled)
    if fmt == "st":
        return to_st(sampled)
    if fmt == "plcopen":
        return to_plcopen(sampled)
    if fmt == "json":
        return to_json_text(sampled)
    raise ValueError(f"unknown export format '{fmt}' (one of {', '.join(FORMATS)})")
