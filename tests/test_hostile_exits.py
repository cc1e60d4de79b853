"""Hostile and faulty input that used to end in exit 3 or a traceback: each is now exit 2 (bad
input) with one line on stderr naming what was wrong and where, or exit 1 with a complete
result. ``nhplan.cli.main`` is called in-process (faults of the OS are simulated there)."""

from __future__ import annotations

import contextlib
import errno
import os
import socket
import subprocess
import threading
import time
from pathlib import Path

import pytest
import yaml
from cli_helpers import cli
from conftest import ROOT
from helpers import edited_urdf, pioneer_run

from nhplan.cli import main

URDF = ROOT / "urdf"
PIONEER = URDF / "pioneer2dx.urdf"
NO_TRACE = "Traceback"


def _cli(args: list) -> tuple[int, str]:
    """``nhplan ARGS`` in-process (:func:`cli_helpers.cli`): the exit code and stderr."""
    proc = cli(*args)
    return proc.returncode, proc.stderr


def _one_line(err: str) -> str:
    """The single line on stderr (asserted: one, no traceback)."""
    assert NO_TRACE not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def _write(path, data) -> str:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


# -- a start whose rollout overflows ----------------------------------------------------------
@pytest.mark.parametrize("mode", ["adaptive", "fixed"])
@pytest.mark.parametrize(
    ("key", "value"), [("lambda0", [1e300, 0, 0, 0.1, 0, 0]), ("q0", [1e308, 0, 0])]
)
def test_start_whose_rollout_overflows_is_bad_input(key, value, mode, tmp_path):
    """lambda0[0] = 1e300 or q0[0] = 1e308: the error overflows; refused naming the key."""
    data = pioneer_run(str(PIONEER), mode=mode)
    data[key] = value
    run = _write(tmp_path / "run.yaml", data)
    out = tmp_path / "o"
    code, err = _cli(["run", run, "--out", str(out), "-q"])
    line = _one_line(err)
    assert code == 2, err
    assert line.startswith(f"nhplan run: error: {run}: {key}: expected")
    assert "not finite" in line or "non-finite" in line
    assert not (out / "dc" / "result.json").exists()


def test_unfinite_record_is_worded_not_formatted():
    """A record whose error is not finite (null in JSON) is shown in words, not a crash."""
    from nhplan.tasks.immobilize import Immobilization
    from nhplan.tasks.plan import PlanTask

    rec = {"converged": False, "error": None, "iterations": 3, "jacobian_evaluations": 4}
    rec["wall_time_s"] = 0.5
    (line,) = PlanTask.result_lines("dc", rec, True, "stalled")
    assert "error not finite after 3 iterations" in line
    assert PlanTask.legend(rec, True).startswith("final error not finite")
    rec = {"max_drift": None, "theta": [0.0, 2.0], "wall_time_s": 0.5}
    assert "max drift not finite over" in Immobilization.result_lines("dc", rec, True, "")[0]
    assert Immobilization.legend(rec, True) == "max drift not finite"


# -- YAML nested too deeply --------------------------------------------------------------------
@pytest.mark.parametrize("command", ["run", "batch"])
@pytest.mark.parametrize("opening", ["[", "{a: "])
def test_yaml_nested_too_deeply_is_bad_input(command, opening, tmp_path):
    """100k nested brackets: one line saying so, not a RecursionError (exit 3)."""
    closing = "]" if opening == "[" else "}"
    path = tmp_path / "deep.yaml"
    path.write_text("name: x\nq0: " + opening * 100_000 + "1" + closing * 100_000 + "\n")
    code, err = _cli([command, str(path), "--out", str(tmp_path / "o"), "-q"])
    line = _one_line(err)
    assert code == 2
    assert line.startswith(f"nhplan {command}: error: {path}: <yaml>: expected YAML nested")
    assert "nested too deeply" in line
    assert len(line) < 300


# -- a folder that cannot be written, a full disk -------------------------------------------------
def _no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


@contextlib.contextmanager
def _tmpfs(folder: Path, options: str):
    """A small tmpfs mounted at ``folder`` (root only; the test is skipped where it fails)."""
    folder.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


def test_run_on_a_full_disk_is_one_line_naming_the_file(tmp_path, monkeypatch):
    """ENOSPC while a result file is written (simulated): exit 2, the file and the OS's words."""
    run = _write(tmp_path / "run.yaml", pioneer_run(str(PIONEER)))
    monkeypatch.setattr(os, "fsync", _no_space)
    out = tmp_path / "o"
    code, err = _cli(["run", run, "--out", str(out), "-q"])
    line = _one_line(err)
    assert code == 2
    assert line.startswith(f"nhplan run: error: {out}{os.sep}")
    assert line.endswith("No space left on device (ENOSPC)")
    assert not list(out.rglob("*.tmp"))  # no temporary file is left


@pytest.mark.parametrize(("options", "words"), [("size=16k", "ENOSPC"), ("ro", "EROFS")])
def test_run_on_a_full_or_read_only_tmpfs(options, words, tmp_path):
    """A real small (or read-only) filesystem under --out: exit 2, one line naming the path."""
    data = pioneer_run(str(PIONEER))
    data["output"]["plots"] = True  # more than 16 kB
    run = _write(tmp_path / "run.yaml", data)
    with _tmpfs(tmp_path / "mnt", options) as mnt:
        code, err = _cli(["run", run, "--out", str(mnt / "o"), "-q"])
    line = _one_line(err)
    assert code == 2
    assert line.startswith(f"nhplan run: error: {mnt / 'o'}") and line.endswith(f"({words})")


def test_run_into_an_unwritable_path(tmp_path):
    """--out under /proc (not writable even by root): exit 2 naming it."""
    run = _write(tmp_path / "run.yaml", pioneer_run(str(PIONEER)))
    code, err = _cli(["run", run, "--out", "/proc/nhplan-out", "-q"])
    line = _one_line(err)
    assert code == 2
    assert line.startswith("nhplan run: error: /proc/nhplan-out: ")


def _batch(tmp_path) -> str:
    base = _write(tmp_path / "base.yaml", pioneer_run(str(PIONEER)))
    batch = {"name": "b", "base": base, "sweep": {"task.goal": [[0.5, 0.2, 0.3]]}}
    return _write(tmp_path / "batch.yaml", batch)


def test_batch_whose_summary_cannot_be_written(tmp_path, monkeypatch):
    """ENOSPC on summary.json (simulated in the parent): exit 2 naming it; the old summary and
    the finished case stay."""
    import nhplan.atomic

    batch, out = _batch(tmp_path), tmp_path / "o"
    assert _cli(["batch", batch, "--out", str(out), "-q", "-j", "1"])[0] == 1
    before = (out / "summary.json").read_bytes()
    import nhplan.batch.runner

    monkeypatch.setattr(nhplan.batch.runner, "mark_incomplete", lambda *a: None)  # summary first
    monkeypatch.setattr(nhplan.atomic.os, "fsync", _no_space)
    code, err = _cli(["batch", batch, "--out", str(out), "-q", "--force", "-j", "1"])
    line = _one_line(err)
    assert code == 2
    assert line == f"nhplan batch: error: {out / 'summary.json'}: No space left on device (ENOSPC)"
    assert (out / "summary.json").read_bytes() == before
    assert (out / "0000_goal=0.5,0.2,0.3" / "case.json").is_file()


def test_batch_case_on_a_full_disk_is_a_failed_row(tmp_path, monkeypatch):
    """A worker that cannot publish its case records it as failed, naming the OS error
    (instead of dying with a traceback)."""
    from nhplan.batch import local
    from nhplan.config import load_batch

    batch = load_batch(_batch(tmp_path))
    from nhplan.batch.jobs import Job

    job = Job.for_case(batch, batch.cases[0])
    monkeypatch.setattr(local, "publish_case", lambda *a, **k: _no_space())
    (row,) = local.run_job(job, tmp_path / "o")
    assert row.status == "error"
    assert row.message == "case folder not written: No space left on device (ENOSPC)"
    assert not list((tmp_path / "o").rglob("*.json"))


@pytest.mark.parametrize("options", ["size=4k", "ro"])  # one page: the summary does not fit
def test_batch_on_a_full_or_read_only_tmpfs(options, tmp_path):
    """A real batch on a full (or read-only) filesystem: exit 2 with one line, no worker
    traceback."""
    batch = _batch(tmp_path)
    with _tmpfs(tmp_path / "mnt", options) as mnt:
        code, err = _cli(["batch", batch, "--out", str(mnt / "o"), "-q", "-j", "1"])
    line = _one_line(err)
    assert code == 2
    assert line.startswith(f"nhplan batch: error: {mnt / 'o'}")
    assert line.endswith("(ENOSPC)" if options != "ro" else "(EROFS)")


# -- --scheduler ----------------------------------------------------------------------------------
@pytest.mark.parametrize("address", ["not a url", "tcp://127.0.0.1:99999", "http://h:1", "h:"])
def test_scheduler_that_is_not_an_address(address, tmp_path):
    """Refused at once, before any folder is made, naming --scheduler and the form expected."""
    out = tmp_path / "o"
    start = time.monotonic()
    code, err = _cli(["batch", _batch(tmp_path), "--out", str(out), "--scheduler", address])
    line = _one_line(err)
    assert code == 2 and time.monotonic() - start < 5
    assert line == (
        "nhplan batch: error: --scheduler: expected a Dask scheduler address tcp://HOST:PORT "
        f"(e.g. tcp://127.0.0.1:8786), found {address!r}"
    )
    assert not out.exists()


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def _babbler():
    """A server on 127.0.0.1 that answers every connection with bytes that are not Dask's."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    server.settimeout(0.2)
    stop = threading.Event()

    def serve():
        while not stop.is_set():
            try:
                conn, _ = server.accept()
            except OSError:
                continue
            with conn:
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n" * 4)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield server.getsockname()[1]
    finally:
        stop.set()
        thread.join(5)
        server.close()


@pytest.mark.parametrize("kind", ["closed", "not dask"])
def test_scheduler_that_does_not_answer(kind, tmp_path):
    """A well-formed address where no scheduler answers: exit 2 within a bounded time, naming
    it (not exit 3 after 20 s of retries)."""
    with contextlib.ExitStack() as stack:
        port = _closed_port() if kind == "closed" else stack.enter_context(_babbler())
        address = f"tcp://127.0.0.1:{port}"
        start = time.monotonic()
        code, err = _cli(
            ["batch", _batch(tmp_path), "-q", "--out", str(tmp_path / "o"), "--scheduler", address]
        )
        took = time.monotonic() - start
    line = _one_line(err)
    assert code == 2 and took < 15, (code, took)
    assert line.startswith(
        f"nhplan batch: error: --scheduler: no Dask scheduler answers at {address}"
    )
    words = "Timed out trying to connect" if kind == "closed" else "is not a Dask scheduler"
    assert words in line and len(line) < 300


# -- a wheel of radius <= 0 -------------------------------------------------------------------
@pytest.mark.parametrize("radius", ["0", "-0.0825", "nan"])
@pytest.mark.parametrize("command", ["inspect", "run"])
def test_wheel_cylinder_of_radius_not_positive(command, radius, tmp_path):
    """A wheel cylinder of radius 0 (exit 3) or -0.0825 (accepted and printed): refused naming
    the link, the joint and the radius."""
    old = '<cylinder radius="0.0825" length="0.037"/>'
    urdf = edited_urdf(
        tmp_path, "bad.urdf", PIONEER, (old, f'<cylinder radius="{radius}" length="0.037"/>')
    )
    if command == "inspect":
        args = ["inspect", str(urdf), "--system", "differential_drive"]
    else:
        run = _write(tmp_path / "run.yaml", pioneer_run(str(urdf)))
        args = ["run", run, "--out", str(tmp_path / "o"), "-q"]
    code, err = _cli(args)
    line = _one_line(err)
    assert code == 2
    assert line.endswith(
        f"{urdf}: link 'left_wheel' (wheel of joint 'left_wheel_joint'): cylinder radius: "
        f"expected a radius > 0 [m], found {float(radius):g}"
    )
    assert not (tmp_path / "o").exists()


def test_car_wheel_sphere_of_radius_zero(tmp_path):
    """The same for a car's wheel, here made a sphere of radius 0."""
    old = '<cylinder radius="0.08" length="0.05"/>'
    urdf = edited_urdf(tmp_path, "car.urdf", URDF / "car.urdf", (old, '<sphere radius="0"/>'))
    code, err = _cli(["inspect", str(urdf), "--system", "car"])
    line = _one_line(err)
    assert code == 2
    assert "sphere radius: expected a radius > 0 [m], found 0" in line and "wheel of joint" in line


# -- URDF links defined twice, joints that are not a tree --------------------------------------
def _pioneer_with(tmp_path, kind: str) -> Path:
    text = PIONEER.read_text()
    if kind == "duplicate link":
        i = text.index('<link name="left_wheel"')
        j = text.index("</link>", i) + len("</link>")
        text = text[:j] + "\n" + text[i:j] + text[j:]
    else:
        child = {"two parents": "right_wheel", "loop": "base_footprint"}[kind]
        extra = (
            f'<joint name="extra" type="fixed"><parent link="left_wheel"/>'
            f'<child link="{child}"/></joint>\n'
        )
        k = text.rindex("</robot>")
        text = text[:k] + extra + text[k:]
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("kind", "words"),
    [
        ("duplicate link", "link 'left_wheel' is defined 2 times; expected each <link> name once"),
        (
            "two parents",
            "link 'right_wheel' is the child of two joints ('right_wheel_joint' and 'extra'); "
            "expected a tree: one parent joint per link",
        ),
        (
            "loop",
            "the joints form a loop (base_link -> left_wheel -> base_footprint -> base_link); "
            "expected a tree of links",
        ),
    ],
)
def test_urdf_that_is_not_a_tree_is_named_by_nhplan_alone(kind, words, tmp_path, capfd):
    """nhplan's own line, with no urdfdom line (printed from C++ on fd 2) before it."""
    urdf = _pioneer_with(tmp_path, kind)
    code = main(["inspect", str(urdf), "--system", "differential_drive"])
    line = _one_line(capfd.readouterr().err)
    assert code == 2
    assert line == f"nhplan inspect: error: {urdf}: {words}"


# -- joint limits with lower > upper ------------------------------------------------------------
@pytest.mark.parametrize("command", ["inspect", "run"])
def test_steering_limits_lower_above_upper_name_the_joint(command, tmp_path):
    """inspect said nothing and run blamed q0: both now name the URDF joint and its limits."""
    from conftest import CONFIGS, absolute_run

    old = '<limit lower="-0.7" upper="0.7" effort="10" velocity="2"/>'
    new = '<limit lower="0.7" upper="-0.7" effort="10" velocity="2"/>'
    urdf = edited_urdf(tmp_path, "car.urdf", URDF / "car.urdf", (old, new))
    if command == "inspect":
        args = ["inspect", str(urdf), "--system", "car"]
    else:
        data = absolute_run(CONFIGS / "car_parallel_park.yaml", {"steps": 40})
        data["robot"]["urdf"] = str(urdf)
        args = ["run", _write(tmp_path / "run.yaml", data), "--out", str(tmp_path / "o"), "-q"]
    code, err = _cli(args)
    line = _one_line(err)
    assert code == 2
    assert line.endswith(
        f"{urdf}: joint 'front_left_steering_joint': lower limit 0.7 > upper limit -0.7; "
        "expected lower <= upper"
    )


# -- --q0 entries that are not finite; a base that is not a run file ---------------------------
@pytest.mark.parametrize(
    ("q0", "k", "shown"), [(["nan", "0", "0"], 0, "nan"), (["0", "inf", "0"], 1, "inf")]
)
def test_inspect_q0_entry_not_finite_is_named(q0, k, shown):
    """--q0 nan 0 0 said "found 3": the entry that is not finite is named."""
    args = ["inspect", str(PIONEER), "--system", "differential_drive", "--q0", *q0]
    code, err = _cli(args)
    assert code == 2
    assert (
        _one_line(err)
        == f"nhplan inspect: error: --q0[{k}]: expected a finite number, found {shown}"
    )


def test_batch_base_that_is_not_a_run_file_is_not_echoed(tmp_path):
    """base: /etc/passwd echoed the whole file: one short line naming the base."""
    secret = tmp_path / "notes.txt"
    secret.write_text("\n".join(f"user{i}:x:{i}:{i}::/home/user{i}:/bin/sh" for i in range(500)))
    batch = _write(tmp_path / "batch.yaml", {"base": str(secret), "sweep": {"steps": [10]}})
    code, err = _cli(["batch", batch, "--out", str(tmp_path / "o"), "-q"])
    line = _one_line(err)
    assert code == 2
    assert line == (
        f"nhplan batch: error: {batch}: base: expected a run file (a YAML mapping of run keys), "
        f"found '{secret} (text)'"
    )
    assert "user1" not in line
