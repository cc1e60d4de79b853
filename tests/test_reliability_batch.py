"""Issue 6, item 4: a batch stopped by SIGTERM (as by a job scheduler) stops cleanly, leaves no
partial files and resumes to the summary of an uninterrupted batch. (SIGINT, a raising case,
a killed worker and a time limit are in tests/test_batch.py.)"""

from __future__ import annotations

import json
import signal

from test_batch import GOALS, _batch_proc, _wait_for_tmp_case, strip, write_batch

from nhplan.batch import run_batch
from nhplan.cli import main
from nhplan.config import load_batch


def test_sigterm_mid_batch_stops_cleanly_and_resumes_to_the_same_summary(tmp_path):
    path = write_batch(
        tmp_path, {"sweep": {"task.goal": GOALS}}, {"steps": 200, "task.mode": "fixed"}
    )
    full = run_batch(load_batch(path), tmp_path / "full", workers=1)
    assert [r["status"] for r in full.rows] == ["converged"] * 4
    out = tmp_path / "out"
    proc = _batch_proc(path, out, "--workers", "1")
    try:
        _wait_for_tmp_case(out, "0001_")  # case 0 is done, case 1 is running
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    partial = json.loads((out / "summary.json").read_text())["rows"]
    statuses = [r["status"] for r in partial]
    assert statuses[0] == "converged" and "pending" in statuses
    assert not (out / ".tmp").exists()
    for r in partial:
        folder = out / r["case"]
        if r["status"] == "pending":  # no half-written case
            assert not folder.exists()
        else:
            assert (folder / "case.json").is_file() and (folder / "dc" / "result.json").is_file()
    assert main(["batch", str(path), "--out", str(out), "--workers", "1", "-q"]) == 0
    resumed = json.loads((out / "summary.json").read_text())["rows"]
    assert strip(resumed) == strip(full.rows)
    for r in full.rows:  # the resumed cases computed the same numbers
        a = json.loads((tmp_path / "full" / r["case"] / "dc" / "result.json").read_text())
        b = json.loads((out / r["case"] / "dc" / "result.json").read_text())
        a.pop("wall_time_s"), b.pop("wall_time_s")
        assert a == b
