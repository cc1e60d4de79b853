"""The values a batch passes around: a case to run (:class:`Job`), what a cluster worker gets
(:class:`RemoteJob`), a summary row (:class:`Row`) and the protocol of the executors that run
jobs (:class:`Executor`).

All are frozen and picklable: jobs travel to local worker processes and to Dask workers, rows
come back. A :class:`Row` is a row computed by this process; the files (``case.json``,
``summary.json``) hold its :meth:`Row.as_dict`, and rows read back from them stay mappings.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple, Protocol

from ..exceptions import NhplanError

#: the statuses of a finished case (skipped on resume unless ``force``)
DONE_STATUSES = ("converged", "not_converged", "done", "incomplete")


def json_safe(value):
    """``value`` with non-finite floats as text (``"nan"``, ``"inf"``), for strict JSON: a
    case's overrides may hold the very values that make it invalid."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return repr(value)


@dataclass(frozen=True)
class Job:
    """One case of a batch to run.

    Attributes:
        index: the case's place in the batch.
        name: its folder name (``0003_goal=1,0.5,-1.5708``).
        overrides: the keys the case sets over the base (as the batch file gives them).
        data: the merged run mapping.
        source: what error messages name (``batch.yaml (case 0003_...)``).
        base_dir: where relative paths of ``data`` start; ``None`` in a :class:`RemoteJob`,
            whose paths start at the worker's copy of the robot.
        digest: the case's resolved run (:func:`run_digest` of the client's ``data`` and
            ``base_dir``), kept in its ``case.json``: a resume reruns a case whose run changed.
    """

    index: int
    name: str
    overrides: dict
    data: dict
    source: str
    base_dir: str | Path | None
    digest: str = ""

    @classmethod
    def for_case(cls, batch, case) -> Job:
        """The job of ``case`` (a :class:`nhplan.config.Case`) of ``batch``."""
        return cls(
            index=case.index,
            name=case.name,
            overrides=case.overrides,
            data=case.data,
            source=f"{batch.source} (case {case.name})",
            base_dir=batch.base_dir,
            digest=run_digest(case.data, batch.base_dir),
        )


def run_digest(data: dict, base_dir: str | Path | None) -> str:
    """A SHA-256 of a case's merged run mapping and the folder its relative paths start at:
    equal digests, equal runs."""
    where = None if base_dir is None else str(Path(base_dir).resolve())
    text = json.dumps([json_safe(data), where], sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class ClientRobot:
    """The robot of a case as the client sees it, sent with the case to a cluster worker.

    Attributes:
        digest: the :class:`~nhplan.bundle.RobotBundle` the worker unpacks.
        urdf: the client's URDF path, which the case's files name.
        urdf_spec: how the run file spelled it.
        package_dirs: the client's ``robot.package_dirs`` (for the case's ``config.yaml``).
    """

    digest: str
    urdf: str
    urdf_spec: str
    package_dirs: tuple[str, ...] | None


@dataclass(frozen=True)
class RemoteJob:
    """What a cluster worker gets for a case: the job (its run mapping naming no client folder)
    and the client's robot."""

    job: Job
    robot: ClientRobot


@dataclass(frozen=True)
class WorkerRobot:
    """On a cluster worker, its copy of the case's robot: the run is loaded from ``urdf``, its
    files name ``client``'s paths, exactly as a local run writes them."""

    urdf: str
    client: ClientRobot


@dataclass(frozen=True)
class Row:
    """One row of the summary: a case and one inverse (or the case alone when it failed).

    Fields a row does not have are ``None`` (``iterations`` of an immobilization, ...).
    """

    case: str
    index: int
    overrides: Any
    inverse: str | None = None
    status: str | None = None
    converged: bool | None = None
    iterations: int | None = None
    error: float | None = None
    max_drift: float | None = None
    wall_time_s: float | None = None
    message: str | None = None

    @classmethod
    def of(cls, case, **fields) -> Row:
        """The row of ``case`` (anything with ``name``, ``index`` and ``overrides``)."""
        return cls(case.name, case.index, json_safe(case.overrides), **fields)

    def as_dict(self) -> dict:
        """The row as written to ``case.json`` and ``summary.json`` (keys in :data:`FIELDS`
        order)."""
        return {name: getattr(self, name) for name in FIELDS}


#: the columns of ``summary.csv`` and the keys of a row
FIELDS = tuple(f.name for f in dataclasses.fields(Row))

#: the columns whose median over a summary's rows is told (``summary.json``'s ``medians``)
MEDIAN_FIELDS = ("iterations", "wall_time_s", "error", "max_drift")


def row_medians(rows: Sequence[dict]) -> dict[str, float | None]:
    """The median of each of :data:`MEDIAN_FIELDS` over the rows that have a finite number
    there (``None`` when no row has one: ``max_drift`` of plans, ``iterations`` of
    immobilizations)."""
    import numpy as np

    out: dict[str, float | None] = {}
    for name in MEDIAN_FIELDS:
        values = [
            float(r[name])
            for r in rows
            if isinstance(r.get(name), int | float)
            and not isinstance(r.get(name), bool)
            and math.isfinite(r[name])
        ]
        out[name] = float(np.median(values)) if values else None
    return out


def failure_rows(job: Job, status: str, message: str, wall: float | None = None) -> list[Row]:
    """The single row recorded for a case that did not produce results."""
    return [Row.of(job, status=status, converged=False, message=message, wall_time_s=wall)]


#: ``on_rows(job, rows)``: an executor's report of a case it has recorded
OnRows = Callable[[Job, list[Row]], None]


class Ending(NamedTuple):
    """How an executor's run ended.

    Attributes:
        interrupted: stopped early (Ctrl-C / SIGTERM).
        stopped: names of the cases that were running when it was interrupted.
        lost: the error when the executor itself went away (the Dask scheduler), else None.
    """

    interrupted: bool
    stopped: frozenset[str] = frozenset()
    lost: NhplanError | None = None


class Executor(Protocol):
    """Runs the jobs of a batch: publishes each case's folder under ``out`` and reports it."""

    def run(
        self, jobs: Sequence[Job], out: Path, on_rows: OnRows, stop: Callable[[], bool]
    ) -> Ending:
        """Run ``jobs`` until done or ``stop()`` is true.

        Args:
            jobs: the cases to run.
            out: the batch folder (each case goes to ``out/<name>``).
            on_rows: called once per case recorded, with its rows.
            stop: true once the batch is to stop.
        """
        ...
