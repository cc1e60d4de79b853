"""Output jobs in forked children (nhplan/viz/jobs.py): the same files as in place, every
failure raised in the parent, no fork where it is not safe."""

from __future__ import annotations

import os
import sys
import threading

import pytest

from nhplan.exceptions import InputError
from nhplan.viz import jobs as jobs_module
from nhplan.viz.jobs import OutputJobs, fork_available

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="no os.fork here")


def _write(path, text):
    path.write_text(f"{text} from {os.getpid()}")


def _fail(message):
    raise InputError(message)


class _Odd(Exception):
    def __init__(self, a, b):  # pickles, but does not unpickle with its one argument
        super().__init__(f"{a}-{b}")


def _odd():
    raise _Odd(1, 2)


@pytest.fixture
def forkable(monkeypatch):
    """Children are forked even if this test process has other threads (pytest's own)."""
    monkeypatch.setattr(jobs_module.threading, "active_count", lambda: 1)
    monkeypatch.delenv("NHPLAN_SERIAL_OUTPUTS", raising=False)


def test_jobs_run_in_children_and_finish_waits_for_all(tmp_path, forkable):
    jobs = OutputJobs(workers=5)
    for i in range(5):
        jobs.run(f"file {i}", _write, tmp_path / f"f{i}.txt", f"job {i}")
    jobs.finish()
    assert jobs.forked == 5
    pids = set()
    for i in range(5):
        text = (tmp_path / f"f{i}.txt").read_text()
        assert text.startswith(f"job {i} from ")
        pids.add(int(text.rsplit(" ", 1)[1]))
    assert os.getpid() not in pids and len(pids) == 5


def test_with_every_worker_busy_a_job_runs_in_place(tmp_path, forkable):
    import time

    jobs = OutputJobs(workers=1)
    jobs.run("slow", time.sleep, 1.0)
    jobs.run("next", _write, tmp_path / "n.txt", "next")  # the one child is still asleep
    assert (tmp_path / "n.txt").read_text() == f"next from {os.getpid()}"
    jobs.finish()
    assert jobs.forked == 1


def test_a_failing_child_raises_its_error_in_the_parent_after_the_others(tmp_path, forkable):
    jobs = OutputJobs(workers=3)
    jobs.run("first", _write, tmp_path / "a.txt", "a")
    jobs.run("the plots of dc", _fail, "robot.footprint: expected a polygon")
    jobs.run("last", _write, tmp_path / "b.txt", "b")
    assert jobs.forked == 3
    with pytest.raises(InputError, match="robot.footprint: expected a polygon") as info:
        jobs.finish()
    if sys.version_info >= (3, 11):  # where exceptions have notes: where it was raised
        assert any("the plots of dc" in note for note in info.value.__notes__)
    assert (tmp_path / "a.txt").is_file() and (tmp_path / "b.txt").is_file()
    jobs.finish()  # raised once: nothing left


def test_an_exception_that_cannot_travel_comes_back_as_its_traceback(forkable):
    jobs = OutputJobs(workers=2)
    jobs.run("odd", _odd)
    with pytest.raises(RuntimeError, match=r"writing odd failed:[\s\S]*_Odd: 1-2"):
        jobs.finish()


def test_in_place_without_parallel_with_threads_or_when_asked(tmp_path, monkeypatch):
    for jobs in (OutputJobs(parallel=False), OutputJobs(workers=0)):
        jobs.run("here", _write, tmp_path / "x.txt", "x")
        assert jobs.forked == 0
        assert (tmp_path / "x.txt").read_text() == f"x from {os.getpid()}"
    # a second thread alive: a fork would copy none of it, so no fork
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        assert not fork_available()
        jobs = OutputJobs(workers=2)
        jobs.run("here", _write, tmp_path / "y.txt", "y")
        assert jobs.forked == 0 and (tmp_path / "y.txt").read_text().endswith(str(os.getpid()))
    finally:
        stop.set()
        thread.join()
    monkeypatch.setattr(jobs_module.threading, "active_count", lambda: 1)
    monkeypatch.setenv("NHPLAN_SERIAL_OUTPUTS", "1")
    assert not fork_available()
    with pytest.raises(InputError):  # in place: the error is raised at once
        OutputJobs(workers=2).run("now", _fail, "at once")


def test_a_run_writes_the_same_plots_from_children_as_in_place(tmp_path, forkable, monkeypatch):
    from cli_helpers import ball_run

    from nhplan.atomic import INCOMPLETE
    from nhplan.config import load_run
    from nhplan.run import execute_run

    path = ball_run(tmp_path, **{"task.inverse": "dc", "task.max_iterations": 40})
    config = load_run(path)
    forked = []
    finish = OutputJobs.finish
    monkeypatch.setattr(
        OutputJobs, "finish", lambda self: forked.append(self.forked) or finish(self)
    )
    execute_run(config, tmp_path / "children", background=True)
    execute_run(config, tmp_path / "here", background=False)
    assert forked == [1, 0]  # the four plots of dc in one child; then all in place
    names = sorted(p.name for p in (tmp_path / "here" / "dc").glob("*.png"))
    assert names == ["controls.png", "error.png", "path.png", "states.png"]
    for name in names:
        assert (tmp_path / "children" / "dc" / name).read_bytes() == (
            tmp_path / "here" / "dc" / name).read_bytes(), name  # fmt: skip
    assert not (tmp_path / "children" / INCOMPLETE).exists()
