r"""Where numba's compiled kernels are cached, and the notice that they are being compiled.

numba's own default (``cache=True``) writes next to the source file, in
``nhplan/systems/__pycache__``: inside ``site-packages`` after ``pip install .``. pip's
uninstall leaves those files behind, and the leftover ``nhplan/`` folder then shadows a later
editable install as a namespace package (``cannot import name '__version__' from 'nhplan'
(unknown location)``). So nhplan caches its kernels in a per-user folder instead, chosen
once, when :mod:`nhplan.systems.kernels` is imported (:func:`cache_dir`):

1. ``NHPLAN_CACHE_DIR``, when set (nhplan's kernels only);
2. numba's own ``NUMBA_CACHE_DIR``, when the user set it (numba then places every cache there);
3. else ``platformdirs.user_cache_dir("nhplan")`` + ``/numba`` (``~/.cache/nhplan/numba`` on
   Linux, the platform's cache folder elsewhere).

Inside it numba keeps one sub-folder per source location (its own naming), and invalidates
entries when the source file changes. When the folder cannot be created or written, the kernels
are compiled without a disk cache (every process compiles; never a write into the package).

The first call of a kernel with no cached code compiles it (seconds). :func:`watch` reports
that moment once per process: a log record ``compiling nhplan's kernels, once, ...`` at INFO on
the logger ``nhplan.compile`` and a call of every function given to :func:`on_compile`. The
library never prints; the command line shows the record on stderr.
"""

from __future__ import annotations

import logging
import os
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path

log = logging.getLogger("nhplan.compile")

#: the notice, logged once per process when a kernel is compiled rather than loaded from disk
COMPILE_MESSAGE = "compiling nhplan's kernels, once, ~5-10 s (cached for later runs)"

ENV_VAR = "NHPLAN_CACHE_DIR"

_callbacks: list[Callable[[str], None]] = []
_lock = threading.Lock()
_announced = False
_listener_installed = False
_watched: set[str] = set()


def cache_dir(environ=None) -> tuple[Path | None, str]:
    """The folder for nhplan's compiled kernels and where the choice came from.

    Returns:
        ``(folder, source)``, ``source`` one of ``"NHPLAN_CACHE_DIR"``, ``"NUMBA_CACHE_DIR"``,
        ``"user cache"``; ``folder`` None when it cannot be created or written.
    """
    env = os.environ if environ is None else environ
    if env.get(ENV_VAR):
        folder, source = Path(env[ENV_VAR]).expanduser(), ENV_VAR
    elif env.get("NUMBA_CACHE_DIR"):
        folder, source = Path(env["NUMBA_CACHE_DIR"]).expanduser(), "NUMBA_CACHE_DIR"
    else:
        import platformdirs

        folder, source = Path(platformdirs.user_cache_dir("nhplan")) / "numba", "user cache"
    return (folder if _writable(folder) else None), source


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        log.warning("cannot use %s for compiled kernels (%s); compiling without a cache", folder,
                    exc)  # fmt: skip
        return False
    return True


def jit(fn, folder: Path | None, **options):
    """``numba.njit(cache=True, **options)(fn)`` with its cache in ``folder`` (None: no cache).

    numba fixes a function's cache location when it is decorated, from ``numba.config.CACHE_DIR``;
    it is set for that moment only, so other numba users in the process keep theirs.
    """
    import numba
    from numba.core import config

    if folder is None:
        return numba.njit(cache=False, **options)(fn)
    saved = config.CACHE_DIR
    config.CACHE_DIR = str(folder)
    try:
        return numba.njit(cache=True, **options)(fn)
    finally:
        config.CACHE_DIR = saved


def on_compile(callback: Callable[[str], None]) -> None:
    """Call ``callback(message)`` (once per process) when nhplan's kernels start compiling."""
    with _lock:
        if callback not in _callbacks:
            _callbacks.append(callback)


def watch(module_name: str) -> None:
    """Report, once per process, the first compilation of a kernel defined in ``module_name``
    (numba's ``numba:compile`` event, which fires only when nothing usable is cached)."""
    global _listener_installed
    from numba.core import event

    class _Listener(event.Listener):
        def on_start(self, ev):
            disp = (ev.data or {}).get("dispatcher")
            func = getattr(disp, "py_func", None)
            if getattr(func, "__module__", None) in _watched:
                _announce()

        def on_end(self, ev):
            pass

    with _lock:
        _watched.add(module_name)
        if _listener_installed:
            return
        _listener_installed = True
    event.register("numba:compile", _Listener())


def _announce() -> None:
    global _announced
    with _lock:
        if _announced:
            return
        _announced = True
        callbacks = list(_callbacks)
    log.info(COMPILE_MESSAGE)
    for cb in callbacks:
        cb(COMPILE_MESSAGE)


def warm_up_in_background() -> threading.Thread:
    """Start :func:`nhplan.systems.kernels.warm_up` in a daemon thread and return it.

    A run's first evaluation then finds the kernels compiled (numba serialises compilation
    under its own lock, so a call that arrives first simply waits). What overlaps is numba's
    start-up and its cache loading or compiling with the caller's imports and robot loading.
    A failure here is only logged: the run compiles on its first call as it would anyway.
    """

    def work():
        try:
            from .systems import kernels

            kernels.warm_up()
        except Exception:  # noqa: BLE001 -- never fail a run from the warm-up thread
            log.debug("kernel warm-up failed; compiling on first use", exc_info=True)

    thread = threading.Thread(target=work, name="nhplan-kernel-warm-up", daemon=True)
    thread.start()
    return thread
