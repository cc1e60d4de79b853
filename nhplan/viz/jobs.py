"""Output files written beside the run: each job (a function that writes files) in a forked
child process while the run goes on, or in the run's own process.

A run's plots cost several times its solve (matplotlib lays out and draws every tick and label
of nine figures); they depend on nothing but the results, so on a machine with a spare core
:class:`OutputJobs` forks a child per job while one of its ``workers`` is free (else the job
runs in place) and the run solves the next inverse or builds its page meanwhile.
:meth:`OutputJobs.finish` waits for every child and raises the first failure, in the parent,
as the child raised it; the run marks its folder complete only after that. Children are only
forked where it is safe: POSIX ``fork`` (not macOS, whose system libraries do not survive a
fork), and only from a process with a single thread (a fork copies no other thread and no lock
they hold); elsewhere, and in batch workers (which are the parallelism already), each job runs
in place, the same function on the same data, so the files are the same either way.
"""

from __future__ import annotations

import os
import pickle
import sys
import threading
import traceback
from collections.abc import Callable

__all__ = ["OutputJobs", "fork_available"]

#: children at most, whatever the cores (each imports matplotlib once: ~0.5 s of CPU)
MAX_WORKERS = 3


def fork_available() -> bool:
    """Whether this process may fork output children now (module doc)."""
    return (
        hasattr(os, "fork")
        and sys.platform != "darwin"
        and threading.active_count() == 1
        and os.environ.get("NHPLAN_SERIAL_OUTPUTS", "") in ("", "0")
    )


class OutputJobs:
    """Jobs writing a run's output files, in children or in place (module doc).

    Args:
        parallel: fork children when :func:`fork_available` (checked at each job);
            False: every job runs in place.
        workers: children at most at a time (default: the cores but one, at most
            :data:`MAX_WORKERS`; no child on one core).
    """

    def __init__(self, parallel: bool = True, workers: int | None = None,
                 prepare: Callable[[], object] | None = None):  # fmt: skip
        spare = (os.cpu_count() or 1) - 1
        self.workers = min(MAX_WORKERS, spare) if workers is None else int(workers)
        self.parallel = bool(parallel) and self.workers > 0
        self.prepare = prepare
        self._children: list[tuple[int, int, str]] = []  # (pid, read end, what)
        self._failure: BaseException | None = None
        self.forked = 0

    def run(self, what: str, fn: Callable, *args, **kwargs) -> None:
        """Run ``fn(*args, **kwargs)`` (``what`` names it in an error) in a child when one of
        the ``workers`` is free, else here (the run's own process is the other worker: it
        never waits for a child to start a job)."""
        self._reap_finished()
        if not (self.parallel and fork_available()) or len(self._children) >= self.workers:
            fn(*args, **kwargs)
            return
        if self.prepare is not None:  # once, before the first child: what every job imports
            prepare, self.prepare = self.prepare, None
            prepare()
        sys.stdout.flush()
        sys.stderr.flush()
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: the job, its failure down the pipe, never back to the caller
            os.close(read)
            code = 0
            try:
                fn(*args, **kwargs)
            except BaseException as exc:  # noqa: BLE001 -- everything goes to the parent
                code = 1
                _send(write, exc)
            finally:
                for stream in (sys.stdout, sys.stderr):
                    try:
                        stream.flush()
                    except Exception:  # noqa: BLE001, S110 -- a closed stream: nothing to do
                        pass
                os._exit(code)
        os.close(write)
        self.forked += 1
        self._children.append((pid, read, what))

    def finish(self) -> None:
        """Wait for every child; raise the first failure (the child's exception, or a
        ``RuntimeError`` with its traceback when it cannot travel)."""
        while self._children:
            self._reap(self._children.pop(0))
        failure, self._failure = self._failure, None
        if failure is not None:
            raise failure

    def _reap_finished(self) -> None:
        """Collect the children that have exited (without waiting for the others)."""
        for child in list(self._children):
            pid, status = os.waitpid(child[0], os.WNOHANG)
            if pid != 0:
                self._children.remove(child)
                self._reap(child, status)

    def _reap(self, child: tuple[int, int, str], status: int | None = None) -> None:
        pid, read, what = child
        with os.fdopen(read, "rb") as pipe:
            data = pipe.read()
        if status is None:
            _, status = os.waitpid(pid, 0)
        if self._failure is not None:
            return
        if data:
            self._failure = _received(data, what)
        elif status != 0:
            self._failure = RuntimeError(f"writing {what}: its process ended with status "
                                         f"{status} and no error")  # fmt: skip


def _send(fd: int, exc: BaseException) -> None:
    """``(the exception pickled, or None; its traceback text)`` down ``fd``."""
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    try:
        pickled = pickle.dumps(exc)
        pickle.loads(pickled)  # an exception whose __init__ takes other arguments: its text
    except Exception:  # noqa: BLE001
        pickled = None
    with os.fdopen(fd, "wb") as pipe:
        pipe.write(pickle.dumps((pickled, text)))


def _received(data: bytes, what: str) -> BaseException:
    """The child's exception (with a note of where it was raised), else a ``RuntimeError``
    with its traceback."""
    try:
        pickled, text = pickle.loads(data)
        exc = pickle.loads(pickled) if pickled is not None else None
    except Exception:  # noqa: BLE001 -- a broken message: say so
        return RuntimeError(f"writing {what} failed (its error could not be read)")
    if isinstance(exc, BaseException):
        if hasattr(exc, "add_note"):  # Python >= 3.11
            exc.add_note(f"(raised while writing {what}, in a child process)")
        return exc
    return RuntimeError(f"writing {what} failed:\n{text}")
