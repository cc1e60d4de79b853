"""The run schema from its one key table: the page docs/schema.md is the table's, a misspelt
key or choice suggests the nearest valid one, batch overrides keep numbers as numbers."""

from __future__ import annotations

import math

import pytest
import yaml
from cli_helpers import ROOT, ball_run, cli, cli_process, one_line_error

from nhplan.config import load_batch
from nhplan.config.schema_doc import key_paths, numeric_paths, schema_markdown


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
    data = yaml.safe_load(ball_run(tmp_path).read_text())
    *head, last = typo.split(".")
    node = data
    for part in head:
        node = node[part]
    node[last] = node.get(suggestion, 1) if suggestion != "system" else "rolling_ball"
    cfg = tmp_path / "typo.yaml"
    cfg.write_text(yaml.safe_dump(data))
    line = one_line_error(cli("run", cfg, "--out", tmp_path / "o"), "run")
    assert f": {path}: expected one of the keys" in line
    assert line.endswith(f"did you mean {suggestion!r}?")


def test_run_typo_in_a_choice_suggests_the_nearest(tmp_path):
    cfg = ball_run(tmp_path, **{"task.mode": "adaptiv"})
    # the one refusal of `nhplan run` in a fresh interpreter (the others call main in-process)
    line = one_line_error(cli_process("run", cfg, "--out", tmp_path / "o"), "run")
    assert "task.mode: expected one of ['fixed', 'adaptive']" in line
    assert line.endswith("did you mean 'adaptive'?")


def test_no_suggestion_when_nothing_is_near(tmp_path):
    data = yaml.safe_load(ball_run(tmp_path).read_text())
    data["colour"] = "red"
    cfg = tmp_path / "far.yaml"
    cfg.write_text(yaml.safe_dump(data))
    line = one_line_error(cli("run", cfg), "run")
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
    run = ball_run(tmp_path)
    batch = {"base": str(run), section: body}
    if section == "common":
        batch["cases"] = [{"task.gamma": 0.1}]
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump(batch))
    line = one_line_error(cli("batch", path, "--out", tmp_path / "o"), "batch")
    assert f": {where}: expected a key path of the run schema" in line
    assert line.endswith(f"did you mean {suggestion!r}?")


def test_batch_file_key_typo_suggests(tmp_path):
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump({"base": str(ball_run(tmp_path)), "sweeps": {"steps": [10]}}))
    # the one refusal of `nhplan batch` in a fresh interpreter
    line = one_line_error(cli_process("batch", path), "batch")
    assert line.endswith("did you mean 'sweep'?")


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
    proc = cli_process("run", "--help")  # argparse's exit 0 as a shell sees it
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


def test_key_table_is_the_schema():
    from nhplan.config import keys
    from nhplan.endogenous.options import PlanOptions
    from nhplan.systems import KINDS

    assert keys.SYSTEM_KINDS == tuple(KINDS)
    fields = {f.name for f in __import__("dataclasses").fields(PlanOptions)}
    for key in keys.option_keys(keys.PlanTask):  # every solver key names a field of the options
        assert key.attribute in fields, key.path
    by_name = {k.name: k.attribute for k in keys.option_keys(keys.PlanTask) if k.section == "task"}
    assert by_name["tolerance"] == "tol"
    assert "task.goal" in keys.override_paths() and "world.obstacles" not in keys.override_paths()
