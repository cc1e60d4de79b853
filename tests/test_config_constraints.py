"""Worlds in YAML: ``world.obstacles``, ``task.constraints`` and ``robot.footprint``.

Every bad input exits 2 from the command line with the key path on stderr and writes nothing;
a good one builds the same constraint objects as the Python API, and survives the resolved
``config.yaml`` round trip.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml
from conftest import ROOT
from helpers import pioneer_run

import nhplan
from nhplan.cli import main
from nhplan.config import load_run, load_system_for, parse_run
from nhplan.constraints import JointLimits, Obstacles, footprint_from_system
from nhplan.exceptions import ConfigError
from nhplan.tasks import build_constraints

PIONEER = str(ROOT / "urdf" / "pioneer2dx.urdf")
CAR = str(ROOT / "urdf" / "car.urdf")


def pioneer(world=None, constraints=None, **top) -> dict:
    """A small Pioneer plan (no files but result.json/trajectory.npz)."""
    data = pioneer_run(PIONEER)
    if world is not None:
        data["world"] = world
    if constraints is not None:
        data["task"]["constraints"] = constraints
    data.update(top)
    return data


def car(q0, constraints) -> dict:
    return {
        "name": "c",
        "robot": {"urdf": CAR, "system": "car"},
        "q0": q0,
        "horizon": 8.0,
        "basis": {"kind": "trigonometric", "harmonics": 1},
        "lambda0": [0.1, 0, 0, 0, 0, 0.1],
        "steps": 20,
        "task": {"kind": "plan", "goal": [0, 0.5, 0], "max_iterations": 2,
                 "constraints": constraints},
        "output": {"animation": False, "plots": False},
    }  # fmt: skip


DISC = {"kind": "disc", "center": [1.5, 0.0], "radius": 0.4}
BOX = {"kind": "box", "center": [3.0, 1.0], "size": [1.0, 0.5], "yaw": 0.0}

# (id, run mapping, text the one stderr line must contain: the key path and the found value)
BAD = [
    ("negative radius", pioneer({"obstacles": [{**DISC, "radius": -0.4}]}),
     ["world.obstacles[0].radius", "-0.4"]),
    ("zero box size", pioneer({"obstacles": [DISC, {**BOX, "size": [1.0, 0]}]}),
     ["world.obstacles[1].size[1]", "> 0"]),
    ("unknown obstacle kind", pioneer({"obstacles": [{**DISC, "kind": "triangle"}]}),
     ["world.obstacles[0].kind", "triangle", "disc", "box"]),
    ("missing kind", pioneer({"obstacles": [{"center": [1, 0], "radius": 0.2}]}),
     ["world.obstacles[0].kind"]),
    ("key of the other kind", pioneer({"obstacles": [{**DISC, "size": [1, 1]}]}),
     ["world.obstacles[0].size", "for kind disc"]),
    ("centre of three numbers", pioneer({"obstacles": [{**DISC, "center": [1, 0, 0]}]}),
     ["world.obstacles[0].center"]),
    ("obstacles not a list", pioneer({"obstacles": DISC}), ["world.obstacles"]),
    ("unknown world key", pioneer({"walls": []}), ["world.walls"]),
    ("clearance not a number", pioneer({"obstacles": [DISC]}, {"clearance": "wide"}),
     ["task.constraints.clearance", "a number", "wide"]),
    ("clearance a boolean", pioneer({"obstacles": [DISC]}, {"clearance": True}),
     ["task.constraints.clearance"]),
    ("negative clearance", pioneer({"obstacles": [DISC]}, {"clearance": -0.1}),
     ["task.constraints.clearance", ">= 0"]),
    ("limits not a boolean", pioneer(constraints={"limits": "yes"}),
     ["task.constraints.limits", "true or false"]),
    ("negative margin", pioneer({"obstacles": [DISC]}, {"margin": -0.01}),
     ["task.constraints.margin", ">= 0"]),
    ("unknown form", pioneer({"obstacles": [DISC]}, {"form": "both"}),
     ["task.constraints.form", "prioritarian"]),
    ("windows zero", pioneer({"obstacles": [DISC]}, {"windows": 0}),
     ["task.constraints.windows", ">= 1"]),
    ("unknown constraints key", pioneer(constraints={"margins": 1}),
     ["task.constraints.margins"]),
    ("start inside a disc", pioneer({"obstacles": [BOX, {**DISC, "center": [0.1, 0.0]}]}),
     ["q0", "world.obstacles[1]", "disc"]),
    ("start within the clearance of a box",
     pioneer({"obstacles": [{**BOX, "center": [0.0, 0.45], "size": [1.0, 0.5]}]},
             {"clearance": 0.05}),
     ["q0", "world.obstacles[0]", "clearance 0.05"]),
    ("footprint radius negative",
     pioneer({"obstacles": [DISC]}, robot={"urdf": PIONEER, "system": "differential_drive",
                                            "footprint": {"discs": [[0, 0, -0.3]]}}),
     ["robot.footprint.discs[0][2]"]),
    ("footprint disc of two numbers",
     pioneer({"obstacles": [DISC]}, robot={"urdf": PIONEER, "system": "differential_drive",
                                            "footprint": {"discs": [[0, 0.3]]}}),
     ["robot.footprint.discs[0]", "[x, y, r]"]),
    ("steering outside its limit", car([0, 0, 0, 0.9], {"limits": True}),
     ["q0", "front_left_steering_joint"]),
]  # fmt: skip


@pytest.mark.parametrize("data,needles", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input_exit_2_key_path_nothing_written(data, needles, write_run, tmp_path, capsys):
    run = write_run(data)
    out = tmp_path / "out"
    code = main(["run", str(run), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert str(run) in lines[0]
    assert not out.exists()


def test_immobilization_with_a_world_is_refused(write_run, tmp_path, capsys):
    data = yaml.safe_load((ROOT / "configs" / "pioneer_immobilization.yaml").read_text())
    data["robot"]["urdf"] = PIONEER
    data["world"] = {"obstacles": [DISC]}
    code = main(["run", str(write_run(data)), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "world" in err and "immobilize" in err
    data.pop("world")
    data["task"]["constraints"] = {"limits": True}
    code = main(["run", str(write_run(data)), "--out", str(tmp_path / "o")])
    assert code == 2 and "task.constraints" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_limits_false_lets_the_start_outside_its_limits_through(write_run):
    cfg = load_run(write_run(car([0, 0, 0, 0.9], {"limits": False})))
    assert cfg.constraints.limits is False
    assert build_constraints(cfg, load_system_for(cfg))[0] == []
    with pytest.raises(ConfigError) as info:
        load_run(write_run(car([0, 0, 0, 0.9], {})))  # limits default to true
    assert info.value.path == "q0"


def test_yaml_builds_the_api_objects(write_run):
    """The YAML's obstacle constraint equals the Python API's (same g on random states): with
    the default footprint (auto) a Clearance of the URDF's outline, with discs an Obstacles."""
    data = pioneer({"obstacles": [DISC, {**BOX, "yaw": "pi/10"}]}, {"clearance": 0.05})
    cfg = load_run(write_run(data))
    system = load_system_for(cfg)
    cons, notes = build_constraints(cfg, system)
    assert [type(c) for c in cons] == [JointLimits, nhplan.Clearance]
    assert cons[0].size == 0 and not any("no position limits" in n for n in notes)  # base pose
    obstacles = [nhplan.Disc([1.5, 0.0], 0.4), nhplan.Box([3.0, 1.0], [1.0, 0.5], yaw=np.pi / 10)]
    pieces, _ = nhplan.constraints.footprint_polygons(system)
    auto = nhplan.Clearance(obstacles, nhplan.Footprint(pieces), clearance=0.05)
    rng = np.random.default_rng(3)
    Q = rng.uniform([-1, -1, -np.pi], [4, 2, np.pi], size=(200, 3))
    np.testing.assert_array_equal(cons[1].values(Q, np.zeros((200, 2))), auto.values(Q, Q[:, :2]))
    data["robot"]["footprint"] = {"discs": footprint_from_system(system).tolist()}
    cfg = load_run(write_run(data))
    cons, _ = build_constraints(cfg, system)
    assert [type(c) for c in cons] == [JointLimits, Obstacles]
    api = nhplan.Obstacles(obstacles, footprint=footprint_from_system(system), clearance=0.05)
    rng = np.random.default_rng(3)
    Q = rng.uniform([-1, -1, -np.pi], [4, 2, np.pi], size=(200, 3))
    U = np.zeros((200, 2))
    np.testing.assert_array_equal(cons[1].values(Q, U), api.values(Q, U))
    assert cons[1].obstacles[1].yaw == pytest.approx(np.pi / 10)


def test_explicit_footprint_is_used(write_run):
    robot = {"urdf": PIONEER, "system": "differential_drive",
             "footprint": {"discs": [[0.1, 0.0, 0.25], [-0.1, 0, 0.25]]}}  # fmt: skip
    cfg = load_run(write_run(pioneer({"obstacles": [DISC]}, robot=robot)))
    (obs,) = build_constraints(cfg, load_system_for(cfg))[0]  # no task.constraints: no limits
    np.testing.assert_array_equal(obs.footprint, [[0.1, 0, 0.25], [-0.1, 0, 0.25]])
    assert obs.clearance == 0.0
    # the disc at (1.5, 0) r 0.4, footprint disc at x + 0.1 with r 0.25 at the pose (0.5, 0, 0)
    q = np.array([[0.5, 0.0, 0.0]])
    d = obs.distances(q)[0][0, 0]
    np.testing.assert_allclose(d, [1.5 - 0.6 - 0.4 - 0.25, 1.5 - 0.4 - 0.4 - 0.25], atol=1e-15)


def test_resolved_config_round_trip(write_run, tmp_path):
    robot = {"urdf": PIONEER, "system": "differential_drive",
             "footprint": {"discs": [[0.0, 0.0, 0.3]]}}  # fmt: skip
    opts = {"clearance": 0.05, "velocity_limits": True, "margin": 0.03, "form": "egalitarian",
            "windows": None}  # fmt: skip
    data = pioneer({"obstacles": [DISC, BOX]}, opts, robot=robot)
    cfg = load_run(write_run(data))
    d = cfg.to_dict()
    assert d["world"] == {"obstacles": [DISC, BOX]}
    assert d["task"]["constraints"]["clearance"] == 0.05
    assert d["task"]["constraints"]["velocity_limits"] is True
    assert cfg.task.options.constraint_margin == d["task"]["constraints"]["margin"] == 0.03
    assert cfg.task.options.constraint_form == d["task"]["constraints"]["form"] == "egalitarian"
    assert cfg.task.options.constraint_windows is d["task"]["constraints"]["windows"] is None
    assert d["robot"]["footprint"] == {"discs": [[0.0, 0.0, 0.3]]}
    again = parse_run(yaml.safe_load(yaml.safe_dump(d)), source="x.yaml", base_dir=tmp_path)
    assert again.to_dict() == d
    assert (again.obstacles, again.constraints, again.footprint) == (
        cfg.obstacles, cfg.constraints, cfg.footprint)  # fmt: skip


def test_no_world_no_keys(write_run):
    """A run without world or constraint keys resolves to exactly the keys it had before them."""
    cfg = load_run(write_run(pioneer()))
    d = cfg.to_dict()
    assert "world" not in d and "constraints" not in d["task"] and "footprint" not in d["robot"]
    assert not cfg.constrained and cfg.obstacles == () and cfg.constraints is None
    empty = load_run(write_run(pioneer({"obstacles": []})))
    assert not empty.constrained and empty.to_dict() == d
    assert build_constraints(empty, load_system_for(empty)) == ([], ())


def test_obstacles_need_a_mobile_base(write_run, tmp_path, capsys):
    data = yaml.safe_load((ROOT / "configs" / "arm3r_immobilization.yaml").read_text())
    plan = copy.deepcopy(pioneer({"obstacles": [DISC]}))
    plan["robot"] = {**data["robot"], "urdf": str(ROOT / "configs" / data["robot"]["urdf"])}
    system = nhplan.load_system(plan["robot"]["urdf"], kind="manipulator",
                                **{k: v for k, v in data["robot"].items()
                                   if k not in ("urdf", "system")})  # fmt: skip
    plan["q0"] = [0.1] * system.n
    plan["lambda0"] = [0.1, 0, 0] * system.m
    plan["task"]["goal"] = [0.5] * system.r
    code = main(["run", str(write_run(plan)), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "world.obstacles" in err and "mobile base" in err, err
