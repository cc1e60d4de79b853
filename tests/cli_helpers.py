"""The command line as a user meets it, for the tests: ``nhplan.cli.main`` called in-process
(same parsing, messages and exit codes, no interpreter start), a real subprocess for the few
tests that stand for a face of the command line, the shipped ball run with changes, the one
line of a refusal."""

from __future__ import annotations

import contextlib
import io
import logging
import os
import subprocess
import sys
import warnings
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
BALL = ROOT / "configs" / "ball_planning.yaml"


def cli(*args, cwd=None) -> subprocess.CompletedProcess:
    """``nhplan ARGS`` in this process: the exit code, stdout and stderr as a subprocess gives
    them. argparse's exits (``--help``, a bad option) are caught as their code. As in a fresh
    interpreter: no system is kept loaded from before (its load warnings are given again),
    warnings are shown once per call (``catch_warnings`` also undoes ``main``'s
    ``showwarning``), and the root logger's handlers are set aside, so that ``main``'s
    ``logging.basicConfig`` sends its lines to this stderr."""
    from nhplan.cli import main
    from nhplan.config.load import SYSTEMS

    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    root = logging.getLogger()
    handlers, root.handlers = root.handlers[:], []
    here = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        SYSTEMS.clear()
        with warnings.catch_warnings(), contextlib.redirect_stdout(out), \
                contextlib.redirect_stderr(err):  # fmt: skip
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse: --help (0), a bad option (2)
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    finally:
        os.chdir(here)
        root.handlers = handlers
    return subprocess.CompletedProcess(["nhplan", *argv], code, out.getvalue(), err.getvalue())


def cli_process(*args, cwd=None) -> subprocess.CompletedProcess:
    """``python -m nhplan.cli ARGS`` in a fresh interpreter (imports, exit status, streams as
    a user's shell sees them): for the one test of each face of the command line."""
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
