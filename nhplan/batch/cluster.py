r"""The Dask executor (``nhplan batch --scheduler``): the cases of a batch on Dask workers that
share no files.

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
import dataclasses
import logging
import re
import shutil
import tempfile
import threading
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..bundle import RobotBundle, pack_folder, pack_robot, referenced_files, unpack
from ..exceptions import ConfigError, NhplanError
from .case import failure_status, run_case
from .folder import publish_case
from .jobs import ClientRobot, Ending, Job, OnRows, RemoteJob, Row, WorkerRobot, failure_rows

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


# ---------------------------------------------------------------------------------------------
# The worker
# ---------------------------------------------------------------------------------------------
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
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)

    def urdf(self, digest: str) -> Path:
        """The local URDF of the robot ``digest`` (unpacked the first time)."""
        with self._lock:
            if digest not in self._urdfs:
                self._urdfs[digest] = unpack(self.bundles[digest], self.folder / digest[:16])
            return self._urdfs[digest]


@dataclass(frozen=True)
class RemoteResult:
    """What a worker sends back for a case: its rows, the files of its folder (relative names
    -> bytes) and the worker's address (None when the case was not run)."""

    rows: list[Row]
    files: dict[str, bytes]
    worker: str | None


def _cancel_check(worker, task_key) -> Callable[[], bool]:
    """True once the client has cancelled the task (Ctrl-C): the worker marks it."""

    def cancelled() -> bool:
        try:
            ts = worker.state.tasks.get(task_key)
            return ts is None or ts.state == "cancelled"
        except Exception:  # noqa: BLE001 -- another distributed: never stop a case for it
            return False

    return cancelled


def _run_try(remote: RemoteJob, robots: RobotFiles, time_limit, cancelled):
    """Run the case in a scratch folder of the worker: its rows and files (as bytes)."""
    urdf = robots.urdf(remote.robot.digest)
    with tempfile.TemporaryDirectory(prefix="nhplan-case-", dir=robots.folder) as tmp:
        folder = Path(tmp) / "case"
        folder.mkdir()
        robot = WorkerRobot(str(urdf), remote.robot)
        rows = run_case(remote.job, folder, robot, time_limit=time_limit, cancelled=cancelled)
        files = pack_folder(folder)
    return rows, files


def run_remote(remote: RemoteJob, plugin: str, topic: str, time_limit: float | None):
    """The task of one case on a worker; returns a :class:`RemoteResult`."""
    from distributed import get_client, get_worker
    from distributed.worker import thread_state

    worker = get_worker()
    cancelled = _cancel_check(worker, getattr(thread_state, "key", None))
    robots = worker.plugins.get(plugin)
    if robots is None:
        raise RuntimeError(f"worker {worker.address} has no plugin {plugin!r} (the batch's robots)")
    job = remote.job
    with _CASE_LOCK:
        if cancelled():
            return RemoteResult([], {}, worker.address)
        client = get_client()
        key = [topic, job.name]
        tried = list(client.get_metadata(key, default=None) or [])
        if len(tried) >= MAX_TRIES:
            message = (
                f"the worker running it died {len(tried)} times ({', '.join(tried)}); "
                "not tried again"
            )
            return RemoteResult(failure_rows(job, "crashed", message), {}, None)
        client.set_metadata(key, [*tried, worker.address])
        worker.log_event(topic, {"case": job.name, "worker": worker.address})
        rows, files = _run_try(remote, robots, time_limit, cancelled)
        # this try did not die: only tries that died count (a finished case whose result is
        # lost with its worker before the client fetched it is computed again, not blamed)
        client.set_metadata(key, tried)
    return RemoteResult(rows, files, worker.address)


# ---------------------------------------------------------------------------------------------
# The client: what is sent
# ---------------------------------------------------------------------------------------------
def _warn_missing_here(urdf, package_dirs) -> None:
    """The :class:`~nhplan.exceptions.MeshWarning` of files the URDF references that do not
    resolve at the client (and so are not sent), given here, once per robot, exactly as a local
    run gives it: the workers' own warnings stay in their logs. Loading the model is how the
    warning is made (a few milliseconds; what is wrong with the model is the worker's to say)."""
    from ..robot import load_robot

    with contextlib.suppress(NhplanError):
        load_robot(urdf, package_dirs=package_dirs)


def _pack(job: Job, by_path: dict[tuple, RobotBundle]):
    """The run config of ``job`` (validated as a local run would) and its robot's bundle
    (packed once per URDF and package dirs)."""
    from ..config import parse_run

    config = parse_run(job.data, source=job.source, base_dir=job.base_dir)
    if config.map is not None:  # its files are not sent yet: refused, not failed on a worker
        raise ConfigError("world.map", "a run without a map on a Dask cluster (maps are read "
                          "by local batches only; run this batch without --scheduler)",
                          config.map, source=job.source)  # fmt: skip
    urdf, dirs = config.robot.urdf, config.robot.package_dirs
    if (urdf, dirs) not in by_path:  # the files the client's load would read
        by_path[urdf, dirs] = pack_robot(urdf, package_dirs=dirs)
        if by_path[urdf, dirs].missing:
            _warn_missing_here(urdf, dirs)
    return config, by_path[urdf, dirs]


def _remote_job(job: Job, config, bundle: RobotBundle) -> RemoteJob:
    """``job`` as sent: its run mapping names the URDF the worker unpacks, no client folder."""
    urdf = config.robot.urdf
    data = dict(job.data)
    data["robot"] = dict(data["robot"], urdf=urdf)
    # the client's package dirs do not exist on the worker: its package:// files are
    # unpacked next to its URDF, which run_case takes as base_dir, so "." names them
    # (ahead of the worker's own ROS_PACKAGE_PATH)
    data["robot"].pop("package_dirs", None)
    if any(name.startswith("package://") for name in referenced_files(bundle.urdf_text)):
        data["robot"]["package_dirs"] = ["."]
    robot = ClientRobot(
        digest=bundle.digest,
        urdf=urdf,
        urdf_spec=config.robot.urdf_spec,
        package_dirs=config.robot.package_dirs,  # for the case's config.yaml only
    )
    return RemoteJob(dataclasses.replace(job, data=data, base_dir=None), robot)


def _prepare(
    jobs: Sequence[Job], out: Path, on_rows: OnRows
) -> tuple[list[RemoteJob], dict[str, RobotBundle]]:
    """Validate each case and pack its robot; cases refused here are recorded at once.

    Returns the jobs as sent and the bundles by digest.
    """
    by_path: dict[tuple, RobotBundle] = {}
    bundles: dict[str, RobotBundle] = {}
    ready = []
    for job in jobs:
        start = time.perf_counter()
        try:
            config, bundle = _pack(job, by_path)
        except NhplanError as exc:
            message = " ".join(str(exc).split())
            rows = failure_rows(job, failure_status(exc), message, time.perf_counter() - start)
            publish_case(out, job, rows)
            on_rows(job, rows)
            continue
        bundles[bundle.digest] = bundle
        ready.append(_remote_job(job, config, bundle))
    return ready, bundles


# ---------------------------------------------------------------------------------------------
# The client: the run
# ---------------------------------------------------------------------------------------------
#: a scheduler address: ``[PROTOCOL://]HOST:PORT`` (HOST a name, an IPv4 or a [bracketed] IPv6)
_ADDRESS_RE = re.compile(
    r"^(?:(?:tcp|tls|ws|wss|ucx)://)?"
    r"(?:[A-Za-z0-9](?:[A-Za-z0-9._-]*[A-Za-z0-9])?|\[[0-9A-Fa-f:.]+\])"
    r":(\d{1,5})$"
)
#: seconds the client tries to reach the scheduler before the batch is refused
CONNECT_TIMEOUT_S = 3.0


def check_scheduler_address(address: str) -> str:
    """``address`` when it has the form of a scheduler address.

    Raises:
        NhplanError: any other text, naming ``--scheduler`` and the form expected.
    """
    match = _ADDRESS_RE.match(address) if isinstance(address, str) else None
    if match is None or not 0 < int(match.group(1)) < 65536:
        shown = address if len(str(address)) <= 60 else str(address)[:60] + "..."
        raise NhplanError(
            "--scheduler: expected a Dask scheduler address tcp://HOST:PORT "
            f"(e.g. tcp://127.0.0.1:8786), found {shown!r}"
        )
    return address


def _probe(address: str) -> None:
    """Open (and close) one comm to the scheduler within :data:`CONNECT_TIMEOUT_S`.

    Raises:
        NhplanError: nothing answers there as a Dask scheduler in that time.
    """
    import asyncio

    from distributed.comm import connect

    async def once():
        comm = await connect(address, timeout=CONNECT_TIMEOUT_S)
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(once(), CONNECT_TIMEOUT_S + 2.0))
    except (OSError, TimeoutError) as exc:  # refused, timed out
        words = " ".join(str(exc).split())[:120] or type(exc).__name__
    except Exception as exc:  # something else answered (its bytes misread as a frame length)
        words = f"what answers there is not a Dask scheduler: {type(exc).__name__}"
    else:
        return
    raise NhplanError(
        f"--scheduler: no Dask scheduler answers at {address} within "
        f"{CONNECT_TIMEOUT_S:g} s ({words})"
    )


def _connect(scheduler):
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise NhplanError(
            "--scheduler: expected dask.distributed to be installed (pip install 'nhplan[dask]')"
        ) from exc
    if isinstance(scheduler, str):
        _probe(check_scheduler_address(scheduler))
    try:
        if isinstance(scheduler, str):
            return Client(scheduler, timeout=10, set_as_default=False)
        return Client(scheduler, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise NhplanError(f"--scheduler: cannot connect to {scheduler!r} ({exc})") from None


class DaskExecutor:
    """The :class:`~nhplan.batch.jobs.Executor` of a Dask cluster.

    Args:
        scheduler: a scheduler address (``"tcp://host:8786"``) or a ``Cluster`` object.
        case_time_limit: stop a case after this many seconds (``timeout``): a plan stops
            between two iterations; a case that does not stop is abandoned and its worker
            restarted.
    """

    def __init__(self, scheduler, case_time_limit: float | None = None):
        self.scheduler = scheduler
        self.case_time_limit = case_time_limit

    def run(
        self, jobs: Sequence[Job], out: Path, on_rows: OnRows, stop: Callable[[], bool]
    ) -> Ending:
        """Run ``jobs`` on the cluster; ``lost`` is the :class:`SchedulerLost` when the
        scheduler went away mid-batch (what finished is published).

        Raises:
            NhplanError: no dask, the scheduler cannot be reached or the workers cannot take
                the robots' files.
        """
        run = _ClusterRun(_connect(self.scheduler), self.scheduler, out, on_rows)
        try:
            interrupted = run.run(jobs, stop, self.case_time_limit)
        except SchedulerLost as exc:
            return Ending(False, lost=exc)
        return Ending(interrupted, frozenset(run.stopped))


class _ClusterRun:
    """The client's side of one batch on a cluster: the futures of the cases sent and who runs
    them."""

    def __init__(self, client, scheduler, out: Path, on_rows: OnRows):
        self.client = client
        self.address = getattr(client.scheduler, "address", scheduler)
        self.out = out
        self.on_rows = on_rows
        token = uuid.uuid4().hex[:12]
        self.token = token
        self.plugin = f"nhplan-robots-{token}"
        self.topic = f"nhplan-{token}"
        self.limit: float | None = None
        self.lock = threading.Lock()
        self.started: dict[str, tuple[str, float]] = {}  # case -> (worker, when the client heard)
        self.pending: dict = {}  # future -> RemoteJob
        self.resubmits: dict[str, int] = {}  # case -> times sent again
        self.registered = False
        self.stopped: set[str] = set()  # cases running when the batch was interrupted

    def run(self, jobs: Sequence[Job], stop: Callable[[], bool], limit: float | None) -> bool:
        """Send the cases and wait for them; returns True when interrupted."""
        self.limit = limit
        interrupted = False
        try:
            ready, bundles = _prepare(jobs, self.out, self.on_rows)
            if not ready:
                return False
            self._register(bundles)
            self._warn_about_workers()
            self.client.subscribe_topic(self.topic, self._on_event)
            for remote in ready:
                self._submit(remote)
            interrupted = self._wait(stop)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            self._close(interrupted)
        return interrupted

    def _on_event(self, event) -> None:
        _, msg = event
        with self.lock:
            self.started[msg["case"]] = (msg["worker"], time.monotonic())

    def _register(self, bundles: dict[str, RobotBundle]) -> None:
        try:
            self.client.register_plugin(RobotFiles(bundles), name=self.plugin)
        except Exception as exc:  # noqa: BLE001 -- the workers could not take the plugin
            raise NhplanError(
                f"--scheduler: the workers of {self.address} could not take the batch's robot "
                f"files ({type(exc).__name__}: {exc}); is nhplan installed on them?"
            ) from None
        self.registered = True

    def _warn_about_workers(self) -> None:
        workers = self.client.scheduler_info().get("workers", {})
        if not workers:
            log.warning("no workers at %s yet: the cases wait for one to connect", self.address)
        elif any(w.get("nthreads", 1) > 1 for w in workers.values()):
            log.warning(
                "workers with several threads run one case at a time; start them with "
                "--nthreads 1 (and --nworkers N) to use every core"
            )

    def _submit(self, remote: RemoteJob, again: int = 0) -> None:
        name = remote.job.name
        suffix = f"-again{again}" if again else ""
        fut = self.client.submit(
            run_remote,
            remote,
            self.plugin,
            self.topic,
            self.limit,
            key=f"nhplan-{self.token}-{name}{suffix}",
            pure=False,
        )
        self.pending[fut] = remote
        self.resubmits[name] = again

    def _wait(self, stop: Callable[[], bool]) -> bool:
        """Until every case is recorded (False) or ``stop()`` (True).

        Raises:
            SchedulerLost: the scheduler stayed away longer than :data:`SCHEDULER_GRACE_S`.
        """
        away_since = None
        while self.pending:
            if stop():
                return True
            if self.client.status != "running":
                away_since = away_since or time.monotonic()
                if self.client.status in ("closing", "closed") or (
                    time.monotonic() - away_since > SCHEDULER_GRACE_S
                ):
                    raise self._lost()
                time.sleep(0.2)
                continue
            away_since = None
            finished = self._harvest()
            if self.limit is not None:
                self._enforce_limit()
            if not finished:
                time.sleep(0.1)
        return False

    def _harvest(self) -> list:
        """Publish and report the finished futures' cases; returns those futures."""
        finished = [f for f in self.pending if f.done()]
        for fut in finished:
            remote = self.pending.pop(fut)
            job = remote.job
            rows = _collect(fut, job, self.out)
            if rows is None:  # the scheduler forgot the case
                again = self.resubmits[job.name]
                if self.client.status == "running" and again < RESUBMITS:
                    # it is still there (a connection that dropped and came back, as on a
                    # loaded machine): send the case again rather than stop the batch
                    log.warning("case %s was lost by the scheduler: sent again", job.name)
                    self._submit(remote, again + 1)
                    continue
                self.pending[fut] = remote
                raise self._lost()
            self.on_rows(job, rows)
            with self.lock:
                self.started.pop(job.name, None)
        return finished

    def _enforce_limit(self) -> None:
        """A case still running well past the limit (it did not stop itself): record
        ``timeout``, cancel it and restart its worker (when the worker has a nanny)."""
        now = time.monotonic()
        with self.lock:
            late = {
                name: worker
                for name, (worker, since) in self.started.items()
                if now - since > self.limit + HARD_LIMIT_GRACE_S
            }
        if not late:
            return
        for fut, remote in list(self.pending.items()):
            job = remote.job
            worker = late.get(job.name)
            if worker is None:
                continue
            self.pending.pop(fut)
            self.client.cancel([fut])
            with self.lock:
                self.started.pop(job.name, None)
            message = f"killed after the case time limit {self.limit} s (worker {worker})"
            try:
                self.client.restart_workers([worker], timeout=30)
            except Exception as exc:  # noqa: BLE001 -- no nanny: the worker keeps its thread busy
                log.warning("could not restart worker %s after a time limit: %s", worker, exc)
                message += ", which could not be restarted"
            rows = failure_rows(job, "timeout", message)
            publish_case(self.out, job, rows)
            self.on_rows(job, rows)

    def _lost(self) -> SchedulerLost:
        """Record the cases that were running as ``crashed``; the batch then stops."""
        for remote in self.pending.values():
            job = remote.job
            where = self.started.get(job.name)
            if where is None:
                continue  # never started: stays pending
            message = f"the scheduler went away while it ran on {where[0]}"
            rows = failure_rows(job, "crashed", message)
            publish_case(self.out, job, rows)
            self.on_rows(job, rows)
        self.pending.clear()
        return SchedulerLost(
            f"--scheduler: the scheduler {self.address} went away; the finished cases are kept "
            f"in {self.out}, run the batch again to resume"
        )

    def _close(self, interrupted: bool) -> None:
        """Cancel what is left, withdraw this batch's topic, metadata and plugin, disconnect."""
        client = self.client
        if interrupted:
            with self.lock:
                self.stopped.update(
                    r.job.name for r in self.pending.values() if r.job.name in self.started
                )
        with contextlib.suppress(Exception):
            if self.pending:
                client.cancel(list(self.pending))
        with contextlib.suppress(Exception):
            client.unsubscribe_topic(self.topic)
        with contextlib.suppress(Exception):
            if client.status == "running":
                client.set_metadata([self.topic], None)  # the try counts of this batch
        if self.registered and client.status == "running":
            with contextlib.suppress(Exception):
                client.unregister_worker_plugin(self.plugin)
        with contextlib.suppress(Exception):
            client.close(timeout=5)


def _collect(fut, job: Job, out: Path) -> list[Row] | None:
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
            publish_case(out, job, result.rows, result.files)
            fut.release()
            return result.rows
    elif fut.status == "error":
        exc = fut.exception()
        if isinstance(exc, KilledWorker):
            rows = failure_rows(job, "crashed", f"the workers running it died ({exc})")
        else:  # the task itself failed on the worker (not nhplan's code: it never raises)
            rows = failure_rows(job, "error", f"on the worker: {type(exc).__name__}: {exc}")
    else:  # cancelled / lost: not by us, so the scheduler forgot it
        return None
    fut.release()
    publish_case(out, job, rows)
    return rows
