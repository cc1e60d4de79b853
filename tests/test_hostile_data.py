"""Faulty data and unlucky timing: a case time limit counts the case, not its worker's start-up;
an edited batch reruns its changed cases on resume; two runs into one folder are refused; a run
never writes over its own run file; workers end with a killed parent; a run failing mid-way
leaves its folder marked ``INCOMPLETE``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml
from cli_helpers import cli
from conftest import CONFIGS, ROOT, absolute_run
from test_batch import FAST, write_batch  # the same small Pioneer runs and batches

import nhplan.run
from nhplan.batch import run_batch
from nhplan.cli import main
from nhplan.config import load_batch

SLOW = {"task.mode": "fixed", "task.tolerance": 1e-300, "task.max_iterations": 10**7, "steps": 200}
GOALS = [[0.5, 0.2, 0.3], [0.6, -0.2, 0.0], [0.4, 0.3, 0.5]]
#: a spawned worker (multiprocessing's ``--multiprocessing-fork``) that starts slowly, as under
#: load: Python runs this sitecustomize before the worker's own imports
SLOW_START = """import sys, time
if "--multiprocessing-fork" in sys.argv:
    time.sleep({seconds})
"""


def write_run(path: Path, overrides: dict | None = None) -> Path:
    data = absolute_run(CONFIGS / "pioneer_plan.yaml", {**FAST, **(overrides or {})})
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def nhplan_proc(*args, env=None):
    return subprocess.Popen(
        [sys.executable, "-m", "nhplan.cli", *map(str, args)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip


def stop(proc) -> None:
    if proc.poll() is None:
        proc.kill()
        proc.communicate(timeout=30)


def wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = predicate()
        if found:
            return found
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def running_cases(out: Path) -> dict[str, int]:
    """The cases being written under ``out/.tmp`` -> the pid of the worker writing each."""
    tmp = out / ".tmp"
    try:
        return {d.name.rsplit("-", 1)[0]: int(d.name.rsplit("-", 1)[1]) for d in tmp.iterdir()}
    except (OSError, ValueError):
        return {}


def alive(pid: int) -> bool:
    """``pid`` runs (a zombie waiting for its reaper does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


# -- the case time limit ----------------------------------------------------------------------
def test_case_time_limit_counts_the_case_not_the_worker_start_up(tmp_path):
    # workers take 6 s to start (past the 4 s limit); the cases themselves take well under 1 s
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(SLOW_START.format(seconds=6))
    pythonpath = [str(site), str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(pythonpath))
    path = write_batch(tmp_path, {"sweep": {"task.goal": GOALS[:2]}})
    out = tmp_path / "out"
    proc = nhplan_proc("batch", path, "--out", out, "--workers", "2", "--case-time-limit", "4",
                       env=env)  # fmt: skip
    try:
        _, err = proc.communicate(timeout=240)
    finally:
        stop(proc)
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["converged", "converged"], err
    assert proc.returncode == 0, err
    assert all(r["wall_time_s"] < 4 for r in rows)


# -- an edited batch -------------------------------------------------------------------------
def test_resume_reruns_the_cases_whose_run_changed_and_keeps_the_others(tmp_path, capsys):
    path = write_batch(tmp_path, {"cases": [{"task.goal": g} for g in GOALS]})
    out = tmp_path / "out"
    first = run_batch(load_batch(path), out, workers=1).rows
    assert [r["status"] for r in first] == ["converged"] * 3
    stamp = {r["case"]: (out / r["case"] / "case.json").stat().st_mtime_ns for r in first}
    # the edit is below the folder name's 6 significant digits: the same case folder
    edited = [GOALS[0], [0.6, -0.2, 0.0], [0.4, 0.3, 0.5000004]]
    doc = yaml.safe_load(path.read_text())
    doc["cases"] = [{"task.goal": g} for g in edited]
    path.write_text(yaml.safe_dump(doc))
    batch = load_batch(path)
    assert [c.name for c in batch.cases] == [r["case"] for r in first]

    assert main(["batch", str(path), "--out", str(out), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "2 of 3 cases already done" in err and "1 of 3 cases changed" in err
    again = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in again] == ["converged"] * 3
    for r in first[:2]:  # unchanged: reused as they were
        assert (out / r["case"] / "case.json").stat().st_mtime_ns == stamp[r["case"]]
    changed = first[2]["case"]
    assert (out / changed / "case.json").stat().st_mtime_ns != stamp[changed]
    result = json.loads((out / changed / "dc" / "result.json").read_text())
    assert result["goal"] == edited[2]
    # an edit of the base changes every case
    base = yaml.safe_load((tmp_path / "base.yaml").read_text())
    base["task"]["tolerance"] = 5e-5
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    assert main(["batch", str(path), "--out", str(out), "--workers", "1"]) == 0
    assert "3 of 3 cases changed" in capsys.readouterr().err


# -- one folder, one writer ------------------------------------------------------------------
def test_a_second_run_into_a_folder_in_use_exits_2_naming_it(tmp_path):
    slow = write_run(tmp_path / "slow.yaml", SLOW)
    fast = write_run(tmp_path / "fast.yaml")
    out = tmp_path / "out"
    first = nhplan_proc("run", slow, "--out", out, "-q")
    try:
        wait_for(out.is_dir, 120, "the first run's folder")  # it plans from then on
        time.sleep(1.0)
        second = cli("run", fast, "--out", out, "-q")  # in-process: the lock is the first's
        err = second.stderr
        assert first.poll() is None  # still running: it held the folder all along
    finally:
        stop(first)
    assert second.returncode == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("nhplan run: error: --out:"), err
    assert str(out) in lines[0] and "in use by another nhplan run" in lines[0]
    assert not (out / "config.yaml").exists()  # the second wrote nothing
    # the lock dies with its holder (SIGKILL): the folder is usable again
    assert main(["run", str(fast), "--out", str(out), "-q"]) == 0
    assert not (out / ".nhplan.lock").exists() and (out / "config.yaml").is_file()


def test_a_second_batch_into_a_folder_in_use_exits_2(tmp_path, capsys):
    path = write_batch(tmp_path, {"cases": [SLOW]})
    out = tmp_path / "out"
    first = nhplan_proc("batch", path, "--out", out, "--workers", "1", "-q")
    pid = None
    try:
        pid = next(iter(wait_for(lambda: running_cases(out), 120, "the first batch's case")))
        pid = running_cases(out)[pid]
        second = ["batch", str(path), "--out", str(out), "--case-time-limit", "20"]
        assert main(second) == 2  # (bounded in time should the folder not be refused)
        assert first.poll() is None
    finally:
        first.terminate()  # SIGTERM: the batch stops its worker
        try:
            first.communicate(timeout=60)
        finally:
            stop(first)
            if pid is not None and alive(pid):
                os.kill(pid, signal.SIGKILL)
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("nhplan batch: error: --out:") and str(out) in err[-1]
    assert "in use by another nhplan run or batch" in err[-1]


# -- the run file is the user's ---------------------------------------------------------------
def test_run_refuses_an_out_where_config_yaml_is_the_run_file(tmp_path, capsys):
    run_file = write_run(tmp_path / "d" / "config.yaml")
    before = run_file.read_bytes()
    assert main(["run", str(run_file), "--out", str(run_file.parent), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("nhplan run: error: --out:"), err
    assert str(run_file) in err[0] and "choose another --out" in err[0]
    assert run_file.read_bytes() == before
    assert sorted(os.listdir(run_file.parent)) == ["config.yaml"]


# -- a killed batch parent ------------------------------------------------------------------
def test_workers_end_when_the_batch_parent_is_killed(tmp_path):
    path = write_batch(tmp_path, {"cases": [SLOW, {**SLOW, "task.goal": GOALS[1]}]})
    out = tmp_path / "out"
    proc = nhplan_proc("batch", path, "--out", out, "--workers", "2", "-q")
    pids: list[int] = []
    try:
        pids = list(wait_for(lambda: (lambda r: r if len(r) == 2 else None)(running_cases(out)),
                             180, "two running cases").values())  # fmt: skip
        time.sleep(1.0)  # both inside their plans
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 10
        while any(alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [p for p in pids if alive(p)]
    finally:
        for p in pids:  # never leave a worker behind, even when the test fails
            if alive(p):
                os.kill(p, signal.SIGKILL)
        _, err = proc.communicate(timeout=30)  # the workers held stderr open
    assert not left, f"workers still running 10 s after their parent died: {left}"
    assert "Traceback" not in err, err
    assert (out / "INCOMPLETE").is_file()  # the killed batch's folder says so


# -- a run failing mid-way ------------------------------------------------------------------
def test_a_run_failing_after_its_first_inverse_leaves_its_folder_marked(tmp_path, monkeypatch):
    run_file = write_run(tmp_path / "run.yaml", {"task.inverse": ["dc", "pinv"]})
    solve = nhplan.run.solve

    def fails_on_the_second(config, system, inverse, *args, **kwargs):
        if inverse == "pinv":
            raise OSError(28, "No space left on device")
        return solve(config, system, inverse, *args, **kwargs)

    monkeypatch.setattr(nhplan.run, "solve", fails_on_the_second)
    out = tmp_path / "out"
    assert main(["run", str(run_file), "--out", str(out), "-q"]) != 0
    assert (out / "dc" / "result.json").is_file()  # the first inverse was written ...
    assert (out / "INCOMPLETE").is_file()  # ... and the folder says it is not complete
    assert not (out / "config.yaml").exists() and not (out / ".nhplan.lock").exists()
    monkeypatch.setattr(nhplan.run, "solve", solve)
    assert main(["run", str(run_file), "--out", str(out), "-q"]) == 0
    assert sorted(os.listdir(out)) == ["config.yaml", "dc", "pinv"]  # complete: no marker


def test_a_finished_batch_folder_is_not_marked(tmp_path):
    path = write_batch(tmp_path, {"cases": [{"task.goal": GOALS[0]}]})
    out = tmp_path / "out"
    assert main(["batch", str(path), "--out", str(out), "--workers", "1", "-q"]) == 0
    assert sorted(os.listdir(out)) == ["0000_goal=0.5,0.2,0.3", "summary.csv", "summary.json"]


def test_a_run_refused_before_its_first_file_leaves_no_folder(tmp_path):
    """A run refused after its folder was locked (a rollout from lambda0 that is not finite)
    leaves no empty folder behind; a folder that existed before stays."""
    data = absolute_run(CONFIGS / "ball_planning.yaml")
    data["lambda0"][0] = 1e300
    run = tmp_path / "run.yaml"
    run.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    proc = cli("run", run, "--out", out, "-q", cwd=ROOT)
    assert proc.returncode == 2, proc.stderr
    assert "lambda0" in proc.stderr and not out.exists()
    out.mkdir()
    proc = cli("run", run, "--out", out, "-q", cwd=ROOT)
    assert proc.returncode == 2 and out.is_dir() and not list(out.iterdir())
