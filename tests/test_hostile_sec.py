"""Hostile input, the security part: what ``nhplan view`` serves and to whom, YAML alias bombs
and huge sweeps, run names that climb out of ``out/``, mesh paths that point at system files."""

from __future__ import annotations

import contextlib
import http.client
import resource
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from nhplan.cli import main
from nhplan.config import load_batch
from nhplan.config.batch import MAX_CASES
from nhplan.config.yaml_io import parse_yaml_text
from nhplan.exceptions import ConfigError
from nhplan.urdf_source import mesh_file
from nhplan.viz.server import make_server


# -- nhplan view ------------------------------------------------------------------------------
@contextlib.contextmanager
def _served(folder, timeout=10.0):
    """``(server, port)`` of a view server of ``folder`` on 127.0.0.1, shut down afterwards."""
    server = make_server(folder, 0, timeout=timeout)
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05})
    thread.start()
    try:
        yield server, server.server_address[1]
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


def _get(port, path, host=None):
    """``(status, body)`` of a GET with the Host header ``host`` (default: the server's own)."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.putrequest("GET", path, skip_host=True)
        conn.putheader("Host", host if host is not None else f"127.0.0.1:{port}")
        conn.endheaders()
        resp = conn.getresponse()
        return resp.status, resp.read()
    finally:
        conn.close()


@pytest.fixture
def page(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "animation.html").write_text("<html>nhplan page</html>")
    (folder / "plots").mkdir()
    (folder / "plots" / "path.png").write_bytes(b"png")
    return folder


def test_view_refuses_files_reached_through_a_symlink_out_of_its_folder(page):
    (page / "x").symlink_to("/")
    (page / "leak.txt").symlink_to("/etc/passwd")
    with _served(page) as (_server, port):
        assert _get(port, "/animation.html") == (200, b"<html>nhplan page</html>")
        assert _get(port, "/plots/path.png") == (200, b"png")
        for path in ("/x/etc/passwd", "/leak.txt", "/x/", "/../../etc/passwd", "/%2e%2e/etc"):
            status, body = _get(port, path)
            assert status == 404 and b"root:" not in body, path


def test_view_answers_only_its_own_loopback_host_names(page):
    with _served(page) as (_server, port):
        assert _get(port, "/animation.html", f"localhost:{port}")[0] == 200
        for host in ("evil.example", f"evil.example:{port}", "127.0.0.1", "localhost:1", ""):
            status, body = _get(port, "/animation.html", host)
            assert status in (400, 403, 421) and b"nhplan page" not in body, host


def test_view_lists_no_directory(page):
    with _served(page) as (_server, port):
        for path in ("/", "/plots", "/plots/"):
            status, body = _get(port, path)
            assert status == 404 and b"path.png" not in body and b"animation" not in body, path


def test_view_drops_a_half_sent_request_after_its_timeout_and_serves_others(page):
    with _served(page, timeout=0.5) as (_server, port):
        slow = socket.create_connection(("127.0.0.1", port), timeout=10)
        try:
            slow.sendall(b"GET /animation.html HTTP/1.1\r\nHost: 127.0.0.1")  # and no more
            t0 = time.monotonic()
            assert _get(port, "/animation.html")[0] == 200  # not blocked by the slow one
            assert slow.recv(1024) == b""  # the server closed it
            assert time.monotonic() - t0 < 5
        finally:
            slow.close()


def test_view_client_dropping_a_download_leaves_no_traceback(page, capfd):
    (page / "big.bin").write_bytes(b"\0" * (32 << 20))
    with _served(page) as (_server, port):
        s = socket.create_connection(("127.0.0.1", port), timeout=10)
        s.sendall(f"GET /big.bin HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n\r\n".encode())
        assert s.recv(65536).startswith(b"HTTP/1.0 200")
        s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        s.close()  # a reset in the middle of the download
        time.sleep(1.0)
        assert _get(port, "/animation.html")[0] == 200
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Exception" not in err, err


# -- YAML alias bombs, quoted values, huge sweeps ---------------------------------------------
ROOT = Path(__file__).resolve().parent.parent


def test_a_run_file_whose_horizon_is_an_alias_bomb_is_refused_quickly(tmp_path):
    levels = ["&a0 [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        levels.append(f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    # the anchors inside the horizon itself: one value, nine levels deep
    horizon = levels[0]
    for level in levels[1:]:
        horizon = f"[{horizon}, {level}]"
    text = (ROOT / "configs" / "ball_planning.yaml").read_text().split("\n")
    text = [line for line in text if line and not line.startswith("#")]
    text = "\n".join(text).replace("../urdf", (ROOT / "urdf").as_posix())
    text = text.replace("horizon: 5.0", f"horizon: {horizon}")
    assert len(text) < 1200
    run = tmp_path / "bomb.yaml"
    run.write_text(text)

    def limit():  # the old reader grew past 3 GB: stop it at 1 GB
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    t0 = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "nhplan.cli", "run", str(run), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=120, preexec_fn=limit,
    )  # fmt: skip
    assert time.monotonic() - t0 < 60
    err = [line for line in proc.stderr.splitlines() if "error" in line]
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert len(err) == 1 and "aliases expand to more than" in err[0] and "line 6" in err[0]
    assert len(err[0]) < 400 and "Traceback" not in proc.stderr


def test_a_recursive_alias_is_refused():
    with pytest.raises(ConfigError, match="refers to its own anchor"):
        parse_yaml_text("a: &a [1, *a]\n")


def test_aliases_within_the_bound_read_as_before():
    data = parse_yaml_text("base: &b {steps: 60, horizon: 5}\ncases: [*b, *b, {<<: *b}]")
    assert data["cases"] == [{"steps": 60, "horizon": 5}] * 3


def test_a_message_quotes_a_bounded_excerpt_of_a_long_value(tmp_path, capsys):
    run = tmp_path / "long.yaml"
    text = (ROOT / "configs" / "ball_planning.yaml").read_text()
    text = text.replace("../urdf", (ROOT / "urdf").as_posix())
    run.write_text(text.replace("horizon: 5.0", f"horizon: [{', '.join(['123456789'] * 5000)}]"))
    assert main(["run", str(run), "--out", str(tmp_path / "o")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("nhplan run: error: ") and "horizon: expected a number" in line
    assert "123456789, 123456789" in line and line.endswith("...") and len(line) < 500


def test_a_sweep_of_a_hundred_million_cases_is_refused_before_they_are_built(tmp_path, capsys):
    batch = tmp_path / "huge.yaml"
    keys = ["task.gamma", "task.tolerance", "task.max_iterations", "steps", "horizon",
            "task.goal", "lambda0", "q0"]  # fmt: skip
    batch.write_text(
        f"base: {(ROOT / 'configs' / 'ball_planning.yaml').as_posix()}\nsweep:\n"
        + "".join(f"  {k}: [{', '.join(str(v) for v in range(10))}]\n" for k in keys)
    )
    t0 = time.monotonic()
    assert main(["batch", str(batch), "--out", str(tmp_path / "o")]) == 2
    assert time.monotonic() - t0 < 10
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "sweep: expected at most 100000 cases, found 100000000" in line
    assert "10 x 10 x 10 x 10 x 10 x 10 x 10 x 10" in line
    assert not (tmp_path / "o").exists()
    assert f"{MAX_CASES:,}" in (ROOT / "docs" / "batches.md").read_text()


# -- names stay inside out/ -------------------------------------------------------------------
@pytest.mark.parametrize("name", ["/ABS/escaped", "../../escaped", "a/../../escaped", "."])
def test_a_run_name_that_leaves_out_is_refused(tmp_path, monkeypatch, capsys, name):
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    target = name.replace("/ABS", str(tmp_path))
    text = (ROOT / "configs" / "ball_planning.yaml").read_text()
    text = text.replace("name: ball_planning", f"name: {target!r}").replace(
        "../urdf", str(ROOT / "urdf")
    )
    text = text.replace("steps: 200", "steps: 60").replace(
        "max_iterations: 5000", "max_iterations: 3"
    )
    run = tmp_path / "r.yaml"
    run.write_text(text)
    assert main(["run", str(run), "--quiet"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"nhplan run: error: {run}: name: expected a name for the folder out/")
    assert not (tmp_path / "escaped").exists() and not (tmp_path / "work" / "out").exists()


def test_a_batch_name_that_leaves_out_is_refused_and_case_names_stay_inside(tmp_path, capsys):
    base = (ROOT / "configs" / "ball_planning.yaml").as_posix()
    batch = tmp_path / "b.yaml"
    escaped = tmp_path / "escaped"
    batch.write_text(f"name: {escaped}\nbase: {base}\nsweep: {{task.gamma: [0.02]}}\n")
    assert main(["batch", str(batch)]) == 2 and not escaped.exists()
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert f"{batch}: name: expected a name for the folder out/" in line
    batch.write_text(
        f"base: {base}\ncases: [{{task.inverse: ../../../x}}, {{task.inverse: /etc/x}}]\n"
    )
    names = [case.name for case in load_batch(batch).cases]
    assert names == ["0000_inverse=.._.._.._x", "0001_inverse=_etc_x"]
    assert all("/" not in n and n not in (".", "..") for n in names)


# -- mesh paths that point at system files ----------------------------------------------------
def test_a_mesh_pointing_at_etc_passwd_is_a_missing_mesh_before_planning(tmp_path, capsys):
    deep = tmp_path / "a" / "b" / "c"
    deep.mkdir(parents=True)
    text = (ROOT / "urdf" / "pioneer2dx.urdf").read_text()
    box = '<geometry><box size="0.40 0.26 0.01"/></geometry>'
    assert text.count(box) == 1
    bad = "../" * (len(deep.parts) + 2) + "etc/passwd"
    (deep / "p.urdf").write_text(
        text.replace(box, f'<geometry><mesh filename="{bad}"/></geometry>')
    )
    run = (ROOT / "configs" / "pioneer_plan.yaml").read_text()
    run = run.replace("../urdf/pioneer2dx.urdf", "p.urdf").replace("[dc, pinv]", "dc")
    run = run.replace("plots: true", "plots: false")
    (deep / "r.yaml").write_text(run)
    out = tmp_path / "out"
    assert main(["run", str(deep / "r.yaml"), "--out", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "error" not in err
    assert "meshes of 1 link(s) do not resolve (passwd)" in err  # the short line names the file
    assert (out / "animation.html").is_file() and (out / "dc" / "result.json").is_file()
    assert b"root:" not in (out / "animation.html").read_bytes()


def test_mesh_files_are_meshes_and_package_meshes_stay_in_their_package(tmp_path):
    (tmp_path / "pkg" / "m").mkdir(parents=True)
    (tmp_path / "pkg" / "m" / "a.STL").write_text("solid a\nendsolid a\n")
    (tmp_path / "secret.stl").write_text("solid s\nendsolid s\n")
    (tmp_path / "notes.txt").write_text("not a mesh")
    urdf = tmp_path / "r.urdf"
    dirs = [str(tmp_path)]
    assert mesh_file("package://pkg/m/a.STL", urdf, dirs)[0] == tmp_path / "pkg" / "m" / "a.STL"
    assert mesh_file("notes.txt", urdf, dirs)[0] is None
    assert "not a mesh file" in mesh_file(str(tmp_path / "notes.txt"), urdf, dirs)[1]
    assert mesh_file("package://pkg/../secret.stl", urdf, dirs) == (
        None, "package://pkg/../secret.stl leaves its package 'pkg'",
    )  # fmt: skip
