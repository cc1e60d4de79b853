r"""``nhplan batch``: many runs from one base, in local processes or on a Dask cluster.

Each case runs in its own folder ``DIR/<case>/`` (a stable name from its index and overrides,
e.g. ``0003_goal=1,0.5,-1.5708``) holding the files of SPEC sec. 4 and ``case.json`` (its rows
of the summary). A case is written into ``DIR/.tmp/`` and renamed into place only when it is
complete, so an interrupted batch never leaves a half-written case; the rerun removes the
leftovers and runs what is missing. Cases already finished (``converged``, ``not_converged``,
``done``, ``incomplete`` -- an immobilization stopped at a singular configuration) are skipped
unless ``force``; failed ones (``invalid``, ``error``, ``crashed``,
``timeout``) are run again.

Local execution uses long-lived worker processes, each running one case at a time; when a
worker dies (killed, out of memory, a crash in compiled code) its case is recorded as
``crashed`` with the exit code and a fresh worker takes its place. With ``case_time_limit`` a
case running longer is killed and recorded as ``timeout``. Workers ignore SIGINT: the parent
stops them on Ctrl-C / SIGTERM, writes the summary of what finished and returns.

``DIR/summary.csv`` and ``DIR/summary.json`` list one row per case and inverse: ``case``,
``index``, ``overrides``, ``inverse``, ``status``, ``converged``, ``iterations``, ``error``,
``max_drift``, ``wall_time_s``, ``message``.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import math
import multiprocessing as mp
import os
import shutil
import signal
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import wait as mp_wait
from pathlib import Path

from .atomic import write_json, write_text
from .config import BatchConfig

log = logging.getLogger(__name__)

FIELDS = (
    "case",
    "index",
    "overrides",
    "inverse",
    "status",
    "converged",
    "iterations",
    "error",
    "max_drift",
    "wall_time_s",
    "message",
)
DONE_STATUSES = ("converged", "not_converged", "done", "incomplete")
TMP = ".tmp"


@dataclass(frozen=True)
class Summary:
    """The rows of ``summary.json`` (batch order) and whether the batch was interrupted."""

    rows: list[dict]
    interrupted: bool = False


# ---------------------------------------------------------------------------------------------
# One case (runs in a worker)
# ---------------------------------------------------------------------------------------------
def json_safe(value):
    """``value`` with non-finite floats as text (``"nan"``, ``"inf"``), for strict JSON: a
    case's overrides may hold the very values that make it invalid."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return repr(value)


def _row(job: dict, **kw) -> dict:
    row = dict.fromkeys(FIELDS)
    row.update(case=job["name"], index=job["index"], overrides=json_safe(job["overrides"]))
    row.update(kw)
    return row


def failure_rows(job: dict, status: str, message: str, wall: float | None = None) -> list[dict]:
    """The single row recorded for a case that did not produce results."""
    return [_row(job, status=status, converged=False, message=message, wall_time_s=wall)]


def _publish(tmp: Path, final: Path) -> None:
    """Move a complete case folder into place (replacing an older one)."""
    if final.exists():
        trash = final.parent / TMP / f"old-{final.name}-{os.getpid()}"
        os.replace(final, trash)
        shutil.rmtree(trash, ignore_errors=True)
    os.replace(tmp, final)


def run_job(job: dict) -> list[dict]:
    """Run one case and publish its folder; never raises for a case's own failure.

    ``job`` holds ``index``, ``name``, ``overrides``, ``data`` (the merged run mapping),
    ``base_dir``, ``source`` and ``out_dir``.
    """
    from .config import parse_run
    from .exceptions import ConfigError, NhplanError
    from .run import execute_run

    out = Path(job["out_dir"])
    tmp = out / TMP / f"{job['name']}-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    start = time.perf_counter()
    try:
        config = parse_run(job["data"], source=job["source"], base_dir=job["base_dir"])
        outcomes = execute_run(config, tmp)
    except NhplanError as exc:
        status = "invalid" if isinstance(exc, ConfigError) else "error"
        rows = failure_rows(job, status, " ".join(str(exc).split()), time.perf_counter() - start)
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
    except Exception as exc:  # a case that raises is recorded; the others go on
        log.debug("case %s raised:\n%s", job["name"], traceback.format_exc())
        rows = failure_rows(
            job, "error", f"{type(exc).__name__}: {exc}", time.perf_counter() - start
        )
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
    else:
        rows = []
        for o in outcomes:
            rec = o.record
            if rec["task"] == "plan":
                status = "converged" if rec["converged"] else "not_converged"
                rows.append(
                    _row(
                        job,
                        inverse=o.inverse,
                        status=status,
                        converged=rec["converged"],
                        iterations=rec["iterations"],
                        error=rec["error"],
                        wall_time_s=rec["wall_time_s"],
                        message=o.reason,
                    )
                )
            else:
                rows.append(
                    _row(
                        job,
                        inverse=o.inverse,
                        status="done" if o.completed else "incomplete",
                        max_drift=rec["max_drift"],
                        wall_time_s=rec["wall_time_s"],
                        message="" if o.completed else o.reason,
                    )
                )
    write_json(tmp / "case.json", {"rows": rows})
    _publish(tmp, out / job["name"])
    return rows


def _worker_main(conn) -> None:
    """A local worker: run jobs from ``conn`` until told to stop (``None``)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when to stop
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        conn.send(run_job(job))


# ---------------------------------------------------------------------------------------------
# Local process pool that survives dying workers
# ---------------------------------------------------------------------------------------------
class _Worker:
    def __init__(self, ctx):
        parent, child = ctx.Pipe()
        self.conn = parent
        self.process = ctx.Process(target=_worker_main, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.job: dict | None = None
        self.started = 0.0

    def give(self, job: dict) -> None:
        self.job = job
        self.started = time.monotonic()
        self.conn.send(job)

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


def _run_local(jobs, workers, on_rows, case_time_limit, stop_flag) -> bool:
    """Run ``jobs``; returns True when interrupted."""
    ctx = mp.get_context("spawn")
    pending = list(jobs)
    pool = [_Worker(ctx) for _ in range(min(workers, len(pending)))]
    interrupted = False
    try:
        while True:
            for w in pool:
                if w.job is None and pending and not stop_flag():
                    w.give(pending.pop(0))
            busy = [w for w in pool if w.job is not None]
            if not busy:
                break
            if stop_flag():
                interrupted = True
                break
            ready = mp_wait([w.conn for w in busy] + [w.process.sentinel for w in busy], 0.2)
            now = time.monotonic()
            for i, w in enumerate(pool):
                if w.job is None:
                    continue
                job = w.job
                if w.conn in ready:
                    try:
                        rows = w.conn.recv()
                    except (EOFError, OSError):
                        rows = None
                    if rows is not None:
                        w.job = None
                        on_rows(job, rows)
                        continue
                if not w.process.is_alive():
                    w.process.join(timeout=1)
                    code = w.process.exitcode
                    on_rows(job, _record_failure(job, "crashed", f"worker died (exit code {code})"))
                    w.stop(kill=True)
                    pool[i] = _Worker(ctx)
                elif case_time_limit is not None and now - w.started > case_time_limit:
                    on_rows(
                        job,
                        _record_failure(
                            job, "timeout", f"killed after the case time limit {case_time_limit} s"
                        ),
                    )
                    w.stop(kill=True)
                    pool[i] = _Worker(ctx)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        for w in pool:
            w.stop(kill=interrupted or w.job is not None)
    return interrupted


def _record_failure(job: dict, status: str, message: str) -> list[dict]:
    """Write the case folder of a case whose worker died or was killed."""
    rows = failure_rows(job, status, message)
    out = Path(job["out_dir"])
    tmp = out / TMP / f"{job['name']}-parent"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    write_json(tmp / "case.json", {"rows": rows})
    _publish(tmp, out / job["name"])
    return rows


def _run_dask(jobs, scheduler, on_rows, stop_flag) -> bool:
    try:
        from dask.distributed import Client, as_completed
    except ImportError as exc:
        from .exceptions import NhplanError

        raise NhplanError(
            "--scheduler: expected dask.distributed to be installed (pip install 'nhplan[dask]')"
        ) from exc
    from .exceptions import NhplanError

    try:
        client = Client(scheduler, timeout=10) if isinstance(scheduler, str) else Client(scheduler)
    except (OSError, TimeoutError) as exc:
        raise NhplanError(f"--scheduler: cannot connect to {scheduler!r} ({exc})") from None
    interrupted = False
    try:
        futures = {}
        for job in jobs:
            fut = client.submit(
                run_job, job, key=f"nhplan-{job['name']}-{time.time_ns()}", pure=False
            )
            futures[fut] = job
        try:
            for fut in as_completed(futures):
                job = futures[fut]
                try:
                    rows = fut.result()
                except Exception as exc:  # KilledWorker and friends
                    rows = _record_failure(job, "crashed", f"{type(exc).__name__}: {exc}")
                on_rows(job, rows)
                if stop_flag():
                    interrupted = True
                    break
        except KeyboardInterrupt:
            interrupted = True
        if interrupted:
            client.cancel(list(futures))
    finally:
        client.close()
    return interrupted


# ---------------------------------------------------------------------------------------------
def load_case_rows(out: Path, name: str) -> list[dict] | None:
    path = out / name / "case.json"
    try:
        return json.loads(path.read_text(encoding="utf-8"))["rows"]
    except (OSError, ValueError, KeyError):
        return None


def _csv_value(v):
    if isinstance(v, dict | list):
        return json.dumps(v, sort_keys=True)
    return "" if v is None else v


def write_summary(out: Path, rows: list[dict]) -> None:
    """``summary.json`` and ``summary.csv``, atomically."""
    write_json(out / "summary.json", {"rows": rows})
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _csv_value(r.get(k)) for k in FIELDS})
    write_text(out / "summary.csv", buf.getvalue())


def run_batch(
    batch: BatchConfig,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler=None,
    force: bool = False,
    progress: Callable[[str], None] | None = None,
    case_time_limit: float | None = None,
) -> Summary:
    """Run every case of ``batch`` under ``out_dir`` and write the summary.

    Args:
        batch: from :func:`nhplan.config.load_batch`.
        out_dir: the batch folder.
        workers: local processes (default ``os.cpu_count()``); ignored with ``scheduler``.
        scheduler: a Dask scheduler address (``"tcp://host:8786"``) or a ``Cluster`` object.
        force: rerun cases already done.
        progress: ``progress(line)`` for human-readable progress.
        case_time_limit: local processes only -- kill a case after this many seconds.

    Returns:
        The :class:`Summary` (also written as ``summary.csv`` / ``summary.json``).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(out / TMP, ignore_errors=True)  # leftovers of an interrupted batch
    say = progress or (lambda line: None)

    jobs = []
    skipped = 0
    for case in batch.cases:
        rows = None if force else load_case_rows(out, case.name)
        if rows is not None and all(r.get("status") in DONE_STATUSES for r in rows):
            skipped += 1
            continue
        jobs.append(
            {
                "index": case.index,
                "name": case.name,
                "overrides": case.overrides,
                "data": case.data,
                "base_dir": batch.base_dir,
                "source": f"{batch.source} (case {case.name})",
                "out_dir": str(out.resolve()),
            }
        )
    total = len(batch.cases)
    if skipped:
        say(f"{skipped} of {total} cases already done (use --force to rerun them)")

    stop = {"flag": False}

    def on_signal(signum, frame):
        stop["flag"] = True

    old_handlers = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            old_handlers[sig] = signal.signal(sig, on_signal)
        except ValueError:  # not in the main thread
            pass
    done = {"n": skipped}

    def on_rows(job, rows):
        done["n"] += 1
        r = rows[0]
        extra = f" error {r['error']:.2e}" if isinstance(r.get("error"), float) else ""
        msg = f" ({r['message']})" if r.get("status") not in DONE_STATUSES else ""
        say(f"[{done['n']}/{total}] {job['name']}: {r['status']}{extra}{msg}")

    interrupted = False
    try:
        if jobs:
            if scheduler is not None:
                interrupted = _run_dask(jobs, scheduler, on_rows, lambda: stop["flag"])
            else:
                n = workers or os.cpu_count() or 1
                interrupted = _run_local(jobs, n, on_rows, case_time_limit, lambda: stop["flag"])
    finally:
        for sig, h in old_handlers.items():
            signal.signal(sig, h)
        shutil.rmtree(out / TMP, ignore_errors=True)
    interrupted = interrupted or stop["flag"]

    rows: list[dict] = []
    for case in batch.cases:
        case_rows = load_case_rows(out, case.name)
        if case_rows is None:
            case_rows = [
                _row(
                    {"name": case.name, "index": case.index, "overrides": case.overrides},
                    status="pending",
                    message="not run (interrupted)",
                )
            ]
        rows.extend(case_rows)
    write_summary(out, rows)
    if interrupted:
        say("interrupted: finished cases are kept; run the batch again to resume")
    return Summary(rows, interrupted)
