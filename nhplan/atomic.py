"""Atomic file writes: a temporary file in the same directory, then :func:`os.replace`.

A reader (or an interrupted run) therefore sees either the old file or the complete new one,
never a half-written file.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _write_via(path: str | os.PathLike, writer: Callable[[io.BufferedWriter], None]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            writer(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file normal rights
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(exc, OSError) and exc.filename is None:  # ENOSPC names no file: name it
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    _write_via(path, lambda f: f.write(data))


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    write_bytes(path, text.encode("utf-8"))


def write_json(path: str | os.PathLike, obj: Any) -> None:
    """Write strict JSON (``allow_nan=False``: a NaN raises instead of being written)."""
    write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def write_npz(path: str | os.PathLike, **arrays) -> None:
    """Write a ``.npz`` of ``arrays`` atomically."""
    import numpy as np

    def writer(f):
        np.savez(f, **arrays)

    _write_via(path, writer)


def write_figure(path: str | os.PathLike, fig, **kwargs) -> None:
    """Save a matplotlib figure atomically (PNG by the file's suffix)."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    _write_via(path, lambda f: fig.savefig(f, format=fmt, **kwargs))
