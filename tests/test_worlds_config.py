"""Worlds as users have them, from YAML: polygon obstacles, ROS maps, footprints and
map-sized coordinates.

Every bad input exits 2 with one stderr line naming the key and writes nothing; a start or a
goal whose footprint overlaps the world names the obstacle; a plan far from the origin gives
the same numbers as the same plan near it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from cli_helpers import cli, one_line_error
from conftest import ROOT
from helpers import pioneer_run

from nhplan.config import load_run, load_system_for, parse_run
from nhplan.constraints import Clearance, Obstacles
from nhplan.tasks import build_constraints

PIONEER = str(ROOT / "urdf" / "pioneer2dx.urdf")
SQUARE = {"kind": "polygon", "vertices": [[1.2, -0.3], [1.8, -0.3], [1.8, 0.3], [1.2, 0.3]]}


def pioneer(world=None, footprint=None, **task) -> dict:
    data = pioneer_run(PIONEER, **task)
    if world is not None:
        data["world"] = world
    if footprint is not None:
        data["robot"]["footprint"] = footprint
    return data


def write_map(folder, rows, resolution=0.1, origin=(0.0, 0.0, 0.0), **extra) -> str:
    """A P5 PGM map of ``rows`` (strings: '#' occupied, '.' free) and its YAML."""
    h, w = len(rows), len(rows[0])
    pixels = bytes(0 if ch == "#" else 254 for row in rows for ch in row)
    (folder / "m.pgm").write_bytes(b"P5\n%d %d\n255\n" % (w, h) + pixels)
    meta = {"image": "m.pgm", "resolution": resolution, "origin": list(origin),
            "occupied_thresh": 0.65, "free_thresh": 0.196, "negate": 0, **extra}  # fmt: skip
    (folder / "m.yaml").write_text(yaml.safe_dump(meta))
    return str(folder / "m.yaml")


def refused(tmp_path, data, *parts):
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "out"
    proc = cli("run", path, "--out", out)
    line = one_line_error(proc, "run")
    for part in parts:
        assert part in line, line
    assert not out.exists()
    return line


# -- parsing ------------------------------------------------------------------------------------
def test_polygon_obstacle_round_trips_through_config_yaml():
    cw = [[1, 1], [1, 2], [2, 2], [2, 1]]  # clockwise: accepted as written
    cfg = parse_run(pioneer({"obstacles": [{"kind": "polygon", "vertices": cw}]}))
    assert cfg.obstacles[0].kind == "polygon"
    assert cfg.obstacles[0].to_dict() == {"kind": "polygon", "vertices": cw}
    again = parse_run(cfg.to_dict())
    assert again.obstacles == cfg.obstacles
    ob = cfg.obstacles[0].build()
    d, _ = ob.sdf(np.array([[1.5, 1.5], [3.0, 1.5]]))
    np.testing.assert_allclose(d, [-0.5, 1.0], atol=1e-12)  # centre and 1 m right of it


@pytest.mark.parametrize(
    "footprint, kind",
    [("auto", "auto"), ({"polygon": [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]]},
                        "polygon"), ({"discs": [[0, 0, 0.3]]}, "discs")],
)  # fmt: skip
def test_footprint_kinds_build_their_constraint(footprint, kind):
    cfg = parse_run(pioneer({"obstacles": [SQUARE]}, footprint=footprint))
    assert cfg.footprint.kind == kind
    assert parse_run(cfg.to_dict()).footprint == cfg.footprint
    cons, _ = build_constraints(cfg, load_system_for(cfg))
    (con,) = cons
    assert isinstance(con, Obstacles if kind == "discs" else Clearance)
    q = np.array([[0.0, 0.0, 0.0]])
    if kind == "polygon":  # the rectangle's front edge at x = 0.3, the square's at 1.2
        np.testing.assert_allclose(con.min_clearance(q), 0.9, atol=1e-12)
    if kind == "discs":
        np.testing.assert_allclose(con.min_clearance(q), 1.2 - 0.3, atol=1e-12)


def test_map_cells_become_obstacles(tmp_path):
    rows = ["....", "..##", "...."]  # the image's top row is the map's largest y
    path = write_map(tmp_path, rows, resolution=0.5, origin=(1.0, -1.0, 0.0))
    cfg = parse_run(pioneer({"map": path}))
    assert cfg.map == str(tmp_path / "m.yaml")
    cons, _ = build_constraints(cfg, load_system_for(cfg))
    boxes = cons[0].obstacles
    lo = np.min([b.bounds()[:2] for b in boxes], axis=0)
    hi = np.max([b.bounds()[2:] for b in boxes], axis=0)
    # row 1 of 3 from the top -> y from -1 + 0.5 to -1 + 1.0; columns 2-3 -> x from 2 to 3
    np.testing.assert_allclose([*lo, *hi], [2.0, -0.5, 3.0, 0.0], atol=1e-12)
    rel = parse_run(pioneer({"map": "m.yaml"}), base_dir=tmp_path)  # relative to the run file
    assert rel.map == cfg.map


# -- refusals -----------------------------------------------------------------------------------
def test_self_intersecting_polygon_is_refused(tmp_path):
    bow = {"kind": "polygon", "vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}
    refused(tmp_path, pioneer({"obstacles": [SQUARE, bow]}), "world.obstacles[1].vertices")


def test_polygon_with_two_vertices_is_refused(tmp_path):
    two = {"kind": "polygon", "vertices": [[0, 0], [1, 1]]}
    refused(tmp_path, pioneer({"obstacles": [two]}), "world.obstacles[0].vertices", "3")


def test_footprint_polygon_and_discs_together_are_refused(tmp_path):
    fp = {"polygon": [[0, 0], [1, 0], [0, 1]], "discs": [[0, 0, 1]]}
    refused(tmp_path, pioneer({"obstacles": [SQUARE]}, footprint=fp), "robot.footprint",
            "exactly one")  # fmt: skip


def test_self_intersecting_footprint_is_refused(tmp_path):
    fp = {"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}
    refused(tmp_path, pioneer({"obstacles": [SQUARE]}, footprint=fp), "robot.footprint.polygon")


def test_map_whose_image_is_missing_is_refused(tmp_path):
    path = write_map(tmp_path, ["#."])
    (tmp_path / "m.pgm").unlink()
    refused(tmp_path, pioneer({"map": path}), "world.map", "m.pgm")


def test_map_whose_image_is_not_an_image_is_refused(tmp_path):
    path = write_map(tmp_path, ["#."])
    (tmp_path / "m.pgm").write_text("not an image")
    refused(tmp_path, pioneer({"map": path}), "world.map", "m.pgm")


@pytest.mark.parametrize(
    "key, value", [("resolution", "fine"), ("origin", [0, "left", 0]), ("resolution", -1)]
)
def test_map_with_bad_numbers_is_refused(tmp_path, key, value):
    path = write_map(tmp_path, ["#."], **{key: value})
    refused(tmp_path, pioneer({"map": path}), "world.map", key)


def test_start_inside_a_polygon_names_it(tmp_path):
    around = {"kind": "polygon", "vertices": [[-1, -1], [1, -1], [1, 1], [-1, 1]]}
    refused(tmp_path, pioneer({"obstacles": [SQUARE, around]}), "q0", "world.obstacles[1]")


def test_goal_whose_footprint_overlaps_names_the_obstacle(tmp_path):
    data = pioneer({"obstacles": [SQUARE]}, goal=[1.5, 0.0, 0.0])
    refused(tmp_path, data, "task.goal", "world.obstacles[0]")


def test_start_on_an_occupied_cell_names_the_map(tmp_path):
    path = write_map(tmp_path, ["###", "###", "###"], resolution=0.5, origin=(-0.75, -0.75, 0))
    refused(tmp_path, pioneer({"map": path}), "q0", "world.map")


# -- map-sized coordinates -----------------------------------------------------------------------
def _far_run(tmp_path, dx: float, dy: float) -> dict:
    """A Pioneer plan past a polygon, translated by (dx, dy) (the numbers are dyadic, so the
    translated ones are exact doubles too)."""
    square = np.array([[1.25, 0.625], [1.75, 0.625], [1.75, 1.125], [1.25, 1.125]])
    data = pioneer(
        {"obstacles": [{"kind": "polygon", "vertices": (square + [dx, dy]).tolist()}]},
        goal=[0.5 + dx, 0.25 + dy, 0.3],
        max_iterations=200,
        constraints={"limits": False, "clearance": 0.05},
    )
    data["q0"] = [dx, dy, 0.0]
    data["task"]["mode"] = "adaptive"
    return data


def test_a_plan_at_map_sized_coordinates_equals_the_plan_at_the_origin(tmp_path):
    results = {}
    for name, (dx, dy) in {"near": (0.0, 0.0), "far": (4.5e9, -3.0e6)}.items():
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump(_far_run(tmp_path, dx, dy), sort_keys=False))
        proc = cli("run", path, "--out", tmp_path / name, "-q")
        assert proc.returncode == 0, proc.stderr
        rec = json.loads((tmp_path / name / "dc" / "result.json").read_text())
        with np.load(tmp_path / name / "dc" / "trajectory.npz") as z:
            results[name] = (rec, z["q"].copy())
    (near, qn), (far, qf) = results["near"], results["far"]
    assert near["lambda"] == far["lambda"]  # computed in a frame at the start: the same walk
    assert near["iterations"] == far["iterations"]
    assert far["constraints"]["min_clearance"] == near["constraints"]["min_clearance"]
    assert far["goal"] == [0.5 + 4.5e9, 0.25 - 3.0e6, 0.3]  # reported in the user's frame
    err = np.linalg.norm(np.subtract(far["y_final"], far["goal"]))
    assert err < 1e-4 + 1e-6  # the run's tolerance (and the doubles' spacing at 4.5e9)
    np.testing.assert_allclose(qf[:, 0] - 4.5e9, qn[:, 0], atol=1e-6)
    np.testing.assert_array_equal(qf[:, 2], qn[:, 2])
    cfg = yaml.safe_load((tmp_path / "far" / "config.yaml").read_text())
    assert cfg["q0"][:2] == [4.5e9, -3.0e6]  # the resolved run as the user wrote it


def test_a_run_near_the_origin_is_computed_in_the_world_frame():
    from nhplan.tasks.frame import LocalFrame

    cfg = load_run(ROOT / "configs" / "pioneer_around_obstacle.yaml", check_system=False)
    frame = LocalFrame.of(cfg, load_system_for(cfg))
    assert frame.identity and frame.to_local(cfg) is cfg
    far = LocalFrame.of(parse_run(_far_run(None, 4.5e9 + 499.0, 0.0)), load_system_for(cfg))
    assert far.offset == (4.5e9, 0.0)  # rounded to the kilometre: exact differences
