r"""Where numba's compiled kernels are cached, the kernels compiled when nhplan is built, and
the notice that they are being compiled.

numba's own default (``cache=True``) writes next to the source file, in
``nhplan/systems/__pycache__``: inside ``site-packages`` after ``pip install .``. pip's
uninstall leaves those files behind, and the leftover ``nhplan/`` folder then shadows a later
editable install as a namespace package (``cannot import name '__version__' from 'nhplan'
(unknown location)``). So nhplan caches its kernels in a per-user folder instead, chosen
once, when the package :mod:`nhplan.systems.kernels` is imported (:func:`cache_dir`):

1. ``NHPLAN_CACHE_DIR``, when set (nhplan's kernels only);
2. numba's own ``NUMBA_CACHE_DIR``, when the user set it (numba then places every cache there);
3. else ``platformdirs.user_cache_dir("nhplan")`` + ``/numba`` (``~/.cache/nhplan/numba`` on
   Linux, the platform's cache folder elsewhere).

Inside it the kernels live in ``kernels-<digest of every source file of the package>``
(:func:`cache_subfolder` of the package folder, through the locator :func:`jit` installs):
keyed on what the sources say rather than where they live, so an installed copy and a checkout
with the same sources share them, and an edit of any kernel file gets a new folder. That key
covers all the files because a kernel inlines kernels of other files (the rollout the kinds'
kinematics), and numba's own check, the function's bytecode, does not see a change in a
callee. numba itself keys each entry on the function's bytecode, its argument types and the
CPU. When the folder cannot be created or written, the kernels are compiled without a disk
cache (every process compiles; never a write into the package).

**Compiled at build time.** ``pip install .`` builds nhplan with ``nhplan/_build_kernels.py``,
which compiles every entry point (:func:`nhplan.systems.kernels.precompile`) into the package's
``_compiled`` folder, with ``build.json`` saying for which numba, NumPy, Python and machine.
That folder is read-only data of the installed package (pip's uninstall removes it). When
:mod:`~nhplan.systems.kernels` is imported, :func:`seed` copies the functions it lacks into the
per-user folder, on an exact ``build.json`` match; so the first run after an install loads its
kernels instead of compiling them. Editable installs skip the build step and compile on first
use.

The first call of a kernel with no cached code compiles it (seconds). :func:`watch` reports
that moment once per process: a log record ``compiling nhplan's kernels, once, ...`` at INFO on
the logger ``nhplan.compile`` and a call of every function given to :func:`on_compile`. The
library never prints; the command line shows the record on stderr.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
import shutil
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


def jit(fn, folder: Path | None, sources=None, **options):
    """``numba.njit(cache=True, **options)(fn)`` with its cache in ``folder`` (None: no cache).

    The cache of a function goes to ``folder/<cache_subfolder(sources)>`` (``sources``: a
    folder of source files, or by default the function's own file; :class:`ContentLocator`):
    keyed on what the sources say, not where they live, so that the
    kernels compiled when pip built nhplan (:func:`seed`) serve the installed copy, and an
    editable checkout with the same source shares them. numba fixes a function's cache location
    when it is decorated; the locator (and, where numba's internals differ, ``CACHE_DIR``) is set
    for that moment only, so other numba users in the process keep theirs.
    """
    import numba
    from numba.core import config

    if folder is None:
        return numba.njit(cache=False, **options)(fn)
    locator, impl = _content_locator()
    saved = config.CACHE_DIR, getattr(impl, "_locator_classes", None)
    config.CACHE_DIR = str(folder)
    if locator is not None:
        locator.folder = str(folder)
        locator.sources = None if sources is None else str(sources)
        impl._locator_classes = [locator, *saved[1]]
    try:
        return numba.njit(cache=True, **options)(fn)
    finally:
        config.CACHE_DIR = saved[0]
        if locator is not None:
            impl._locator_classes = saved[1]
            locator.folder = locator.sources = None


def _source_files(sources) -> tuple[Path, list[Path]]:
    path = Path(sources).resolve()
    return path, (sorted(path.glob("*.py")) if path.is_dir() else [path])


def source_digest(sources) -> str:
    """The first 20 hex digits of the SHA-256 of a source file's bytes, or, for a folder, of
    its ``*.py`` files (each one's name, size and bytes, in name order). Read once per process
    while the files' sizes and mtimes stay the same: every kernel asks it at import."""
    path, files = _source_files(sources)
    stats = tuple((f, f.stat().st_mtime_ns, f.stat().st_size) for f in files)
    return _digest(stats, path.is_dir())


@functools.cache
def _digest(stats: tuple, folder: bool) -> str:
    h = hashlib.sha256()
    for f, _mtime, _size in stats:
        data = f.read_bytes()
        if folder:  # the file boundaries are part of the key
            h.update(f"{f.name}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()[:20]


def cache_subfolder(sources) -> str:
    """The sub-folder of the cache folder that holds the kernels of ``sources``:
    ``<name>-<source_digest>``, the name the folder's own (``kernels-3f0c...`` for the package
    :mod:`nhplan.systems.kernels`) or, for a source file, its folder's (``systems-3f0c...``)."""
    path, _ = _source_files(sources)
    name = path.name if path.is_dir() else path.parent.name
    return f"{name}-{source_digest(path)}"


_locator_cls = None


def _content_locator():
    """``(ContentLocator, numba's CacheImpl)``, or ``(None, None)`` when numba's caching
    internals are not the ones this was written against (numba's own locator is used then)."""
    global _locator_cls
    try:
        from numba.core.caching import CacheImpl, _CacheLocator
    except ImportError:  # pragma: no cover - another numba layout
        return None, None
    if not isinstance(getattr(CacheImpl, "_locator_classes", None), list):  # pragma: no cover
        return None, None
    if _locator_cls is None:

        class ContentLocator(_CacheLocator):
            """numba cache locator: ``<folder>/<cache_subfolder(sources)>``, stamped with the
            sources' content digest (``sources``: the function's own file unless :func:`jit`
            names a folder; numba's own stamps by content too since 0.6x, by mtime before; the
            folder is what differs: numba's names it after the source's path)."""

            folder: str | None = None
            sources: str | None = None

            def __init__(self, py_func, py_file):
                sources = py_file if self.sources is None else self.sources
                self._lineno = py_func.__code__.co_firstlineno
                self._stamp = source_digest(sources)
                self._cache_path = os.path.join(self.folder, cache_subfolder(sources))

            def get_cache_path(self):
                return self._cache_path

            def get_source_stamp(self):
                return self._stamp

            def get_disambiguator(self):
                return str(self._lineno)

            @classmethod
            def from_function(cls, py_func, py_file):
                if cls.folder is None or not os.path.isfile(py_file):
                    return None
                self = cls(py_func, py_file)
                try:
                    self.ensure_cache_path()
                except OSError:
                    return None
                return self

        _locator_cls = ContentLocator
    return _locator_cls, CacheImpl


# -- kernels compiled when nhplan was built (pip install .) -----------------------------------
#: where the build puts them: inside the installed package, read-only data recorded in the
#: wheel's RECORD (so pip uninstall removes them); never written at run time
PACKAGED_DIR = Path(__file__).resolve().parent / "_compiled"
BUILD_INFO = "build.json"


def build_info() -> dict:
    """What compiled code depends on beyond the source: numba, NumPy (major.minor), Python
    and the machine. The build records it; :func:`seed` copies only on an exact match (numba
    checks its own version and the CPU of each entry again when it loads them)."""
    import platform
    import sys

    import numba
    import numpy

    return {
        "numba": numba.__version__,
        "numpy": ".".join(numpy.__version__.split(".")[:2]),
        "python": f"{sys.version_info[0]}.{sys.version_info[1]}{getattr(sys, 'abiflags', '')}",
        "machine": platform.machine(),
    }


def seed(folder: Path | None, sources, packaged: Path | None = None) -> int:
    """Copy the kernels of ``sources`` (a source file or folder, as :func:`jit` was given)
    compiled at build time (``packaged``, default
    :data:`PACKAGED_DIR`) into the cache ``folder``, for every function whose index is not
    there yet; returns how many functions were copied (0 when there is nothing to copy, the
    build was for another numba/NumPy/Python/machine, or ``folder`` is None).

    Per function, its index (``.nbi``) and data (``.nbc``) go together and each file lands by
    an atomic rename, so a concurrent process sees either nothing or whole files.
    """
    packaged = PACKAGED_DIR if packaged is None else Path(packaged)
    if folder is None or not packaged.is_dir():
        return 0
    sub = cache_subfolder(sources)
    src = packaged / sub
    if not src.is_dir():
        return 0
    try:
        recorded = json.loads((packaged / BUILD_INFO).read_text())
    except (OSError, ValueError):
        return 0
    if recorded != build_info():
        log.debug("precompiled kernels are for %s, not %s: compiling", recorded, build_info())
        return 0
    dst = Path(folder) / sub
    copied = 0
    try:
        dst.mkdir(parents=True, exist_ok=True)
        for index in sorted(src.glob("*.nbi")):
            if (dst / index.name).exists():
                continue
            stem = index.name[: -len(".nbi")]
            for f in [*sorted(src.glob(f"{stem}.*.nbc")), index]:  # the index last
                tmp = dst / f".{f.name}.{os.getpid()}.tmp"
                shutil.copyfile(f, tmp)
                os.replace(tmp, dst / f.name)
            copied += 1
    except OSError as exc:
        log.debug("could not copy the precompiled kernels to %s (%s)", dst, exc)
    return copied


def on_compile(callback: Callable[[str], None]) -> None:
    """Call ``callback(message)`` (once per process) when nhplan's kernels start compiling."""
    with _lock:
        if callback not in _callbacks:
            _callbacks.append(callback)


def watch(module_name: str) -> None:
    """Report, once per process, the first compilation of a kernel defined in ``module_name``
    or, for a package, in one of its modules (numba's ``numba:compile`` event, which fires only
    when nothing usable is cached)."""
    global _listener_installed
    from numba.core import event

    class _Listener(event.Listener):
        def on_start(self, ev):
            disp = (ev.data or {}).get("dispatcher")
            func = getattr(disp, "py_func", None)
            if _is_watched(getattr(func, "__module__", None) or ""):
                _announce()

        def on_end(self, ev):
            pass

    with _lock:
        _watched.add(module_name)
        if _listener_installed:
            return
        _listener_installed = True
    event.register("numba:compile", _Listener())


def _is_watched(module: str) -> bool:
    return any(module == w or module.startswith(w + ".") for w in _watched)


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
