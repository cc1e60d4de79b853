r"""``nhplan batch --scheduler``: the cases of a batch on Dask workers that share no files.

What travels over the wire:

* **once per worker**: a :class:`RobotFiles` worker plugin holding every URDF of the batch and
  the mesh / package files it references, as bytes with relative names
  (:func:`nhplan.bundle.pack_robot`). The scheduler keeps the plugin and hands it to every
  worker, also to one that joins or is restarted later; the worker unpacks a robot into its
  own scratch folder the first time a case needs it and loads the system once.
* **per case**: the case's run mapping (validated by the client first), its name, index and
  overrides, and the digest of its robot. Nothing names a client path that the worker opens.
* **back, per case**: the summary rows and every file of the case folder (``result.json``,
  ``trajectory.npz``, plots, ``config.yaml``, ...) as bytes. Only the client writes under
  ``--out``: into ``--out/.tmp/`` first, then renamed into place.

Faults:

* a worker that dies mid-case: the scheduler gives the case to another worker. Each try
  is noted in the scheduler's metadata (``[batch token, case]``) before the case starts and
  withdrawn when it ends, so what stays are the tries whose worker died; a start that finds
  :data:`MAX_TRIES` of them records the case as ``crashed``, naming the workers (at most 3
  tries, whatever the scheduler's ``allowed-failures``). A ``KilledWorker`` from the scheduler
  is ``crashed`` too.
* ``case_time_limit``: a plan stops between two iterations once over the limit (``timeout``);
  a case that does not stop (an immobilization, a hang in compiled code) is recorded as
  ``timeout`` by the client shortly after and its worker restarted when it has a nanny.
* the scheduler going away: the batch stops with :class:`SchedulerLost`; finished cases are
  kept, cases that were running are ``crashed`` (run again on the next run), the others stay
  ``pending``.
* Ctrl-C: the futures are cancelled (a running plan notices at its next iteration and frees
  its worker); finished cases are kept and the next run resumes.
"""

from __future__ import annotations

import contextlib
import logging
import tempfile
import threading
import time
import uuid
from collections.abc import Callable
from pathlib import Path

from .batch import failure_rows, failure_status, publish_case, run_case
from .bundle import RobotBundle, pack_folder, pack_robot, referenced_files, unpack
from .exceptions import NhplanError

log = logging.getLogger(__name__)

#: tries of a case whose worker dies (the first run included)
MAX_TRIES = 3
#: times a case the scheduler forgot while the client stayed connected is sent again
RESUBMITS = 3
#: seconds without a scheduler before the batch stops
SCHEDULER_GRACE_S = 10.0
#: seconds past ``case_time_limit`` before the client gives up on a case that does not stop
HARD_LIMIT_GRACE_S = 10.0


#: one case at a time per worker process: a loaded system (and its Pinocchio workspace) is
#: shared by the cases of a process, so threads of one worker must not run two at once
_CASE_LOCK = threading.Lock()


class SchedulerLost(NhplanError):
    """The Dask scheduler went away during a batch (finished cases are kept)."""


def _worker_plugin_base():
    from distributed.diagnostics.plugin import WorkerPlugin

    return WorkerPlugin


class RobotFiles(_worker_plugin_base()):
    """Worker plugin: the batch's robots, unpacked on first use into the worker's scratch
    folder (removed with the plugin)."""

    def __init__(self, bundles: dict[str, RobotBundle]):
        self.bundles = bundles
        self.folder: Path | None = None

    def setup(self, worker) -> None:
        self.folder = Path(tempfile.mkdtemp(prefix="nhplan-robots-", dir=worker.local_directory))
        self._lock = threading.Lock()
        self._urdfs: dict[str, Path] = {}

    def teardown(self, worker) -> None:
        import shutil

        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)

    def urdf(self, digest: str) -> Path:
        """The local URDF of the robot ``digest`` (unpacked the first time)."""
        with self._lock:
            if digest not in self._urdfs:
                self._urdfs[digest] = unpack(self.bundles[digest], self.folder / digest[:16])
            return self._urdfs[digest]


def run_remote(job: dict, plugin: str, topic: str, time_limit: float | None) -> dict:
    """The task of one case on a worker: ``{"rows", "files", "worker"}``."""
    from distributed import get_client, get_worker
    from distributed.worker import thread_state

    worker = get_worker()
    task_key = getattr(thread_state, "key", None)

    def cancelled() -> bool:  # the client cancelled (Ctrl-C): the worker marks the task
        try:
            ts = worker.state.tasks.get(task_key)
            return ts is None or ts.state == "cancelled"
        except Exception:  # noqa: BLE001 -- another distributed: never stop a case for it
            return False

    robots = worker.plugins.get(plugin)
    if robots is None:
        raise RuntimeError(f"worker {worker.address} has no plugin {plugin!r} (the batch's robots)")
    with _CASE_LOCK:
        if cancelled():
            return {"rows": [], "files": {}, "worker": worker.address}
        client = get_client()
        key = [topic, job["name"]]
        tried = list(client.get_metadata(key, default=None) or [])
        if len(tried) >= MAX_TRIES:
            message = (
                f"the worker running it died {len(tried)} times ({', '.join(tried)}); "
                "not tried again"
            )
            return {"rows": failure_rows(job, "crashed", message), "files": {}, "worker": None}
        client.set_metadata(key, [*tried, worker.address])
        worker.log_event(topic, {"case": job["name"], "worker": worker.address})
        urdf = robots.urdf(job["robot_digest"])
        with tempfile.TemporaryDirectory(prefix="nhplan-case-", dir=robots.folder) as tmp:
            folder = Path(tmp) / "case"
            folder.mkdir()
            rows = run_case(
                job, folder, robot_urdf=str(urdf), time_limit=time_limit, cancelled=cancelled
            )
            files = pack_folder(folder)
        # this try did not die: only tries that died count (a finished case whose result is
        # lost with its worker before the client fetched it is computed again, not blamed)
        client.set_metadata(key, tried)
    return {"rows": rows, "files": files, "worker": worker.address}


# ---------------------------------------------------------------------------------------------
# The client
# ---------------------------------------------------------------------------------------------
def _warn_missing_here(urdf, package_dirs) -> None:
    """The :class:`~nhplan.exceptions.MeshWarning` of files the URDF references that do not
    resolve at the client (and so are not sent), given here, once per robot, exactly as a local
    run gives it: the workers' own warnings stay in their logs. Loading the model is how the
    warning is made (a few milliseconds; what is wrong with the model is the worker's to say)."""
    from .robot import load_robot

    with contextlib.suppress(NhplanError):
        load_robot(urdf, package_dirs=package_dirs)


def _prepare(jobs, out: Path, on_rows) -> tuple[list[tuple[dict, dict]], dict[str, RobotBundle]]:
    """Validate each case and pack its robot; cases refused here are recorded at once.

    Returns ``[(job, wire job), ...]`` and the bundles by digest.
    """
    from .config import parse_run

    by_path: dict[tuple, RobotBundle] = {}
    bundles: dict[str, RobotBundle] = {}
    ready = []
    for job in jobs:
        start = time.perf_counter()
        try:
            config = parse_run(job["data"], source=job["source"], base_dir=job["base_dir"])
            urdf, dirs = config.robot.urdf, config.robot.package_dirs
            if (urdf, dirs) not in by_path:  # the files the client's load would read
                by_path[urdf, dirs] = pack_robot(urdf, package_dirs=dirs)
                if by_path[urdf, dirs].missing:
                    _warn_missing_here(urdf, dirs)
        except NhplanError as exc:
            message = " ".join(str(exc).split())
            rows = failure_rows(job, failure_status(exc), message, time.perf_counter() - start)
            publish_case(out, job["name"], rows)
            on_rows(job, rows)
            continue
        bundle = by_path[urdf, dirs]
        bundles[bundle.digest] = bundle
        data = dict(job["data"])
        data["robot"] = dict(data["robot"], urdf=urdf)
        # the client's package dirs do not exist on the worker: its package:// files are
        # unpacked next to its URDF, which run_case takes as base_dir, so "." names them
        # (ahead of the worker's own ROS_PACKAGE_PATH)
        data["robot"].pop("package_dirs", None)
        if any(name.startswith("package://") for name in referenced_files(bundle.urdf_text)):
            data["robot"]["package_dirs"] = ["."]
        wire = {
            "index": job["index"],
            "name": job["name"],
            "overrides": job["overrides"],
            "data": data,
            "source": job["source"],
            "robot_digest": bundle.digest,
            "robot_urdf": urdf,
            "robot_urdf_spec": config.robot.urdf_spec,
            "robot_package_dirs": dirs,  # for the case's config.yaml only
        }
        ready.append((job, wire))
    return ready, bundles


def _connect(scheduler):
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise NhplanError(
            "--scheduler: expected dask.distributed to be installed (pip install 'nhplan[dask]')"
        ) from exc
    try:
        if isinstance(scheduler, str):
            return Client(scheduler, timeout=10, set_as_default=False)
        return Client(scheduler, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise NhplanError(f"--scheduler: cannot connect to {scheduler!r} ({exc})") from None


def run_on_cluster(
    jobs: list[dict],
    scheduler,
    out: Path,
    on_rows: Callable[[dict, list[dict]], None],
    stop_flag: Callable[[], bool],
    case_time_limit: float | None = None,
    stopped: set[str] | None = None,
) -> bool:
    """Run ``jobs`` on the Dask cluster at ``scheduler``; returns True when interrupted (the
    names of the cases then running are added to ``stopped``).

    Raises:
        NhplanError: no dask, or the scheduler cannot be reached.
        SchedulerLost: the scheduler went away mid-batch (what finished is published).
    """
    client = _connect(scheduler)
    address = getattr(client.scheduler, "address", scheduler)
    token = uuid.uuid4().hex[:12]
    plugin = f"nhplan-robots-{token}"
    topic = f"nhplan-{token}"
    started: dict[str, tuple[str, float]] = {}  # case -> (worker, when the client heard)
    lock = threading.Lock()

    def on_event(event) -> None:
        _, msg = event
        with lock:
            started[msg["case"]] = (msg["worker"], time.monotonic())

    interrupted = False
    registered = False
    pending: dict = {}
    try:
        ready, bundles = _prepare(jobs, out, on_rows)
        if not ready:
            return False
        try:
            client.register_plugin(RobotFiles(bundles), name=plugin)
        except Exception as exc:  # noqa: BLE001 -- the workers could not take the plugin
            raise NhplanError(
                f"--scheduler: the workers of {address} could not take the batch's robot files "
                f"({type(exc).__name__}: {exc}); is nhplan installed on them?"
            ) from None
        registered = True
        workers = client.scheduler_info().get("workers", {})
        if not workers:
            log.warning("no workers at %s yet: the cases wait for one to connect", address)
        elif any(w.get("nthreads", 1) > 1 for w in workers.values()):
            log.warning(
                "workers with several threads run one case at a time; start them with "
                "--nthreads 1 (and --nworkers N) to use every core"
            )
        client.subscribe_topic(topic, on_event)
        wires: dict[str, tuple[dict, int]] = {}  # case -> (its message, resubmissions)

        def submit(job: dict, wire: dict, again: int = 0) -> None:
            suffix = f"-again{again}" if again else ""
            fut = client.submit(
                run_remote,
                wire,
                plugin,
                topic,
                case_time_limit,
                key=f"nhplan-{token}-{job['name']}{suffix}",
                pure=False,
            )
            pending[fut] = job
            wires[job["name"]] = (wire, again)

        for job, wire in ready:
            submit(job, wire)
        away_since = None
        while pending:
            if stop_flag():
                interrupted = True
                break
            if client.status != "running":
                away_since = away_since or time.monotonic()
                if client.status in ("closing", "closed") or (
                    time.monotonic() - away_since > SCHEDULER_GRACE_S
                ):
                    raise _lost(address, out, pending, started, on_rows)
                time.sleep(0.2)
                continue
            away_since = None
            finished = [f for f in pending if f.done()]
            for fut in finished:
                job = pending.pop(fut)
                rows = _collect(fut, job, out, address)
                if rows is None:  # the scheduler forgot the case
                    wire, again = wires[job["name"]]
                    if client.status == "running" and again < RESUBMITS:
                        # it is still there (a connection that dropped and came back, as on a
                        # loaded machine): send the case again rather than stop the batch
                        log.warning("case %s was lost by the scheduler: sent again", job["name"])
                        submit(job, wire, again + 1)
                        continue
                    pending[fut] = job
                    raise _lost(address, out, pending, started, on_rows)
                on_rows(job, rows)
                with lock:
                    started.pop(job["name"], None)
            if case_time_limit is not None:
                _enforce_limit(client, pending, started, lock, case_time_limit, out, on_rows)
            if not finished:
                time.sleep(0.1)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if interrupted and stopped is not None:
            with lock:
                stopped.update(job["name"] for job in pending.values() if job["name"] in started)
        with contextlib.suppress(Exception):
            if pending:
                client.cancel(list(pending))
        with contextlib.suppress(Exception):
            client.unsubscribe_topic(topic)
        with contextlib.suppress(Exception):
            if client.status == "running":
                client.set_metadata([topic], None)  # the try counts of this batch
        if registered and client.status == "running":
            with contextlib.suppress(Exception):
                client.unregister_worker_plugin(plugin)
        with contextlib.suppress(Exception):
            client.close(timeout=5)
    return interrupted


def _collect(fut, job: dict, out: Path, address: str) -> list[dict] | None:
    """Publish a finished future's case; ``None`` when its result is gone with the scheduler."""
    from distributed import KilledWorker

    if fut.status == "finished":
        try:
            result = fut.result(timeout=60)
        except Exception as exc:  # noqa: BLE001 -- the result could not be fetched
            if fut.status in ("lost", "cancelled"):
                return None
            rows = failure_rows(job, "crashed", f"its result was lost: {type(exc).__name__}: {exc}")
        else:
            rows = result["rows"]
            publish_case(out, job["name"], rows, result["files"])
            fut.release()
            return rows
    elif fut.status == "error":
        exc = fut.exception()
        if isinstance(exc, KilledWorker):
            rows = failure_rows(job, "crashed", f"the workers running it died ({exc})")
        else:  # the task itself failed on the worker (not nhplan's code: it never raises)
            rows = failure_rows(job, "error", f"on the worker: {type(exc).__name__}: {exc}")
    else:  # cancelled / lost: not by us, so the scheduler forgot it
        return None
    fut.release()
    publish_case(out, job["name"], rows)
    return rows


def _enforce_limit(client, pending, started, lock, limit, out, on_rows) -> None:
    """A case still running well past ``limit`` (it did not stop itself): record ``timeout``,
    cancel it and restart its worker (when the worker has a nanny)."""
    now = time.monotonic()
    with lock:
        late = {
            name: worker
            for name, (worker, since) in started.items()
            if now - since > limit + HARD_LIMIT_GRACE_S
        }
    if not late:
        return
    for fut, job in list(pending.items()):
        worker = late.get(job["name"])
        if worker is None:
            continue
        pending.pop(fut)
        client.cancel([fut])
        with lock:
            started.pop(job["name"], None)
        message = f"killed after the case time limit {limit} s (worker {worker})"
        try:
            client.restart_workers([worker], timeout=30)
        except Exception as exc:  # noqa: BLE001 -- no nanny: the worker keeps its thread busy
            log.warning("could not restart worker %s after a time limit: %s", worker, exc)
            message += ", which could not be restarted"
        rows = failure_rows(job, "timeout", message)
        publish_case(out, job["name"], rows)
        on_rows(job, rows)


def _lost(address, out: Path, pending: dict, started: dict, on_rows) -> SchedulerLost:
    """Record the cases that were running as ``crashed``; the batch then stops."""
    for job in pending.values():
        where = started.get(job["name"])
        if where is None:
            continue  # never started: stays pending
        rows = failure_rows(job, "crashed", f"the scheduler went away while it ran on {where[0]}")
        publish_case(out, job["name"], rows)
        on_rows(job, rows)
    pending.clear()
    return SchedulerLost(
        f"--scheduler: the scheduler {address} went away; the finished cases are kept in "
        f"{out}, run the batch again to resume"
    )
