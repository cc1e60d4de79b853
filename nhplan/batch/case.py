"""One case of a batch, run into a folder: the case runner of the local workers and the cluster
workers alike.

:func:`run_case` never raises for a case's own failure: a refused run mapping is ``invalid``,
anything else the run raises is ``error``, a plan stopped by the case time limit is
``timeout``; the folder is then left empty and a single row says why.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import math
import shutil
import time
import traceback
from collections.abc import Callable
from pathlib import Path

from ..exceptions import ConfigError, NhplanError
from ..tasks import for_record
from .jobs import Job, Row, WorkerRobot, failure_rows

log = logging.getLogger(__name__)


class CaseTimeout(Exception):
    """Raised between plan iterations once a case has used its time limit (cluster workers)."""


class CaseCancelled(Exception):
    """Raised between plan iterations once the client has cancelled the case (Ctrl-C)."""


def failure_status(exc: BaseException) -> str:
    """``invalid`` for a refused run mapping, ``error`` for anything else a case raised."""
    return "invalid" if isinstance(exc, ConfigError) else "error"


def _stopper(time_limit: float | None, cancelled: Callable[[], bool] | None):
    """The ``progress(inverse, iteration, error)`` of a plan that stops it once over
    ``time_limit`` seconds or cancelled; None when neither is asked."""
    if time_limit is None and cancelled is None:
        return None
    deadline = math.inf if time_limit is None else time.monotonic() + time_limit

    def progress(inverse, iteration, error):
        if time.monotonic() > deadline:
            raise CaseTimeout
        if cancelled is not None and cancelled():
            raise CaseCancelled

    return progress


def _load(job: Job, robot: WorkerRobot | None):
    """The run config of ``job`` and, on a cluster worker, its system loaded from the worker's
    copy of the robot (the config then names the client's paths)."""
    from ..config import parse_run
    from ..run import load_system_for

    if robot is None:
        return parse_run(job.data, source=job.source, base_dir=job.base_dir), None
    data = copy.deepcopy(job.data)
    data["robot"]["urdf"] = robot.urdf
    local = parse_run(data, source=job.source, base_dir=Path(robot.urdf).parent)
    system = load_system_for(local)
    client_robot = dataclasses.replace(  # the files name the client's paths
        local.robot,
        urdf=robot.client.urdf,
        urdf_spec=robot.client.urdf_spec,
        package_dirs=robot.client.package_dirs,
    )
    return dataclasses.replace(local, robot=client_robot), system


def _outcome_row(job: Job, outcome) -> Row:
    """The summary row of one inverse's outcome (:class:`nhplan.run.Outcome`), its columns
    chosen by the task that wrote the record."""
    rec = outcome.record
    fields = for_record(rec).summary_fields(rec, outcome.completed, outcome.reason)
    return Row.of(job, inverse=outcome.inverse, **fields)


def run_case(
    job: Job,
    folder: Path,
    robot: WorkerRobot | None = None,
    time_limit: float | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> list[Row]:
    """Run one case into ``folder`` (existing, empty); never raises for a case's own failure
    (its folder is then left empty).

    Args:
        job: the case.
        folder: where the run's files go.
        robot: on a cluster worker, its copy of the run's robot: the run is loaded from it but
            its files name the client's URDF, exactly as a local run writes them.
        time_limit: stop a plan between two iterations after this many seconds (``timeout``).
        cancelled: stop a plan between two iterations once this returns True (the rows then
            say ``pending``; nobody publishes them).
    """
    from ..run import execute_run

    start = time.perf_counter()
    progress = _stopper(time_limit, cancelled)

    def failed(status: str, message: str) -> list[Row]:
        if robot is not None:  # name the client's file, not the worker's copy
            message = message.replace(str(robot.urdf), robot.client.urdf)
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
        return failure_rows(job, status, message, time.perf_counter() - start)

    try:
        config, system = _load(job, robot)
        outcomes = execute_run(config, folder, progress=progress, system=system)
    except CaseTimeout:
        return failed("timeout", f"stopped after the case time limit {time_limit} s")
    except CaseCancelled:
        return failed("pending", "stopped: the client cancelled it")
    except NhplanError as exc:
        return failed(failure_status(exc), " ".join(str(exc).split()))
    except Exception as exc:  # a case that raises is recorded; the others go on
        log.debug("case %s raised:\n%s", job.name, traceback.format_exc())
        return failed("error", f"{type(exc).__name__}: {exc}")
    return [_outcome_row(job, o) for o in outcomes]
