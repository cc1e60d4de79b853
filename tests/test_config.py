"""YAML schema: every bad input is refused with its key path, exit code 2 and no traceback."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import yaml
from conftest import CONFIGS, ROOT, absolute_run
from helpers import DELETE, pioneer_run, set_key

from nhplan import ConfigError, MeshWarning, NhplanError
from nhplan.cli import main
from nhplan.config import load_batch, load_run, parse_run, parse_yaml_text

PIONEER = str(ROOT / "urdf" / "pioneer2dx.urdf")
BALL = str(ROOT / "urdf" / "rolling_ball.urdf")


def pioneer_plan(**task) -> dict:
    return pioneer_run(PIONEER, **task)


# (id, key path to change, new value, text the message must contain)
BAD = [
    ("unknown key", "colour", "red", "colour"),
    ("unknown task key", "task.goall", [1, 2, 3], "task.goall"),
    ("unknown robot key", "robot.mass", 3.0, "robot.mass"),
    ("q0 wrong length", "q0", [0, 0], "q0"),
    ("goal wrong length", "task.goal", [1, 2], "task.goal"),
    ("lambda0 wrong length", "lambda0", [0.2, 0, 0], "lambda0"),
    ("string for a number", "horizon", "five", "horizon"),
    ("string in a vector", "task.goal", [1, "x", 0], "task.goal[1]"),
    ("NaN", "task.goal", [1, math.nan, 0], "task.goal[1]"),
    ("inf", "q0", [0, math.inf, 0], "q0[1]"),
    ("negative horizon", "horizon", -1.0, "horizon"),
    ("zero horizon", "horizon", 0, "horizon"),
    ("unknown inverse", "task.inverse", "jacobi", "task.inverse"),
    ("unknown inverse in list", "task.inverse", ["dc", "svd"], "task.inverse[1]"),
    ("unknown mode", "task.mode", "newton", "task.mode"),
    ("unknown system", "robot.system", "hovercraft", "robot.system"),
    ("unknown task kind", "task.kind", "explore", "task.kind"),
    ("unknown basis", "basis.kind", "legendre", "basis.kind"),
    ("steps < 1", "steps", 0, "steps"),
    ("steps not integer", "steps", 2.5, "steps"),
    ("harmonics < 0", "basis.harmonics", -1, "basis.harmonics"),
    ("gamma > 1 fixed", "task.gamma", 1.5, "task.gamma"),
    ("gamma 0", "task.gamma", 0.0, "task.gamma"),
    ("tolerance <= 0", "task.tolerance", 0.0, "task.tolerance"),
    ("max_iterations 0", "task.max_iterations", 0, "task.max_iterations"),
    ("boolean as number", "horizon", True, "horizon"),
    ("missing urdf file", "robot.urdf", "/nonexistent/robot.urdf", "robot.urdf"),
    ("missing goal", "task.goal", DELETE, "task.goal"),
    ("missing q0", "q0", DELETE, "q0"),
    ("missing horizon", "horizon", DELETE, "horizon"),
    ("robot not a mapping", "robot", "pioneer", "robot"),
    ("f0 in a plan", "task.f0", [0] * 6, "task.f0"),
    ("negative time limit", "task.time_limit_s", -2, "task.time_limit_s"),
    ("negative damping", "task.damping", -0.1, "task.damping"),
    ("output not bool", "output.plots", "yes please", "output.plots"),
]


@pytest.mark.parametrize(("what", "path", "value", "named"), BAD, ids=[b[0] for b in BAD])
def test_bad_run_exits_2_naming_the_key(what, path, value, named, write_run, tmp_path, capsys):
    data = set_key(pioneer_plan(), path, value)
    run = tmp_path / "bad.yaml"
    # yaml.safe_dump writes NaN/inf as .nan/.inf, which YAML reads back as floats
    run.write_text(yaml.safe_dump(data))
    code = main(["run", str(run), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert named in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert str(run) in err  # the file is named
    # and the API raises a ConfigError with the same key path
    with pytest.raises(ConfigError) as info:
        load_run(run)
    assert named.split("[")[0] in info.value.path


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("robot: {urdf: a}\nrobot: {urdf: b}\n", "duplicate key 'robot'"),
        ("- 1\n- 2\n", "<root>"),
        ("q0: [1, 2\n", "valid YAML"),
        ("'just a string'\n", "<root>"),
    ],
)
def test_yaml_that_is_not_a_run(text, needle, tmp_path, capsys):
    run = tmp_path / "bad.yaml"
    run.write_text(text)
    assert main(["run", str(run), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_missing_file_exits_2(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.yaml")]) == 2
    assert "nope.yaml" in capsys.readouterr().err


def test_python_objects_are_not_constructed():
    with pytest.raises(ConfigError):
        parse_yaml_text("x: !!python/object/apply:os.system ['true']\n")


def test_numbers_written_as_text():
    cfg = parse_run(set_key(pioneer_plan(), "q0", ["pi/2", "-2*pi/3", "1e-4"]), base_dir=ROOT)
    assert cfg.q0 == (math.pi / 2, -2 * math.pi / 3, 1e-4)


def test_defaults_and_resolved_config_roundtrip():
    data = pioneer_plan()
    del data["task"]["max_iterations"]
    cfg = parse_run(data, base_dir=ROOT)
    assert cfg.task.inverse == ("dc",)
    opts = cfg.task.options
    assert opts.gamma == 0.02 and opts.tol == 1e-4
    assert opts.max_iterations == 5000 and opts.mode == "fixed"
    again = parse_run(yaml.safe_load(yaml.safe_dump(cfg.to_dict())), base_dir="/")
    assert again.to_dict() == cfg.to_dict()


def test_holonomic_immobilization_refuses_space_keys():
    data = absolute_run(CONFIGS / "arm3r_immobilization.yaml", {"horizon": 5.0})
    with pytest.raises(ConfigError) as info:
        parse_run(data, base_dir=ROOT)
    assert info.value.path == "horizon"


def test_f0_length_checked_against_s():
    data = absolute_run(CONFIGS / "pioneer_immobilization.yaml", {"task.f0": [0.0] * 17})
    cfg = parse_run(data, base_dir=ROOT)
    from nhplan.config import load_system_for

    with pytest.raises(ConfigError) as info:
        cfg.task.check(cfg, load_system_for(cfg))
    assert info.value.path == "task.f0" and "18" in str(info.value)


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_config_validates(path):
    data = parse_yaml_text(path.read_text(), source=str(path))
    if "base" in data:
        batch = load_batch(path)
        assert len(batch.cases) >= 1
        for case in batch.cases[:3]:
            parse_run(case.data, source=str(path), base_dir=batch.base_dir)
    else:
        with warnings.catch_warnings():  # the published copies' meshes are absent on purpose
            warnings.simplefilter("ignore", MeshWarning)
            cfg = load_run(path)
        assert cfg.name == path.stem


def test_batch_expansion_grid_and_names(tmp_path):
    base = absolute_run(CONFIGS / "ball_planning.yaml")
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    (tmp_path / "b.yaml").write_text(
        yaml.safe_dump(
            {
                "base": "base.yaml",
                "sweep": {"horizon": [4.0, 5.0], "task.gamma": [0.01, 0.02, 0.05]},
            }
        )
    )
    batch = load_batch(tmp_path / "b.yaml")
    assert len(batch.cases) == 6
    pairs = {(c.data["horizon"], c.data["task"]["gamma"]) for c in batch.cases}
    assert pairs == {(h, g) for h in (4.0, 5.0) for g in (0.01, 0.02, 0.05)}
    assert [c.name for c in batch.cases][:2] == [
        "0000_horizon=4_gamma=0.01",
        "0001_horizon=4_gamma=0.02",
    ]
    # the base is not modified by the cases
    assert batch.base["horizon"] == 5.0


@pytest.mark.parametrize(
    ("doc", "needle"),
    [
        ({"base": "base.yaml", "sweep": {"task.goall": [[1, 0, 0]]}}, "sweep.task.goall"),
        ({"base": "base.yaml", "sweep": {"horizon": []}}, "sweep.horizon"),
        ({"base": "base.yaml"}, "sweep"),
        ({"base": "base.yaml", "cases": [{"task": {"inverze": "dc"}}]}, "cases[0].task.inverze"),
        ({"base": "missing.yaml", "cases": [{"horizon": 3}]}, "missing.yaml"),
        ({"base": "base.yaml", "cases": [{"horizon": 3}], "workers": 3}, "workers"),
    ],
)
def test_bad_batch_files(doc, needle, tmp_path, capsys):
    (tmp_path / "base.yaml").write_text(
        yaml.safe_dump(absolute_run(CONFIGS / "ball_planning.yaml"))
    )
    (tmp_path / "b.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(NhplanError):
        load_batch(tmp_path / "b.yaml")
    assert main(["batch", str(tmp_path / "b.yaml"), "--quiet", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_vectors_are_floats():
    cfg = parse_run(pioneer_plan(), base_dir=ROOT)
    assert all(isinstance(v, float) for v in cfg.lambda0)
    assert np.allclose(cfg.task.goal, [0.5, 0.2, 0.3])


# -- the task objects, chosen where the file is parsed -----------------------------------------


# -- the key table -----------------------------------------------------------------------------


def test_system_cache_is_bounded_and_reuses():
    from nhplan.config import SystemCache

    cache = SystemCache(size=1)
    plan = parse_run(pioneer_plan(), base_dir=ROOT)
    first = cache.get(plan)
    assert cache.get(plan) is first and len(cache) == 1  # reused
    ball = parse_run(absolute_run(CONFIGS / "ball_planning.yaml"), base_dir=ROOT)
    cache.get(ball)
    assert len(cache) == 1 and cache.get(plan) is not first  # the oldest went out
    with pytest.raises(ValueError):
        SystemCache(size=0)
