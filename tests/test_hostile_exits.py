"""Hostile and faulty input that used to end in exit 3 or a traceback: each is now exit 2 (bad
input) with one line on stderr naming what was wrong and where, or exit 1 with a complete
result. ``nhplan.cli.main`` is called in-process (faults of the OS are simulated there)."""

from __future__ import annotations

import pytest
import yaml
from conftest import ROOT
from helpers import pioneer_run

from nhplan.cli import main

URDF = ROOT / "urdf"
PIONEER = URDF / "pioneer2dx.urdf"
NO_TRACE = "Traceback"


def _cli(args: list[str], capsys) -> tuple[int, str]:
    code = main(args)
    return code, capsys.readouterr().err


def _one_line(err: str) -> str:
    """The single line on stderr (asserted: one, no traceback)."""
    assert NO_TRACE not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def _write(path, data) -> str:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


# -- a start whose rollout overflows ----------------------------------------------------------
@pytest.mark.parametrize("mode", ["adaptive", "fixed"])
@pytest.mark.parametrize(
    ("key", "value"), [("lambda0", [1e300, 0, 0, 0.1, 0, 0]), ("q0", [1e308, 0, 0])]
)
def test_start_whose_rollout_overflows_is_bad_input(key, value, mode, tmp_path, capsys):
    """lambda0[0] = 1e300 or q0[0] = 1e308: the error overflows; refused naming the key."""
    data = pioneer_run(str(PIONEER), mode=mode)
    data[key] = value
    run = _write(tmp_path / "run.yaml", data)
    out = tmp_path / "o"
    code, err = _cli(["run", run, "--out", str(out), "-q"], capsys)
    line = _one_line(err)
    assert code == 2, err
    assert line.startswith(f"nhplan run: error: {run}: {key}: expected")
    assert "not finite" in line or "non-finite" in line
    assert not (out / "dc" / "result.json").exists()


def test_unfinite_record_is_worded_not_formatted():
    """A record whose error is not finite (null in JSON) is shown in words, not a crash."""
    from nhplan.tasks.immobilize import Immobilization
    from nhplan.tasks.plan import PlanTask

    rec = {"converged": False, "error": None, "iterations": 3, "jacobian_evaluations": 4}
    rec["wall_time_s"] = 0.5
    (line,) = PlanTask.result_lines("dc", rec, True, "stalled")
    assert "error not finite after 3 iterations" in line
    assert PlanTask.legend(rec, True).startswith("final error not finite")
    rec = {"max_drift": None, "theta": [0.0, 2.0], "wall_time_s": 0.5}
    assert "max drift not finite over" in Immobilization.result_lines("dc", rec, True, "")[0]
    assert Immobilization.legend(rec, True) == "max drift not finite"


# -- YAML nested too deeply --------------------------------------------------------------------
@pytest.mark.parametrize("command", ["run", "batch"])
@pytest.mark.parametrize("opening", ["[", "{a: "])
def test_yaml_nested_too_deeply_is_bad_input(command, opening, tmp_path, capsys):
    """100k nested brackets: one line saying so, not a RecursionError (exit 3)."""
    closing = "]" if opening == "[" else "}"
    path = tmp_path / "deep.yaml"
    path.write_text("name: x\nq0: " + opening * 100_000 + "1" + closing * 100_000 + "\n")
    code, err = _cli([command, str(path), "--out", str(tmp_path / "o"), "-q"], capsys)
    line = _one_line(err)
    assert code == 2
    assert line.startswith(f"nhplan {command}: error: {path}: <yaml>: expected YAML nested")
    assert "nested too deeply" in line
    assert len(line) < 300
