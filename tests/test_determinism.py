"""The same run gives bit-identical numbers twice and inside a batch."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import yaml
from conftest import CONFIGS, absolute_run

sys.path.insert(0, str(Path(__file__).resolve().parent))

from nhplan.batch import run_batch  # noqa: E402
from nhplan.cli import main  # noqa: E402
from nhplan.config import load_batch  # noqa: E402


# -- item 5: determinism ---------------------------------------------------------------------
def _numbers(folder: Path) -> dict:
    rec = json.loads((folder / "result.json").read_text())
    rec.pop("wall_time_s")
    rec.pop("name")
    with np.load(folder / "trajectory.npz") as z:
        rec["npz"] = {k: z[k].tobytes() for k in z.files}
    return rec


def test_same_run_gives_bit_identical_numbers_twice_and_in_a_batch(tmp_path):
    data = absolute_run(
        CONFIGS / "ball_planning.yaml",
        {"steps": 60, "task.mode": "adaptive", "output.animation": False, "output.plots": False},
    )
    run = tmp_path / "run.yaml"
    run.write_text(yaml.safe_dump(data))
    assert main(["run", str(run), "--out", str(tmp_path / "a"), "-q"]) == 0
    assert main(["run", str(run), "--out", str(tmp_path / "b"), "-q"]) == 0
    (tmp_path / "batch.yaml").write_text(
        yaml.safe_dump({"base": "run.yaml", "cases": [{"steps": 60}, {"steps": 60}]})
    )
    summary = run_batch(load_batch(tmp_path / "batch.yaml"), tmp_path / "batch", workers=2)
    assert [r["status"] for r in summary.rows] == ["converged"] * 4
    for inv in ("dc", "pinv"):
        first = _numbers(tmp_path / "a" / inv)
        assert _numbers(tmp_path / "b" / inv) == first
        for row in summary.rows[:2]:  # two worker processes, same numbers
            assert _numbers(tmp_path / "batch" / row["case"] / inv) == first
