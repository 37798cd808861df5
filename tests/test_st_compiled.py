"""The exported function block proven in a real IEC 61131-3 compiler (issue 16).

matiec's ``iec2c`` (the Beremiz compiler, built once into a cache directory by
``../shared/tools/build-matiec.sh``) translates the exported Structured Text into C; gcc
builds it with the harness ``tests/data/plc/harness.c``, which calls the block cycle by
cycle on a PLC clock (``__CURRENT_TIME``, the time the block's TON reads) and prints its
set-points. The set-points are compared with the schedule's profiles, the exported tables
interpolated at the elapsed time, on a steady 10 ms cycle and on a jittery one (5-15 ms
from a seed), for the start, the stop from stop tables and the stop that mirrors the start;
and the block's start / stop / abort behaviour and its table check are run in the compiled
block.

The tolerance (:func:`tolerance`) is the REAL arithmetic's: the block computes in 32-bit
floats, so its time carries a relative rounding of about 6e-8 (enough to move a
reference by that times the largest slope times the elapsed time) and its interpolation a
few roundings of the speed; eight float32 epsilons of both together is above any such
error and three orders below what a timing error of one cycle would give (10 ms times a
slope of 0.4 m/s^2 is 4 mm/s).
"""

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from seqopt.export import render, sample_schedule
from seqopt.export.st import FB_NAME, iec_identifiers, tables_crc32
from seqopt.export.tables import profile_speed
from seqopt.schema.schedule import DriveProfile, Schedule

ROOT = Path(__file__).resolve().parents[1]
HARNESS = ROOT / "tests" / "data" / "plc" / "harness.c"
BUILD_MATIEC = ROOT.parent / "shared" / "tools" / "build-matiec.sh"
MATIEC_DIR = Path(os.environ.get("SEQOPT_MATIEC_DIR", Path.home() / ".cache/seqopt/matiec"))
BUILD_TOOLS = ("gcc", "g++", "bison", "flex", "autoreconf", "make")

EPS32 = float(np.finfo(np.float32).eps)
STEADY_NS = 10_000_000
DT_S = 0.1  # table step: 201 samples a start table, 161 a stop table


def drive(name, T0=0.0, T1=2.0, T2=4.0, Tf=20.0, Ts=20.0, shape="harrison"):
    return DriveProfile(name=name, T0_s=T0, T1_s=T1, T2_s=T2, Tf_s=Tf, Ts_s=Ts,
                        creep_speed_m_s=0.5, speed_m_s=5.0, shape=shape)


def start_schedule():
    return Schedule(strategy="staggered", drives=[
        drive("D1"), drive("D2", 5.635, 7.635, 9.635, 13.113),
        drive("D3", 8.0, 9.0, 11.0, 18.0, shape="nordell")])


def stop_schedule():
    """A sequenced stop of 16 s: D3 first, D1 last (speed at t = start form at Ts - t)."""
    return Schedule(strategy="sequenced stop", kind="stop", drives=[
        drive("D1", 0.0, 1.0, 2.0, 9.0, 16.0), drive("D2", 1.5, 2.5, 3.5, 11.0, 16.0),
        drive("D3", 3.0, 4.0, 5.0, 12.5, 16.0, shape="nordell")])


def mirror_schedule():
    """A start whose drives end at two different Ts: the mirrored stop reads each group
    of tables from its own Ts."""
    return Schedule(strategy="staggered", drives=[
        drive("D1"), drive("D2", 5.635, 7.635, 9.635, 13.113, 15.0), drive("D3", 8.0, 9.0, 11.0,
                                                                         18.0)])


# ------------------------------------------------------------------- the compiler
@pytest.fixture(scope="session")
def matiec() -> Path:
    """matiec's directory (iec2c and lib), built once into the cache when missing."""
    if (MATIEC_DIR / "iec2c").exists() and (MATIEC_DIR / "lib/C/iec_std_lib.h").exists():
        return MATIEC_DIR
    missing = [t for t in BUILD_TOOLS if shutil.which(t) is None]
    if missing or not BUILD_MATIEC.exists():
        pytest.skip(f"cannot build matiec: {'missing ' + ', '.join(missing) if missing else ''}"
                    f"{'' if BUILD_MATIEC.exists() else f'no {BUILD_MATIEC}'}")
    # built beside the cache and moved in whole, so an interrupted build leaves no half
    building = MATIEC_DIR.with_name(f"{MATIEC_DIR.name}.build-{os.getpid()}")
    shutil.rmtree(building, ignore_errors=True)
    subprocess.run(["bash", str(BUILD_MATIEC), str(building)], check=True,
                   capture_output=True, timeout=900)
    shutil.rmtree(MATIEC_DIR, ignore_errors=True)
    MATIEC_DIR.parent.mkdir(parents=True, exist_ok=True)
    os.replace(building, MATIEC_DIR)
    return MATIEC_DIR


def block_io(sampled, fb_type: str, extra_outputs: tuple[str, ...] = ()) -> str:
    """block_io.h for the harness: the block's C names, its outputs (the drives', then
    ``extra_outputs``, more REAL outputs by their ST names) and tables."""
    idents = [i.upper() for i in iec_identifiers([t.name for t in sampled.tables])]
    tables = [f"ATAB_{i}" for i in idents]
    if sampled.stop is not None:
        tables += [f"ASTOP_{i}" for i in idents]
    idents += [name.upper() for name in extra_outputs]
    outs = " ".join(f"case {k}: return fb->{i}.value;" for k, i in enumerate(idents))
    sets = " ".join(f"case {k}: (fb).{t}.value.table[i] = (x); break;"
                    for k, t in enumerate(tables))
    return (f"#define FB_TYPE {fb_type}\n#define FB_INIT {fb_type}_init__\n"
            f"#define FB_BODY {fb_type}_body__\n#define N_OUTPUTS {len(idents)}\n"
            f"static REAL output_of({fb_type} *fb, int k) {{ switch (k) {{ {outs} }} "
            f"return 0; }}\n#define OUTPUT(fb, k) output_of(&(fb), (k))\n"
            f"#define SET_TABLE(fb, k, i, x) switch (k) {{ {sets} }}\n")


def compile_block(sampled, matiec: Path, where: Path,
                  extra_outputs: tuple[str, ...] = ()) -> Path:
    """The exported ST translated by iec2c and built with the harness (printing the
    drives' references, then ``extra_outputs``); the executable."""
    where.mkdir(parents=True, exist_ok=True)
    st = where / "block.st"
    st.write_text(render(sampled, "st"))
    out = where / "c"
    out.mkdir(exist_ok=True)
    r = subprocess.run([str(matiec / "iec2c"), "-f", "-I", str(matiec / "lib"), "-T", str(out),
                        str(st)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    (where / "block_io.h").write_text(block_io(sampled, FB_NAME.upper(), extra_outputs))
    exe = where / "block"
    r = subprocess.run(["gcc", "-O1", "-w", "-I", str(matiec / "lib/C"), "-I", str(out), "-I",
                        str(where), "-o", str(exe), str(HARNESS), "-lm"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    return exe


@dataclass
class Run:
    """What the block printed, one row per call."""

    clock_ns: np.ndarray
    state: np.ndarray
    error: np.ndarray
    busy: np.ndarray
    done: np.ndarray
    stopping: np.ndarray
    stopped: np.ndarray
    aborted: np.ndarray
    checking: np.ndarray
    crc: np.ndarray
    time_s: np.ndarray
    out: np.ndarray  # calls x drives

    def elapsed_s(self, k0: int) -> np.ndarray:
        """Clock time since call ``k0``, s (from whole nanoseconds)."""
        return (self.clock_ns - self.clock_ns[k0]) * 1e-9

    def first(self, mask) -> int:
        """The first call where ``mask`` holds."""
        hits = np.flatnonzero(mask)
        assert hits.size, "never"
        return int(hits[0])


class Script:
    """Commands for the harness; every ``calls`` appends one row per call to the run."""

    def __init__(self):
        self.lines: list[str] = []
        self.n_calls = 0

    def send(self, line: str) -> "Script":
        self.lines.append(line)
        return self

    def inputs(self, start=False, stop=False, abort=False) -> "Script":
        return self.send(f"in {int(start)} {int(stop)} {int(abort)}")

    def calls(self, dts_ns) -> range:
        """One call after each clock step (ns); the rows they give."""
        dts_ns = list(dts_ns)
        self.lines += [f"c {int(d)}" for d in dts_ns]
        rows = range(self.n_calls, self.n_calls + len(dts_ns))
        self.n_calls += len(dts_ns)
        return rows

    def table(self, k: int, values) -> "Script":
        for i, v in enumerate(np.asarray(values, dtype=np.float32)):
            self.send(f"tab {k} {i} {int(v.view(np.uint32)):08x}")
        return self


def run(exe: Path, script: Script) -> Run:
    r = subprocess.run([str(exe)], input="\n".join(script.lines) + "\n", capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    lines = [line.split() for line in r.stdout.splitlines()]
    assert len(lines) == script.n_calls
    rows = np.array(lines, dtype=float)
    col = rows.T
    flags = [c.astype(bool) for c in col[3:9]]
    return Run(np.array([int(line[0]) for line in lines]), col[1].astype(int),
               col[2].astype(int), *flags, col[9].astype(np.int64), col[10], rows[:, 11:])


def cycle_ns(kind: str, n: int, seed: int = 16) -> np.ndarray:
    """``n`` task cycles, ns: ``steady`` 10 ms, or ``jittery`` uniform in 5-15 ms."""
    if kind == "steady":
        return np.full(n, STEADY_NS)
    return np.random.default_rng(seed).integers(5_000_000, 15_000_001, n)


def tables_at(tables, t_s, dt_s=DT_S) -> np.ndarray:
    """The tables (as the REALs the block holds) interpolated at ``t_s``: calls x drives."""
    grid = np.arange(len(tables[0].values)) * dt_s
    return np.column_stack([np.interp(t_s, grid, np.float32(t.values).astype(float))
                            for t in tables])


def tolerance(tables, t_end_s: float) -> float:
    """What the block's REAL arithmetic may differ from the float64 interpolation by (see
    the module doc): eight float32 epsilons of the largest speed plus the largest table
    slope times the longest elapsed time."""
    v_max = max(float(np.max(np.abs(t.values))) for t in tables)
    slope = max(float(np.max(np.abs(np.diff(t.values)))) / DT_S for t in tables)
    return 8 * EPS32 * (v_max + slope * t_end_s)


# ----------------------------------------------------------------------- the blocks
@pytest.fixture(scope="module")
def with_stop(matiec, tmp_path_factory):
    s = sample_schedule(start_schedule(), DT_S, stop=stop_schedule())
    return s, compile_block(s, matiec, tmp_path_factory.mktemp("with_stop"))


@pytest.fixture(scope="module")
def mirrored(matiec, tmp_path_factory):
    s = sample_schedule(mirror_schedule(), DT_S)
    return s, compile_block(s, matiec, tmp_path_factory.mktemp("mirrored"))


def start_and_hold(script: Script, cycles, seconds: float) -> range:
    """A start edge, then calls for ``seconds`` of the clock."""
    script.inputs(start=True)
    n = int(np.searchsorted(np.cumsum(cycles), seconds * 1e9)) + 1
    return script.calls(cycles[:n])


# ---------------------------------------------------------------------- the profiles
@pytest.mark.parametrize("cycle", ["steady", "jittery"])
def test_start_follows_the_profile_at_the_elapsed_time(with_stop, cycle):
    sampled, exe = with_stop
    script = Script()
    cycles = cycle_ns(cycle, 4000)
    start_and_hold(script, cycles, 22.0)
    r = run(exe, script)
    # 1086 values: the check takes two calls at the default 1000 a call, the references 0
    k0 = r.first(r.state == 1)
    assert k0 == 2 - 1 and r.checking[0] and (r.out[0] == 0).all() and r.error[0] == 0
    elapsed = r.elapsed_s(k0)
    want = tables_at(sampled.tables, np.minimum(elapsed, sampled.end_s))
    tol = tolerance(sampled.tables, sampled.end_s)
    err = np.abs(r.out - want).max()
    print(f"{cycle}: {len(r.state)} calls, worst |set-point - table| {err:.3g} "
          f"(tolerance {tol:.3g}) m/s")
    assert err <= tol
    # against the profile itself, within the table's own interpolation error
    prof = np.column_stack([profile_speed(t.drive, np.minimum(elapsed, sampled.end_s))
                            for t in sampled.tables])
    assert np.abs(r.out - prof).max() <= max(t.max_error for t in sampled.tables) + tol
    # running, then holding from the first call at or past the last sample
    k_done = r.first(r.state == 2)
    assert elapsed[k_done] >= sampled.end_s > elapsed[k_done - 1]
    assert r.busy[k0:k_done].all() and not r.busy[k_done:].any() and r.done[k_done:].all()
    assert np.array_equal(r.out[-1], np.float32([t.values[-1] for t in sampled.tables]))
    np.testing.assert_allclose(r.time_s[k0:k_done], elapsed[k0:k_done], rtol=4 * EPS32,
                               atol=1e-9)
    if cycle == "jittery":
        # the test can tell: time from the call count (calls x the mean cycle) is far off
        counted = np.arange(k_done - k0) * cycles.mean() * 1e-9
        assert np.abs(tables_at(sampled.tables, counted) - r.out[k0:k_done]).max() > 100 * tol


@pytest.mark.parametrize("cycle", ["steady", "jittery"])
def test_stop_runs_the_stop_tables_from_holding(with_stop, cycle):
    sampled, exe = with_stop
    stop = sampled.stop
    script = Script()
    cycles = cycle_ns(cycle, 8000, seed=7)
    held = start_and_hold(script, cycles, 21.0)
    script.send("per 100")  # 1086 values: the check takes 11 calls, the belt held meanwhile
    script.inputs(stop=True)
    n = int(np.searchsorted(np.cumsum(cycles[len(held):]), 18e9)) + 1
    rows = script.calls(cycles[len(held):len(held) + n])
    r = run(exe, script)
    final = np.float32([t.values[-1] for t in sampled.tables])
    s = slice(rows.start, None)
    check = r.state[s] == 5
    assert check[:10].all() and not check[10:].any()  # the 11th call checks and stops
    assert r.stopping[s][:10].all() and r.checking[s][:10].all()
    assert (r.out[s][:10] == final).all()  # holding during the check
    k0 = rows.start + r.first(r.state[s] == 6)
    elapsed = r.elapsed_s(k0)
    k_end = r.first((r.state == 0) & (np.arange(len(r.state)) > k0))
    want = tables_at(stop.tables, elapsed[k0:k_end])
    tol = tolerance(stop.tables, stop.end_s)
    err = np.abs(r.out[k0:k_end] - want).max()
    print(f"{cycle}: stop over {k_end - k0} calls, worst |set-point - stop table| {err:.3g} "
          f"(tolerance {tol:.3g}) m/s")
    assert err <= tol
    prof = np.column_stack([profile_speed(t.drive, elapsed[k0:k_end], "stop")
                            for t in stop.tables])
    assert np.abs(r.out[k0:k_end] - prof).max() <= max(t.max_error for t in stop.tables) + tol
    assert elapsed[k_end] >= stop.end_s > elapsed[k_end - 1]
    assert r.stopping[k0:k_end].all() and not r.busy[k0:].any()
    assert (r.out[k_end:] == 0).all() and r.stopped[k_end:].all() and not r.aborted.any()
    assert (r.error == 0).all()


@pytest.mark.parametrize("cycle", ["steady", "jittery"])
def test_stop_without_stop_tables_mirrors_the_start(mirrored, cycle):
    sampled, exe = mirrored
    script = Script()
    cycles = cycle_ns(cycle, 6000, seed=3)
    held = start_and_hold(script, cycles, 20.5)
    script.inputs(stop=True)
    rows = script.calls(cycles[len(held):len(held) + 2600])
    r = run(exe, script)
    k0 = rows.start
    assert r.state[k0] == 6  # the check of 603 values runs in the stop call
    k_end = r.first((r.state == 0) & (np.arange(len(r.state)) > k0))
    elapsed = r.elapsed_s(k0)[k0:k_end]
    # each drive's start table read backwards from its own Ts (D2 ends at 15 s, the rest 20)
    want = np.column_stack([tables_at([t], t.drive.Ts_s - elapsed)[:, 0]
                            for t in sampled.tables])
    tol = tolerance(sampled.tables, sampled.end_s)
    assert np.abs(r.out[k0:k_end] - want).max() <= tol
    # the stop seqopt simulate runs: the start profile mirrored
    prof = np.column_stack([profile_speed(t.drive, elapsed, "stop") for t in sampled.tables])
    assert np.abs(r.out[k0:k_end] - prof).max() <= max(t.max_error for t in sampled.tables) + tol
    assert r.elapsed_s(k0)[k_end] >= sampled.schedule.duration_s > r.elapsed_s(k0)[k_end - 1]
    assert r.stopped[k_end:].all() and (r.out[k_end:] == 0).all()


# ----------------------------------------------------------------------- behaviour
def test_stop_during_a_start_never_speeds_a_drive_up(with_stop):
    sampled, exe = with_stop
    script = Script()
    cycles = cycle_ns("jittery", 6000, seed=11)
    before = start_and_hold(script, cycles, 7.0)  # D1 in its S-curve, D2 ramping, D3 at rest
    script.inputs(stop=True)
    rows = script.calls(cycles[len(before):len(before) + 2000])
    r = run(exe, script)
    k0 = rows.start + 1  # the check takes two calls: the references hold in the first
    assert r.state[k0 - 2] == 1 and r.state[k0 - 1] == 5 and r.state[k0] == 6
    assert (r.out[k0 - 1] == r.out[k0 - 2]).all()
    # each reference: the lower of its value and its stop table, from the stop command
    elapsed = r.elapsed_s(k0)
    table = tables_at(sampled.stop.tables, elapsed)
    ref = r.out[k0 - 1].copy()
    tol = tolerance(sampled.stop.tables, sampled.stop.end_s)
    k_end = r.first((r.state == 0) & (np.arange(len(r.state)) > k0))
    for k in range(k0, k_end):
        ref = np.minimum(ref, table[k])
        assert np.abs(r.out[k] - ref).max() <= tol, k
    assert (np.diff(r.out[k0 - 1:], axis=0) <= tol).all()  # no drive speeds up
    assert r.out[k0 - 1, 2] == 0 and (r.out[k0:, 2] == 0).all()  # D3 had not started
    assert r.stopped[k_end:].all() and (r.out[-1] == 0).all()


def test_abort_during_a_stop_ramps_down_at_rdecel(with_stop):
    sampled, exe = with_stop
    script = Script()
    cycles = cycle_ns("jittery", 6000, seed=5)
    held = start_and_hold(script, cycles, 21.0)
    script.inputs(stop=True)
    stopping = script.calls(cycles[len(held):len(held) + 300])
    script.send("decel 0.5")
    script.inputs(stop=True, abort=True)
    rows = script.calls(cycles[len(held) + 300:len(held) + 1800])
    r = run(exe, script)
    k0 = rows.start
    assert r.state[stopping.stop - 1] == 6 and r.state[k0] == 3 and r.aborted[k0:].all()
    assert not r.stopping[k0:].any()
    at_abort = r.out[k0 - 1]
    elapsed = r.elapsed_s(k0)
    k_end = r.first((r.state == 0) & (np.arange(len(r.state)) > k0))
    want = np.maximum(at_abort[None, :] - 0.5 * elapsed[k0:k_end, None], 0.0)
    assert np.abs(r.out[k0:k_end] - want).max() <= 1e-4  # a sum of REAL steps
    assert (r.out[k_end:] == 0).all() and not r.stopped.any()
    assert elapsed[k_end] == pytest.approx(at_abort.max() / 0.5, abs=0.016)


def test_start_during_a_stop_and_a_held_stop_are_ignored(with_stop):
    sampled, exe = with_stop
    script = Script()
    cycles = cycle_ns("steady", 6000)
    held = start_and_hold(script, cycles, 21.0)
    script.inputs(stop=True)
    script.calls(cycles[:100])
    script.inputs()  # stop released, then a start edge while stopping
    script.calls(cycles[:1])
    script.inputs(start=True)
    during = script.calls(cycles[:1700])  # to the end of the 16 s stop
    script.inputs(stop=True)
    script.calls(cycles[:1])
    script.inputs(start=True, stop=True)  # a start edge while bStop is held
    vetoed = script.calls(cycles[:5])
    script.inputs()
    script.calls(cycles[:1])
    script.inputs(start=True)
    restart = script.calls(cycles[:3])
    r = run(exe, script)
    assert (r.state[during][:1400] == 6).all() and r.state[during][-1] == 0
    assert r.stopped[during][-1] and not r.busy[during].any()
    assert (r.state[vetoed] == 0).all() and (r.out[vetoed] == 0).all()
    assert list(r.state[restart]) == [4, 1, 1] and not r.stopped[restart].any()
    assert len(held) > 0


def test_stop_during_the_check_cancels_the_start(with_stop):
    sampled, exe = with_stop
    script = Script().send("per 100")
    script.inputs(start=True)
    first = script.calls([STEADY_NS] * 3)
    script.inputs(start=True, stop=True)
    after = script.calls([STEADY_NS] * 3)
    r = run(exe, script)
    assert (r.state[first] == 4).all() and r.checking[first].all() and not r.busy.any()
    assert (r.state[after] == 0).all() and (r.out == 0).all() and (r.error == 0).all()


def test_corrupted_table_refuses_the_start(with_stop):
    sampled, exe = with_stop
    bad = np.float32(sampled.stop.tables[1].values).copy()
    bad[40] += np.float32(0.25)  # one value of D2's stop table, the checksum left alone
    script = Script().table(4, bad)
    script.inputs(start=True)
    rows = script.calls([STEADY_NS] * 20)
    r = run(exe, script)
    assert r.checking[0] and r.error[0] == 0  # the first of two calls of the check
    assert (r.error[rows][1:] == 2).all() and (r.state[rows][1:] == 0).all()
    assert not (r.busy | r.done | r.stopping).any() and (r.out == 0).all()
    good = tables_crc32([t.values for t in sampled.handover_tables])
    assert r.crc[1] != good and r.crc[1] == tables_crc32(
        [t.values for t in sampled.tables] + [sampled.stop.tables[0].values, bad,
                                              sampled.stop.tables[2].values])


def test_stop_tables_corrupted_while_running_ramp_down(with_stop):
    sampled, exe = with_stop
    script = Script()
    cycles = cycle_ns("steady", 6000)
    held = start_and_hold(script, cycles, 21.0)
    script.table(3, np.zeros(len(sampled.stop.tables[0].values)))  # a stray write
    script.inputs(stop=True)
    rows = script.calls(cycles[:2500])
    r = run(exe, script)
    k0 = rows.start + 1  # the second call of the check finds it
    assert r.done[k0 - 2] and r.state[k0 - 1] == 5
    assert r.error[k0] == 2 and r.state[k0] == 3 and r.aborted[k0]
    assert r.out[k0].max() == pytest.approx(5.0, abs=0.01)  # ramping, not dropped
    assert r.state[-1] == 0 and (r.out[-1] == 0).all() and not r.stopped.any()
    assert len(held) > 0


@pytest.mark.parametrize("when, code", [("during", 4), ("before", 1)])
def test_flag_cleared_at_a_stop_ramps_down(with_stop, when, code):
    sampled, exe = with_stop
    script = Script()
    cycles = cycle_ns("steady", 6000)
    start_and_hold(script, cycles, 21.0)
    if when == "before":
        script.send("flag 0")  # a push under way when the stop comes
    script.inputs(stop=True)
    stopping = script.calls(cycles[:200])
    if when == "during":
        script.send("flag 0")
    rows = script.calls(cycles[:2500])
    r = run(exe, script)
    k = stopping.start if when == "before" else rows.start
    assert r.state[k] == 3 and r.error[k] == code and r.aborted[k]
    if when == "during":
        assert (r.state[stopping][1:] == 6).all()
    assert r.state[-1] == 0 and (r.out[-1] == 0).all()


# ---------------------------------------------------------------------- share settings
def test_share_settings_compile_and_hold_their_values(matiec, tmp_path):
    """Exported with the controlled downhill model, the block carries its drives' share
    settings as REAL outputs: matiec compiles it, the start runs its tables as without
    them, and every share output holds its exported value (as a REAL) on every call."""
    from seqopt.export.st import sharing_parameters
    from seqopt.schema import load_model
    from seqopt.schema.schedule import concurrent_schedule

    model = load_model("example_downhill_controlled")
    sampled = sample_schedule(concurrent_schedule(model), 1.0, model=model)
    params = sharing_parameters(sampled)
    assert len(params) == 10
    exe = compile_block(sampled, matiec, tmp_path, tuple(q.name for q in params))
    script = Script()
    cycles = cycle_ns("steady", 4300)
    start_and_hold(script, cycles, 42.0)
    r = run(exe, script)
    n = len(sampled.tables)
    shares = r.out[:, n:]
    assert shares.shape[1] == len(params)
    assert np.array_equal(np.float32(shares), np.tile(np.float32([q.value for q in params]),
                                          (len(r.out), 1)))
    k0 = r.first(r.state == 1)
    elapsed = r.elapsed_s(k0)
    want = tables_at(sampled.tables, np.minimum(elapsed, sampled.end_s), 1.0)
    assert np.abs(r.out[:, :n] - want)[k0:].max() <= tolerance(sampled.tables, sampled.end_s)
