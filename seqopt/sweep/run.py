"""Running a sweep on ``dask.distributed``, persisting each point as it finishes.

The client submits one task per point not yet done to a ``LocalCluster`` of worker
processes with one thread each (CasADi's solvers are not to be shared between threads)
or to an existing scheduler, and writes each record as it arrives to ``DIR/points/``,
one small JSON file per point, written atomically (:func:`seqopt.io.write_set`). A rerun
of the same sweep into the same folder reads them back and submits only the rest, so an
interrupted sweep resumes where it stopped; ``DIR/points/sweep.json`` holds the sweep's
digest, and a folder that holds another sweep's points is refused. A robustness sweep's
schedule (a strategy made on the base model, or an optimum) is one task before the
points, persisted alike (``DIR/points/schedule.json``).
"""

from __future__ import annotations

import json
import logging
import os
import signal
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from seqopt.errors import InputError
from seqopt.io import Interrupted, handle_interrupts
from seqopt.sweep.load import LoadedSweep

POINTS_DIR = "points"
SWEEP_FILE = "sweep.json"
SCHEDULE_FILE = "schedule.json"


def _point_file(index: int) -> str:
    return f"{index:06d}.json"


class PointStore:
    """The finished points of a sweep in ``DIR/points/``: one JSON record per point."""

    def __init__(self, out_dir, loaded: LoadedSweep):
        self.dir = Path(out_dir) / POINTS_DIR
        self.digest = loaded.spec.digest
        self.count = len(loaded.points)

    def open(self) -> None:
        """Check that the folder holds no other sweep's points; mark it as this sweep's."""
        from seqopt.io import json_bytes, write_set

        mark = self.dir / SWEEP_FILE
        if mark.is_file():
            try:
                held = json.loads(mark.read_text()).get("digest")
            except (OSError, ValueError, AttributeError):
                held = None
            if held != self.digest:
                raise InputError(str(self.dir.parent), "--out",
                                 f"holds the points of another sweep (or of other input "
                                 f"files) in {self.dir}; give another folder or remove it")
            return
        write_set(self.dir, {SWEEP_FILE: json_bytes({"digest": self.digest,
                                                     "points": self.count})})

    def finished(self) -> dict[int, dict]:
        """The records of this sweep's finished points, by index (an unreadable file or
        one of another digest counts as not finished)."""
        out = {}
        if not self.dir.is_dir():
            return out
        for f in self.dir.glob("[0-9]*.json"):
            try:
                rec = json.loads(f.read_text())
            except (OSError, ValueError):
                continue
            if isinstance(rec, dict) and rec.get("digest") == self.digest \
                    and f.name == _point_file(rec.get("point", -1)):
                out[rec["point"]] = rec
        return out

    def save(self, rec: dict, name: str | None = None) -> None:
        from seqopt.io import json_bytes, write_set

        write_set(self.dir, {name or _point_file(rec["point"]): json_bytes(rec)})

    def schedule(self) -> dict | None:
        f = self.dir / SCHEDULE_FILE
        try:
            rec = json.loads(f.read_text())
        except (OSError, ValueError):
            return None
        return rec if isinstance(rec, dict) and rec.get("digest") == self.digest else None


@dataclass
class SweepOutcome:
    """The records of every point (in point order), the robustness schedule's record,
    how many points this run computed and how many it found done."""

    records: list[dict]
    schedule: dict | None
    computed: int
    resumed: int
    wall_time_s: float
    workers: int


class SweepInterrupted(Exception):
    """SIGINT or SIGTERM during a sweep: the points finished so far are saved."""

    def __init__(self, signum: int, saved: int, total: int, where: Path):
        self.signum, self.saved, self.total, self.where = signum, saved, total, where
        super().__init__(signum)


@contextmanager
def _sigint_ignored():
    """SIGINT ignored inside the block (in the main thread; elsewhere nothing changes).

    Processes started meanwhile inherit the ignored signal, so that a Ctrl-C, which the
    terminal sends to the whole process group, reaches the client alone: the client
    stops the sweep and closes the cluster, and the workers print no traceback."""
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


# Dask settings of the local cluster's processes (workers, nannies, scheduler). A point
# runs on the worker's task thread while the worker's event loop thread wakes for its
# periodic callbacks; every wake-up takes the GIL (and, on a busy machine, can hold it
# while the system runs something else). With Dask's defaults a worker wakes about 65
# times a second (the event-loop tick every 20 ms, the memory monitor every 100 ms, the
# system monitor every 500 ms, ...), and its other threads used about 2 % of a core beside
# a busy point (0.34-0.41 s of CPU in an 18 s sweep); with these, about 5 times a second
# and 0.12 s. The statistical profiler samples every thread's stack each 10 ms: about 8 %
# of a point's time, for a dashboard nobody looks at here.
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",        # event-loop health check (default 20ms)
    "distributed.admin.system-monitor.interval": "5s",  # CPU/memory/IO samples (500ms)
    "distributed.admin.system-monitor.gil.enabled": False,  # GIL sampling (with gilknocker)
    "distributed.worker.memory.monitor-interval": "1s",  # memory limits (100ms)
}


@contextmanager
def local_cluster(workers: int | None = None):
    """A ``LocalCluster`` of ``workers`` worker processes (default: the machine's cores)
    with one thread each, SIGINT ignored (see :func:`_sigint_ignored`), Dask's settings
    :data:`LOCAL_CLUSTER_CONFIG` (no statistical profiler, fewer wake-ups) and glibc's own
    memory-trim threshold, closed after the block."""
    import dask
    from distributed import LocalCluster

    n = workers or os.cpu_count() or 1
    # The nanny's MALLOC_TRIM_THRESHOLD_ (64 KiB) fixes glibc's thresholds, so that every
    # array of a simulation above them is mapped and unmapped anew: a point ran about 20 %
    # slower with it; the workers keep glibc's own, adaptive thresholds instead
    environ = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()
               if k != "MALLOC_TRIM_THRESHOLD_"}
    with _sigint_ignored(), dask.config.set({**LOCAL_CLUSTER_CONFIG,
                                             "distributed.nanny.pre-spawn-environ": environ}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR)
    try:
        yield cluster
    finally:
        cluster.close()


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None,
                connect_timeout_s: float = 20.0):
    """A ``distributed.Client``: of the scheduler at ``scheduler`` (an address such as
    ``tcp://host:8786``, given up after ``connect_timeout_s``), else of a new
    :func:`local_cluster` of ``workers`` processes, closed after the block."""
    from distributed import Client

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=f"{connect_timeout_s}s")
        except (OSError, TimeoutError, ValueError) as exc:
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise InputError("", "--scheduler", f"cannot connect to '{scheduler}' "
                                                f"({reason})") from None
        try:
            yield client
        finally:
            client.close()
        return
    with local_cluster(workers) as cluster, Client(cluster) as client:
        yield client


def _failed(index: int, values: dict, digest: str, exc: BaseException) -> dict:
    """The record of a point whose task did not return (its worker died, ...)."""
    text = " ".join(str(exc).split())
    return {"point": index, "digest": digest, "values": values, "worker": None,
            "status": "failed", "error": f"{type(exc).__name__}: {text}"[:2000],
            "metrics": {}, "compile_time_s": 0.0, "compiled": 0, "wall_time_s": None}


def run_sweep(loaded: LoadedSweep, out_dir, *, scheduler: str | None = None,
              workers: int | None = None, progress: bool = True,
              retry_failed: bool = False, connect_timeout_s: float = 20.0) -> SweepOutcome:
    """Run every point of ``loaded`` not yet finished in ``out_dir`` (see the module
    docstring and :func:`dask_client`); with ``retry_failed`` the points that failed
    before run again.

    Raises :class:`SweepInterrupted` on SIGINT or SIGTERM, with the finished points
    saved."""
    from distributed import as_completed

    from seqopt.sweep.worker import evaluate_point, reference_schedule

    t0 = time.perf_counter()
    store = PointStore(out_dir, loaded)
    store.open()
    done = store.finished()
    if retry_failed:
        done = {i: r for i, r in done.items() if r["status"] != "failed"}
    resumed = len(done)
    todo = [i for i in range(len(loaded.points)) if i not in done]
    spec = loaded.spec
    robust = spec.sweep.task.kind == "robustness"
    schedule_rec = store.schedule() if robust else None
    if retry_failed and schedule_rec is not None and "error" in schedule_rec:
        schedule_rec = None
    computed = 0
    with handle_interrupts():  # SIGINT and SIGTERM raise Interrupted in the block
        try:
            with dask_client(scheduler, workers, connect_timeout_s) as client, \
                    _Progress(progress, len(loaded.points), resumed) as bar:
                n_workers = len(client.scheduler_info().get("workers", {}))
                spec_f = client.scatter(spec, broadcast=True, hash=False)
                if robust and schedule_rec is None:
                    bar.status("making the schedule every point runs")
                    fut = client.submit(reference_schedule, spec_f, pure=False,
                                        key=f"seqopt-schedule-{spec.digest[:16]}")
                    try:
                        schedule_rec = fut.result()
                    except Exception as exc:  # noqa: BLE001 - recorded, reported
                        text = " ".join(str(exc).split())
                        schedule_rec = {"digest": spec.digest,
                                        "error": f"{type(exc).__name__}: {text}"[:2000]}
                    store.save(schedule_rec, SCHEDULE_FILE)
                if robust and "error" in schedule_rec:
                    from seqopt.errors import ComputationError

                    raise ComputationError(f"the schedule of the robustness sweep could not "
                                           f"be made: {schedule_rec['error']} (run again "
                                           f"with --retry-failed to try again)")
                sched_doc = schedule_rec["schedule"] if robust else None
                futures = {}
                for i in todo:
                    f = client.submit(evaluate_point, spec_f, i, loaded.points[i], sched_doc,
                                      pure=False, key=f"seqopt-point-{spec.digest[:16]}-{i}")
                    futures[f] = i
                bar.status("")
                for f in as_completed(futures):
                    i = futures[f]
                    try:
                        rec = f.result()
                    except Exception as exc:  # noqa: BLE001 - a lost point is recorded
                        rec = _failed(i, loaded.points[i], spec.digest, exc)
                    store.save(rec)
                    done[i] = rec
                    computed += 1
                    bar.advance(rec["status"])
        except Interrupted as sig:
            raise SweepInterrupted(sig.signum, len(store.finished()), len(loaded.points),
                                   store.dir) from None
    records = [done[i] for i in range(len(loaded.points))]
    return SweepOutcome(records=records, schedule=schedule_rec, computed=computed,
                        resumed=resumed, wall_time_s=time.perf_counter() - t0,
                        workers=n_workers)


class _Progress:
    """A rich progress bar on stderr (points done, failed, elapsed, remaining), or
    nothing."""

    def __init__(self, show: bool, total: int, done: int):
        self.show, self.total, self.done, self.failed = show, total, done, 0

    def __enter__(self):
        if self.show:
            from rich.console import Console
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                       TimeElapsedColumn, TimeRemainingColumn)

            self._bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                 MofNCompleteColumn(), TextColumn("{task.fields[note]}"),
                                 TimeElapsedColumn(), TimeRemainingColumn(),
                                 console=Console(stderr=True))
            self._bar.__enter__()
            self._task = self._bar.add_task("sweep", total=self.total, completed=self.done,
                                            note="starting the workers")
        return self

    def status(self, text: str) -> None:
        if self.show:
            self._bar.update(self._task, note=text)

    def advance(self, status: str) -> None:
        self.failed += status != "ok"
        if self.show:
            note = f"{self.failed} not ok" if self.failed else ""
            self._bar.update(self._task, advance=1, note=note)

    def __exit__(self, *exc):
        if self.show:
            self._bar.__exit__(*exc)
        return False
