r"""``nhplan batch``: many runs from one base, in local processes or on a Dask cluster.

Each case runs in its own folder ``DIR/<case>/`` (a stable name from its index and overrides,
e.g. ``0003_goal=1,0.5,-1.5708``) holding the files of SPEC sec. 4 and ``case.json`` (its rows
of the summary). A case is written into ``DIR/.tmp/`` and renamed into place only when it is
complete, so an interrupted batch never leaves a half-written case; the rerun removes the
leftovers and runs what is missing. Cases already finished (``converged``, ``not_converged``,
``done``, ``incomplete`` -- an immobilization stopped at a singular configuration) are skipped
unless ``force``; failed ones (``invalid``, ``error``, ``crashed``,
``timeout``) are run again.

With ``scheduler`` the cases run on a Dask cluster whose workers need not see the client's
files (:mod:`nhplan.cluster`): the robot's files travel to the workers, each case's files come
back as bytes and only this process writes under ``DIR``, through the same ``DIR/.tmp/`` and
rename as the local pool.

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

import copy
import csv
import dataclasses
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
from .exceptions import ConfigError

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


class CaseTimeout(Exception):
    """Raised between plan iterations once a case has used its time limit (cluster workers)."""


class CaseCancelled(Exception):
    """Raised between plan iterations once the client has cancelled the case (Ctrl-C)."""


def failure_status(exc: BaseException) -> str:
    """``invalid`` for a refused run mapping, ``error`` for anything else a case raised."""
    return "invalid" if isinstance(exc, ConfigError) else "error"


def run_case(
    job: dict,
    folder: Path,
    robot_urdf: str | None = None,
    time_limit: float | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> list[dict]:
    """Run one case into ``folder`` (existing, empty); never raises for a case's own failure
    (its folder is then left empty).

    Args:
        job: ``index``, ``name``, ``overrides``, ``data`` (the merged run mapping), ``source``
            and ``base_dir`` (where relative paths of ``data`` start); on a cluster worker also
            ``robot_urdf``, ``robot_urdf_spec`` and ``robot_package_dirs``, the client's URDF
            path, its spelling and the client's ``robot.package_dirs`` (for the written
            ``config.yaml``; ``data`` names the worker's own).
        folder: where the run's files go.
        robot_urdf: on a cluster worker, the local copy of the run's URDF: the run is loaded
            from it but its files name the client's URDF, exactly as a local run writes them.
        time_limit: stop a plan between two iterations after this many seconds (``timeout``).
        cancelled: stop a plan between two iterations once this returns True (the rows then
            say ``pending``; nobody publishes them).
    """
    from .config import parse_run
    from .exceptions import NhplanError
    from .run import execute_run, load_system_for

    start = time.perf_counter()
    progress = None
    if time_limit is not None or cancelled is not None:
        deadline = math.inf if time_limit is None else time.monotonic() + time_limit

        def progress(inverse, iteration, error):
            if time.monotonic() > deadline:
                raise CaseTimeout
            if cancelled is not None and cancelled():
                raise CaseCancelled

    def failed(status: str, message: str) -> list[dict]:
        if robot_urdf is not None:  # name the client's file, not the worker's copy
            message = message.replace(str(robot_urdf), job["robot_urdf"])
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
        return failure_rows(job, status, message, time.perf_counter() - start)

    try:
        if robot_urdf is None:
            config = parse_run(job["data"], source=job["source"], base_dir=job["base_dir"])
            system = None
        else:
            data = copy.deepcopy(job["data"])
            data["robot"]["urdf"] = robot_urdf
            local = parse_run(data, source=job["source"], base_dir=Path(robot_urdf).parent)
            system = load_system_for(local)
            robot = dataclasses.replace(  # the files name the client's paths
                local.robot,
                urdf=job["robot_urdf"],
                urdf_spec=job["robot_urdf_spec"],
                package_dirs=job.get("robot_package_dirs"),
            )
            config = dataclasses.replace(local, robot=robot)
        outcomes = execute_run(config, folder, progress=progress, system=system)
    except CaseTimeout:
        return failed("timeout", f"stopped after the case time limit {time_limit} s")
    except CaseCancelled:
        return failed("pending", "stopped: the client cancelled it")
    except NhplanError as exc:
        return failed(failure_status(exc), " ".join(str(exc).split()))
    except Exception as exc:  # a case that raises is recorded; the others go on
        log.debug("case %s raised:\n%s", job["name"], traceback.format_exc())
        return failed("error", f"{type(exc).__name__}: {exc}")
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
    return rows


def publish_case(
    out: Path,
    name: str,
    rows: list[dict],
    files: dict[str, bytes] | None = None,
    tmp: Path | None = None,
) -> None:
    """Move a finished case into place as ``out/name``, atomically.

    ``tmp`` is a folder under ``out/.tmp`` already holding the case's files (local workers);
    otherwise one is made and ``files`` (relative names -> bytes, sent back by a cluster
    worker) are written into it. ``case.json`` (``rows``) is added last.
    """
    if tmp is None:
        tmp = out / TMP / f"{name}-client"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
    if files:
        from .bundle import unpack_files

        unpack_files(files, tmp)
    write_json(tmp / "case.json", {"rows": rows})
    _publish(tmp, out / name)


def run_job(job: dict) -> list[dict]:
    """Run one case and publish its folder (local processes); never raises for a case's own
    failure.

    ``job`` holds ``index``, ``name``, ``overrides``, ``data`` (the merged run mapping),
    ``base_dir``, ``source`` and ``out_dir``.
    """
    out = Path(job["out_dir"])
    tmp = out / TMP / f"{job['name']}-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    rows = run_case(job, tmp)
    publish_case(out, job["name"], rows, tmp=tmp)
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


def _run_local(jobs, workers, on_rows, case_time_limit, stop_flag, stopped=None) -> bool:
    """Run ``jobs``; returns True when interrupted (the names of the cases then running are
    added to ``stopped``)."""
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
            if interrupted and w.job is not None and stopped is not None:
                stopped.add(w.job["name"])
            w.stop(kill=interrupted or w.job is not None)
    return interrupted


def _record_failure(job: dict, status: str, message: str) -> list[dict]:
    """Write the case folder of a case whose worker died or was killed."""
    rows = failure_rows(job, status, message)
    publish_case(Path(job["out_dir"]), job["name"], rows)
    return rows


# ---------------------------------------------------------------------------------------------
class ProgressLine:
    """One live line on stderr for a batch: cases done of total, failed, rate and ETA."""

    def __init__(self, name: str, total: int, done: int, stream=None):
        import sys

        from tqdm import tqdm

        self.stream = stream or sys.stderr
        self.failed = 0
        self.bar = tqdm(
            total=total,
            initial=done,
            desc=name,
            unit="case",
            file=self.stream,
            dynamic_ncols=True,
            smoothing=0.1,
            bar_format="{desc}: {n_fmt}/{total_fmt} done{postfix} | {rate_fmt} | ETA {remaining}",
            postfix="0 failed",
        )

    def advance(self, ok: bool) -> None:
        if not ok:
            self.failed += 1
            self.bar.set_postfix_str(f"{self.failed} failed", refresh=False)
        self.bar.update(1)

    def write(self, line: str) -> None:
        self.bar.write(line, file=self.stream)

    def close(self) -> None:
        self.bar.close()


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


def _pending_message(was_running: bool, scheduler_lost: bool) -> str:
    if was_running:
        return "stopped while running (interrupted); runs again on resume"
    return "not run (the scheduler went away)" if scheduler_lost else "not run (interrupted)"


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
        SchedulerLost: the Dask scheduler went away (an :class:`~nhplan.NhplanError`); the
            summary of what finished is written first.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(out / TMP, ignore_errors=True)  # leftovers of an interrupted batch
    say = progress or (lambda line: None)
    bar = None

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
    if progress_line and jobs:
        bar = ProgressLine(batch.name, total, skipped)
        say = bar.write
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
        ok = all(row.get("status") in ("converged", "done") for row in rows)
        if bar is None or not ok:
            say(f"[{done['n']}/{total}] {job['name']}: {r['status']}{extra}{msg}")
        if bar is not None:
            bar.advance(ok)

    interrupted = False
    lost = None
    stopped: set[str] = set()  # cases running when the batch was interrupted
    try:
        if jobs:
            if scheduler is not None:
                try:
                    from .cluster import SchedulerLost, run_on_cluster
                except ImportError as exc:
                    from .exceptions import NhplanError

                    raise NhplanError(
                        "--scheduler: expected dask.distributed to be installed "
                        f"(pip install 'nhplan[dask]'; {exc})"
                    ) from None

                try:
                    interrupted = run_on_cluster(
                        jobs,
                        scheduler,
                        out,
                        on_rows,
                        lambda: stop["flag"],
                        case_time_limit,
                        stopped,
                    )
                except SchedulerLost as exc:
                    lost = exc
            else:
                n = workers or os.cpu_count() or 1
                interrupted = _run_local(
                    jobs, n, on_rows, case_time_limit, lambda: stop["flag"], stopped
                )
    finally:
        for sig, h in old_handlers.items():
            signal.signal(sig, h)
        shutil.rmtree(out / TMP, ignore_errors=True)
        if bar is not None:
            bar.close()
    interrupted = interrupted or stop["flag"]

    rows: list[dict] = []
    for case in batch.cases:
        case_rows = load_case_rows(out, case.name)
        if case_rows is None:
            case_rows = [
                _row(
                    {"name": case.name, "index": case.index, "overrides": case.overrides},
                    status="pending",
                    message=_pending_message(case.name in stopped, lost is not None),
                )
            ]
        rows.extend(case_rows)
    write_summary(out, rows)
    if lost is not None:
        counts: dict[str, int] = {}
        for row in rows:
            counts[row["status"]] = counts.get(row["status"], 0) + 1
        told = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        raise type(lost)(f"{lost} (summary: {told})") from None
    if interrupted:
        say("interrupted: finished cases are kept; run the batch again to resume")
    return Summary(rows, interrupted)
