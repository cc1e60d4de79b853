"""``run_batch``: the cases of a batch still to run, an executor that runs them, the summary."""

from __future__ import annotations

import contextlib
import functools
import os
import shutil
import signal
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..atomic import folder_lock, mark_complete, mark_incomplete
from ..config import BatchConfig
from ..exceptions import NhplanError
from .folder import TMP, case_changed, load_case_rows, write_summary
from .jobs import DONE_STATUSES, Ending, Executor, Job, Row
from .local import ProcessPool
from .progress import BatchReport


@dataclass(frozen=True)
class Summary:
    """The rows of ``summary.json`` (batch order) and whether the batch was interrupted."""

    rows: list[dict]
    interrupted: bool = False


def _jobs_to_run(batch: BatchConfig, out: Path, force: bool) -> tuple[list[Job], int, int]:
    """The jobs of the cases not yet done (all with ``force``), how many are skipped and how
    many of those to run hold the results of another run (the batch was edited since)."""
    jobs = []
    skipped = changed = 0
    for case in batch.cases:
        job = Job.for_case(batch, case)
        rows = None if force else load_case_rows(out, case.name, job.digest)
        if rows is not None and all(r.get("status") in DONE_STATUSES for r in rows):
            skipped += 1
            continue
        changed += case_changed(out, job)
        jobs.append(job)
    return jobs, skipped, changed


def _executor(scheduler, workers: int | None, case_time_limit: float | None) -> Executor:
    """The Dask executor with ``scheduler``, else the local process pool."""
    if scheduler is None:
        return ProcessPool(workers or os.cpu_count() or 1, case_time_limit)
    try:
        from .cluster import DaskExecutor
    except ImportError as exc:
        raise NhplanError(
            "--scheduler: expected dask.distributed to be installed "
            f"(pip install 'nhplan[dask]'; {exc})"
        ) from None
    return DaskExecutor(scheduler, case_time_limit)


class _Stop:
    """Set by SIGINT / SIGTERM while :meth:`on_signals` is active: the batch then stops."""

    def __init__(self):
        self.flag = False

    def __call__(self) -> bool:
        return self.flag

    def _set(self, signum, frame) -> None:
        self.flag = True

    @contextlib.contextmanager
    def on_signals(self):
        old_handlers = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                old_handlers[sig] = signal.signal(sig, self._set)
            except ValueError:  # not in the main thread
                pass
        try:
            yield self
        finally:
            for sig, h in old_handlers.items():
                signal.signal(sig, h)


def _pending_message(was_running: bool, scheduler_lost: bool) -> str:
    if was_running:
        return "stopped while running (interrupted); runs again on resume"
    return "not run (the scheduler went away)" if scheduler_lost else "not run (interrupted)"


def _summary_rows(batch: BatchConfig, out: Path, ending: Ending) -> list[dict]:
    """Every case's rows as published, in batch order; a case without them is ``pending``."""
    rows: list[dict] = []
    for case in batch.cases:
        case_rows = load_case_rows(out, case.name, Job.for_case(batch, case).digest)
        if case_rows is None:
            message = _pending_message(case.name in ending.stopped, ending.lost is not None)
            case_rows = [Row.of(case, status="pending", message=message).as_dict()]
        rows.extend(case_rows)
    return rows


def _with_counts(lost: NhplanError, rows: list[dict]) -> NhplanError:
    """``lost`` again, its message ending with the summary's counts of each status."""
    counts: dict[str, int] = {}
    for row in rows:
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    told = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    return type(lost)(f"{lost} (summary: {told})")


def run_batch(
    batch: BatchConfig,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler=None,
    force: bool = False,
    progress: Callable[[str], None] | None = None,
    case_time_limit: float | None = None,
    progress_line: bool = False,
) -> Summary:
    """Run every case of ``batch`` under ``out_dir`` and write the summary.

    The folder is locked while the batch runs (a second batch into it is refused) and holds
    ``INCOMPLETE`` until every case has its rows in the summary. A case whose resolved run
    changed since its folder was written (the batch file or its base edited) runs again.

    Args:
        batch: from :func:`nhplan.config.load_batch`.
        out_dir: the batch folder.
        workers: local processes (default ``os.cpu_count()``); ignored with ``scheduler``.
        scheduler: a Dask scheduler address (``"tcp://host:8786"``) or a ``Cluster`` object.
        force: rerun cases already done.
        progress: ``progress(line)`` for human-readable progress (a line per case).
        case_time_limit: stop a case after this many seconds (``timeout``): local processes
            are killed; on a cluster a plan stops between two iterations, and a case that does
            not stop is abandoned and its worker restarted.
        progress_line: instead of a line per finished case, one live line on stderr (done,
            failed, total, rate, ETA; ``tqdm``), with the failed cases printed above it.

    Returns:
        The :class:`Summary` (also written as ``summary.csv`` / ``summary.json``).

    Raises:
        FolderBusy: another process holds ``out_dir`` (an :class:`~nhplan.NhplanError`).
        SchedulerLost: the Dask scheduler went away (an :class:`~nhplan.NhplanError`); the
            summary of what finished is written first.
    """
    out = Path(out_dir)
    with folder_lock(out):
        mark_incomplete(out, f"the batch {batch.name!r}")
        executor = functools.partial(_executor, scheduler, workers, case_time_limit)
        summary = _run_locked(batch, out, executor, force, progress, progress_line)
        if not any(r["status"] == "pending" for r in summary.rows):
            mark_complete(out)
    return summary


def _run_locked(
    batch, out: Path, executor: Callable[[], Executor], force, progress, progress_line
) -> Summary:
    """:func:`run_batch` in its locked folder."""
    shutil.rmtree(out / TMP, ignore_errors=True)  # leftovers of an interrupted batch
    jobs, skipped, changed = _jobs_to_run(batch, out, force)
    total = len(batch.cases)
    report = BatchReport(batch.name, total, skipped, progress, live=bool(progress_line and jobs))
    if skipped:
        report.say(f"{skipped} of {total} cases already done (use --force to rerun them)")
    if changed:
        report.say(f"{changed} of {total} cases changed since they ran: running them again")
    stop = _Stop()
    ending = Ending(False)
    try:
        with stop.on_signals():
            if jobs:
                ending = executor().run(jobs, out, report.case, stop)
    finally:
        shutil.rmtree(out / TMP, ignore_errors=True)
        report.close()
    interrupted = ending.interrupted or stop.flag
    rows = _summary_rows(batch, out, ending)
    write_summary(out, rows)
    if ending.lost is not None:
        raise _with_counts(ending.lost, rows) from None
    if interrupted:
        report.say("interrupted: finished cases are kept; run the batch again to resume")
    return Summary(rows, interrupted)
