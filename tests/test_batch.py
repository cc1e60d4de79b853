"""Batches: failures are recorded while the others finish, reruns skip finished cases, Dask gives
the local summary, dead workers / time limits / interrupts (SIGINT, SIGTERM) lose nothing and
resume to the summary of an uninterrupted batch."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from cli_helpers import ball_run, cli
from conftest import CONFIGS, absolute_run

from nhplan.batch import run_batch
from nhplan.cli import main
from nhplan.config import load_batch

FAST = {"steps": 40, "output.animation": False, "output.plots": False, "task.inverse": "dc"}
GOALS = [[0.5, 0.2, 0.3], [0.6, -0.2, 0.0], [0.4, 0.3, 0.5], [0.7, 0.1, -0.2]]


def write_batch(tmp_path: Path, doc: dict, base_overrides: dict | None = None) -> Path:
    base = absolute_run(CONFIGS / "pioneer_plan.yaml", {**FAST, **(base_overrides or {})})
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump({"name": "t", "base": "base.yaml", **doc}))
    return path


def strip(rows):
    """Summary rows without the wall time (the only field allowed to differ between runs)."""
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_failing_case_is_recorded_and_rerun_skips(tmp_path, capsys):
    goals = [GOALS[0], [1.0, 2.0], GOALS[1]]  # the middle goal has the wrong length
    path = write_batch(tmp_path, {"sweep": {"task.goal": goals}})
    out = tmp_path / "out"
    code = main(["batch", str(path), "--out", str(out), "--workers", "2"])
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["index"] for r in summary] == [0, 1, 2]
    assert [r["status"] for r in summary] == ["converged", "invalid", "converged"]
    assert "task.goal" in summary[1]["message"] and "3 numbers" in summary[1]["message"]
    for r in (summary[0], summary[2]):
        assert r["error"] < 1e-4 and r["iterations"] >= 1 and r["wall_time_s"] > 0
        assert (out / r["case"] / "dc" / "result.json").is_file()
    csv_lines = (out / "summary.csv").read_text().splitlines()
    assert csv_lines[0].startswith("case,index,overrides,inverse,status,converged")
    assert len(csv_lines) == 4
    assert not (out / ".tmp").exists()
    capsys.readouterr()

    before = {r["case"]: (out / r["case"] / "case.json").stat().st_mtime_ns for r in summary}
    assert main(["batch", str(path), "--out", str(out), "--workers", "1"]) == 1  # 1 case left
    err = capsys.readouterr().err
    assert "2 of 3 cases already done" in err
    again = json.loads((out / "summary.json").read_text())["rows"]
    assert again == summary or strip(again) == strip(summary)
    for r in (summary[0], summary[2]):  # finished cases were not touched
        assert (out / r["case"] / "case.json").stat().st_mtime_ns == before[r["case"]]
    # --force reruns everything
    assert main(["batch", str(path), "--out", str(out), "--force", "-q"]) == 1
    assert (out / summary[0]["case"] / "case.json").stat().st_mtime_ns != before[summary[0]["case"]]


def test_case_that_raises_is_recorded(tmp_path):
    # a URDF that is not a differential drive: the constraint layer raises inside the case
    arm = str(CONFIGS.parent / "urdf" / "planar_3r.urdf")
    path = write_batch(tmp_path, {"cases": [{"task.goal": GOALS[0]}, {"robot.urdf": arm}]})
    summary = run_batch(load_batch(path), tmp_path / "out", workers=1)
    statuses = [r["status"] for r in summary.rows]
    assert statuses == ["converged", "error"]
    assert "planar_3r" in summary.rows[1]["message"] or "wheel" in summary.rows[1]["message"]


def test_dask_local_cluster_gives_the_local_summary(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    path = write_batch(tmp_path, {"sweep": {"task.goal": GOALS[:3]}})
    local = run_batch(load_batch(path), tmp_path / "local", workers=2)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:  # fmt: skip
        remote = run_batch(load_batch(path), tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert strip(remote.rows) == strip(local.rows)
    assert all(r["status"] == "converged" for r in local.rows)
    for r in local.rows:
        a = json.loads((tmp_path / "local" / r["case"] / "dc" / "result.json").read_text())
        b = json.loads((tmp_path / "dask" / r["case"] / "dc" / "result.json").read_text())
        a.pop("wall_time_s"), b.pop("wall_time_s")
        assert a == b  # bit-identical numbers


SLOW = {"task.mode": "fixed", "task.tolerance": 1e-300, "task.max_iterations": 10**7, "steps": 200}


def _batch_proc(path, out, *extra):
    return subprocess.Popen(
        [sys.executable, "-m", "nhplan.cli", "batch", str(path), "--out", str(out), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def _wait_for_tmp_case(out: Path, name_prefix: str, timeout: float = 120) -> int:
    """The pid of the worker running the case whose folder starts with ``name_prefix``."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        tmp = out / ".tmp"
        if tmp.is_dir():
            for d in tmp.iterdir():
                if d.name.startswith(name_prefix):
                    return int(d.name.rsplit("-", 1)[1])
        time.sleep(0.05)
    raise AssertionError("the case never started")


def test_killed_worker_and_time_limit_are_recorded(tmp_path):
    cases = [
        {"task.goal": GOALS[0]},
        {**SLOW, "task.goal": GOALS[1]},  # killed by the test
        {**SLOW, "task.goal": GOALS[2]},  # killed by the time limit
        {"task.goal": GOALS[3]},
    ]
    path = write_batch(tmp_path, {"cases": cases})
    out = tmp_path / "out"
    # 10 s: the limit counts the case, not its worker's start-up and imports (test_hostile_data
    # holds cases of well under 1 s to 4 s); the slow one runs into it, burning CPU until then
    proc = _batch_proc(path, out, "--workers", "2", "--case-time-limit", "10")
    try:
        pid = _wait_for_tmp_case(out, "0001_")
        os.kill(pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, err
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["converged", "crashed", "timeout", "converged"]
    assert "exit code -9" in rows[1]["message"]
    assert "time limit" in rows[2]["message"]
    assert not (out / ".tmp").exists()


def test_interrupted_batch_resumes_to_the_same_summary(tmp_path):
    goals = GOALS + [[0.55, 0.25, 0.1], [0.45, -0.1, 0.2]]
    path = write_batch(
        tmp_path, {"sweep": {"task.goal": goals}}, {"steps": 200, "task.mode": "fixed"}
    )
    full = run_batch(load_batch(path), tmp_path / "full", workers=1)
    out = tmp_path / "out"
    proc = _batch_proc(path, out, "--workers", "1")
    try:
        _wait_for_tmp_case(out, "0002_")  # cases 0 and 1 are done, 2 is running
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    partial = json.loads((out / "summary.json").read_text())["rows"]
    statuses = [r["status"] for r in partial]
    assert statuses[:2] == ["converged", "converged"] and "pending" in statuses
    assert not (out / ".tmp").exists()
    for r in partial:  # a case folder exists only when complete
        if r["status"] == "pending":
            assert not (out / r["case"]).exists()
    assert main(["batch", str(path), "--out", str(out), "--workers", "1", "-q"]) == 0
    resumed = json.loads((out / "summary.json").read_text())["rows"]
    diff = [(a, b) for a, b in zip(strip(resumed), strip(full.rows), strict=True) if a != b]
    assert not diff, diff


def test_sigterm_mid_batch_stops_cleanly_and_resumes_to_the_same_summary(tmp_path):
    path = write_batch(
        tmp_path, {"sweep": {"task.goal": GOALS}}, {"steps": 200, "task.mode": "fixed"}
    )
    full = run_batch(load_batch(path), tmp_path / "full", workers=1)
    assert [r["status"] for r in full.rows] == ["converged"] * 4
    out = tmp_path / "out"
    proc = _batch_proc(path, out, "--workers", "1")
    try:
        _wait_for_tmp_case(out, "0001_")  # case 0 is done, case 1 is running
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    partial = json.loads((out / "summary.json").read_text())["rows"]
    statuses = [r["status"] for r in partial]
    assert statuses[0] == "converged" and "pending" in statuses
    assert not (out / ".tmp").exists()
    for r in partial:
        folder = out / r["case"]
        if r["status"] == "pending":  # no half-written case
            assert not folder.exists()
        else:
            assert (folder / "case.json").is_file() and (folder / "dc" / "result.json").is_file()
    assert main(["batch", str(path), "--out", str(out), "--workers", "1", "-q"]) == 0
    resumed = json.loads((out / "summary.json").read_text())["rows"]
    assert strip(resumed) == strip(full.rows)
    for r in full.rows:  # the resumed cases computed the same numbers
        a = json.loads((tmp_path / "full" / r["case"] / "dc" / "result.json").read_text())
        b = json.loads((out / r["case"] / "dc" / "result.json").read_text())
        a.pop("wall_time_s"), b.pop("wall_time_s")
        assert a == b


def test_progress_is_one_live_line_on_a_terminal_and_plain_lines_otherwise(tmp_path):
    import fcntl
    import pty
    import struct
    import termios

    goals = [GOALS[0], [1.0, 2.0], GOALS[1]]  # the middle case is invalid
    path = write_batch(tmp_path, {"sweep": {"task.goal": goals}})
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "nhplan.cli", "batch", str(path), "--out", str(tmp_path / "a")]
            + ["--workers", "1"],
            stdout=subprocess.PIPE, stderr=slave, text=True,
        )  # fmt: skip
        os.close(slave)
        chunks = []
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        proc.wait(timeout=120)
    finally:
        os.close(master)
    tty = b"".join(chunks).decode(errors="replace")
    assert proc.returncode == 1
    assert "\r" in tty and "3/3 done, 1 failed" in tty and "ETA" in tty
    assert "case/s" in tty or "s/case" in tty  # the rate
    assert "[2/3] 0001_goal=1,2: invalid" in tty  # a failed case is told above the line
    assert "[1/3]" not in tty and "[3/3]" not in tty  # no line per converged case
    assert "summary: converged 2, invalid 1" in tty

    proc = cli("batch", path, "--out", tmp_path / "b", "--workers", "1")  # stderr not a tty
    err = proc.stderr
    assert proc.returncode == 1
    assert "\r" not in err and "ETA" not in err  # not a terminal: no live line
    assert "[1/3] 0000_" in err and "[3/3] 0002_" in err
    assert "summary: converged 2, invalid 1" in err


def test_summary_csv_keeps_numbers_as_numbers(tmp_path):
    run = ball_run(tmp_path, **{"task.max_iterations": 2, "steps": 50})
    batch = {
        "base": str(run),
        "common": {"task.inverse": "dc", "output": {"plots": False, "animation": False}},
        "cases": [{"task.goal": [1, 0, "-pi/2"], "task.tolerance": "1e-3", "name": "pi/2"}],
    }
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump(batch))
    proc = cli("batch", path, "--out", tmp_path / "out", "--workers", "1", "--quiet")
    assert proc.returncode in (0, 1), proc.stderr
    with open(tmp_path / "out" / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    overrides = json.loads(rows[0]["overrides"])
    assert overrides["task.goal"] == [1, 0, -math.pi / 2]
    assert overrides["task.tolerance"] == 1e-3
    assert overrides["name"] == "pi/2"  # a string key stays a string
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["rows"][0]["overrides"]["task.goal"][2] == -math.pi / 2
