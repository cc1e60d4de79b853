r"""``nhplan batch``: many runs from one base, in local processes or on a Dask cluster.

Each case runs in its own folder ``DIR/<case>/`` (a stable name from its index and overrides,
e.g. ``0003_goal=1,0.5,-1.5708``) holding the files ``nhplan run`` writes (README, "YAML
runs") and ``case.json`` (its rows of the summary). A case is written into ``DIR/.tmp/`` and
renamed into place only when it is complete, so an interrupted batch never leaves a
half-written case; the rerun removes the leftovers and runs what is missing. Cases already
finished (``converged``, ``not_converged``, ``done``, ``incomplete`` -- an immobilization
stopped at a singular configuration) are skipped unless ``force``; failed ones (``invalid``,
``error``, ``crashed``, ``timeout``) are run again.

The package, by concern:

* :mod:`~nhplan.batch.jobs`: the values passed around -- :class:`Job` (a case to run),
  :class:`RemoteJob` (what a cluster worker gets), :class:`Row` (a summary row) -- and the
  :class:`Executor` protocol both executors follow.
* :mod:`~nhplan.batch.case`: :func:`run_case`, one case into a folder (never raises for the
  case's own failure).
* :mod:`~nhplan.batch.folder`: the batch folder (publishing a case, ``case.json``, the summary).
* :mod:`~nhplan.batch.local`: :class:`ProcessPool`, long-lived local worker processes; a worker
  that dies (killed, out of memory, a crash in compiled code) makes its case ``crashed`` with
  the exit code and a fresh worker takes its place; with ``case_time_limit`` a case running
  longer is killed and recorded as ``timeout``.
* :mod:`~nhplan.batch.cluster` (needs ``dask.distributed``): ``DaskExecutor``, workers that
  need not see the client's files: the robot's files travel to the workers, each case's files
  come back as bytes and only this process writes under ``DIR``, through the same
  ``DIR/.tmp/`` and rename as the local pool.
* :mod:`~nhplan.batch.progress`: a line per finished case or one live line.
* :mod:`~nhplan.batch.runner`: :func:`run_batch`. Workers ignore SIGINT: on Ctrl-C / SIGTERM
  it stops them, writes the summary of what finished and returns.

``DIR/summary.csv`` and ``DIR/summary.json`` list one row per case and inverse: ``case``,
``index``, ``overrides``, ``inverse``, ``status``, ``converged``, ``iterations``, ``error``,
``max_drift``, ``wall_time_s``, ``message``.
"""

from .case import CaseCancelled, CaseTimeout, failure_status, run_case
from .folder import TMP, load_case_rows, publish_case, write_summary
from .jobs import (
    DONE_STATUSES,
    FIELDS,
    ClientRobot,
    Ending,
    Executor,
    Job,
    RemoteJob,
    Row,
    WorkerRobot,
    failure_rows,
    json_safe,
    row_medians,
)
from .local import ProcessPool, run_job
from .progress import BatchReport, ProgressLine, summary_line
from .runner import Summary, run_batch

__all__ = [
    "DONE_STATUSES",
    "FIELDS",
    "TMP",
    "BatchReport",
    "CaseCancelled",
    "CaseTimeout",
    "ClientRobot",
    "Ending",
    "Executor",
    "Job",
    "ProcessPool",
    "ProgressLine",
    "RemoteJob",
    "Row",
    "Summary",
    "WorkerRobot",
    "failure_rows",
    "failure_status",
    "json_safe",
    "load_case_rows",
    "publish_case",
    "row_medians",
    "run_batch",
    "run_case",
    "run_job",
    "summary_line",
    "write_summary",
]
