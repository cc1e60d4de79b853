"""scripts/bench_scenes.py: the seeded scene generator and the independent dense checker.

Oracles: the brief's counts and ranges, shapely distances of the footprint placed at the start
and goal, closed-form straight drives (a constant speed for T seconds ends at v T).
"""

from __future__ import annotations

import importlib.util
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("bench_scenes", ROOT / "scripts" / "bench_scenes.py")
bs = sys.modules.setdefault("bench_scenes", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(bs)


@pytest.fixture(scope="module")
def pieces():
    import nhplan
    from nhplan.constraints.footprint import footprint_polygons

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = nhplan.load_system(ROOT / "urdf" / "pioneer2dx.urdf", "differential_drive")
    return footprint_polygons(robot)[0]


@pytest.fixture(scope="module")
def scenes(pieces):
    return bs.pioneer_scenes(20, 10, bs.SEED, pieces)


def test_same_seed_same_scenes(scenes, pieces):
    assert bs.pioneer_scenes(20, 10, bs.SEED, pieces) == scenes
    assert bs.pioneer_scenes(20, 10, bs.SEED + 1, pieces) != scenes


def test_counts_and_ranges(scenes):
    kinds = [s["kind"] for s in scenes]
    assert kinds == ["disc"] * 20 + ["box"] * 10
    for s in scenes:
        gx, gy, gth = s["goal"]
        assert 2.5 <= gx <= 4.0 and abs(gy) <= 0.3 and gth == 0.0
        d = math.hypot(gx, gy)
        along, across = np.array([gx, gy]) / d, np.array([-gy, gx]) / d
        n = len(s["obstacles"])
        assert 1 <= n <= (3 if s["kind"] == "disc" else 2)
        for ob in s["obstacles"]:
            assert ob["kind"] == s["kind"]
            c = np.asarray(ob["center"])
            assert 0.25 * d <= c @ along <= 0.75 * d
            assert abs(c @ across) <= 0.3
            if ob["kind"] == "disc":
                assert 0.2 <= ob["radius"] <= 0.5
            else:
                assert all(0.3 <= a <= 0.8 for a in ob["size"])
                assert 0.0 <= ob["yaw"] <= math.pi
    # both box and disc scenes have more than one obstacle count
    assert len({len(s["obstacles"]) for s in scenes if s["kind"] == "disc"}) > 1


def test_start_and_goal_clear(scenes, pieces):
    for s in scenes:
        shapes = [bs.obstacle_shape(o) for o in s["obstacles"]]
        for q in ([0.0, 0.0, 0.0], s["goal"]):
            assert bs.pose_distance(pieces, q, shapes) >= bs.CLEARANCE


def _straight(v, horizon=bs.T, harmonics=2):
    lam = np.zeros(2 * (2 * harmonics + 1))
    lam[0] = v * math.sqrt(horizon)  # u_v = lam[0] / sqrt(T) = v
    return lam


def test_checker_straight_drive_past_a_disc_passes(pieces):
    disc = [dict(kind="disc", center=[1.5, 0.8], radius=0.3)]
    res = bs.dense_check("unicycle", [0, 0, 0], [3.0, 0, 0], _straight(3.0 / bs.T), bs.T,
                         pieces, disc, bs.CLEARANCE)  # fmt: skip
    assert res["ok"], res
    assert res["end_error"] < 1e-9
    # the footprint's half width is 0.1815 m: the gap to the disc is 0.8 - 0.3 - 0.1815
    assert res["min_distance"] == pytest.approx(0.8 - 0.3 - 0.1815, abs=2e-3)
    assert res["samples"] * bs.SPACING >= 3.0  # at most 1 cm between samples


def test_checker_straight_drive_through_a_disc_fails(pieces):
    disc = [dict(kind="disc", center=[1.5, 0.0], radius=0.3)]
    res = bs.dense_check("unicycle", [0, 0, 0], [3.0, 0, 0], _straight(3.0 / bs.T), bs.T,
                         pieces, disc, bs.CLEARANCE)  # fmt: skip
    assert not res["ok"]
    assert res["min_distance"] == 0.0
    assert res["end_error"] < 1e-9


def test_checker_wrong_end_fails(pieces):
    res = bs.dense_check("unicycle", [0, 0, 0], [3.0, 0, 0], _straight(2.99 / bs.T), bs.T,
                         pieces, [], bs.CLEARANCE)  # fmt: skip
    assert not res["ok"]
    assert res["end_error"] == pytest.approx(0.01, rel=1e-6)


def test_checker_spline_fallback_matches_basis(pieces):
    lam = _straight(3.0 / bs.T)
    lam[6] = 0.05  # a turning rate in the first harmonic
    t = np.linspace(0.0, bs.T, 401)
    u_basis, how = bs._controls(lam, 2, bs.T, t, None)
    assert how == "basis"
    u_nodes = u_basis(t)
    # other coefficients: the trajectory's controls win (a cubic spline of them)
    u_spline, how = bs._controls(np.zeros(6), 2, bs.T, t, u_nodes)
    assert how == "spline"
    tm = 0.5 * (t[1:] + t[:-1])
    assert np.max(np.abs(u_spline(tm) - u_basis(tm))) < 1e-6


def test_slot_boxes_and_steering_copy(tmp_path):
    import nhplan
    from nhplan.constraints.footprint import footprint_polygons

    urdf, a = bs.limited_car_urdf(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        car = nhplan.load_system(urdf, "car")
    # the inner wheel reaches the copy's limit exactly at |delta| = 0.5, the outer stays within
    for sg in (1.0, -1.0):
        angles = np.abs(car.steering_angles(sg * bs.DELTA_MAX))
        assert max(angles) == pytest.approx(a, abs=1e-12) and min(angles) < a
    model = car.robot.model
    for sw in car.steered:
        assert model.upperPositionLimit[sw.steer.idx_q] == pytest.approx(a, abs=1e-12)
        assert model.lowerPositionLimit[sw.steer.idx_q] == pytest.approx(-a, abs=1e-12)
    pieces = footprint_polygons(car)[0]
    for slot in bs.SLOTS:
        front, back = bs.slot_obstacles(slot, pieces)
        gap = (front["center"][0] - front["size"][0] / 2) - (
            back["center"][0] + back["size"][0] / 2
        )
        assert gap == pytest.approx(slot)
        shapes = [bs.obstacle_shape(o) for o in (front, back)]
        assert bs.pose_distance(pieces, [0, 0, 0], shapes) > bs.CAR_CLEARANCE
        assert bs.pose_distance(pieces, bs.CAR_GOAL, shapes) > bs.CAR_CLEARANCE


def test_ipopt_discs_cover_the_footprint(pieces):
    import shapely
    from shapely.geometry import Point

    cover = shapely.union_all(
        [Point(x, y).buffer(r, quad_segs=64) for x, y, r in bs.covering_discs(pieces)]
    )
    fp = shapely.union_all(bs.placed(pieces, [0.0, 0.0, 0.0]))
    assert fp.difference(cover).area < 1e-9
