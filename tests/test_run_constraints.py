"""A constrained run end to end: the ``constraints`` block of ``result.json`` and
the ``nhplan run`` lines against an independent check of the written trajectory, the warning
line of limits a URDF does not have, the obstacles and limit bands in the plots, the obstacles
in the animation's scene, and unchanged results for a run without constraints."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import ROOT

import nhplan
from nhplan.cli import main
from nhplan.config import load_run, load_system_for
from nhplan.run import solve
from nhplan.tasks import build_constraints
from nhplan.viz import meshcat_export, plots

PIONEER_SHORT = {"steps": 60, "output.animation": False}
#: the runs whose assertions read no figure draw none (test_path_and_comparison_... draws them)
NO_FIGURES = {**PIONEER_SHORT, "output.plots": False}


def _record(out, inv):
    return json.loads((out / inv / "result.json").read_text())


def _disc_clearance(q, footprint, center, radius):
    """Least distance [m] from the footprint (its convex pieces in the base frame) to a disc
    obstacle, along the states ``q`` -- with shapely, not with the constraint layer."""
    import shapely
    from shapely import affinity

    shape = shapely.union_all([shapely.Polygon(P) for P in footprint.pieces])
    centre = shapely.Point(center)
    best = math.inf
    for x, y, th in q[:, :3]:
        placed = affinity.translate(affinity.rotate(shape, th, origin=(0, 0), use_radians=True),
                                    x, y)  # fmt: skip
        best = min(best, placed.distance(centre) - radius)
    return best


def test_result_block_and_cli_lines_match_an_independent_check(short_run, tmp_path, capsys):
    """The shipped Pioneer-around-a-disc config, shortened, from the command line."""
    run = short_run("pioneer_around_obstacle", NO_FIGURES)
    out = tmp_path / "out"
    code = main(["run", str(run), "--out", str(out)])
    err = capsys.readouterr().err
    cfg = load_run(run)
    system = load_system_for(cfg)
    (obs,) = build_constraints(cfg, system)[0]
    (disc,) = cfg.obstacles
    assert code == 0, err
    assert "warning" not in err  # limits: false, and the Pioneer has none
    for inv in cfg.task.inverse:
        rec = _record(out, inv)
        block = rec["constraints"]
        assert set(block) == {"satisfied", "max_limit_violation", "min_clearance"}
        assert block["satisfied"] is True and rec["converged"] is True
        assert block["max_limit_violation"] == 0.0
        with np.load(out / inv / "trajectory.npz") as z:
            q = z["q"]
        # the goal lies behind the disc on the straight line: the path had to go around it
        assert np.max(np.abs(q[:, 1])) > disc.radius
        nodes = _disc_clearance(q, obs.footprint, disc.center, disc.radius)
        # the report checks the nodes and the RK4 stage points between them
        assert block["min_clearance"] <= nodes + 1e-12
        assert block["min_clearance"] >= nodes - 5e-3
        assert block["min_clearance"] >= cfg.constraints.clearance - 1e-6
        # resampled between the nodes (linearly, 8 times finer): still clear of the margin
        t = np.linspace(0, 1, len(q))
        fine = np.linspace(0, 1, 8 * len(q))
        qf = np.column_stack([np.interp(fine, t, q[:, j]) for j in range(3)])
        assert _disc_clearance(qf, obs.footprint, disc.center, disc.radius) >= 0.05 - 1e-3
        line = (
            f"[{inv}] constraints hold: least clearance {block['min_clearance']:.4g} m, "
            f"largest limit violation {block['max_limit_violation']:.3g}"
        )
        assert line in err.splitlines()


def test_limits_of_a_urdf_without_them_no_warning_for_the_base_pose(short_run, tmp_path, capsys):
    # the Pioneer's state is its base pose x, y, theta, which no URDF limits (it is no joint):
    # nothing to warn about (a real unlimited joint still is: tests/test_first_hour_warn.py)
    run = short_run("pioneer_plan", {"task.constraints": {"limits": True}, "output.plots": False,
                                     "output.animation": False})  # fmt: skip
    code = main(["run", str(run), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert "warning" not in err and "sets no position limits" not in err, err
    assert code in (0, 1)
    for inv in ("dc", "pinv"):
        block = _record(tmp_path / "o", inv)["constraints"]
        assert block == {"satisfied": True, "max_limit_violation": 0.0, "min_clearance": None}
    assert "constraints hold: no obstacles" in err


def test_path_and_comparison_draw_the_obstacles(tmp_path, write_run):
    import yaml

    data = yaml.safe_load((ROOT / "configs" / "pioneer_around_obstacle.yaml").read_text())
    data["robot"]["urdf"] = str(ROOT / "urdf" / "pioneer2dx.urdf")
    data["world"]["obstacles"].append({"kind": "box", "center": [2.0, 1.2], "size": [0.6, 0.2],
                                       "yaw": "pi/6"})  # fmt: skip
    data["steps"] = 40
    data["task"]["max_iterations"] = 3
    cfg = load_run(write_run(data))
    system = load_system_for(cfg)
    cons, _ = build_constraints(cfg, system)
    results = [solve(cfg, system, inv, constraints=cons)[0] for inv in cfg.task.inverse]
    fig = plots.plan_path(system, results[0], constraints=cons)
    (ax,) = fig.axes
    disc = [p for p in ax.patches if p.get_gid() == "obstacle0"]
    box = [p for p in ax.patches if p.get_gid() == "obstacle1"]
    feet = [p for p in ax.patches if p.get_gid() == "footprint"]
    assert len(disc) == len(box) == 1
    assert disc[0].center == (1.5, 0.0) and disc[0].radius == 0.4 and disc[0].get_fill()
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    corner = (2.0 + 0.3 * c - 0.1 * s, 1.2 + 0.3 * s + 0.1 * c)  # (+half length, +half width)
    np.testing.assert_allclose(box[0].get_xy()[2], corner, atol=1e-12)
    rings = cons[0].footprint.outline()
    assert len(feet) == 5 * len(rings)
    # the footprint at the start (0, 0, theta = 0): its outline in the base frame
    np.testing.assert_allclose(feet[0].get_xy()[: len(rings[0])], rings[0], atol=1e-12)
    plots.save(fig, tmp_path / "path.png")
    assert (tmp_path / "path.png").stat().st_size > 5000
    cmp = plots.compare_plans(system, results, constraints=cons)
    for top in cmp.axes[:2]:
        assert {p.get_gid() for p in top.patches} >= {"obstacle0", "obstacle1", "footprint"}
    bare = plots.plan_path(system, results[0])
    assert not bare.axes[0].patches


def test_states_shade_the_cars_steering_limit():
    """For the car the band is on the bicycle angle delta, where the inner front wheel reaches
    its joint limit a: tan(delta) = L tan(a) / (L + |y| tan(a)) (Ackermann, closed form)."""
    system = nhplan.load_system(str(ROOT / "urdf" / "car.urdf"), kind="car")
    cons = [nhplan.JointLimits(system)]
    lo, hi = plots.state_limit_bands(system, cons)
    a = 0.7
    L, y = system.wheelbase, abs(system.steered[0].y)
    bound = math.atan(L * math.tan(a) / (L + y * math.tan(a)))
    assert hi[3] == pytest.approx(bound, abs=1e-9) and lo[3] == pytest.approx(-bound, abs=1e-9)
    assert bound < a and np.all(np.isinf(hi[:3]))
    t = np.linspace(0, 4, 41)
    q = np.column_stack([t, 0 * t, 0 * t, 0.3 * np.sin(t)])
    traj = nhplan.Trajectory(t=t, q=q, u=np.zeros((41, 2)))
    fig = plots.states(system, traj, limits=(lo, hi))
    axes = [ax for ax in fig.axes if ax.get_visible()]
    delta_ax = [ax for ax in axes if "delta" in ax.get_ylabel()][0]
    bands = [p for p in delta_ax.patches if p.get_gid() == "limit"]
    assert len(bands) == 2
    ymin, ymax = delta_ax.get_ylim()
    assert ymin < -bound and ymax > bound
    (b0, b1), (t0, t1) = sorted((b.get_y(), b.get_y() + b.get_height()) for b in bands)
    assert b1 == pytest.approx(-bound, abs=1e-12) and t0 == pytest.approx(bound, abs=1e-12)
    assert b0 == pytest.approx(ymin) and t1 == pytest.approx(ymax)
    for ax in axes:
        if ax is not delta_ax:
            assert not [p for p in ax.patches if p.get_gid() == "limit"]
    assert not plots.states(system, traj).axes[3].patches


def test_animation_scene_has_flat_obstacles():
    system = nhplan.load_system(str(ROOT / "urdf" / "pioneer2dx.urdf"), kind="differential_drive")
    t = np.linspace(0, 1, 5)
    motion = meshcat_export.motions_from_trajectories(
        system, {"dc": nhplan.Trajectory(t=t, q=np.zeros((5, 3)), u=np.zeros((5, 2)))}
    )
    obstacles = [nhplan.Disc([1.5, 0.0], 0.4), nhplan.Box([3.0, 1.0], [1.0, 0.5], yaw=0.5)]
    cmds, meta = meshcat_export.build_commands(system, motion, obstacles=obstacles)
    assert meta["nodes"]["world"] == [
        "/meshcat/nhplan/world/obstacle000",
        "/meshcat/nhplan/world/obstacle001",
    ]
    objs = {c["path"]: c for c in cmds if c["type"] == "set_object" and "world" in c["path"]}
    geo = [objs[p]["object"]["geometries"][0] for p in meta["nodes"]["world"]]
    assert geo[0]["type"] == "CylinderGeometry" and geo[0]["radiusTop"] == 0.4
    assert geo[0]["height"] == meshcat_export.OBSTACLE_HEIGHT
    assert geo[1]["type"] == "BoxGeometry" and [geo[1]["width"], geo[1]["height"]] == [1.0, 0.5]
    assert geo[1]["depth"] == meshcat_export.OBSTACLE_HEIGHT
    tf = {c["path"]: np.array(c["matrix"]).reshape(4, 4).T for c in cmds
          if c["type"] == "set_transform" and "world" in c["path"]}  # fmt: skip
    T0, T1 = (tf[p] for p in meta["nodes"]["world"])
    np.testing.assert_allclose(T0[:3, 3], [1.5, 0, 0.01])
    np.testing.assert_allclose(T0[:3, 1], [0, 0, 1], atol=1e-15)  # the cylinder axis stands up
    np.testing.assert_allclose(T1[:2, 0], [math.cos(0.5), math.sin(0.5)])
    # the camera frames the obstacles too
    assert meta["centre"][0] > 1.0
    _, bare = meshcat_export.build_commands(system, motion)
    assert "world" not in bare["nodes"]


def test_no_world_same_results_and_files(short_run, tmp_path, capsys):
    """Without obstacles or task.constraints nothing changes: an empty world gives the same
    result.json (but the wall time) and trajectory bytes as none, and no constraints block."""
    outs = []
    for k, extra in enumerate(({}, {"world": {"obstacles": []}})):
        run = short_run("pioneer_plan", {"output.plots": False, "output.animation": False,
                                         **extra})  # fmt: skip
        out = tmp_path / f"o{k}"
        assert main(["run", str(run), "--out", str(out), "-q"]) == 0
        outs.append(out)
    assert "constraints" not in capsys.readouterr().err
    for inv in ("dc", "pinv"):
        a, b = (_record(o, inv) for o in outs)
        a.pop("wall_time_s"), b.pop("wall_time_s")
        assert a == b and "constraints" not in a
        assert (outs[0] / inv / "trajectory.npz").read_bytes() == (
            outs[1] / inv / "trajectory.npz"
        ).read_bytes()
