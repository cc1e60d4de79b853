"""The TPCAP benchmark cases (tests/data/tpcap/), their loader scripts/tpcap.py and the
competition's car urdf/tpcap_car.urdf.

Oracles: the stored lengths of the published files, counts read off the files by hand, shapely
for polygon validity, areas and distances, closed forms for the vehicle rectangle and the
Ackermann steering limit.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from shapely.geometry import Polygon

import nhplan

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "tpcap"
URDF = ROOT / "urdf" / "tpcap_car.urdf"

_spec = importlib.util.spec_from_file_location("tpcap", ROOT / "scripts" / "tpcap.py")
tpcap = sys.modules.setdefault("tpcap", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(tpcap)

#: characters of each published file as stored (tests/data/tpcap/SOURCE.md)
SIZES = (543, 537, 544, 4701, 7505, 4216, 537, 530, 396, 907,
         991, 878, 673, 673, 669, 2048, 2446, 3146, 12579, 3235)  # fmt: skip
#: obstacles per case, read off each file's 7th number
OBSTACLES = (3, 3, 3, 33, 53, 29, 3, 3, 2, 5, 5, 5, 4, 4, 4, 11, 10, 12, 37, 16)
#: least distance [m] of the start's and the goal's vehicle rectangle to the obstacles (shapely)
CLEARANCE = {
    1: (0.5571, 0.3108), 2: (1.4331, 0.4222), 3: (1.1655, 0.3613), 4: (1.2022, 0.3624),
    5: (0.5341, 0.2134), 6: (0.7502, 0.4432), 7: (0.7767, 0.1692), 8: (0.6085, 0.1806),
    9: (0.5884, 0.2664), 10: (0.6082, 1.3653), 11: (1.7108, 6.8307), 12: (3.6467, 2.7274),
    13: (1.0140, 0.3608), 14: (0.8488, 0.2386), 15: (0.6336, 0.2869), 16: (0.5392, 0.4741),
    17: (1.2371, 0.4385), 18: (0.8307, 0.3666), 19: (0.6541, 0.2954), 20: (0.1482, 0.3925),
}  # fmt: skip


def case(i: int):
    return tpcap.load_case(DATA / f"Case{i}.csv")


@pytest.fixture(scope="module")
def cases():
    return [case(i) for i in range(1, 21)]


# -- the files -----------------------------------------------------------------------------------
def test_case_files_are_the_published_bytes():
    for i, size in enumerate(SIZES, start=1):
        raw = (DATA / f"Case{i}.csv").read_bytes()
        assert len(raw) == size, f"Case{i}.csv"
        assert raw.endswith(b"\r\n") and raw.count(b"\n") == 1, f"Case{i}.csv: one CRLF line"
    source = (DATA / "SOURCE.md").read_text()
    for i, size in enumerate(SIZES, start=1):
        assert f"| Case{i}.csv |" in source and f"| {size} |" in source


def test_every_case_loads_with_the_counts_of_its_file(cases):
    assert [c.name for c in cases] == [f"Case{i}" for i in range(1, 21)]
    assert tuple(len(c.obstacles) for c in cases) == OBSTACLES
    assert sum(OBSTACLES) == 245
    # the numbers, re-read: 7 + n + 2 * (vertices) of them, the vertices their tail
    for i, c in enumerate(cases, start=1):
        nums = [float(t) for t in (DATA / f"Case{i}.csv").read_text().strip().split(",")]
        counts = [len(v) for v in c.obstacles]
        assert nums[7 : 7 + len(counts)] == counts
        assert np.array_equal(np.concatenate(c.obstacles).ravel(), nums[7 + len(counts) :])
        assert c.start == tuple(nums[0:3]) and c.goal == tuple(nums[3:6])


def test_counts_the_cases_hold(cases):
    """245 obstacles (not the 112 an earlier count gave: case 5 alone has 53, cases 4-6 115),
    all but two not axis-aligned rectangles, 3 to 11 vertices; cases 13-15 at 1e9 m."""
    rows = tpcap.summary_rows(DATA)
    assert sum(r["obstacles"] for r in rows) == 245
    assert sum(r["not_axis_aligned"] for r in rows) == 243
    assert [r["not_axis_aligned"] for r in rows][18] == 35  # case 19: two axis-aligned ones
    assert max(r["vertices_max"] for r in rows) == 11 and min(r["vertices_min"] for r in rows) == 3
    assert [len(v) for v in cases[19].obstacles] == [5, 5, 5, 4, 3] + [6] * 11
    assert cases[12].start[0] == pytest.approx(4.48437881124645e9, abs=1e-5)
    assert cases[13].start[0] == pytest.approx(4.50892752864075e9, abs=1e-5)
    assert cases[14].start[0] == pytest.approx(7.00860071929408e9, abs=1e-5)
    big = [c.magnitude() > 1e8 for c in cases]
    assert big == [i in (13, 14, 15) for i in range(1, 21)]
    assert max(c.magnitude() for c in cases if c.magnitude() < 1e8) < 30.0
    assert tpcap.is_axis_aligned_rectangle([[0, 0], [2, 0], [2, 1], [0, 1]])
    assert not tpcap.is_axis_aligned_rectangle([[0, 0], [2, 0.01], [2, 1], [0, 1]])


def test_obstacles_are_simple_polygons_once_repeated_vertices_go(cases):
    for c in cases:
        origin = np.array(c.start[:2])
        for raw, clean in zip(c.obstacles, c.polygons(), strict=True):
            assert 3 <= len(clean) <= len(raw)
            assert not np.any(np.all(clean == np.roll(clean, 1, axis=0), axis=1))
            shape = Polygon(clean - origin)
            assert shape.is_valid and shape.area > 0.01, c.name
            assert shape.area == pytest.approx(Polygon(raw - origin).area, rel=1e-12)
    # case 19 lists the corners of its 29 rectangles two or three times each
    assert [len(p) for p in cases[18].polygons()] == [4] * 29 + [6, 6, 6, 5, 6, 6, 6, 6]
    assert tpcap.distinct_vertices([[0, 0], [0, 0], [1, 0], [1, 1], [0, 0]]).tolist() == [
        [0, 0], [1, 0], [1, 1]
    ]  # fmt: skip


def test_start_and_goal_rectangles_are_clear_of_every_obstacle(cases):
    """shapely in a frame at the start (cases 13-15: 1e9 m would leave ~1e-6 m of precision)."""
    for i, c in enumerate(cases, start=1):
        origin = np.array(c.start[:2])
        shapes = [Polygon(p - origin) for p in c.polygons()]
        for pose, want in zip((c.start, c.goal), CLEARANCE[i], strict=True):
            car = Polygon(tpcap.vehicle_rectangle(pose) - origin)
            d = min(car.distance(s) for s in shapes)
            assert d == pytest.approx(want, abs=1e-4), c.name
            assert not any(car.intersects(s) for s in shapes)
    assert min(min(v) for v in CLEARANCE.values()) == pytest.approx(0.1482, abs=1e-4)


# -- the vehicle ---------------------------------------------------------------------------------
def test_vehicle_rectangle_closed_form():
    v = tpcap.VEHICLE
    assert (v.wheelbase, v.front_overhang, v.rear_overhang, v.width) == (2.8, 0.96, 0.929, 1.942)
    assert v.length == pytest.approx(4.689, abs=1e-12)
    at0 = tpcap.vehicle_rectangle()
    assert at0.tolist() == [[-0.929, -0.971], [3.76, -0.971], [3.76, 0.971], [-0.929, 0.971]]
    x, y = at0[:, 0], at0[:, 1]
    shoelace = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    assert shoelace == pytest.approx(4.689 * 1.942, rel=1e-12)  # positive: counter-clockwise
    pose = (3.0, -2.0, 0.7)
    rect = tpcap.vehicle_rectangle(pose)
    c, s = math.cos(0.7), math.sin(0.7)
    heading, left = np.array([c, s]), np.array([-s, c])
    axle = np.array(pose[:2])
    assert np.allclose(rect[0], axle - 0.929 * heading - 0.971 * left, atol=1e-14)
    assert np.allclose(rect[2], axle + 3.76 * heading + 0.971 * left, atol=1e-14)
    assert Polygon(rect).area == pytest.approx(4.689 * 1.942, rel=1e-12)
    # at map coordinates the corners are the pose plus the same offsets, to the rounding of 1e10
    big = tpcap.vehicle_rectangle((7.0e9, -8.7e9, 0.7))
    assert np.abs((big - np.array([7.0e9, -8.7e9])) - (rect - axle)).max() < 4e-6


def test_default_horizon(cases):
    assert [tpcap.default_horizon(c) for c in cases] == [
        20.0 if c.distance() <= 25.0 else 5.0 * math.ceil(0.8 * c.distance() / 5.0) for c in cases
    ]
    assert tpcap.default_horizon(cases[18]) == 35.0  # 38.5 m: 30.8 s rounded up
    assert tpcap.run_yaml(cases[10], "car.urdf")["horizon"] == 25.0  # 30.2 m
    assert tpcap.run_yaml(cases[0], "car.urdf", horizon=12)["horizon"] == 12.0


def test_goal_yaw_is_taken_nearest_the_start():
    assert tpcap.nearest_angle(-3.0, 3.0) == pytest.approx(-3.0 + 2 * math.pi)
    assert tpcap.nearest_angle(0.5, -0.2) == 0.5
    assert tpcap.nearest_angle(7.0, 0.0) == pytest.approx(7.0 - 2 * math.pi)


@pytest.fixture(scope="module")
def car():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return nhplan.load_system(URDF, "car")


def test_car_urdf_loads_as_the_competition_car(car):
    assert car.kind == "car"
    assert car.wheelbase == pytest.approx(2.8, abs=1e-12)
    assert car.axle.track == pytest.approx(1.6, abs=1e-12)
    assert car.axle.radius == pytest.approx(0.33, abs=1e-12)
    assert car.robot.total_mass == pytest.approx(1500.0, abs=1e-9)
    model = car.robot.model
    for sw in car.steered:
        j = model.getJointId(sw.steer.name)
        iq, iv = model.idx_qs[j], model.idx_vs[j]
        limits = (model.lowerPositionLimit[iq], model.upperPositionLimit[iq])
        assert limits == (-0.9035932, 0.9035932)
        assert model.velocityLimit[iv] == 0.5
    for name in ("rear_left_wheel_joint", "rear_right_wheel_joint", "front_left_wheel_joint"):
        j = model.getJointId(name)
        assert model.velocityLimit[model.idx_vs[j]] * 0.33 == pytest.approx(2.5, rel=1e-14)


def test_nhplan_inspect_reads_the_car(capsys):
    import json

    from nhplan.cli import main

    assert main(["inspect", str(URDF), "--system", "car", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["wheelbase"] == pytest.approx(2.8, abs=1e-12)
    assert info["mass"] == pytest.approx(1500.0, abs=1e-9)
    assert sorted(w["lateral_offset"] for w in info["steered_wheels"]) == [-0.8, 0.8]


def test_car_urdf_limits_in_the_planner_units(car):
    """Driving straight at 2.5 m/s and steering at 0.5 rad/s are on the velocity limits; the
    joint limit 0.9035932 of the inner wheel is its Ackermann angle atan2(L s, L c - y s) at the
    competition's bicycle limit delta = 0.75 (y = 0.8 m; s, c = sin, cos 0.75), where the outer
    wheel is at atan2(L s, L c + y s) = 0.6343 rad."""
    limits = nhplan.VelocityLimits(car)
    q = np.zeros((1, 4))
    g = limits.values(q, np.array([[2.5, 0.0]]))[0]
    assert g.max() == pytest.approx(0.0, abs=1e-12)
    g = limits.values(q, np.array([[0.0, 0.5]]))[0]
    assert g.max() == pytest.approx(0.0, abs=1e-12)
    s, c = math.sin(0.75), math.cos(0.75)
    assert math.atan2(2.8 * s, 2.8 * c - 0.8 * s) == pytest.approx(0.9035932, abs=1e-7)
    angles = np.sort(np.abs(car.steering_angles(0.75)))
    assert angles[1] == pytest.approx(0.9035932, abs=1e-7)
    assert angles[0] == pytest.approx(math.atan2(2.8 * s, 2.8 * c + 0.8 * s), abs=1e-12)
    assert angles[0] == pytest.approx(0.6343, abs=1e-4)
    joint = nhplan.JointLimits(car)
    for delta in (0.75, -0.75):
        assert joint.values(np.array([[0, 0, 0, delta]]), np.zeros((1, 2)))[0].max() == (
            pytest.approx(0.0, abs=1e-7)
        )
    assert joint.values(np.array([[0, 0, 0, 0.7501]]), np.zeros((1, 2)))[0].max() > 1e-5


# -- the run ---------------------------------------------------------------------------------------
def test_run_yaml_of_a_case(tmp_path):
    c = case(19)
    run = tpcap.run_yaml(c, "../urdf/tpcap_car.urdf")
    assert run["robot"] == {
        "urdf": "../urdf/tpcap_car.urdf",
        "system": "car",
        "footprint": {"polygon": tpcap.vehicle_rectangle().tolist()},
    }
    assert run["q0"] == [*c.start, 0.0]
    assert run["task"]["goal"][:2] == list(c.goal[:2])
    assert run["task"]["goal"][2] == pytest.approx(c.goal[2])  # 0.944 is nearest 3.133
    assert run["task"]["constraints"] == {"limits": True, "velocity_limits": True, "clearance": 0}
    obstacles = run["world"]["obstacles"]
    assert len(obstacles) == 37 and {o["kind"] for o in obstacles} == {"polygon"}
    assert [len(o["vertices"]) for o in obstacles] == [len(p) for p in c.polygons()]
    s = 2 * (2 * run["basis"]["harmonics"] + 1)
    assert len(run["lambda0"]) == s
    # a goal behind the start: backwards at the speed that covers the distance along the heading
    c5 = case(5)
    along = (c5.goal[0] - c5.start[0]) * math.cos(c5.start[2]) + (
        c5.goal[1] - c5.start[1]
    ) * math.sin(c5.start[2])
    lam = tpcap.run_yaml(c5, "car.urdf", horizon=25.0)["lambda0"]
    assert lam[0] == pytest.approx(along / 25.0) and abs(lam[0]) <= 2.5
    # the YAML text reads back to the same mapping, every float exact
    text = tpcap.yaml_text(run, "a comment\nof two lines")
    assert text.startswith("# a comment\n# of two lines\n")
    assert yaml.safe_load(text) == run
    assert yaml.safe_load(tpcap.yaml_text({"a": [1e-05, -2.5e-300, 1e20]})) == {
        "a": [1e-05, -2.5e-300, 1e20]
    }


def test_run_yaml_with_a_seed_and_the_competition_caps():
    c = case(1)
    plain = tpcap.run_yaml(c, "car.urdf")
    assert "seed" not in plain["task"] and "lambda0" in plain and "basis" in plain
    assert tpcap.run_yaml(c, "car.urdf", seed=None, caps=False) == plain
    run = tpcap.run_yaml(c, "car.urdf", seed="auto", caps=True, horizon="auto", harmonics=None)
    assert run["task"]["seed"] == "auto" and run["horizon"] == "auto"
    assert "lambda0" not in run and "basis" not in run
    assert run["task"]["constraints"] == {
        "limits": True,
        "velocity_limits": False,
        "speed_limits": {"v": 2.5, "steering_rate": 0.5},
        "clearance": 0.0,
    }
    seeded = tpcap.run_yaml(c, "car.urdf", seed={"planner": "rrtconnect", "time_limit_s": 5})
    assert seeded["task"]["seed"] == {"planner": "rrtconnect", "time_limit_s": 5}
    assert seeded["basis"]["harmonics"] == 4 and "lambda0" not in seeded
    # horizon auto without a seed: lambda0 from the default horizon
    auto = tpcap.run_yaml(c, "car.urdf", horizon="auto", caps=True)
    assert auto["horizon"] == "auto" and auto["lambda0"] == plain["lambda0"]
    with pytest.raises(ValueError, match="horizon"):
        tpcap.run_yaml(c, "car.urdf", horizon="long")


def test_the_capped_run_parses():
    """caps=True, horizon auto: nhplan reads the run (the speed limits give the horizon)."""
    from nhplan.config.schema import parse_run

    run = tpcap.run_yaml(case(2), str(URDF), horizon="auto", caps=True)
    config = parse_run(run, "<test>", ROOT)
    assert tuple(config.q0) == (*case(2).start, 0.0)


def test_main_writes_the_run_and_the_summary(tmp_path, capsys):
    out = tmp_path / "run.yaml"
    assert tpcap.main([str(DATA / "Case5.csv"), "--out", str(out)]) == 0
    data = yaml.safe_load(out.read_text())
    assert (tmp_path / data["robot"]["urdf"]).resolve() == URDF.resolve()
    assert len(data["world"]["obstacles"]) == 53
    assert tpcap.main(["--summary"]) == 0
    text = capsys.readouterr().out
    assert "20 cases, 245 obstacles, 243 not axis-aligned rectangles, up to 11 vertices" in text
    assert "Case15" in text and "8.722e+09" in text


def test_bad_case_files_are_refused_naming_what_was_found(tmp_path, capsys):
    bad = tmp_path / "Case99.csv"
    bad.write_text("0,0,0,1,1,0,2,4,4,0,0,1,0,1,1,0,1,5,5\n")
    with pytest.raises(ValueError, match="expected 25 numbers for 2 obstacles of 8 vertices; "
                       "found 19"):  # fmt: skip
        tpcap.load_case(bad)
    bad.write_text("0,0,0,1,1,0,1.5,4\n")
    with pytest.raises(ValueError, match="obstacle count"):
        tpcap.load_case(bad)
    bad.write_text("0,0,zero\n")
    with pytest.raises(ValueError, match="comma-separated numbers"):
        tpcap.load_case(bad)
    assert tpcap.main([str(bad), "--out", str(tmp_path / "x.yaml")]) == 2
    assert capsys.readouterr().err.startswith("tpcap.py: error: ")
    assert not (tmp_path / "x.yaml").exists()


def test_the_run_of_a_case_parses(tmp_path):
    """Every case's run file reads, and its start is accepted (clear of every obstacle)."""
    from nhplan.config import load_run
    from nhplan.run import load_system_for

    for i in range(1, 21):
        out = tmp_path / f"case{i}.yaml"
        assert tpcap.main([str(DATA / f"Case{i}.csv"), "--out", str(out)]) == 0
        config = load_run(out)
        assert len(config.obstacles) == OBSTACLES[i - 1]
        assert tuple(config.q0) == (*case(i).start, 0.0)
        system = load_system_for(config)
        constraints, _ = config.task.constraints(config, system)  # refuses a start in the world
        assert {c.kind for c in constraints} == {"limit", "obstacle"}
