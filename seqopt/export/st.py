"""IEC 61131-3 Structured Text: a FUNCTION_BLOCK that plays the start tables.

The block is plain IEC 61131-3 (no vendor library, no TON): it counts its own calls and
takes the time as ``calls * rCycle_s``, so it needs only the task's cycle time. Behaviour:

* idle, all speed references 0;
* a rising edge of ``bStart`` while idle (and ``bAbort`` FALSE) runs the tables from
  t = 0, interpolating linearly between samples (``bBusy``);
* after the last sample the final speeds are held (``bDone``); the block stays there until
  an abort, and ignores ``bStart`` (a restart would drop a running belt's reference to 0);
* ``bAbort`` (latched) ramps every reference down to 0 at ``rDecel`` (table units per s;
  default the fastest drive's speed over the schedule's duration); when all are 0 the block
  is idle again (``bAborted`` stays TRUE until the next start). A non-positive ``rDecel`` or
  ``rCycle_s`` cannot ramp, so the references drop to 0 at once and the drives' own ramps
  apply.

Table hand-over (``seqopt push``): the tables, the valid flag ``bTablesValid`` and the
checksum ``dwTablesCrc`` are variables of the block's instance, which a push writes in the
order flag FALSE, tables, checksum, flag TRUE. The block starts only from a complete set:

* a start edge with ``bTablesValid`` FALSE is refused (``nError`` 1);
* otherwise the block checks the tables first (``bChecking``, ``nCheckPerCall`` values per
  call, all at once when not positive): it recomputes :func:`tables_crc32` over them and
  refuses the start when a value is not finite (``nError`` 3) or the result differs from
  ``dwTablesCrc`` (``nError`` 2); the check ends as soon as the flag drops (``nError`` 1);
* a flag cleared while the tables run (a push under way) ramps down as an abort does
  (``nError`` 4); while holding, the final speeds are kept without reading the tables, so
  a push for the next start leaves a running belt alone.

The exported file's own tables come with the flag set and their checksum, so the block runs
them as exported. ``nError`` is 0 after a start that passed the check.

Drive names become IEC identifiers through :func:`iec_identifiers`; the same block
description (:class:`FunctionBlock`) is rendered here as text and by
:mod:`seqopt.export.plcopen` as PLCopen XML.
"""

from __future__ import annotations

import re
import unicodedata
import zlib
from dataclasses import dataclass

import numpy as np

from seqopt.export.tables import SampledSchedule

FB_NAME = "FB_SeqoptStart"
TABLE_PREFIX = "aTab_"
FLAG_NAME = "bTablesValid"
CHECKSUM_NAME = "dwTablesCrc"
_VALUES_PER_LINE = 8

# IEC 61131-3 (3rd ed., Annex C) keywords, elementary and generic type names, standard
# function and function block names, IL operators, and reserved words of the common
# IDEs (CODESYS, TwinCAT): none may name a variable. Identifiers are case-insensitive.
_KEYWORDS = """
ABSTRACT ACTION AND AND_THEN ARRAY AT BY CASE CLASS CONFIGURATION CONSTANT CONTINUE DO ELSE
ELSIF END_ACTION END_CASE END_CLASS END_CONFIGURATION END_FOR END_FUNCTION
END_FUNCTION_BLOCK END_IF END_INTERFACE END_METHOD END_NAMESPACE END_PROGRAM END_PROPERTY
END_REPEAT END_RESOURCE END_STEP END_STRUCT END_TRANSITION END_TYPE END_UNION END_VAR
END_WHILE EN ENO EXIT EXTENDS F_EDGE FALSE FINAL FOR FROM FUNCTION FUNCTION_BLOCK IF
IMPLEMENTS INITIAL_STEP INTERFACE INTERNAL JMP METHOD MOD NAMESPACE NON_RETAIN NOT NULL OF
ON OR OR_ELSE OVERLAP OVERRIDE PERSISTENT POINTER PRIORITY PRIVATE PROGRAM PROPERTY
PROTECTED PUBLIC R_EDGE READ_ONLY READ_WRITE REF REF_TO REFERENCE REPEAT RESOURCE RETAIN
RETURN SINGLE STEP STRUCT SUPER TASK THEN THIS TO TRANSITION TRUE TYPE UNION UNTIL USING
VAR VAR_ACCESS VAR_CONFIG VAR_EXTERNAL VAR_GLOBAL VAR_IN_OUT VAR_INPUT VAR_INST
VAR_OUTPUT VAR_STAT VAR_TEMP WHILE WITH XOR
BOOL BYTE WORD DWORD LWORD SINT INT DINT LINT USINT UINT UDINT ULINT REAL LREAL TIME LTIME
DATE LDATE TIME_OF_DAY LTIME_OF_DAY TOD LTOD DATE_AND_TIME LDATE_AND_TIME DT LDT STRING
WSTRING CHAR WCHAR BIT
ANY ANY_DERIVED ANY_ELEMENTARY ANY_MAGNITUDE ANY_NUM ANY_REAL ANY_INT ANY_SIGNED
ANY_UNSIGNED ANY_BIT ANY_STRING ANY_CHARS ANY_CHAR ANY_DATE ANY_DURATION
ABS SQRT LN LOG EXP EXPT SIN COS TAN ASIN ACOS ATAN ATAN2 ADD SUB MUL DIV MOVE SHL SHR ROL
ROR SEL MAX MIN LIMIT MUX GT GE EQ LE LT NE LEN LEFT RIGHT MID CONCAT INSERT DELETE
REPLACE FIND TRUNC ROUND SIZEOF ADR ADRINST BITADR INI
TON TOF TP CTU CTD CTUD R_TRIG F_TRIG SR RS
LD LDN ST STN S R S1 R1 ANDN ORN XORN JMPC JMPCN CAL CALC CALCN RET RETC RETCN
"""
KEYWORDS = frozenset(_KEYWORDS.split())
_TYPES = ("BOOL|BYTE|WORD|DWORD|LWORD|SINT|INT|DINT|LINT|USINT|UINT|UDINT|ULINT|REAL|LREAL|"
          "TIME|LTIME|DATE|LDATE|TOD|LTOD|DT|LDT|STRING|WSTRING|CHAR|WCHAR|TIME_OF_DAY|"
          "LTIME_OF_DAY|DATE_AND_TIME|LDATE_AND_TIME|BCD")
# conversions are functions too: REAL_TO_INT, TRUNC_DINT, TO_REAL, ...
_CONVERSION = re.compile(rf"^(?:(?:{_TYPES})_TO_(?:{_TYPES})|TRUNC_(?:{_TYPES})|TO_(?:{_TYPES}))$")

# the block's own variables: a drive may not take these names
INTERNAL_NAMES = ("bStart", "bAbort", "rCycle_s", "rDecel", "nCheckPerCall", "bBusy", "bDone",
                  "bAborted", "bChecking", "nError", "rTime_s", "N_LAST", "N_VALUES",
                  "R_STEP_S", FLAG_NAME, CHECKSUM_NAME, "bStartPrev", "nState", "nCycles",
                  "nIdx", "rFrac", "rStepDown", "bMoving", "nChk", "nChkEnd", "nTab", "nPos",
                  "nBit", "nExp", "rVal", "rAbs", "rMant", "dwWord", "dwCrc")

# the smallest normal and the largest finite REAL, as the checksum's ST twin spells them
_REAL_MIN_NORMAL = "1.17549435E-38"
_REAL_MAX = "3.40282347E+38"


def real_words(values) -> np.ndarray:
    """The 32-bit words the checksum covers: each value as the REAL (IEEE 754 binary32) it
    is written as, its bit pattern, with zero of either sign and subnormals counted as 0.
    A value that is not finite as a REAL is a ValueError."""
    f = np.asarray(values, dtype=np.float64).astype(np.float32)
    if not np.all(np.isfinite(f)):
        raise ValueError("a table value is not finite as a REAL")
    words = f.view(np.uint32).copy()
    words[np.abs(f) < np.float32(float(_REAL_MIN_NORMAL))] = 0
    return words


def tables_crc32(tables) -> int:
    """The tables' checksum: CRC-32 (the zlib / IEEE 802.3 polynomial, reflected, initial
    and final value 16#FFFFFFFF) over :func:`real_words` of every table in order, each word
    least significant byte first. The function block's check recomputes the same value in
    ST (bitwise, 32 shifts per value), so this is the one definition."""
    data = b"".join(real_words(t).astype("<u4").tobytes() for t in tables)
    return zlib.crc32(data) & 0xFFFFFFFF


def is_keyword(name: str) -> bool:
    """Whether ``name`` is reserved in IEC 61131-3 (case-insensitive)."""
    up = name.upper()
    return up in KEYWORDS or bool(_CONVERSION.match(up))


def sanitise(name: str) -> str:
    """A valid IEC 61131-3 identifier resembling ``name``, not yet checked for clashes.

    ASCII letters, digits and single underscores, starting with a letter and not ending
    with an underscore; accents are dropped (``Förder`` -> ``Forder``), other characters
    become underscores; a leading digit gets ``Drive_`` in front and a keyword ``_drive``
    after (``AT`` -> ``AT_drive``).
    """
    ascii_name = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode()
    ident = re.sub(r"[^A-Za-z0-9]+", "_", ascii_name).strip("_")
    if not ident:
        return "Drive"
    if ident[0].isdigit():
        ident = "Drive_" + ident
    if is_keyword(ident):
        ident += "_drive"
    return ident


def iec_identifiers(names: list[str], reserved=INTERNAL_NAMES) -> list[str]:
    """One identifier per drive name: valid, not a keyword, and unique case-insensitively
    together with its table ``aTab_<id>`` and the ``reserved`` names (``_2``, ``_3``... are
    appended to break ties)."""
    used = {r.upper() for r in reserved}
    out = []
    for name in names:
        base = sanitise(name)
        ident, k = base, 2
        while ident.upper() in used or (TABLE_PREFIX + ident).upper() in used:
            ident, k = f"{base}_{k}", k + 1
        used.update({ident.upper(), (TABLE_PREFIX + ident).upper()})
        out.append(ident)
    return out


def real_literal(x: float, as_real: bool = False) -> str:
    """An IEC REAL literal of ``x`` to 9 significant digits (enough to give back the same
    32-bit REAL), always with a decimal point: ``5.0``, ``0.05``, ``1.5E-07``. With
    ``as_real`` the digits are those of ``x`` rounded to a REAL first, so the literal reads
    back as exactly that REAL (the value a push writes and the checksum covers), however
    the compiler parses it."""
    if as_real:
        x = float(np.float32(x))
    mantissa, _, exp = f"{float(x):.9g}".partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    if mantissa in ("-0.0", "-0"):
        mantissa = "0.0"
    return f"{mantissa}E{exp}" if exp else mantissa


def comment_text(text: str) -> str:
    """``text`` safe inside a ``(* *)`` comment (and in XML): printable ASCII, one line,
    no comment delimiters."""
    ascii_text = unicodedata.normalize("NFKD", str(text)).encode("ascii", "replace").decode()
    flat = re.sub(r"[\x00-\x1f\x7f]+", " ", ascii_text)
    return flat.replace("(*", "( *").replace("*)", "* )").replace("]]>", "]] >")


@dataclass(frozen=True)
class Var:
    """One variable declaration: ``type`` is an elementary type name, or ``ARRAY`` for a
    REAL table holding ``values``."""

    name: str
    type: str
    initial: str | None = None
    comment: str = ""
    values: tuple[str, ...] = ()


@dataclass(frozen=True)
class FunctionBlock:
    """Everything both renderers need: header, declarations by section, body."""

    name: str
    header: list[str]
    inputs: list[Var]
    outputs: list[Var]
    constants: list[Var]
    locals: list[Var]
    body: str


def _unit_label(sampled: SampledSchedule) -> str:
    return {"m/s": "m/s", "percent": "% of the drive's running speed", "rpm": "rpm"}[sampled.unit]


def header_lines(sampled: SampledSchedule, idents: list[str], name: str) -> list[str]:
    """The header comment: source schedule, sample step, units, drive -> identifier."""
    s = sampled.schedule
    src = sampled.source.replace("\\", "/").rsplit("/", 1)[-1] if sampled.source else "-"
    lines = [
        f"{name}: start schedule generated by seqopt",
        f"source schedule: {src} (strategy '{s.strategy}', model '{s.model or '-'}')",
        f"sample step {sampled.dt_s:g} s, {sampled.n_steps + 1} samples per table, "
        f"t = 0 .. {sampled.end_s:g} s (schedule duration {s.duration_s:g} s"
        + (", padded to a whole step with the final speed)" if sampled.padded else ")"),
        f"speed unit: {_unit_label(sampled)}; abort deceleration default "
        f"{sampled.default_decel():.6g} per s",
        "linear interpolation error at most "
        f"{max(t.max_error for t in sampled.tables):.3g} (table units)",
        "call once per task cycle with rCycle_s = the task cycle time in s;",
        "rising bStart runs the tables, the final speeds are held, bAbort ramps to 0.",
        f"a start needs {FLAG_NAME} TRUE and the tables' CRC-32 equal to {CHECKSUM_NAME} "
        "(else nError says why);",
        f"seqopt push clears {FLAG_NAME}, writes the tables and {CHECKSUM_NAME}, then sets it.",
        "drives:",
    ]
    for tab, ident in zip(sampled.tables, idents):
        lines.append(f"  {tab.name} -> output {ident}, table {TABLE_PREFIX}{ident} "
                     f"(T0 {tab.drive.T0_s:g}, T1 {tab.drive.T1_s:g}, T2 {tab.drive.T2_s:g}, "
                     f"Tf {tab.drive.Tf_s:g}, Ts {tab.drive.Ts_s:g} s, {tab.drive.shape})")
    return [comment_text(line) for line in lines]


def _body(idents: list[str]) -> str:
    """The statements: edge detection, the table check, the state machine, one
    interpolation per drive."""
    def per_drive(template: str) -> str:
        return "\n".join(template.format(o=i, a=TABLE_PREFIX + i, k=k)
                         for k, i in enumerate(idents))

    return f"""(* a rising edge of bStart checks the tables, then runs them from t = 0, unless an
   abort is pending; without the valid flag the start is refused *)
IF bStart AND NOT bStartPrev AND NOT bAbort AND nState = 0 THEN
    bAborted := FALSE;
    IF {FLAG_NAME} THEN
        nState := 4;
        nError := 0;
        nChk := 0;
        dwCrc := 16#FFFFFFFF;
    ELSE
        nError := 1;
    END_IF;
END_IF;
bStartPrev := bStart;
IF bAbort AND (nState = 1 OR nState = 2) THEN
    nState := 3;
    bAborted := TRUE;
END_IF;
IF bAbort AND nState = 4 THEN
    (* nothing moves yet: an abort during the check ends it *)
    nState := 0;
    bAborted := TRUE;
END_IF;
(* a cleared flag means a push is replacing the tables *)
IF NOT {FLAG_NAME} AND nState = 4 THEN
    nState := 0;
    nError := 1;
END_IF;
IF NOT {FLAG_NAME} AND nState = 1 THEN
    nState := 3;
    bAborted := TRUE;
    nError := 4;
END_IF;

IF nState = 4 THEN
    (* CRC-32 over the tables' REAL bit patterns (seqopt.export.st.tables_crc32) *)
    IF nCheckPerCall <= 0 OR nCheckPerCall >= N_VALUES - nChk THEN
        nChkEnd := N_VALUES;
    ELSE
        nChkEnd := nChk + nCheckPerCall;
    END_IF;
    WHILE nChk < nChkEnd AND nError = 0 DO
        nTab := nChk / (N_LAST + 1);
        nPos := nChk - nTab * (N_LAST + 1);
        CASE nTab OF
{per_drive("            {k}: rVal := {a}[nPos];")}
        ELSE
            rVal := 0.0;
        END_CASE;
        rAbs := ABS(rVal);
        IF NOT (rAbs <= {_REAL_MAX}) THEN
            nError := 3;
        ELSIF rAbs < {_REAL_MIN_NORMAL} THEN
            (* zero of either sign, or subnormal *)
            dwWord := 16#00000000;
        ELSE
            (* rAbs = rMant * 2^(nExp - 150) with rMant a whole number in [2^23, 2^24);
               scaling by powers of 2 is exact, so rMant and nExp are the REAL's own *)
            rMant := rAbs;
            nExp := 150;
            WHILE rMant >= 4294967296.0 DO
                rMant := rMant * 0.00390625;
                nExp := nExp + 8;
            END_WHILE;
            WHILE rMant >= 16777216.0 DO
                rMant := rMant * 0.5;
                nExp := nExp + 1;
            END_WHILE;
            WHILE rMant < 32768.0 DO
                rMant := rMant * 256.0;
                nExp := nExp - 8;
            END_WHILE;
            WHILE rMant < 8388608.0 DO
                rMant := rMant * 2.0;
                nExp := nExp - 1;
            END_WHILE;
            dwWord := SHL(DINT_TO_DWORD(nExp), 23)
                      OR (DINT_TO_DWORD(REAL_TO_DINT(rMant)) AND 16#007FFFFF);
            IF rVal < 0.0 THEN
                dwWord := dwWord OR 16#80000000;
            END_IF;
        END_IF;
        (* the word least significant bit first: the reflected CRC-32 of its 4 bytes *)
        dwCrc := dwCrc XOR dwWord;
        FOR nBit := 1 TO 32 DO
            IF (dwCrc AND 16#00000001) <> 16#00000000 THEN
                dwCrc := SHR(dwCrc, 1) XOR 16#EDB88320;
            ELSE
                dwCrc := SHR(dwCrc, 1);
            END_IF;
        END_FOR;
        nChk := nChk + 1;
    END_WHILE;
    IF nError <> 0 THEN
        nState := 0;
    ELSIF nChk >= N_VALUES THEN
        IF (dwCrc XOR 16#FFFFFFFF) = {CHECKSUM_NAME} THEN
            nState := 1;
            nCycles := 0;
            nIdx := 0;
        ELSE
            nError := 2;
            nState := 0;
        END_IF;
    END_IF;
END_IF;

IF nState = 1 THEN
    (* time from the call count, so rounding does not accumulate *)
    rTime_s := DINT_TO_REAL(nCycles) * rCycle_s;
    nCycles := nCycles + 1;
    WHILE nIdx < N_LAST AND rTime_s >= DINT_TO_REAL(nIdx + 1) * R_STEP_S DO
        nIdx := nIdx + 1;
    END_WHILE;
    IF nIdx >= N_LAST THEN
        (* past the last sample: the final speeds, held without reading the tables again *)
        nState := 2;
{per_drive("        {o} := {a}[N_LAST];")}
    END_IF;
END_IF;

IF nState = 1 THEN
    rFrac := (rTime_s - DINT_TO_REAL(nIdx) * R_STEP_S) / R_STEP_S;
    IF rFrac < 0.0 THEN
        rFrac := 0.0;
    ELSIF rFrac > 1.0 THEN
        rFrac := 1.0;
    END_IF;
{per_drive("    {o} := {a}[nIdx] + ({a}[nIdx + 1] - {a}[nIdx]) * rFrac;")}
ELSIF nState = 3 THEN
    (* abort: ramp every reference to 0 at rDecel; without a usable rate, stop at once *)
    rStepDown := rDecel * rCycle_s;
    bMoving := FALSE;
    IF rStepDown > 0.0 THEN
{per_drive(chr(10).join([
        "        IF {o} > rStepDown THEN",
        "            {o} := {o} - rStepDown;",
        "            bMoving := TRUE;",
        "        ELSE",
        "            {o} := 0.0;",
        "        END_IF;"]))}
    ELSE
{per_drive("        {o} := 0.0;")}
    END_IF;
    IF NOT bMoving THEN
        nState := 0;
    END_IF;
ELSIF nState <> 2 THEN
    (* idle or checking: no speed *)
{per_drive("    {o} := 0.0;")}
END_IF;
bBusy := nState = 1;
bDone := nState = 2;
bChecking := nState = 4;
"""


def function_block(sampled: SampledSchedule, name: str = FB_NAME) -> FunctionBlock:
    """The block for ``sampled``: declarations and body, ready to render."""
    idents = iec_identifiers([t.name for t in sampled.tables])
    unit = sampled.unit
    n = sampled.n_steps
    inputs = [
        Var("bStart", "BOOL", comment="rising edge: run the tables from t = 0"),
        Var("bAbort", "BOOL", comment="TRUE: ramp all references to 0 at rDecel (latched)"),
        Var("rCycle_s", "REAL", "0.01", "task cycle time, s"),
        Var("rDecel", "REAL", real_literal(sampled.default_decel()),
            f"abort deceleration, {unit} per s"),
        Var("nCheckPerCall", "DINT", "1000",
            "table values checked per call before a start (all at once if not positive)"),
    ]
    outputs = [Var(i, "REAL",
                   comment=comment_text(f"speed reference of drive '{t.name}', {unit}"))
               for t, i in zip(sampled.tables, idents)]
    outputs += [
        Var("bBusy", "BOOL", comment="running the tables"),
        Var("bDone", "BOOL", comment="tables finished, holding the final speeds"),
        Var("bAborted", "BOOL", comment="aborted: ramping down or stopped"),
        Var("bChecking", "BOOL", comment="checking the tables before a start"),
        Var("nError", "INT", "0", "why the last start was refused or ended: 0 none, 1 "
            f"{FLAG_NAME} not set, 2 checksum differs from {CHECKSUM_NAME}, 3 a table "
            f"value not finite, 4 {FLAG_NAME} cleared while running (ramped down)"),
        Var("rTime_s", "REAL", comment="time since the start, s"),
    ]
    constants = [
        Var("N_LAST", "DINT", str(n), "index of the last sample"),
        Var("N_VALUES", "DINT", str(len(sampled.tables) * (n + 1)), "values in all tables"),
        Var("R_STEP_S", "REAL", real_literal(sampled.dt_s), "sample step, s"),
    ]
    tables = [Var(TABLE_PREFIX + i, "ARRAY",
                  comment=comment_text(f"drive '{t.name}' speed table, {unit}"),
                  values=tuple(real_literal(v, as_real=True) for v in t.values))
              for t, i in zip(sampled.tables, idents)]
    crc = tables_crc32([t.values for t in sampled.tables])
    handover = [
        Var(FLAG_NAME, "BOOL", "TRUE", "the tables are complete (seqopt push clears it "
            "first and sets it last)"),
        Var(CHECKSUM_NAME, "DWORD", f"16#{crc:08X}", "CRC-32 of the tables' REAL values "
            "(seqopt push writes it after the tables)"),
    ]
    state = [
        Var("bStartPrev", "BOOL", comment="bStart in the previous call"),
        Var("nState", "INT", "0", "0 idle, 1 running, 2 holding, 3 aborting"),
        Var("nCycles", "DINT", "0", "calls since the start"),
        Var("nIdx", "DINT", "0", "table interval in use"),
        Var("rFrac", "REAL", comment="position inside the interval, 0..1"),
        Var("rStepDown", "REAL", comment="abort ramp per call"),
        Var("bMoving", "BOOL", comment="a reference is still above 0"),
        Var("nChk", "DINT", "0", "table values checked so far"),
        Var("nChkEnd", "DINT", "0", "values checked by the end of this call"),
        Var("nTab", "DINT", "0", "table of the value in the check"),
        Var("nPos", "DINT", "0", "index of the value in its table"),
        Var("nBit", "INT", "0", "CRC bit step"),
        Var("nExp", "DINT", "0", "biased exponent of the value"),
        Var("rVal", "REAL", comment="value in the check"),
        Var("rAbs", "REAL", comment="its magnitude"),
        Var("rMant", "REAL", comment="its significand as a whole number"),
        Var("dwWord", "DWORD", comment="its IEEE 754 bit pattern"),
        Var("dwCrc", "DWORD", comment="CRC-32 so far"),
    ]
    return FunctionBlock(name=name, header=header_lines(sampled, idents, name), inputs=inputs,
                         outputs=outputs, constants=constants,
                         locals=tables + handover + state,
                         body=_body(idents))


def _declaration(v: Var, n_last: int) -> str:
    """One ``name : TYPE := init; (* comment *)`` line (several for a table)."""
    note = f" (* {v.comment} *)" if v.comment else ""
    if v.type == "ARRAY":
        rows = [", ".join(v.values[i:i + _VALUES_PER_LINE])
                for i in range(0, len(v.values), _VALUES_PER_LINE)]
        init = ",\n        ".join(rows)
        return f"   {note}\n    {v.name} : ARRAY[0..{n_last}] OF REAL := [\n        {init}];"
    init = f" := {v.initial}" if v.initial is not None else ""
    return f"    {v.name} : {v.type}{init};{note}"


def render_st(fb: FunctionBlock) -> str:
    """The block as Structured Text source."""
    n_last = int(next(v.initial for v in fb.constants if v.name == "N_LAST"))
    out = ["(*"] + [f"    {line}" for line in fb.header] + ["*)", f"FUNCTION_BLOCK {fb.name}"]
    for keyword, vars_ in (("VAR_INPUT", fb.inputs), ("VAR_OUTPUT", fb.outputs),
                           ("VAR CONSTANT", fb.constants), ("VAR", fb.locals)):
        out.append(keyword)
        out += [_declaration(v, n_last) for v in vars_]
        out.append("END_VAR")
    out.append(fb.body.rstrip("\n"))
    out.append("END_FUNCTION_BLOCK")
    return "\n".join(out) + "\n"


def to_st(sampled: SampledSchedule, name: str = FB_NAME) -> str:
    """Structured Text of the start block for ``sampled``."""
    return render_st(function_block(sampled, name))
