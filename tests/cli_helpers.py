"""The command line as a user meets it, for the tests: a subprocess, the shipped ball run with
changes, the one line of a refusal."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
BALL = ROOT / "configs" / "ball_planning.yaml"


def cli(*args, cwd=None) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(
        [sys.executable, "-m", "nhplan.cli", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=300,
    )


def ball_run(tmp_path: Path, name: str = "ball.yaml", **changes) -> Path:
    """The shipped ball run with ``changes`` (dotted keys), the URDF made absolute."""
    data = yaml.safe_load(BALL.read_text())
    data["robot"]["urdf"] = str(ROOT / "urdf" / "rolling_ball.urdf")
    for key, value in changes.items():
        node = data
        *head, last = key.split(".")
        for part in head:
            node = node[part]
        node[last] = value
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def one_line_error(proc, command: str) -> str:
    assert proc.returncode == 2, proc.stderr
    assert "internal error" not in proc.stderr and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith(f"nhplan {command}: error: ")
    return lines[-1]
