"""The local executor: long-lived worker processes, each running one case at a time.

When a worker dies (killed, out of memory, a crash in compiled code) its case is recorded as
``crashed`` with the exit code and a fresh worker takes its place. With ``case_time_limit`` a
case running longer is killed and recorded as ``timeout``; the time counts from when the
worker says it starts the case, after its own start-up (imports, the kernels loaded). Workers
ignore SIGINT: the parent stops them on Ctrl-C / SIGTERM; a worker whose parent dies (even by
SIGKILL) ends at once, silently. nhplan's warnings of a case (a mesh that does not resolve)
are sent to the parent, which gives each distinct one once, as a local run would.
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import shutil
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from multiprocessing.connection import wait as mp_wait
from pathlib import Path

from ..exceptions import NhplanWarning, os_error_text
from .case import run_case
from .folder import TMP, publish_case
from .jobs import Ending, Job, OnRows, Row, failure_rows


def run_job(job: Job, out: Path) -> list[Row]:
    """Run one case and publish its folder as ``out/<name>``; never raises for a case's own
    failure."""
    tmp = out / TMP / f"{job.name}-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    rows = run_case(job, tmp)
    try:
        publish_case(out, job, rows, tmp=tmp)
    except OSError as exc:  # a full disk: the case is recorded as failed in the summary
        shutil.rmtree(tmp, ignore_errors=True)
        return failure_rows(job, "error", f"case folder not written: {os_error_text(exc)}")
    return rows


#: what a worker sends when it starts a case (its rows follow)
_STARTED = "started"


def _exit_when_parent_dies() -> None:
    """End this worker process, silently, as soon as its parent is gone."""
    if sys.platform.startswith("linux"):  # the kernel kills us with the parent
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    parent = mp.parent_process()
    if parent is None:
        return

    def watch() -> None:  # portable, and covers a parent that died before the prctl
        mp_wait([parent.sentinel])
        os._exit(1)

    threading.Thread(target=watch, name="nhplan-parent-watch", daemon=True).start()


def _start_up() -> None:
    """What every case needs, loaded before the first one so that its time limit counts the
    case alone: the run's modules and the kernels (from numba's disk cache)."""
    from .. import run  # noqa: F401
    from ..warm_up import warm_up_in_background

    warm_up_in_background().join()


def _worker_main(conn, out: str) -> None:
    """A local worker: run jobs from ``conn`` into ``out`` until told to stop (``None``)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when to stop
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _exit_when_parent_dies()
    _start_up()
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        conn.send(_STARTED)
        with warnings.catch_warnings(record=True) as caught:
            rows = run_job(job, Path(out))
        for w in caught:  # nhplan's to the parent (shown there once), the others here
            if issubclass(w.category, NhplanWarning):
                conn.send(w.message if isinstance(w.message, Warning) else w.category(w.message))
            else:
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        conn.send(rows)


class _Worker:
    """One worker process and the job it runs (None when idle)."""

    def __init__(self, ctx, out: Path):
        parent, child = ctx.Pipe()
        self.conn = parent
        self.process = ctx.Process(target=_worker_main, args=(child, str(out)), daemon=True)
        self.process.start()
        child.close()
        self.job: Job | None = None
        self.started: float | None = None  # when the worker said it started the job
        self.warned: list[Warning] = []  # nhplan's warnings the worker sent, not yet shown

    def give(self, job: Job) -> None:
        self.job = job
        self.started = None
        self.conn.send(job)

    def receive(self, now: float) -> list[Row] | None:
        """The job's rows once sent; notes ``now`` as its start when the worker says so."""
        try:
            while self.conn.poll():
                message = self.conn.recv()
                if isinstance(message, Warning):
                    self.warned.append(message)
                elif message == _STARTED:
                    self.started = now
                else:
                    return message
        except (EOFError, OSError):
            pass
        return None

    def stop(self, kill: bool = False) -> None:
        try:
            if kill:
                self.process.kill()
            else:
                self.conn.send(None)
        except (OSError, BrokenPipeError):
            pass
        self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(timeout=5)
        self.conn.close()


def _record_failure(out: Path, job: Job, status: str, message: str) -> list[Row]:
    """Write the case folder of a case whose worker died or was killed."""
    rows = failure_rows(job, status, message)
    try:
        publish_case(out, job, rows)
    except OSError:  # a full disk: the row still goes into the summary
        pass
    return rows


class ProcessPool:
    """The :class:`~nhplan.batch.jobs.Executor` of local processes (``spawn``) that survives
    dying workers.

    Args:
        workers: processes (at most one per job).
        case_time_limit: kill a case's worker after this many seconds (``timeout``).
    """

    def __init__(self, workers: int, case_time_limit: float | None = None):
        self.workers = workers
        self.case_time_limit = case_time_limit
        self._shown: set[tuple[type, str]] = set()  # the workers' warnings given here

    def _show_warnings(self, w: _Worker) -> None:
        """Give here, once each, the nhplan warnings ``w``'s cases gave (one per robot: their
        text names the URDF), so that the client shows them as a local run does."""
        for message in w.warned:
            key = (type(message), str(message))
            if key not in self._shown:
                self._shown.add(key)
                warnings.warn(message, stacklevel=2)
        w.warned.clear()

    def run(
        self, jobs: Sequence[Job], out: Path, on_rows: OnRows, stop: Callable[[], bool]
    ) -> Ending:
        """Run ``jobs``; interrupted when ``stop()`` turns true or on KeyboardInterrupt."""
        out = out.resolve()
        ctx = mp.get_context("spawn")
        pending = list(jobs)
        pool = [_Worker(ctx, out) for _ in range(min(self.workers, len(pending)))]
        interrupted = False
        stopped: set[str] = set()
        try:
            while True:
                for w in pool:
                    if w.job is None and pending and not stop():
                        w.give(pending.pop(0))
                busy = [w for w in pool if w.job is not None]
                if not busy:
                    break
                if stop():
                    interrupted = True
                    break
                ready = mp_wait([w.conn for w in busy] + [w.process.sentinel for w in busy], 0.2)
                now = time.monotonic()
                for i, w in enumerate(pool):
                    if w.job is not None:
                        pool[i] = self._check(w, ready, now, ctx, out, on_rows)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            for w in pool:
                if interrupted and w.job is not None:
                    stopped.add(w.job.name)
                w.stop(kill=interrupted or w.job is not None)
        return Ending(interrupted, frozenset(stopped))

    def _check(self, w: _Worker, ready, now: float, ctx, out: Path, on_rows: OnRows) -> _Worker:
        """Report ``w``'s case when it is finished, its worker died or it is over the time
        limit; returns the worker to keep (a fresh one in place of a dead or killed one)."""
        job = w.job
        if w.conn in ready:
            rows = w.receive(now)
            self._show_warnings(w)
            if rows is not None:
                w.job = None
                on_rows(job, rows)
                return w
        limit = self.case_time_limit
        if not w.process.is_alive():
            w.process.join(timeout=1)
            code = w.process.exitcode
            on_rows(job, _record_failure(out, job, "crashed", f"worker died (exit code {code})"))
        elif limit is not None and w.started is not None and now - w.started > limit:
            message = f"killed after the case time limit {limit} s"
            on_rows(job, _record_failure(out, job, "timeout", message))
        else:
            return w
        w.stop(kill=True)
        return _Worker(ctx, out)
