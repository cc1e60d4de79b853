"""``nhplan view``: serve a run folder's ``animation.html`` on 127.0.0.1 only.

The page is self-contained, so a plain static HTTP server is enough (no Meshcat server, no
websocket). The socket is bound to the loopback interface and closed on Ctrl-C / SIGTERM.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

from ..exceptions import NhplanError

log = logging.getLogger(__name__)

HOST = "127.0.0.1"


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 - the stdlib's signature
        log.debug("view: " + format, *args)


def make_server(folder: str | Path, port: int = 7000) -> ThreadingHTTPServer:
    """A static server of ``folder`` bound to ``127.0.0.1:port`` (0: any free port)."""
    handler = functools.partial(_QuietHandler, directory=str(Path(folder).resolve()))
    try:
        return ThreadingHTTPServer((HOST, port), handler)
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
