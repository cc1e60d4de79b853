"""Every bad input -- URDF, YAML, arguments -- is refused where it enters with
an NhplanError subclass naming the source, through the Python API, ``nhplan run``,
``nhplan inspect`` and ``nhplan batch``: exit code 2 (a batch records the case as
``invalid``/``error`` and goes on), one line on stderr, no traceback.

test_config.py covers 35 schema mutations of one run through ``nhplan run``;
this table adds the URDF faults, unreadable files, YAML that is not a run, and checks the
same faults through the API, ``inspect`` and a batch.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
import yaml
from cli_helpers import BALL as BALL_RUN
from cli_helpers import cli, one_line_error
from conftest import ROOT
from helpers import pioneer_run, set_key

import nhplan
from nhplan import ConfigError, ConstraintError, ModelError, NhplanError
from nhplan.batch import run_batch
from nhplan.config import load_batch, load_run

URDF = ROOT / "urdf"
PIONEER_TEXT = (URDF / "pioneer2dx.urdf").read_text()
BALL_TEXT = (URDF / "rolling_ball.urdf").read_text()
NO_TRACE = "Traceback"


# -- runs ---------------------------------------------------------------------------------------
def ball_run(urdf: str) -> dict:
    """A short rolling-ball plan on ``urdf``."""
    return {
        "name": "b",
        "robot": {"urdf": urdf, "system": "rolling_ball"},
        "q0": [0, 0, 0, "pi/4", "pi/2"],
        "horizon": 5.0,
        "basis": {"kind": "trigonometric", "harmonics": 1},
        "lambda0": [5, 0, 0, 0.1, 0, 0],
        "steps": 20,
        "task": {"kind": "plan", "goal": [1, 0, "-pi/2"], "inverse": "dc", "max_iterations": 3},
        "output": {"animation": False, "plots": False},
    }


def edited(text: str, *pairs: tuple[str, str], count: int = -1) -> str:
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, count)
    return text


def _third_wheel(text: str) -> str:
    extra = """
  <joint name="mid_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="mid_wheel"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="mid_wheel">
    <inertial><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0017" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0825" length="0.037"/></geometry></collision>
  </link>
</robot>"""
    return text.replace("</robot>", extra)


def _massless_wheel(text: str) -> str:
    return re.sub(
        r'(<link name="left_wheel">)\s*<inertial>.*?</inertial>', r"\1", text, count=1, flags=re.S
    )


_RIGHT_ORIGIN = '<origin xyz="0 -0.163 0" rpy="0 0 0"/>'
_BALL_VISUAL = '<geometry><sphere radius="0.1"/></geometry>\n      <material name="blue"/>'

#: (id, system, URDF text or bytes, exception type, text the message must contain)
#: The URDF is written to ``<id>.urdf``; the message must also name that file.
URDF_CASES = [
    ("malformed XML", "differential_drive", "<robot name='x'><link name='a'></robot",
     ModelError, "malformed XML"),
    ("not a robot element", "differential_drive", "<model name='x'/>", ModelError, "<robot>"),
    ("not UTF-8", "rolling_ball", b"\xff\xfe<robot>\x00\x81", ModelError, "cannot read"),
    ("zero mass with inertia", "differential_drive",
     edited(PIONEER_TEXT, ('<mass value="7.17"/>', '<mass value="0"/>')),
     ModelError, "link 'base_link'"),
    ("negative mass", "differential_drive",
     edited(PIONEER_TEXT, ('<mass value="7.17"/>', '<mass value="-7.17"/>')),
     ModelError, "mass is -7.17 kg"),
    ("NaN mass", "rolling_ball", edited(BALL_TEXT, ('<mass value="1.0"/>', '<mass value="nan"/>')),
     ModelError, "mass is nan"),
    ("mass not a number", "rolling_ball",
     edited(BALL_TEXT, ('<mass value="1.0"/>', '<mass value="heavy"/>')), ModelError, "heavy"),
    ("non-positive-definite inertia", "differential_drive",
     edited(PIONEER_TEXT, ('izz="0.21433085416666667"', 'izz="-0.2"')),
     ModelError, "indefinite <inertia> in link 'base_link'"),
    ("ball inertia not positive definite", "rolling_ball",
     edited(BALL_TEXT, ('ixx="0.004"', 'ixx="-0.004"')), ModelError, "not positive definite"),
    ("massless moving wheel", "differential_drive", _massless_wheel(PIONEER_TEXT),
     ModelError, "link 'left_wheel'"),
    ("non-coaxial wheels", "differential_drive",
     edited(PIONEER_TEXT, (_RIGHT_ORIGIN, '<origin xyz="0.05 -0.163 0" rpy="0 0 0"/>')),
     ConstraintError, "do not share an axle line"),
    ("one wheel", "differential_drive",
     edited(PIONEER_TEXT, ('<joint name="right_wheel_joint" type="continuous">',
                           '<joint name="right_wheel_joint" type="fixed">')),
     ConstraintError, "only one wheel joint"),
    ("three wheels", "differential_drive", _third_wheel(PIONEER_TEXT),
     ConstraintError, "several wheel pairs"),
    ("ball not a sphere", "rolling_ball",
     edited(BALL_TEXT, ('<geometry><sphere radius="0.1"/></geometry>',
                        '<geometry><box size="0.2 0.2 0.2"/></geometry>')),
     ConstraintError, "expected a <sphere>"),
    # (a mesh that does not resolve is a warning, not a refusal (docs/robots.md),
    # tests/test_published_urdfs.py)
]  # fmt: skip


def _write_urdf(tmp_path: Path, case_id: str, content) -> Path:
    path = tmp_path / (case_id.replace(" ", "_") + ".urdf")
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    return path


def _cli(args: list) -> tuple[int, str]:
    """``nhplan ARGS`` in-process (:func:`cli_helpers.cli`): the exit code and stderr."""
    proc = cli(*args)
    return proc.returncode, proc.stderr


def _one_clear_line(err: str) -> None:
    assert NO_TRACE not in err
    assert len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize(
    ("case_id", "system", "content", "exc", "needle"), URDF_CASES, ids=[c[0] for c in URDF_CASES]
)
def test_bad_urdf_refused_by_api_run_and_inspect(case_id, system, content, exc, needle, tmp_path):
    urdf = _write_urdf(tmp_path, case_id, content)
    # the Python API: the specific subclass, naming the file and the fault
    with pytest.raises(exc) as info:
        nhplan.load_system(urdf, kind=system)
    assert str(urdf) in str(info.value) and needle in str(info.value)
    assert info.value.source == str(urdf)
    # a run naming it: load_run raises the same, nhplan run exits 2 with one line
    data = (pioneer_run if system == "differential_drive" else ball_run)(str(urdf))
    run = tmp_path / "run.yaml"
    run.write_text(yaml.safe_dump(data))
    with pytest.raises(exc):
        load_run(run)
    code, err = _cli(["run", str(run), "--out", str(tmp_path / "out"), "-q"])
    assert code == 2
    _one_clear_line(err)
    assert str(urdf) in err and needle in err
    assert not (tmp_path / "out" / "dc").exists()  # nothing written for a refused run
    # nhplan inspect on the URDF
    code, err = _cli(["inspect", str(urdf), "--system", system])
    assert code == 2
    _one_clear_line(err)
    assert str(urdf) in err and needle in err


def test_missing_and_directory_urdf(tmp_path):
    missing = tmp_path / "absent.urdf"
    with pytest.raises(ModelError, match="absent.urdf: URDF file not found"):
        nhplan.load_system(missing, kind="differential_drive")
    with pytest.raises(ModelError, match="expected a URDF file, found a directory"):
        nhplan.load_system(tmp_path, kind="differential_drive")
    for target in (missing, tmp_path):
        run = tmp_path / "run.yaml"
        run.write_text(yaml.safe_dump(pioneer_run(str(target))))
        with pytest.raises(NhplanError) as info:
            load_run(run)
        assert str(target) in str(info.value)
        code, err = _cli(["run", str(run), "-q", "--out", str(tmp_path / "o")])
        assert code == 2 and str(target) in err
        _one_clear_line(err)
        code, err = _cli(["inspect", str(target), "--system", "differential_drive"])
        assert code == 2 and str(target) in err
        _one_clear_line(err)


# -- YAML and values ------------------------------------------------------------------------
PIONEER = str(URDF / "pioneer2dx.urdf")
BALL = str(URDF / "rolling_ball.urdf")


#: (id, run mapping, key path the ConfigError names, text the message must contain)
#: (the shapes test_config.py covers are not repeated)
VALUE_CASES = [
    ("q0 wrong length for the ball", set_key(ball_run(BALL), "q0", [0, 0, 0]), "q0", "5 numbers"),
    ("lambda0 wrong length vs s", set_key(pioneer_run(PIONEER), "basis.harmonics", 2), "lambda0",
     "10 numbers"),
    ("goal a string", set_key(pioneer_run(PIONEER), "task.goal", "0.5, 0.2, 0.3"), "task.goal",
     "a list of numbers"),
    ("goal nested garbage", set_key(pioneer_run(PIONEER), "task.goal", [[1], {"a": 2}, None]),
     "task.goal[0]", "a number"),
    ("task a list", set_key(pioneer_run(PIONEER), "task", [1, 2]), "task", "a mapping"),
    ("horizon inf", set_key(pioneer_run(PIONEER), "horizon", math.inf), "horizon", "finite"),
    ("lambda0 NaN", set_key(pioneer_run(PIONEER), "lambda0", [0.2, 0, math.nan, 0, 0.1, 0]),
     "lambda0[2]", "finite"),
    ("horizon negative", set_key(pioneer_run(PIONEER), "horizon", -5.0), "horizon", "> 0"),
    ("steps zero", set_key(pioneer_run(PIONEER), "steps", 0), "steps", ">= 1"),
    ("harmonics negative", set_key(pioneer_run(PIONEER), "basis.harmonics", -2), "basis.harmonics",
     ">= 0"),
    ("harmonics a word", set_key(pioneer_run(PIONEER), "basis.harmonics", "three"),
     "basis.harmonics", "an integer"),
    ("gamma above 1 in fixed mode", set_key(pioneer_run(PIONEER), "task.gamma", 1.01), "task.gamma",
     "(0, 1]"),
    ("gamma negative in fixed mode", set_key(pioneer_run(PIONEER), "task.gamma", -0.02),
     "task.gamma", "(0, 1]"),
    ("gamma negative in adaptive mode",
     set_key(set_key(pioneer_run(PIONEER), "task.mode", "adaptive"), "task.gamma", -1.0),
     "task.gamma", "> 0"),
    ("tolerance negative", set_key(pioneer_run(PIONEER), "task.tolerance", -1e-4), "task.tolerance",
     "> 0"),
    ("max_iterations fractional", set_key(pioneer_run(PIONEER), "task.max_iterations", 2.5),
     "task.max_iterations", "an integer"),
    ("unknown system", set_key(pioneer_run(PIONEER), "robot.system", "unicycle"), "robot.system",
     "differential_drive"),
    ("unknown basis", set_key(pioneer_run(PIONEER), "basis.kind", "chebyshev"), "basis.kind",
     "trigonometric"),
    ("unknown inverse", set_key(pioneer_run(PIONEER), "task.inverse", "transpose"), "task.inverse",
     "'dc', 'pinv'"),
    ("unknown mode", set_key(pioneer_run(PIONEER), "task.mode", "bisection"), "task.mode",
     "'fixed', 'adaptive'"),
    ("unknown task", set_key(pioneer_run(PIONEER), "task.kind", "track"), "task.kind",
     "'plan', 'immobilize'"),
    ("option of another system", set_key(pioneer_run(PIONEER), "robot.frame", "ee"), "robot.frame",
     "an option of system 'differential_drive'"),
    ("f0 wrong length",
     set_key(set_key(pioneer_run(PIONEER), "task", {"kind": "immobilize", "f0": [0, 0, 1]}),
             "steps", 20), "task.f0", "6 numbers"),
    ("wheels not a pair", set_key(pioneer_run(PIONEER), "robot.wheels", ["left_wheel_joint"]),
     "robot.wheels", "two joint names"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("case_id", "data", "key", "needle"), VALUE_CASES, ids=[c[0] for c in VALUE_CASES]
)
def test_bad_values_refused_with_the_key_path(case_id, data, key, needle, tmp_path):
    run = tmp_path / "bad.yaml"
    run.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as info:
        load_run(run)
    assert info.value.path == key and needle in str(info.value)
    assert info.value.source == str(run)
    code, err = _cli(["run", str(run), "--out", str(tmp_path / "o"), "-q"])
    assert code == 2
    _one_clear_line(err)
    assert str(run) in err and key in err and needle in err


#: YAML text that is not a run at all: (id, text or bytes, text the message must contain)
FILE_CASES = [
    ("a list", "- 1\n- 2\n", "<root>: expected a mapping"),
    ("a scalar", "42\n", "<root>: expected a mapping"),
    ("empty file", "", "<root>: expected a mapping"),
    ("duplicate nested key", "task:\n  kind: plan\n  kind: immobilize\n", "duplicate key 'kind'"),
    ("tab indentation", "robot:\n\turdf: x\n", "valid YAML"),
    ("not UTF-8", b"name: \xff\xfe\n", "a readable UTF-8 file"),
    ("python object", "q0: !!python/tuple [0, 0, 0]\n", "valid YAML"),
]


@pytest.mark.parametrize(("case_id", "text", "needle"), FILE_CASES, ids=[c[0] for c in FILE_CASES])
def test_files_that_are_not_runs(case_id, text, needle, tmp_path):
    run = tmp_path / "bad.yaml"
    if isinstance(text, bytes):
        run.write_bytes(text)
    else:
        run.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_run(run)
    assert needle in str(info.value) and str(run) in str(info.value)
    for cmd in ("run", "batch"):
        code, err = _cli([cmd, str(run), "--out", str(tmp_path / "o"), "-q"])
        assert code == 2, (cmd, err)
        _one_clear_line(err)
        assert str(run) in err


def test_yaml_path_is_a_directory(tmp_path):
    with pytest.raises(ConfigError, match="a readable UTF-8 file"):
        load_run(tmp_path)
    code, err = _cli(["run", str(tmp_path), "-q"])
    assert code == 2 and str(tmp_path) in err
    _one_clear_line(err)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--system", "differential_drive", "--q0", "0", "0"], "--q0"),
        (["--system", "differential_drive", "--q0", "0", "nan", "0"], "--q0"),
        (["--system", "rolling_ball", "--frame", "ee"], "--frame: expected an option"),
        (["--system", "manipulator"], "frame"),
        (["--system", "hovercraft"], "hovercraft"),
    ],
)
def test_inspect_bad_arguments(args, needle):
    code, err = _cli(["inspect", PIONEER, *args])
    assert code == 2 and needle in err
    _one_clear_line(err)


@pytest.mark.parametrize(
    ("args", "needle"),
    [(["--workers", "0"], "--workers"), (["--case-time-limit", "-1"], "--case-time-limit")],
)
def test_batch_bad_arguments(args, needle, tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text(yaml.safe_dump(pioneer_run(PIONEER)))
    batch = tmp_path / "b.yaml"
    batch.write_text(yaml.safe_dump({"base": "base.yaml", "sweep": {"horizon": [4.0]}}))
    code, err = _cli(["batch", str(batch), "--out", str(tmp_path / "o"), "-q", *args])
    assert code == 2 and needle in err
    _one_clear_line(err)


def test_bad_cases_in_a_batch_are_recorded_and_the_others_finish(tmp_path):
    """The faults above as cases of one batch: each recorded with its status and message."""
    bad_urdfs = {}
    for case_id, system, content, exc, needle in URDF_CASES:
        if system == "differential_drive":
            bad_urdfs[case_id] = (_write_urdf(tmp_path, case_id, content), exc, needle)
    cases = [{"task": {"goal": [0.4, 0.1, 0.2]}}]
    expected = [("converged", None)]
    for urdf, _exc, needle in bad_urdfs.values():
        cases.append({"robot": {"urdf": str(urdf)}})
        expected.append(("error", needle))  # ModelError / ConstraintError: not a schema error
    for case_id, data, key, _needle in VALUE_CASES:
        if case_id in ("task a list", "q0 wrong length for the ball", "f0 wrong length"):
            continue  # not an override of the Pioneer base
        override = {}
        node, ref = override, data
        parts = key.split("[")[0].split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            ref = ref[p]
        node[parts[-1]] = ref[parts[-1]]
        if case_id == "lambda0 wrong length vs s":
            override = {"basis": {"harmonics": 2}}
        if case_id == "gamma negative in adaptive mode":
            override = {"task": {"mode": "adaptive", "gamma": -1.0}}
        cases.append(override)
        expected.append(("invalid", key))
    cases.append({"task": {"goal": [0.5, -0.1, 0.0]}})
    expected.append(("converged", None))
    base = pioneer_run(PIONEER)
    base["task"]["max_iterations"] = 200
    base["task"]["gamma"] = 0.5
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump({"name": "faults", "base": "base.yaml", "cases": cases}))
    out = tmp_path / "out"
    summary = run_batch(load_batch(path), out, workers=2)
    rows = summary.rows
    assert len(rows) == len(expected) >= 30
    for row, (status, needle) in zip(rows, expected, strict=True):
        assert row["status"] == status, (row, needle)
        if needle is not None:
            assert needle in row["message"], (row["message"], needle)
            assert NO_TRACE not in row["message"]
        else:
            assert row["error"] < 1e-4
    on_disk = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in on_disk] == [r["status"] for r in rows]
    assert not (out / ".tmp").exists()


def test_lambda0_whose_rollout_is_not_finite(tmp_path):
    """The car's steering leaves |delta| < pi/2 under this lambda0: refused naming the key."""
    from conftest import CONFIGS, absolute_run

    data = absolute_run(CONFIGS / "car_parallel_park.yaml", {"steps": 60})
    data["lambda0"] = [0.1, 0, 0, 0, 0, 0, 0, 3.0, 0, 0, 0, 0, 0, 0]
    run = tmp_path / "car.yaml"
    run.write_text(yaml.safe_dump(data))
    load_run(run)  # the schema and the lengths are fine
    code, err = _cli(["run", str(run), "--out", str(tmp_path / "o"), "-q"])
    assert code == 2
    _one_clear_line(err)
    assert str(run) in err and "lambda0" in err and "finite" in err


@pytest.mark.parametrize("command", ["run", "batch"])
@pytest.mark.parametrize("below", [False, True])
def test_out_naming_a_file_is_bad_input(tmp_path, command, below):
    existing = tmp_path / "notes.txt"
    existing.write_text("keep me\n")
    out = existing / "sub" if below else existing
    config = BALL_RUN if command == "run" else ROOT / "configs" / "batch_ball_goals.yaml"
    proc = cli(command, config, "--out", out)
    line = one_line_error(proc, command)
    assert "--out" in line and "existing file" in line and str(existing) in line
    assert existing.read_text() == "keep me\n"  # untouched
