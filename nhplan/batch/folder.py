"""The batch folder on disk: case folders published atomically, ``case.json`` read back, the
summary written.

A case is written into ``DIR/.tmp/`` and renamed into place as ``DIR/<case>/`` only when it is
complete, so an interrupted batch never leaves a half-written case.
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
from pathlib import Path

from ..atomic import write_json, write_text
from ..bundle import unpack_files
from .jobs import FIELDS, Job, Row, row_medians

#: the folder of cases being written
TMP = ".tmp"


def _publish(tmp: Path, final: Path) -> None:
    """Move a complete case folder into place (replacing an older one)."""
    if final.exists():
        trash = final.parent / TMP / f"old-{final.name}-{os.getpid()}"
        os.replace(final, trash)
        shutil.rmtree(trash, ignore_errors=True)
    os.replace(tmp, final)


def publish_case(
    out: Path,
    job: Job,
    rows: list[Row],
    files: dict[str, bytes] | None = None,
    tmp: Path | None = None,
) -> None:
    """Move a finished case into place as ``out/<job.name>``, atomically.

    ``tmp`` is a folder under ``out/.tmp`` already holding the case's files (local workers);
    otherwise one is made and ``files`` (relative names -> bytes, sent back by a cluster
    worker) are written into it. ``case.json`` (``rows`` and the job's digest) is added last.
    """
    name = job.name
    if tmp is None:
        tmp = out / TMP / f"{name}-client"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
    if files:
        unpack_files(files, tmp)
    record = {"rows": [row.as_dict() for row in rows], "digest": job.digest}
    write_json(tmp / "case.json", record)
    _publish(tmp, out / name)


def load_case_rows(out: Path, name: str, digest: str | None = None) -> list[dict] | None:
    """The rows of ``out/name/case.json`` as written, or None when there is none or, with
    ``digest``, when they are the results of another run (see :func:`case_changed`)."""
    path = out / name / "case.json"
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        rows = record["rows"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if digest is not None and record.get("digest") != digest:
        return None
    return rows


def case_changed(out: Path, job: Job) -> bool:
    """Whether ``out/<job.name>`` holds the results of a run other than ``job``'s (the batch
    or its base was edited since, or the folder predates digests)."""
    return load_case_rows(out, job.name) is not None and (
        load_case_rows(out, job.name, job.digest) is None
    )


def _csv_value(v):
    if isinstance(v, dict | list):
        return json.dumps(v, sort_keys=True)
    return "" if v is None else v


def write_summary(out: Path, rows: list[dict]) -> None:
    """``summary.json`` (the rows and their :func:`~.jobs.row_medians`) and ``summary.csv``
    (the rows), atomically."""
    write_json(out / "summary.json", {"rows": rows, "medians": row_medians(rows)})
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _csv_value(r.get(k)) for k in FIELDS})
    write_text(out / "summary.csv", buf.getvalue())
