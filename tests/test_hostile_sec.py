"""Hostile input, the security part: what ``nhplan view`` serves and to whom, YAML alias bombs
and huge sweeps, run names that climb out of ``out/``, mesh paths that point at system files."""

from __future__ import annotations

import contextlib
import http.client
import socket
import struct
import threading
import time

import pytest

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
