"""Issue 13: batches on a real Dask cluster whose workers share no files with the client.

A ``dask scheduler`` and two ``dask worker`` subprocesses on 127.0.0.1. Each worker runs in its
own mount namespace (``unshare -m``) with an empty tmpfs over the client's folder, so the batch
and its URDFs do not exist for it, and its own working and temporary folder; where ``unshare``
is not allowed, a preloaded audit hook refuses every ``open`` under the batch folder instead.
The tests check that the workers indeed cannot read the batch file before running it.
"""

from __future__ import annotations

import contextlib
import json
import os
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import CONFIGS

import nhplan
from nhplan.batch import run_batch
from nhplan.config import load_batch

if os.environ.get("CI"):  # CI installs the [test] extra: these tests must run there
    import dask.distributed as distributed
else:
    distributed = pytest.importorskip("dask.distributed")

pytestmark = pytest.mark.cluster

GOALS = [
    [0.5, -1.0, "-pi/2"],
    [1.0, 0.5, 0],
    [1.5, 0.0, "-pi/2"],
    [2.0, -0.5, 0],
    [1.0, -1.0, 0],
    [2.5, 1.0, "-pi/2"],
]
PLOTS = ("controls.png", "states.png", "error.png", "path.png")
STARTUP_S = 90


def strip(rows):
    """Summary rows without the wall time (the only field allowed to differ between runs)."""
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def write_batch(folder: Path, goals: list, animation: bool = False) -> Path:
    """The ball batch of ``configs/batch_ball_goals.yaml`` (adaptive DC) for ``goals``, with
    its URDF copied next to it, all under ``folder`` (the client's ``/tmp``)."""
    (folder / "urdf").mkdir(parents=True)
    shutil.copy(CONFIGS.parent / "urdf" / "rolling_ball.urdf", folder / "urdf")
    (folder / "configs").mkdir()
    shutil.copy(CONFIGS / "ball_planning.yaml", folder / "configs")
    doc = {
        "name": "ball_goals",
        "base": "ball_planning.yaml",
        "common": {
            "task.inverse": "dc",
            "task.mode": "adaptive",
            "task.max_iterations": 300,
            "output.animation": animation,
        },
        "sweep": {"task.goal": goals},
    }
    path = folder / "configs" / "batch.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _unshare_works() -> bool:
    try:
        r = subprocess.run(
            ["unshare", "-m", "--propagation", "private", "sh", "-c", "mount -t tmpfs t /tmp"],
            capture_output=True,
            timeout=20,
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


DENY_PRELOAD = textwrap.dedent(
    '''
    """Worker preload: refuse to open anything under $NHPLAN_TEST_DENY (the client's folder)."""
    import os, sys

    _DENY = os.path.realpath(os.environ["NHPLAN_TEST_DENY"])

    def _hook(event, args):
        if event == "open" and args and isinstance(args[0], (str, bytes, os.PathLike)):
            path = os.path.realpath(os.fsdecode(args[0]))
            if path == _DENY or path.startswith(_DENY + os.sep):
                raise PermissionError(f"worker may not read the client's files: {path}")

    sys.addaudithook(_hook)
    '''
)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=15)


class Cluster:
    """A scheduler and named workers as subprocesses; ``address`` is the scheduler's."""

    def __init__(self, client_dir: Path, log_dir: Path):
        self.client_dir = client_dir
        self.log_dir = log_dir
        self.isolated = _unshare_works() and not os.environ.get("NHPLAN_TEST_NO_UNSHARE")
        self.procs: list[subprocess.Popen] = []
        self.workers: dict[str, subprocess.Popen] = {}
        root = str(Path(nhplan.__file__).resolve().parents[1])
        self.env = dict(os.environ, PYTHONPATH=root, PYTHONUNBUFFERED="1")
        self.env.pop("NHPLAN_TEST_DENY", None)
        port = _free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        self._spawn(
            "scheduler",
            [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1"]
            + ["--port", str(port), "--no-dashboard"],
            cwd=log_dir,
        )

    def _spawn(self, name, cmd, cwd, env=None) -> subprocess.Popen:
        log = open(self.log_dir / f"{name}.log", "wb")  # noqa: SIM115 -- kept for the process
        proc = subprocess.Popen(
            cmd, cwd=cwd, env=env or self.env, stdout=log, stderr=subprocess.STDOUT
        )
        log.close()
        self.procs.append(proc)
        return proc

    def add_worker(self, name: str, nanny: bool = False, preload: str | None = None) -> None:
        """A worker process (with a nanny that restarts it when it dies, if ``nanny``);
        ``preload``: a module of tests/ the worker imports first."""
        worker = [sys.executable, "-m", "dask", "worker", self.address, "--name", name]
        worker += ["--host", "127.0.0.1", "--nthreads", "1", "--no-dashboard"]
        worker += [] if nanny else ["--no-nanny"]
        env = self.env
        if preload:
            worker += ["--preload", preload]
            tests = str(Path(__file__).resolve().parent)
            env = dict(env, PYTHONPATH=f"{env['PYTHONPATH']}{os.pathsep}{tests}")
        if self.isolated:  # an empty tmpfs over the client's folder: the batch is not there
            # (only that folder is hidden: the interpreter, a venv or the checkout may live in
            # /tmp too, as in CI's fresh clone)
            home = Path(tempfile.mkdtemp(prefix=f"nhplan-{name}-"))
            script = (
                f"mount -t tmpfs nhplan-{name} {shlex.quote(str(self.client_dir))} && "
                f"cd {shlex.quote(str(home))} && "
                f"exec {shlex.join(worker)} --local-directory {shlex.quote(str(home / 'dask'))}"
            )
            cmd = ["unshare", "-m", "--propagation", "private", "sh", "-c", script]
            env = dict(env, TMPDIR=str(home))
            cwd = "/"
        else:  # an audit hook refuses reads under the client's folder
            home = Path(tempfile.mkdtemp(prefix=f"nhplan-{name}-"))
            (home / "deny_preload.py").write_text(DENY_PRELOAD)
            cmd = worker + ["--local-directory", str(home / "dask")]
            cmd += ["--preload", str(home / "deny_preload.py")]
            env = dict(env, TMPDIR=str(home), NHPLAN_TEST_DENY=str(self.client_dir))
            cwd = home
        self.workers[name] = self._spawn(name, cmd, cwd=cwd, env=env)

    def client(self):
        return distributed.Client(self.address, timeout=STARTUP_S, set_as_default=False)

    def close(self) -> None:
        for proc in reversed(self.procs):
            _stop(proc)

    def logs(self) -> str:
        return "\n".join(
            f"--- {p.name}\n{p.read_text(errors='replace')[-3000:]}"
            for p in sorted(self.log_dir.glob("*.log"))
        )


def _batch_cli(cluster: Cluster, path: Path, out: Path) -> subprocess.Popen:
    """``nhplan batch path --out out --scheduler <cluster>`` started from the client folder,
    its stdout and stderr piped."""
    return subprocess.Popen(
        [sys.executable, "-m", "nhplan.cli", "batch", str(path), "--out", str(out)]
        + ["--scheduler", cluster.address],
        cwd=cluster.client_dir, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


@contextlib.contextmanager
def running_cluster(tmp_path, names=("wa",), **options):
    """A scheduler and the workers ``names`` (``add_worker`` ``options``) for the client
    folder ``tmp_path/client``, once every worker has joined; stopped on leaving."""
    client_dir = tmp_path / "client"
    client_dir.mkdir()
    logs = Path(tempfile.mkdtemp(prefix="nhplan-cluster-logs-"))
    c = Cluster(client_dir, logs)
    try:
        for name in names:
            c.add_worker(name, **options)
        with c.client() as client:
            client.wait_for_workers(len(names), timeout=STARTUP_S)
        yield c
    finally:
        c.close()
        shutil.rmtree(logs, ignore_errors=True)


@pytest.fixture
def cluster(tmp_path):
    with running_cluster(tmp_path, ("wa", "wb")) as c:
        yield c


def _workers_cannot_read(cluster: Cluster, path: Path) -> None:
    """Every worker fails to read ``path`` (which the client reads) and has its own cwd/tmp."""

    def probe(p):
        try:
            with open(p, "rb") as f:
                f.read(1)
            readable = True
        except OSError:
            readable = False
        return readable, os.getcwd(), tempfile.gettempdir()

    assert path.read_bytes()
    with cluster.client() as client:
        seen = client.run(probe, str(path))
    assert len(seen) == 2
    for readable, cwd, tmp in seen.values():
        assert not readable
        assert cwd != os.getcwd() and not cwd.startswith(str(cluster.client_dir))
        assert tmp != tempfile.gettempdir() or cluster.isolated  # same name, another /tmp


def _check_case_folders(out: Path, rows: list[dict], plots: bool) -> None:
    for r in rows:
        folder = out / r["case"]
        assert json.loads((folder / "case.json").read_text())["rows"] == [r]
        assert (folder / "config.yaml").is_file()
        res = json.loads((folder / "dc" / "result.json").read_text())
        assert res["converged"] is True and res["error"] < 1e-4
        assert res["error"] == r["error"] and res["iterations"] == r["iterations"]
        with np.load(folder / "dc" / "trajectory.npz") as z:
            assert z["q"].shape == (201, 5) and np.all(np.isfinite(z["q"]))
        for png in PLOTS:
            p = folder / "dc" / png
            assert p.is_file() == plots
            if plots:
                assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_workers_without_the_client_files_run_every_case_and_send_the_files_back(cluster, tmp_path):
    path = write_batch(cluster.client_dir, GOALS[:4], animation=True)
    _workers_cannot_read(cluster, path)
    out = cluster.client_dir / "out"
    summary = run_batch(load_batch(path), out, scheduler=cluster.address)
    assert not summary.interrupted
    assert [r["status"] for r in summary.rows] == ["converged"] * 4
    assert json.loads((out / "summary.json").read_text())["rows"] == summary.rows
    _check_case_folders(out, summary.rows, plots=True)
    assert not (out / ".tmp").exists()
    # the same numbers and files as a local run (the worker's paths appear nowhere)
    local = run_batch(load_batch(path), tmp_path / "local", workers=1)
    assert strip(summary.rows) == strip(local.rows)
    for r in local.rows:
        a, b = out / r["case"], tmp_path / "local" / r["case"]
        assert (a / "config.yaml").read_text() == (b / "config.yaml").read_text()
        # the page differs only in meshcat's random object uuids (fixed length)
        page, page_local = (a / "animation.html").read_bytes(), (b / "animation.html").read_bytes()
        assert page.startswith(b"<!DOCTYPE html>") and len(page) == len(page_local) > 10**5
        with np.load(a / "dc" / "trajectory.npz") as za, np.load(b / "dc" / "trajectory.npz") as zb:
            assert all(np.array_equal(za[k], zb[k]) for k in ("t", "q", "u"))


def test_a_worker_killed_mid_batch_loses_nothing(cluster, tmp_path):
    path = write_batch(cluster.client_dir, GOALS)
    _workers_cannot_read(cluster, path)
    reference = run_batch(load_batch(path), tmp_path / "reference", workers=1)
    assert [r["status"] for r in reference.rows] == ["converged"] * len(GOALS)

    out = cluster.client_dir / "out"
    batch = _batch_cli(cluster, path, out)
    killed = False
    try:
        with cluster.client() as client:
            victim = next(
                a for a, w in client.scheduler_info()["workers"].items() if w["name"] == "wa"
            )
            deadline = time.monotonic() + STARTUP_S
            while time.monotonic() < deadline and batch.poll() is None:
                done = list(out.glob("0*/case.json"))
                busy = client.processing(workers=[victim]).get(victim, ())
                if done and busy:  # mid-batch, and wa holds a case
                    os.kill(cluster.workers["wa"].pid, signal.SIGKILL)
                    killed = [str(k) for k in busy]
                    break
                time.sleep(0.02)
        _, err = batch.communicate(timeout=300)
    finally:
        if batch.poll() is None:
            batch.kill()
            batch.wait(timeout=15)
    assert killed, "the batch finished before a worker could be killed\n" + cluster.logs()
    assert all(k.startswith("nhplan-") for k in killed)  # wa died holding a case
    assert cluster.workers["wa"].wait(timeout=15) == -signal.SIGKILL
    assert batch.returncode == 0, err + cluster.logs()
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert strip(rows) == strip(reference.rows)
    _check_case_folders(out, rows, plots=True)
    assert "summary: converged 6" in err


def test_a_case_whose_workers_died_three_times_is_crashed(cluster):
    """The fourth start of a case finds three tries in the scheduler's metadata."""
    from nhplan.batch import ClientRobot, Job, RemoteJob
    from nhplan.batch.cluster import MAX_TRIES, RobotFiles, run_remote

    job = Job(index=0, name="0000_x", overrides={}, data={}, source="x", base_dir=None)
    remote = RemoteJob(job, ClientRobot("0" * 64, "/x.urdf", "x.urdf", None))
    with cluster.client() as client:
        client.register_plugin(RobotFiles({}), name="p")
        tried = [f"tcp://127.0.0.1:{i}" for i in range(MAX_TRIES)]
        client.set_metadata(["topic", job.name], tried)
        result = client.submit(run_remote, remote, "p", "topic", None, pure=False).result(60)
    assert result.files == {}
    [row] = result.rows
    assert row.status == "crashed" and row.converged is False
    assert f"died {MAX_TRIES} times" in row.message and tried[-1] in row.message


SLOW = {"task.mode": "fixed", "task.tolerance": 1e-300, "task.max_iterations": 10**7}


def _cases_batch(folder: Path, cases: list[dict]) -> Path:
    path = write_batch(folder, GOALS[:1])
    doc = yaml.safe_load(path.read_text())
    del doc["sweep"]
    doc["cases"] = cases
    doc["common"]["output.plots"] = False
    path.write_text(yaml.safe_dump(doc))
    return path


def _wait_started(address: str, prefix: str) -> None:
    """Until a worker has announced (to the scheduler's event log) that it runs case
    ``prefix...``; then a moment for the event to reach the batch's client."""
    deadline = time.monotonic() + STARTUP_S
    with distributed.Client(address, timeout=STARTUP_S, set_as_default=False) as client:
        while time.monotonic() < deadline:
            events = client.get_events()
            if any(
                topic.startswith("nhplan-") and msg.get("case", "").startswith(prefix)
                for topic, log in events.items()
                for _, msg in log
                if isinstance(msg, dict)
            ):
                time.sleep(0.5)
                return
            time.sleep(0.05)
    raise AssertionError(f"case {prefix} never started")


def test_every_status_is_what_happened_on_the_cluster(cluster):
    cases = [
        {"task.goal": GOALS[0]},
        {**SLOW, "task.goal": GOALS[1]},  # stopped by --case-time-limit
        {"task.goal": [1.0, 2.0]},  # refused by the worker: r = 3 for the ball
        {"task.gamma": -1.0},  # refused by the client's schema check: never sent
        {"robot.system": "differential_drive"},  # the ball has no wheels: raises on the worker
        {"task.goal": GOALS[2]},
    ]
    path = _cases_batch(cluster.client_dir, cases)
    out = cluster.client_dir / "out"
    # warm both workers first (imports, compiled kernels), so that only the endless case can
    # reach the limit even on a loaded machine
    warm = _cases_batch(cluster.client_dir / "warm", [{"task.goal": g} for g in GOALS[:4]])
    run_batch(load_batch(warm), cluster.client_dir / "warm" / "out", scheduler=cluster.address)
    start = time.monotonic()
    summary = run_batch(load_batch(path), out, scheduler=cluster.address, case_time_limit=10)
    assert time.monotonic() - start < 120  # the endless case did not hold the batch
    statuses = [r["status"] for r in summary.rows]
    assert statuses == ["converged", "timeout", "invalid", "invalid", "error", "converged"]
    timeout, goal, gamma, wheels = summary.rows[1:5]
    assert "time limit 10" in timeout["message"] and 10 <= timeout["wall_time_s"] < 20
    assert "task.goal" in goal["message"] and "3 numbers" in goal["message"]
    assert "task.gamma" in gamma["message"]
    # the message names the client's URDF, not the worker's copy of it
    urdf = str((cluster.client_dir / "urdf" / "rolling_ball.urdf").resolve())
    assert "nhplan-robots-" not in wheels["message"]
    assert urdf in wheels["message"] or "wheel" in wheels["message"]
    for r in summary.rows[1:5]:
        assert os.listdir(out / r["case"]) == ["case.json"]
    assert json.loads((out / "summary.json").read_text())["rows"] == summary.rows


def test_scheduler_gone_stops_the_batch_and_keeps_finished_cases(tmp_path):
    with running_cluster(tmp_path) as c:
        try:
            cases = [{"task.goal": GOALS[0]}, {**SLOW, "task.goal": GOALS[1]}]
            cases += [{"task.goal": g} for g in GOALS[2:4]]
            path = _cases_batch(c.client_dir, cases)
            out = c.client_dir / "out"
            batch = _batch_cli(c, path, out)
            try:
                deadline = time.monotonic() + STARTUP_S
                while not list(out.glob("0000_*/case.json")) and time.monotonic() < deadline:
                    time.sleep(0.05)
                _wait_started(c.address, "0001_")  # case 1 (endless) runs on the only worker
                c.procs[0].kill()  # the scheduler
                _, err = batch.communicate(timeout=120)
            finally:
                if batch.poll() is None:
                    batch.kill()
                    batch.wait(timeout=15)
        finally:
            c.workers["wa"].kill()
    assert batch.returncode == 2, err
    assert "the scheduler" in err and "went away" in err and "Traceback" not in err
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["converged", "crashed", "pending", "pending"]
    assert "scheduler went away while it ran" in rows[1]["message"]
    assert "converged 1, crashed 1, pending 2" in err
    assert (out / rows[0]["case"] / "dc" / "result.json").is_file()
    assert not (out / rows[2]["case"]).exists() and not (out / ".tmp").exists()


def test_ctrl_c_cancels_the_cases_on_the_cluster_and_the_batch_resumes(cluster):
    cases = [{"task.goal": GOALS[0]}, {**SLOW, "task.goal": GOALS[1]}]
    cases += [{"task.goal": g} for g in GOALS[2:4]]
    path = _cases_batch(cluster.client_dir, cases)
    out = cluster.client_dir / "out"
    cmd = [sys.executable, "-m", "nhplan.cli", "batch", str(path), "--out", str(out)]
    cmd += ["--scheduler", cluster.address]
    batch = subprocess.Popen(cmd, cwd=cluster.client_dir, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + STARTUP_S
        while len(list(out.glob("0*/case.json"))) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        _wait_started(cluster.address, "0001_")  # only the endless case 1 is left, running
        batch.send_signal(signal.SIGINT)
        _, err = batch.communicate(timeout=60)
    finally:
        if batch.poll() is None:
            batch.kill()
            batch.wait(timeout=15)
    assert batch.returncode == 130, err
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["converged", "pending", "converged", "converged"]
    assert "stopped while running" in rows[1]["message"]
    assert not (out / rows[1]["case"]).exists() and not (out / ".tmp").exists()
    with cluster.client() as client:  # the cancelled plan stopped: both workers are free
        for addr in client.scheduler_info()["workers"]:
            fut = client.submit(os.getpid, workers=[addr], pure=False)
            assert fut.result(timeout=30) > 0
    done = (rows[0], rows[2], rows[3])
    before = {r["case"]: (out / r["case"] / "case.json").stat().st_mtime_ns for r in done}
    # resume: only case 1 runs again (its time limit ends it this time)
    resumed = run_batch(load_batch(path), out, scheduler=cluster.address, case_time_limit=5)
    assert [r["status"] for r in resumed.rows] == ["converged", "timeout", "converged", "converged"]
    for r in done:
        assert (out / r["case"] / "case.json").stat().st_mtime_ns == before[r["case"]]


def test_a_case_that_kills_its_worker_is_tried_three_times_then_crashed(tmp_path):
    with running_cluster(tmp_path, nanny=True, preload="_cluster_crash_preload") as c:
        cases = [{"task.goal": GOALS[0]}, {"steps": 77}, {"task.goal": GOALS[2]}]
        path = _cases_batch(c.client_dir, cases)
        summary = run_batch(load_batch(path), c.client_dir / "out", scheduler=c.address)
        with c.client() as client:  # the nanny brought the worker back each time
            assert len(client.scheduler_info()["workers"]) == 1
    assert [r["status"] for r in summary.rows] == ["converged", "crashed", "converged"], [
        r["message"] for r in summary.rows
    ]
    message = summary.rows[1]["message"]
    assert "died 3 times" in message and message.count("tcp://127.0.0.1:") == 3
