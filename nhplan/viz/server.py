"""``nhplan view``: serve a run folder's ``animation.html`` on 127.0.0.1 only.

The page is self-contained, so a plain static HTTP server is enough (no Meshcat server, no
websocket). The socket is bound to the loopback interface and closed on Ctrl-C / SIGTERM.

What it serves: only regular files whose real path (symlinks resolved) lies inside the folder,
never a directory listing, and only to requests whose ``Host`` header is ``127.0.0.1:PORT`` or
``localhost:PORT`` (a page of another site that rebinds its DNS name to 127.0.0.1 gets 421).
A connection that sends nothing for :data:`TIMEOUT` seconds is closed, and a client that drops
a download costs a debug log line, not a traceback.
"""

from __future__ import annotations

import email.utils
import functools
import logging
import os
from collections.abc import Callable
from http import HTTPStatus
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

from ..exceptions import NhplanError

log = logging.getLogger(__name__)

HOST = "127.0.0.1"
#: seconds a connection may stay silent (a half-sent request, an idle keep-alive) [s]
TIMEOUT = 10.0


class _Handler(SimpleHTTPRequestHandler):
    """Regular files of the folder only, to the loopback host names only."""

    def log_message(self, format, *args):  # noqa: A002 - the stdlib's signature
        log.debug("view: " + format, *args)

    def _host_ok(self) -> bool:
        port = self.server.server_address[1]
        host = (self.headers.get("Host") or "").strip().lower()
        allowed = {f"127.0.0.1:{port}", f"localhost:{port}"}
        if port == 80:
            allowed |= {"127.0.0.1", "localhost"}
        return host in allowed

    def send_head(self):
        """Headers of the file asked for (its open file is returned), or an error (None)."""
        if not self.headers.get("Host"):
            self.send_error(HTTPStatus.BAD_REQUEST, "a Host header is required")
            return None
        if not self._host_ok():
            self.send_error(HTTPStatus.MISDIRECTED_REQUEST, "this server answers 127.0.0.1 only")
            return None
        root = os.path.realpath(self.directory)
        real = os.path.realpath(self.translate_path(self.path))
        if os.path.commonpath([root, real]) != root or not os.path.isfile(real):
            self.send_error(HTTPStatus.NOT_FOUND, "File not found")
            return None
        try:
            f = open(real, "rb")  # noqa: SIM115 -- the caller copies then closes it
        except OSError:
            self.send_error(HTTPStatus.NOT_FOUND, "File not found")
            return None
        try:
            fs = os.fstat(f.fileno())
            self.send_response(HTTPStatus.OK)
            self.send_header("Content-type", self.guess_type(real))
            self.send_header("Content-Length", str(fs.st_size))
            self.send_header("Last-Modified", email.utils.formatdate(fs.st_mtime, usegmt=True))
            self.end_headers()
        except BaseException:
            f.close()
            raise
        return f

    def list_directory(self, path):
        self.send_error(HTTPStatus.NOT_FOUND, "File not found")
        return None


class _Server(ThreadingHTTPServer):
    daemon_threads = True

    def handle_error(self, request, client_address):
        """A client that goes away (or times out) is no error worth a traceback."""
        import sys

        exc = sys.exc_info()[1]
        if isinstance(exc, ConnectionError | TimeoutError):
            log.debug("view: %s went away: %s", client_address, exc)
        else:
            log.warning("view: request from %s failed: %r", client_address, exc)


def make_server(
    folder: str | Path, port: int = 7000, timeout: float = TIMEOUT
) -> ThreadingHTTPServer:
    """A static server of ``folder`` bound to ``127.0.0.1:port`` (0: any free port); a
    connection silent for ``timeout`` seconds is closed."""
    handler_class = type("_FolderHandler", (_Handler,), {"timeout": timeout})
    handler = functools.partial(handler_class, directory=str(Path(folder).resolve()))
    try:
        return _Server((HOST, port), handler)
    except OSError as exc:
        raise NhplanError(f"--port: cannot listen on {HOST}:{port} ({exc.strerror})") from None


def serve(folder: str | Path, port: int = 7000, ready: Callable[[str], None] | None = None) -> None:
    """Serve until interrupted (KeyboardInterrupt), then shut the socket down."""
    server = make_server(folder, port)
    host, real_port = server.server_address[:2]
    url = f"http://{host}:{real_port}/animation.html"
    if ready is not None:
        ready(url)
    try:
        server.serve_forever(poll_interval=0.2)
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
