"""numba, when importable, and where the kernels' compiled code is cached.

Every kernel of the package is decorated by :func:`jit`: ``numba.njit(cache=True,
nogil=True)`` with its disk cache in the per-user folder :data:`CACHE_DIR` of
:mod:`nhplan.compile_cache`, under a sub-folder keyed on the contents of every source file of
the package (:data:`SOURCES`): a kernel inlines kernels of other files (the rollout the kinds'
kinematics, the tree metric the Ackermann angles), and numba's own check, the function's
bytecode, does not see a change in a callee. Without numba importable, :data:`AVAILABLE` is
False, :func:`jit` returns None and the solver uses its NumPy path (see README for why numba).
"""

from __future__ import annotations

from pathlib import Path

try:  # pragma: no cover - exercised when numba is installed (it is a dependency)
    import numba  # noqa: F401 -- only whether it imports

    AVAILABLE = True
except ImportError:  # pragma: no cover
    AVAILABLE = False

#: the folder of the kernel sources: its ``*.py`` files, together, key the disk cache
SOURCES = Path(__file__).resolve().parent

# the on-disk cache: a per-user folder, never the package (see nhplan.compile_cache); chosen
# here, once, from NHPLAN_CACHE_DIR / NUMBA_CACHE_DIR / the user cache folder
if AVAILABLE:
    from ... import compile_cache as _cc

    CACHE_DIR, CACHE_DIR_SOURCE = _cc.cache_dir()
    _cc.seed(CACHE_DIR, SOURCES)  # the kernels compiled when pip built nhplan, if any
    _cc.watch(__package__)
else:  # pragma: no cover
    CACHE_DIR, CACHE_DIR_SOURCE = None, "numba missing"


def jit(fn):
    """``fn`` compiled by numba (lazily, cached on disk), or None without numba."""
    if not AVAILABLE:
        return None
    return _cc.jit(fn, CACHE_DIR, sources=SOURCES, nogil=True)
