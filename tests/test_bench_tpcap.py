"""scripts/bench_tpcap.py: its independent checker, its cusp counter and a short OMPL plan.

Oracles: hand-made worlds whose answers are known in closed form (a straight drive through a
gap, a box it clips, a steering rate that sweeps the angle past 0.75), nhplan's own basis for
the coefficient order, paths with known reversals.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
_spec = importlib.util.spec_from_file_location("bench_tpcap", ROOT / "scripts" / "bench_tpcap.py")
bt = sys.modules.setdefault("bench_tpcap", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(bt)

T = 10.0
HALF = 0.971  # half the car's width


def box(x0, x1, y0, y1):
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


def gap_world(margin=0.3, origin=(0.0, 0.0)):
    """Two walls along x from 2 m to 8 m, ``margin`` m clear of the car's sides at y = 0."""
    o = np.asarray(origin)
    y = HALF + margin
    return bt.World([box(2, 8, y, y + 2) + o, box(2, 8, -y - 2, -y) + o], origin=o)


def straight(speed=1.0, rate=None):
    """Coefficients: constant ``speed``; the steering rate ``rate`` as its first sine."""
    lam = np.zeros(2 * 5)
    lam[0] = speed * math.sqrt(T)
    if rate is not None:
        lam[5 + 1] = rate / math.sqrt(2.0 / T)  # rate sin(2 pi t / T)
    return bt.trig_controls(lam, T)


def test_a_straight_drive_through_a_gap_passes_even_at_map_coordinates():
    for origin in ((0.0, 0.0), (4.48437e9, -3.1e9)):
        world = gap_world(origin=origin)
        q0 = [origin[0], origin[1], 0.0, 0.0]
        chk = bt.check_controls(world, q0, [origin[0] + 10.0, origin[1], 0.0], straight(), T)
        assert chk["ok"], chk
        assert chk["end_position_error_m"] < 1e-6 and chk["end_yaw_error_rad"] < 1e-12
        assert chk["path_length_m"] == pytest.approx(10.0, abs=1e-6)
        assert chk["cusps"] == 0 and chk["max_step_m"] <= bt.SPACING_M
        assert chk["max_speed"] == pytest.approx(1.0, abs=1e-12)
    # the goal 1 cm off: the end-pose test fails, nothing else
    chk = bt.check_controls(gap_world(), [0, 0, 0, 0], [10.0, 0.01, 0.0], straight(), T)
    assert not chk["ok"] and not chk["end_ok"] and chk["collision_free"] and chk["limits_ok"]


def test_a_drive_that_clips_a_polygon_fails():
    # a post 2 cm into the car's left side, between two check poses' worth of travel
    post = box(5.0, 5.01, HALF - 0.02, HALF + 0.5)
    world = bt.World([post])
    chk = bt.check_controls(world, [0, 0, 0, 0], [10.0, 0.0, 0.0], straight(), T)
    assert not chk["ok"] and not chk["collision_free"] and chk["end_ok"] and chk["limits_ok"]
    # the car's length covers x in [-0.929, 3.76] about the axle: it overlaps the post while
    # the axle is in [5 - 3.76, 5.01 + 0.929], i.e. for 4.699 m of its 10 m
    frac = chk["colliding_poses"] / chk["poses"]
    assert frac == pytest.approx(4.699 / 10.0, abs=0.01)
    # touching counts: a wall exactly at the car's side
    touch = bt.World([box(2, 8, HALF, HALF + 1)])
    assert not bt.check_controls(touch, [0, 0, 0, 0], [10, 0, 0], straight(), T)["collision_free"]
    assert world.free(0.0, 0.0, 0.0) and not world.free(5.0, 0.0, 0.0)


def test_a_steering_limit_broken_fails():
    # delta' = a sin(w t): delta = a / w (1 - cos w t), largest 2 a / w at t = T / 2
    w = 2 * math.pi / T
    a = 0.25
    chk = bt.check_controls(bt.World([]), [0, 0, 0, 0], [0, 0, 0], straight(1.0, a), T)
    assert chk["max_steering"] == pytest.approx(2 * a / w, rel=1e-6)  # 0.796 > 0.75
    assert chk["max_steering_rate"] == pytest.approx(a, rel=1e-6) and not chk["limits_ok"]
    a = 0.2  # 0.637: within the angle limit
    chk = bt.check_controls(bt.World([]), [0, 0, 0, 0], [0, 0, 0], straight(1.0, a), T)
    assert chk["limits_ok"] and chk["max_steering"] == pytest.approx(2 * a / w, rel=1e-6)
    chk = bt.check_controls(bt.World([]), [0, 0, 0, 0], [0, 0, 0], straight(2.6), T)
    assert not chk["limits_ok"] and chk["max_speed"] == pytest.approx(2.6, rel=1e-12)


def test_trig_controls_use_nhplans_coefficient_order():
    from nhplan.endogenous.basis import TrigonometricBasis

    rng = np.random.default_rng(3)
    lam = rng.normal(size=2 * 9)
    t = np.linspace(0.0, 7.0, 50)
    basis = TrigonometricBasis(4)
    want = basis.controls(basis.evaluate(t, 7.0), lam, 2)
    assert np.allclose(bt.trig_controls(lam, 7.0)(t), want, atol=1e-13)
    # sampled controls: linear between the samples
    u = bt.sampled_controls([0.0, 1.0], [[0.0, 2.0], [1.0, 0.0]])(0.25)
    assert u.tolist() == [[0.25, 1.5]]


def test_cusp_counter_counts_two_reversals():
    """Forward 5 m, back 3 m (the state at the reversal repeated), forward 4 m along a
    heading 0.7: two cusps; arcs driven backwards keep their sign."""
    h = np.array([math.cos(0.7), math.sin(0.7)])
    s = np.concatenate([np.linspace(0, 5, 51), [5.0], np.linspace(5, 2, 31), np.linspace(2, 6, 41)])
    poses = np.column_stack([s[:, None] * h, np.full(len(s), 0.7)])
    assert bt.count_cusps(poses) == 2
    assert bt.count_cusps(poses[:51]) == 0 and bt.count_cusps(poses[:80]) == 1
    # a quarter circle of radius 3 driven backwards (heading tangent, motion against it)
    phi = np.linspace(0, math.pi / 2, 100)
    arc = np.column_stack([3 * np.sin(phi), 3 * (1 - np.cos(phi)), phi])[::-1]
    assert bt.count_cusps(arc) == 0
    assert bt.count_cusps(np.vstack([arc[::-1], arc[1:]])) == 1
    chk = bt.check_poses(bt.World([]), poses, (6 * h[0], 6 * h[1], 0.7))
    assert chk["cusps"] == 2 and chk["end_ok"] and chk["path_length_m"] == pytest.approx(12.0)


def test_an_ompl_plan_through_the_gap_is_checked():
    pytest.importorskip("ompl")
    bt.seed_ompl(1)

    class Case:  # the start yaw outside [-pi, pi] (as in cases 10-12, 20): the same to OMPL
        name = "gap"
        start, goal = (-3.0, 0.0, -2 * math.pi), (12.0, 0.0, 0.0)
        vehicle = bt.VEHICLE

        def polygons(self):
            return gap_world(margin=0.5).polygons

    row = bt.ompl_plan(Case(), "rrtconnect", time_s=0.5)
    assert row["found"] and row["success"], row
    chk = row["check"]
    assert chk["collision_free"] and chk["end_ok"] and chk["max_step_m"] <= bt.SPACING_M
    assert row["path_length_m"] >= 15.0 - 1e-9 and chk["path_length_m"] <= row["path_length_m"]
    # validity checked at the check's spacing (2 cm of a corner's travel): under 0.5 % of extent
    assert bt.RESOLUTION_M * bt.corner_factor() == pytest.approx(bt.SPACING_M, rel=1e-12)
    res = row["resolution_fraction"] * row["space_extent_m"]
    assert res == pytest.approx(bt.RESOLUTION_M, rel=1e-12)
    assert row["resolution_fraction"] < 0.005


def test_summary_medians_over_the_cases_both_solved():
    def r(ok, t, length=None, cusps=None):
        return {"success": ok, "time_s": t, "path_length_m": length, "cusps": cusps}

    rows = [
        {"case": "A", "rrtconnect": r(True, 1.0, 10.0, 2), "nhplan": r(True, 3.0, 8.0, 1)},
        {"case": "B", "rrtconnect": r(True, 2.0, 20.0, 4), "nhplan": r(False, 5.0)},
        {"case": "C", "rrtconnect": r(False, 10.0), "nhplan": r(True, 1.0, 5.0, 0)},
    ]
    s = bt.summarize(rows, ("rrtconnect", "nhplan"))
    assert s["methods"]["rrtconnect"]["success"] == 2 and s["methods"]["nhplan"]["success"] == 2
    assert s["common"]["cases"] == ["A"]
    assert s["methods"]["nhplan"]["median_length_m_common"] == 8.0
    assert s["time_ratio_nhplan_over_rrtconnect"] == pytest.approx(3.0 / 2.0)
    assert bt.parse_cases("1-3,7") == [1, 2, 3, 7]


@pytest.mark.slow
def test_the_nhplan_column_runs_in_process_and_is_checked():
    """Case 11 without a seed (lambda0 from scripts/tpcap.py, 4 harmonics; ~5 s): nhplan
    converges with the caps; the checker rebuilds the same controls from the record's lambda and
    finds the end pose and the clearance; it reports the speed between the nodes."""
    import tpcap

    row = bt.nhplan_plan(tpcap.load_case(tpcap.CASES / "Case11.csv"), seed=None, harmonics=4)
    assert row["converged"] and row["constraints_satisfied"], row
    assert row["lambda_vs_trajectory_u"] < 1e-9
    chk = row["check"]
    assert chk["end_ok"] and chk["collision_free"] and chk["max_step_m"] <= bt.SPACING_M
    assert row["nodes"]["max_speed"] <= 2.5 + 1e-6
    assert chk["max_speed"] >= row["nodes"]["max_speed"] - 1e-12  # a finer grid finds no less
    assert chk["max_steering"] <= 0.75 + 1e-6 and chk["max_steering_rate"] <= 0.5 + 1e-6
