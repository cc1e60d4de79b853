"""Atomic file writes: a temporary file in the same directory, then :func:`os.replace`.

A reader (or an interrupted run) therefore sees either the old file or the complete new one,
never a half-written file. A folder being written holds an ``INCOMPLETE`` marker until its
last file is written (:func:`mark_incomplete`), and ``.nhplan.lock`` while a process writes it
(:func:`folder_lock`): a second run into it is refused instead of mixing its files.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .exceptions import NhplanError, os_error_text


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


#: the lock file of a folder a run or batch is writing (see :func:`folder_lock`)
LOCK_NAME = ".nhplan.lock"


class FolderBusy(NhplanError):
    """Another process holds the lock of a folder (:func:`folder_lock`): bad input."""

    def __init__(self, folder: str):
        super().__init__(
            f"--out: the folder {folder!r} is in use by another nhplan run or batch (it holds "
            f"{LOCK_NAME}); wait for it to finish or choose another --out"
        )
        self.folder = folder


def _try_lock(fd: int) -> bool:
    """Take an exclusive OS lock on ``fd`` without waiting; False when another holds it."""
    try:
        import fcntl
    except ImportError:  # Windows
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike):
    """Hold ``folder/.nhplan.lock`` (an OS lock, released when the process ends however it
    ends) while the block runs; the file is removed on leaving, and so is the folder when this
    call made it and nothing was written into it (a run refused before its first file).

    Raises:
        FolderBusy: another process holds it.
        NhplanError: the folder cannot be created or written (naming it and why).
    """
    path = Path(folder) / LOCK_NAME
    made = not Path(folder).exists()
    while True:
        try:
            Path(folder).mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as exc:  # one wording for every OS error of a run's files
            raise NhplanError(os_error_text(exc)) from None
        if not _try_lock(fd):
            os.close(fd)
            raise FolderBusy(str(folder))
        try:  # the holder before may have removed the file between our open and lock
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        yield path
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
        os.close(fd)
        if made:
            with contextlib.suppress(OSError):  # not empty: the run's files stay
                os.rmdir(folder)


#: the marker of a folder whose files are not all written (a run killed or failed mid-way)
INCOMPLETE = "INCOMPLETE"


def mark_incomplete(folder: str | os.PathLike, what: str) -> None:
    """Write ``folder/INCOMPLETE`` saying ``what`` is being written, before its first file."""
    write_text(
        Path(folder) / INCOMPLETE,
        f"{what} did not finish writing this folder (interrupted or failed); its files may "
        "be missing or from an earlier run. Run it again.\n",
    )


def mark_complete(folder: str | os.PathLike) -> None:
    """Remove ``folder/INCOMPLETE`` once every file is written."""
    with contextlib.suppress(FileNotFoundError):
        os.unlink(Path(folder) / INCOMPLETE)
