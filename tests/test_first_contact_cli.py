"""Issue 15, items 4 and 7, as a new user meets them: mistakes on the command line are exit 2
with one useful line (never an internal error), the schema page is the schema code's, batch
overrides keep numbers as numbers, ``inspect`` never prints ``-0``."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import yaml

import nhplan
from nhplan.config import load_batch
from nhplan.config.schema_doc import key_paths, numeric_paths, schema_markdown
from nhplan.exceptions import ConfigError
from nhplan.memory import check_run_memory, machine_bytes, run_bytes

ROOT = Path(__file__).resolve().parent.parent
BALL = ROOT / "configs" / "ball_planning.yaml"


def _cli(*args, cwd=None) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(
        [sys.executable, "-m", "nhplan.cli", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=300,
    )


def _ball(tmp_path: Path, name: str = "ball.yaml", **changes) -> Path:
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


def _one_line_error(proc, command: str) -> str:
    assert proc.returncode == 2, proc.stderr
    assert "internal error" not in proc.stderr and "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith(f"nhplan {command}: error: ")
    return lines[-1]


# ---------------------------------------------------------------------------------------------
# --out naming a file
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("command", ["run", "batch"])
@pytest.mark.parametrize("below", [False, True])
def test_out_naming_a_file_is_bad_input(tmp_path, command, below):
    existing = tmp_path / "notes.txt"
    existing.write_text("keep me\n")
    out = existing / "sub" if below else existing
    config = BALL if command == "run" else ROOT / "configs" / "batch_ball_goals.yaml"
    proc = _cli(command, config, "--out", out)
    line = _one_line_error(proc, command)
    assert "--out" in line and "existing file" in line and str(existing) in line
    assert existing.read_text() == "keep me\n"  # untouched


# ---------------------------------------------------------------------------------------------
# a run too large for memory
# ---------------------------------------------------------------------------------------------
def test_run_too_large_for_memory_is_refused_naming_steps(tmp_path):
    cfg = _ball(tmp_path, steps=100_000_000)
    proc = _cli("run", cfg, "--out", tmp_path / "out")
    line = _one_line_error(proc, "run")
    assert ": steps: " in line and "100000000 steps need about" in line
    need = run_bytes(5, 2, 14, 100_000_000, 7, 2)
    assert f"{need / 2**30:.3g} GiB" in line  # the estimate, for the ball's n, m, s and nq
    have = machine_bytes()
    assert f"{have / 2**30:.3g} GiB" in line
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_memory_estimate_bounds_what_an_evaluation_allocates():
    """``run_bytes`` is an upper bound of the arrays of a space and a full evaluation
    (sensitivities on every node, metric), and not a wild one."""
    system = nhplan.load_system(ROOT / "urdf" / "rolling_ball.urdf", kind="rolling_ball")
    q0 = np.array([0.0, 0.0, 0.0, math.pi / 4, math.pi / 2])
    lam = np.zeros(14)
    lam[0], lam[7] = 5.0, 0.1
    basis = nhplan.TrigonometricBasis(harmonics=3)
    nhplan.EndogenousSpace(system, q0, 5.0, basis, steps=10).evaluate(lam, sensitivities=True)
    steps = 5000
    tracemalloc.start()
    try:
        space = nhplan.EndogenousSpace(system, q0, horizon=5.0, basis=basis, steps=steps)
        ev = space.evaluate(lam, sensitivities=True, metric=True)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert ev.S.shape == (steps + 1, 5, 14)
    est = run_bytes(system.n, system.m, space.s, steps, system.robot.model.nq)
    assert peak <= est <= 4 * peak  # the stage sensitivities of a constrained plan included


def test_check_run_memory_against_a_given_cap():
    need = run_bytes(5, 2, 14, 1000)
    assert check_run_memory(5, 2, 14, 1000, available=need) == need
    with pytest.raises(ConfigError) as err:
        check_run_memory(5, 2, 14, 1000, available=need - 1, source="x.yaml")
    assert err.value.path == "steps" and err.value.found == 1000
    # the steps that would fit, per the linear estimate
    fits = int(re.search(r"at most about (\d+) steps fit", str(err.value)).group(1))
    assert run_bytes(5, 2, 14, fits) <= need - 1 + need / 1000


# ---------------------------------------------------------------------------------------------
# a typo'd key suggests the nearest valid one
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("typo", "path", "suggestion"),
    [
        ("task.tolerence", "task.tolerence", "tolerance"),
        ("horizn", "horizn", "horizon"),
        ("robot.sytem", "robot.sytem", "system"),
        ("output.plot", "output.plot", "plots"),
    ],
)
def test_run_typo_suggests_the_nearest_key(tmp_path, typo, path, suggestion):
    data = yaml.safe_load(_ball(tmp_path).read_text())
    *head, last = typo.split(".")
    node = data
    for part in head:
        node = node[part]
    node[last] = node.get(suggestion, 1) if suggestion != "system" else "rolling_ball"
    cfg = tmp_path / "typo.yaml"
    cfg.write_text(yaml.safe_dump(data))
    line = _one_line_error(_cli("run", cfg, "--out", tmp_path / "o"), "run")
    assert f": {path}: expected one of the keys" in line
    assert line.endswith(f"did you mean {suggestion!r}?")


def test_run_typo_in_a_choice_suggests_the_nearest(tmp_path):
    cfg = _ball(tmp_path, **{"task.mode": "adaptiv"})
    line = _one_line_error(_cli("run", cfg, "--out", tmp_path / "o"), "run")
    assert "task.mode: expected one of ['fixed', 'adaptive']" in line
    assert line.endswith("did you mean 'adaptive'?")


def test_no_suggestion_when_nothing_is_near(tmp_path):
    data = yaml.safe_load(_ball(tmp_path).read_text())
    data["colour"] = "red"
    cfg = tmp_path / "far.yaml"
    cfg.write_text(yaml.safe_dump(data))
    line = _one_line_error(_cli("run", cfg), "run")
    assert "colour" in line and "did you mean" not in line


@pytest.mark.parametrize(
    ("section", "body", "where", "suggestion"),
    [
        ("sweep", {"task.tolerence": [1e-3, 1e-4]}, "sweep.task.tolerence", "task.tolerance"),
        ("cases", [{"task": {"gama": 0.1}}], "cases[0].task.gama", "task.gamma"),
        ("common", {"task.max_iteration": 3}, "common.task.max_iteration", "task.max_iterations"),
    ],
)
def test_batch_typo_suggests_the_nearest_key_path(tmp_path, section, body, where, suggestion):
    run = _ball(tmp_path)
    batch = {"base": str(run), section: body}
    if section == "common":
        batch["cases"] = [{"task.gamma": 0.1}]
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump(batch))
    line = _one_line_error(_cli("batch", path, "--out", tmp_path / "o"), "batch")
    assert f": {where}: expected a key path of the run schema" in line
    assert line.endswith(f"did you mean {suggestion!r}?")


def test_batch_file_key_typo_suggests(tmp_path):
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump({"base": str(_ball(tmp_path)), "sweeps": {"steps": [10]}}))
    line = _one_line_error(_cli("batch", path), "batch")
    assert line.endswith("did you mean 'sweep'?")


# ---------------------------------------------------------------------------------------------
# item 7: the schema page, numbers in overrides, "-0"
# ---------------------------------------------------------------------------------------------
def test_committed_schema_page_is_the_generated_one():
    page = (ROOT / "docs" / "schema.md").read_text(encoding="utf-8")
    assert page == schema_markdown(), "run: python scripts/gen_schema_docs.py"


def test_schema_page_documents_every_key_path_with_solver_defaults():
    page = schema_markdown()
    for path in key_paths():
        assert f"| `{path}` |" in page
    from nhplan.endogenous.options import PlanOptions

    assert f"| `task.tolerance` | number | `{PlanOptions().tol!r}` |" in page
    assert f"| `task.gamma` | number | `{PlanOptions().gamma!r}` |" in page


def test_help_and_readme_point_at_the_schema_page():
    proc = _cli("run", "--help")
    assert proc.returncode == 0 and "docs/schema.md" in proc.stdout and "SPEC" not in proc.stdout
    readme = (ROOT / "README.md").read_text()
    assert "(docs/schema.md)" in readme


def test_batch_overrides_are_numbers_once_parsed():
    batch = load_batch(ROOT / "configs" / "batch_ball_goals.yaml")
    case = batch.cases[0]
    assert case.name == "0000_goal=0.5,-1,-pi_2"  # the folder keeps the text as written
    assert case.overrides == {"task.goal": [0.5, -1.0, -math.pi / 2]}
    assert case.data["task"]["goal"] == [0.5, -1.0, -math.pi / 2]
    assert batch.base["task"]["max_iterations"] == 300
    assert {"q0", "task.goal", "task.tolerance", "steps", "robot.fixed"} <= numeric_paths()
    assert not {"name", "robot.urdf", "task.inverse", "task.mode"} & numeric_paths()


def test_summary_csv_keeps_numbers_as_numbers(tmp_path):
    run = _ball(tmp_path, **{"task.max_iterations": 2, "steps": 50})
    batch = {
        "base": str(run),
        "common": {"task.inverse": "dc", "output": {"plots": False, "animation": False}},
        "cases": [{"task.goal": [1, 0, "-pi/2"], "task.tolerance": "1e-3", "name": "pi/2"}],
    }
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump(batch))
    proc = _cli("batch", path, "--out", tmp_path / "out", "--workers", "1", "--quiet")
    assert proc.returncode in (0, 1), proc.stderr
    with open(tmp_path / "out" / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    overrides = json.loads(rows[0]["overrides"])
    assert overrides["task.goal"] == [1, 0, -math.pi / 2]
    assert overrides["task.tolerance"] == 1e-3
    assert overrides["name"] == "pi/2"  # a string key stays a string
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["rows"][0]["overrides"]["task.goal"][2] == -math.pi / 2


_MINUS_ZERO = re.compile(r"(?<![\w.])-0(?![\w.])|(?<![\w.])-0\.0+(?![\d])(?!e)")


@pytest.mark.parametrize(
    ("urdf", "kind"),
    [("pioneer2dx.urdf", "differential_drive"), ("rolling_ball.urdf", "rolling_ball")],
)
def test_inspect_prints_zero_not_minus_zero(urdf, kind):
    text = _cli("inspect", ROOT / "urdf" / urdf, "--system", kind)
    assert text.returncode == 0, text.stderr
    assert not _MINUS_ZERO.findall(text.stdout), text.stdout
    js = _cli("inspect", ROOT / "urdf" / urdf, "--system", kind, "--json")
    assert js.returncode == 0
    assert "-0.0," not in js.stdout and "-0.0\n" not in js.stdout

    def floats(v):
        if isinstance(v, dict):
            return [x for w in v.values() for x in floats(w)]
        if isinstance(v, list):
            return [x for w in v for x in floats(w)]
        return [v] if isinstance(v, float) else []

    zeros = [x for x in floats(json.loads(js.stdout)) if x == 0.0]
    assert zeros and all(math.copysign(1.0, x) > 0 for x in zeros)
