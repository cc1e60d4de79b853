"""Global routes (``task.seed``): path measures, the fit of a route into coefficients, the OMPL
search with the exact footprint, the keys' errors, and a seeded plan that the straight-line
walk cannot find."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import cli, cli_process

import nhplan
from nhplan.constraints import Box, Disc, Footprint
from nhplan.endogenous import TrigonometricBasis
from nhplan.routes import cusps, path_length, speed_cusps
from nhplan.routes.fit import (
    bicycle_limit,
    durations,
    fit_controls,
    samples,
    segments,
)
from nhplan.routes.search import Checker, find_route

ROOT = Path(__file__).resolve().parents[1]
RECT = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]])


def _line(x0, x1, y=0.0, theta=0.0, n=50):
    x = np.linspace(x0, x1, n)
    return np.column_stack([x, np.full(n, y), np.full(n, theta)])


# -- measures ----------------------------------------------------------------------------------
def test_path_length_is_the_sum_of_chords_and_cusps_count_reversals():
    fwd = _line(0.0, 2.0)
    back = _line(2.0, 0.5)[1:]  # reverse along the same heading
    again = _line(0.5, 1.5)[1:]
    poses = np.vstack([fwd, back, again])
    assert path_length(poses) == pytest.approx(2.0 + 1.5 + 1.0, rel=1e-12)
    assert cusps(poses) == 2
    assert cusps(fwd) == 0
    # a turn on the spot between two forward moves is no reversal
    spin = np.column_stack([np.full(10, 2.0), np.zeros(10), np.linspace(0, 1.0, 10)])
    assert cusps(np.vstack([fwd, spin, [[2.0 + math.cos(1.0), math.sin(1.0), 1.0]]])) == 0


def test_speed_cusps_ignore_dips_through_zero_that_do_not_travel():
    t = np.linspace(0.0, 10.0, 1001)
    v = np.sin(2 * np.pi * t / 10.0)  # forward 5 s, back 5 s: one reversal
    assert speed_cusps(t, v) == 1
    dip = np.where((t > 4.0) & (t < 4.01), -1e-5, np.abs(v))  # 0.1 um backwards
    assert speed_cusps(t, dip) == 0
    assert speed_cusps(t, np.zeros_like(t)) == 0


# -- the fit ----------------------------------------------------------------------------------
def _unicycle(basis, lam, T, q0, n=4000):
    """Integrate x' = v cos th, y' = v sin th, th' = omega (RK4, own code)."""
    t = np.linspace(0.0, T, n + 1)
    sp = basis.s_per_input
    lv, lw = lam[:sp], lam[sp:]

    def f(tt, q):
        p = basis.evaluate(np.array([tt]), T)[0]
        v, w = p @ lv, p @ lw
        return np.array([v * math.cos(q[2]), v * math.sin(q[2]), w])

    q = np.array(q0, dtype=float)
    h = T / n
    for k in range(n):
        tk = t[k]
        k1 = f(tk, q)
        k2 = f(tk + h / 2, q + h / 2 * k1)
        k3 = f(tk + h / 2, q + h / 2 * k2)
        k4 = f(tk + h, q + h * k3)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return q


def test_segments_split_a_route_at_its_reversals_and_rest_at_each():
    poses = np.vstack([_line(0.0, 2.0), _line(2.0, 1.0)[1:]])
    segs = segments(poses)
    assert [s.direction for s in segs] == [1.0, -1.0]
    assert [round(s.length, 9) for s in segs] == [2.0, 1.0]
    times = durations(segs, 0.3)
    t, v, poses, kappa = samples(segs, times)
    assert t[-1] == pytest.approx(np.sum(times))
    # the speed profile starts and stops at rest in every segment, and drives each length
    edges = np.r_[0, np.cumsum([len(v) // 2] * 2)]
    for a, b, seg in zip(edges[:-1], edges[1:], segs, strict=True):
        assert abs(v[a]) < 1e-12 and abs(v[b - 1]) < 1e-12
        assert np.trapezoid(v[a:b], t[a:b]) == pytest.approx(seg.direction * seg.length, rel=1e-4)
    assert np.all(kappa == 0.0)


def test_fitted_controls_drive_a_unicycle_along_a_forward_and_back_route():
    poses = np.vstack([_line(0.0, 2.0), _line(2.0, 1.0)[1:]])
    segs = segments(poses)
    times = durations(segs, 0.3)
    basis = TrigonometricBasis(10)
    T = float(np.sum(times))
    lam = fit_controls("differential_drive", samples(segs, times), T, basis, np.zeros(3))
    end = _unicycle(basis, lam, T, np.zeros(3))
    assert np.hypot(end[0] - 1.0, end[1]) < 0.05  # near the route's end (a fit, not a plan)
    assert abs(end[2]) < 0.05


def test_bicycle_limit_of_the_tpcap_car_is_the_outer_wheels_ackermann_angle():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        car = nhplan.load_system(ROOT / "urdf" / "tpcap_car.urdf", "car")
    lim = bicycle_limit(car)
    model = car.robot.model
    joint = max(float(model.upperPositionLimit[sw.steer.idx_q]) for sw in car.steered)
    # at the limit the inner wheel's Ackermann angle is exactly its joint's limit
    L, y = car.wheelbase, max(abs(sw.y) for sw in car.steered)
    inner = math.atan2(L * math.sin(lim), L * math.cos(lim) - y * math.sin(lim))
    assert inner == pytest.approx(joint, abs=1e-9)


# -- the search -------------------------------------------------------------------------------
def test_checker_is_the_exact_footprint_grown_by_the_pad():
    ch = Checker([Disc([1.0, 0.0], 0.2)], Footprint([RECT]), pad=0.05)
    assert ch.clear(0.0, 0.0, 0.0)  # front edge at 0.35, the disc from 0.8
    assert not ch.clear(0.46, 0.0, 0.0)  # front edge grown to 0.81: touching
    assert ch.clear(0.44, 0.0, 0.0)
    # turned upright above the disc: its rear edge at y - 0.3, grown to y - 0.35, the disc's top 0.2
    assert not ch.clear(1.0, 0.54, math.pi / 2)
    assert ch.clear(1.0, 0.56, math.pi / 2)


def test_route_around_a_wall_is_clear_and_repeatable():
    import shapely

    wall = Box([1.5, 0.3], [0.3, 1.6])
    ch = Checker([wall], Footprint([RECT]), pad=0.02)
    a = find_route([0, 0, 0], [3.0, 0, 0], ch, 0.1, "rrtconnect", 2.0)
    b = find_route([0, 0, 0], [3.0, 0, 0], ch, 0.1, "rrtconnect", 2.0)
    assert a.found and a.planner == "RRTConnect"
    np.testing.assert_array_equal(a.poses, b.poses)  # seeded: the same route every run
    np.testing.assert_allclose(a.poses[0], [0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(a.poses[-1][:2], [3.0, 0], atol=1e-9)
    box = shapely.Polygon(wall.pieces[0])
    for x, y, th in a.poses:  # the exact rectangle, independently of the checker
        c, s = math.cos(th), math.sin(th)
        fp = shapely.Polygon(RECT @ np.array([[c, s], [-s, c]]) + [x, y])
        assert fp.distance(box) > 0.0
    assert a.length >= 3.0 and a.block()["path_length_m"] == pytest.approx(a.length)


# -- the keys ---------------------------------------------------------------------------------
DISC = "world: {obstacles: [{kind: disc, center: [1.5, 0], radius: 0.3}]}"


def _run_file(tmp_path, task_extra: str, world: str | None = DISC, head: str = "") -> Path:
    """A Pioneer plan to (3, 0, 0): ``head`` (basis, lambda0) before its world, ``task_extra``
    (lines of the task) after its goal."""
    urdf = ROOT / "urdf" / "pioneer2dx.urdf"
    text = f"""name: seeded
robot: {{urdf: {urdf}, system: differential_drive}}
q0: [0, 0, 0]
horizon: 10.0
steps: 100
{head}
{world or ""}
task:
  kind: plan
  goal: [3, 0, 0]
{task_extra}
output: {{animation: false, plots: false}}
"""
    path = tmp_path / "run.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "extra, key",
    [
        ("  seed: {planner: rrtkonnect}", "task.seed.planner"),
        ("  seed: {planner: rrtconnect, time_limit_s: 0}", "task.seed.time_limit_s"),
        ("  seed: {planner: rrtconnect, time_limt_s: 2}", "task.seed"),
        ("  seed: always", "task.seed"),
    ],
)
def test_bad_seed_keys_exit_2_naming_the_key(tmp_path, extra, key):
    res = cli("run", str(_run_file(tmp_path, extra)), "--out", str(tmp_path / "o"))
    assert res.returncode == 2, res.stderr
    assert key in res.stderr
    assert not (tmp_path / "o").exists()


def test_a_seed_without_a_world_still_needs_lambda0(tmp_path):
    path = _run_file(tmp_path, "  seed: auto", world=None)
    res = cli("run", str(path), "--out", str(tmp_path / "o"))
    assert res.returncode == 2, res.stderr
    assert "lambda0" in res.stderr


@pytest.mark.slow
def test_seed_finds_the_plan_the_straight_walk_cannot(tmp_path):
    """The Pioneer starts in a pocket open behind it: from the straight line the walk stalls
    against the pocket's end (after its detour restarts); seeded, it backs out and converges
    with every constraint kept, and result.json has the seed and the path."""
    wall = ("    - {kind: box, center: [0.65, 0], size: [0.2, 1.6]}\n"
            "    - {kind: box, center: [0.0, 0.7], size: [1.5, 0.2]}\n"
            "    - {kind: box, center: [0.0, -0.7], size: [1.5, 0.2]}")  # fmt: skip
    base = f"""robot: {{urdf: {ROOT / "urdf" / "pioneer2dx.urdf"}, system: differential_drive}}
q0: [0, 0, 0]
horizon: 12.0
steps: 200
world:
  obstacles:
{wall}
task:
  kind: plan
  goal: [2.0, 0, 0]
  mode: adaptive
  constraints: {{limits: false, clearance: 0.05}}
output: {{animation: false, plots: false}}
"""
    plain = tmp_path / "plain.yaml"
    plain.write_text("name: plain\nbasis: {harmonics: 2}\nlambda0: [0.2, 0, 0, 0, 0, 0, 0, 0, 0, "
                     "0]\n" + base)  # fmt: skip
    seeded = tmp_path / "seeded.yaml"
    seeded.write_text("name: seeded\n" + base.replace("  kind: plan\n", "  kind: plan\n  seed: "
                                                      "auto\n"))  # fmt: skip
    r1 = cli("run", str(plain), "--out", str(tmp_path / "a"))
    r2 = cli("run", str(seeded), "--out", str(tmp_path / "b"))
    assert r1.returncode == 1, r1.stdout  # the straight line's homotopy class has no plan
    assert r2.returncode == 0, r2.stdout + r2.stderr
    rec = json.loads((tmp_path / "b" / "dc" / "result.json").read_text())
    assert rec["converged"] and rec["constraints"]["satisfied"]
    assert rec["constraints"]["min_clearance"] >= 0.05 - 1e-9
    seed = rec["seed"]
    assert seed["found"] and seed["planner"] == "RRTConnect" and seed["path_length_m"] > 2.0
    assert seed["cusps"] >= 1  # out of the pocket backwards, then forwards
    assert rec["path_length_m"] > 2.0 and rec["cusps"] >= 1
    assert "seed: RRTConnect route" in r2.stdout + r2.stderr


def test_a_seed_without_obstacles_changes_nothing(tmp_path):
    import yaml

    data = yaml.safe_load((ROOT / "configs" / "pioneer_plan.yaml").read_text())
    data["robot"]["urdf"] = str(ROOT / "urdf" / "pioneer2dx.urdf")
    data["output"] = {"animation": False, "plots": False}
    data["task"]["inverse"] = "dc"
    plain = tmp_path / "plain.yaml"
    plain.write_text(yaml.safe_dump(data))
    data["task"]["seed"] = "auto"
    seeded = tmp_path / "seeded.yaml"
    seeded.write_text(yaml.safe_dump(data))
    for path, out in ((plain, "a"), (seeded, "b")):
        res = cli("run", str(path), "--out", str(tmp_path / out))
        assert res.returncode == 0, res.stderr
    a = json.loads((tmp_path / "a" / "dc" / "result.json").read_text())
    b = json.loads((tmp_path / "b" / "dc" / "result.json").read_text())
    assert a["lambda"] == b["lambda"] and a["iterations"] == b["iterations"]
    assert "seed" not in b and b["cusps"] == a["cusps"]


def test_a_seed_for_an_arm_exits_2_naming_the_key(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(f"""name: arm
robot: {{urdf: {ROOT / "urdf" / "planar_3r.urdf"}, system: manipulator, frame: ee}}
q0: [0, 1, 0]
horizon: 2.0
lambda0: [0.1, 0, 0, 0, 0, 0, 0.1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
task: {{kind: plan, goal: [1.0, 1.0], seed: auto}}
output: {{animation: false, plots: false}}
""")
    res = cli("run", str(path), "--out", str(tmp_path / "o"))
    assert res.returncode == 2, res.stderr
    assert "task.seed" in res.stderr and "manipulator" in res.stderr


def _walled_in(tmp_path, lam: bool) -> Path:
    """The goal inside a closed ring of boxes: no route exists."""
    ring = "\n".join(
        f"    - {{kind: box, center: [{x}, {y}], size: [{a}, {b}]}}"
        for x, y, a, b in ((3, 1, 2.4, 0.2), (3, -1, 2.4, 0.2), (1.9, 0, 0.2, 2.2),
                           (4.1, 0, 0.2, 2.2))
    )  # fmt: skip
    head = "basis: {harmonics: 2}\nlambda0: [0.3, 0, 0, 0, 0, 0, 0, 0, 0, 0]" if lam else ""
    task = ("  max_iterations: 20\n  seed: {planner: rrtconnect, time_limit_s: 0.3}\n"
            "  constraints: {limits: false}")  # fmt: skip
    return _run_file(tmp_path, task, world=f"world:\n  obstacles:\n{ring}", head=head)


def test_no_route_goes_on_from_lambda0_and_says_so(tmp_path):
    res = cli("run", str(_walled_in(tmp_path, lam=True)), "--out", str(tmp_path / "o"))
    assert res.returncode == 1, res.stderr  # the walk cannot get in either
    assert "found no route in 0.3 s; walking from lambda0" in res.stderr
    rec = json.loads((tmp_path / "o" / "dc" / "result.json").read_text())
    assert rec["seed"]["found"] is False and rec["seed"]["path_length_m"] == 0.0
    assert rec["iterations"] > 0  # it walked


def test_no_route_and_no_lambda0_exits_1_at_rest(tmp_path):
    # the one `nhplan run` that exits 1 in a fresh interpreter (the others call main)
    res = cli_process("run", str(_walled_in(tmp_path, lam=False)), "--out", str(tmp_path / "o"))
    assert res.returncode == 1, res.stderr
    rec = json.loads((tmp_path / "o" / "dc" / "result.json").read_text())
    assert not rec["converged"] and rec["iterations"] == 0
    assert rec["path_length_m"] == 0.0 and rec["cusps"] == 0
    assert rec["constraints"]["satisfied"] and rec["constraints"]["min_clearance"] > 0
    assert "no route" in res.stderr


def test_compiled_clearance_test_agrees_with_shapely():
    """The separating-axis kernel never calls a blocked pose clear, and calls clear what
    shapely finds farther than the pad (but near corners, where it is conservative)."""
    import shapely

    from nhplan.constraints import Polygon
    from nhplan.routes.search import _kernel_args
    from nhplan.systems.kernels.sat import pose_clear, pose_clear_py

    rng = np.random.default_rng(5)
    obstacles = [
        Polygon([[0, 0], [2, 0], [2, 0.3], [0.3, 0.3], [0.3, 2], [0, 2]]),  # non-convex
        Box([3.0, 1.0], [1.0, 0.5], 0.4),
        Disc([1.5, 2.5], 0.4),
    ]
    shapes = [shapely.Polygon(ob.vertices) if ob.kind == "polygon" else None for ob in obstacles]
    shapes[1] = shapely.Polygon(obstacles[1].pieces[0])
    shapes[2] = shapely.Point(1.5, 2.5).buffer(0.4, quad_segs=256)
    world = shapely.union_all(shapes)
    pad = 0.03
    for fp in (Footprint([RECT]), np.array([[0.1, 0.0, 0.2], [-0.15, 0.0, 0.15]])):
        args = _kernel_args(obstacles, fp)
        if isinstance(fp, np.ndarray):
            base = shapely.union_all([shapely.Point(x, y).buffer(r, quad_segs=256)
                                      for x, y, r in fp])  # fmt: skip
        else:
            base = shapely.Polygon(RECT)
        agree = 0
        for _ in range(3000):
            x, y, th = rng.uniform(-1, 4), rng.uniform(-1, 3.5), rng.uniform(-np.pi, np.pi)
            c, s = np.cos(th), np.sin(th)
            placed = shapely.affinity.affine_transform(base, (c, -s, s, c, x, y))
            d = placed.distance(world)
            ok = pose_clear(x, y, th, *args, pad)
            assert ok == pose_clear_py(x, y, th, *args, pad)
            if ok:
                assert d > pad - 1e-3  # never clear when nearer than the pad (64-gon discs)
            agree += ok == (d > pad)
        assert agree >= 0.97 * 3000
