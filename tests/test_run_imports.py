"""A run imports what it uses: without plots, page, CSV or MCAP, none of the packages only
those need (nor yourdfpy/trimesh, which nhplan's own URDF reader replaces on a run's path).

One fresh interpreter, as a user's run starts: in this test process they are all imported."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import yaml
from cli_helpers import BALL, ROOT

UNNEEDED = ("yourdfpy", "trimesh", "matplotlib", "meshcat", "shapely", "networkx", "ompl",
            "mcap", "mcap_ros2", "PIL", "dask", "distributed")  # fmt: skip

SCRIPT = """
import json, sys
from nhplan.cli import main
try:
    code = main(["run", "-q", sys.argv[1], "--out", sys.argv[2]])
except SystemExit as exc:
    code = exc.code
loaded = sorted({m.split(".")[0] for m in sys.modules} & set(json.loads(sys.argv[3])))
print(json.dumps({"code": code, "loaded": loaded}))
"""


def test_a_run_without_outputs_imports_none_of_the_output_packages(tmp_path):
    data = yaml.safe_load(BALL.read_text())
    data["robot"]["urdf"] = str(ROOT / "urdf" / "rolling_ball.urdf")
    data["output"] = {"plots": False, "animation": False, "csv": False, "mcap": False}
    data["task"]["inverse"] = "dc"
    run = tmp_path / "bare.yaml"
    run.write_text(yaml.safe_dump(data, sort_keys=False))
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(run), str(tmp_path / "out"), json.dumps(UNNEEDED)],
        capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)),
        timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["code"] in (0, None)
    assert report["loaded"] == []
    # and the run did what a run does: its result is there
    record = json.loads((tmp_path / "out" / "dc" / "result.json").read_text())
    assert record["converged"] is True
