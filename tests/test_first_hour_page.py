"""Readable pages for robots without meshes: links drawn from their collision shapes or the
box of their inertia (sizes in closed form from the URDF), a goal marker, path colours that
contrast with the floor, the grid's cell size in the legend."""

from __future__ import annotations

import math
import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

import nhplan
from nhplan.viz import scene
from nhplan.viz.page import grid_note, render_html
from nhplan.viz.scene import Motion, build_commands
from nhplan.viz.stand_ins import STAND_IN_RGBA, inertial_box

DATA = Path(__file__).parent / "data" / "published"
MANIFEST = {r["file"]: r for r in yaml.safe_load((DATA / "manifest.yaml").read_text())["robots"]}


def _load(file: str):
    entry = MANIFEST[file]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return nhplan.load_system(DATA / file, kind=entry["kind"], **entry["options"])


def _still(system, k: int = 2) -> list[Motion]:
    q = system.pin_configuration(np.zeros(system.n))
    return [Motion("dc", np.arange(float(k)), np.array([q] * k))]


def _objects(commands) -> dict[str, dict]:
    """``{path: lowered object}`` of the set_object commands."""
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def _transforms(commands) -> dict[str, np.ndarray]:
    return {
        c["path"]: np.asarray(c["matrix"], dtype=float).reshape(4, 4).T
        for c in commands
        if c["type"] == "set_transform"
    }


def _rpy(rpy) -> np.ndarray:
    r, p, y = rpy
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _urdf_inertials(file: str) -> dict:
    """``{link: (mass, inertia in the link frame, centre of mass)}`` read from the URDF."""
    out = {}
    for link in ET.parse(DATA / file).getroot().findall("link"):
        el = link.find("inertial")
        if el is None:
            continue
        i = {k: float(v) for k, v in el.find("inertia").attrib.items()}
        inertia = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                            [i["ixz"], i["iyz"], i["izz"]]])  # fmt: skip
        origin = el.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None
                                  else "0 0 0").split()]  # fmt: skip
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None
                                  else "0 0 0").split()]  # fmt: skip
        R = _rpy(rpy)
        out[link.get("name")] = (float(el.find("mass").get("value")), R @ inertia @ R.T,
                                 np.array(xyz))  # fmt: skip
    return out


def test_inertial_box_recovers_a_boxs_sides_and_axes():
    m, sides = 2.5, np.array([0.3, 0.2, 0.1])
    a, b, c = sides
    diag = m / 12 * np.array([b**2 + c**2, a**2 + c**2, a**2 + b**2])
    R = _rpy([0.3, -0.4, 1.1])
    got, axes = inertial_box(m, R @ np.diag(diag) @ R.T)
    assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-12)
    # the same box: each side along the axis of its own moment
    for k in range(3):
        j = int(np.argmin(np.linalg.norm(np.cross(R.T @ axes[:, k], np.eye(3)), axis=1)))
        assert abs(abs((R.T @ axes[:, k])[j]) - 1) < 1e-9
        assert got[k] == pytest.approx(sides[j], rel=1e-12)
    assert inertial_box(1.0, np.diag([0.002, 0.0, 0.0])) is None  # no positive moments
    assert inertial_box(0.0, np.eye(3)) is None


@pytest.mark.parametrize("file", ["fetch.urdf", "stretch_s2.urdf"])
def test_mesh_less_links_are_inertial_boxes_of_the_urdfs_mass_and_moments(file):
    import pinocchio as pin

    system = _load(file)
    commands, meta = build_commands(system, _still(system))
    subs = meta["substituted"]
    assert meta["legend"][0]["body_color_name"].endswith("links without meshes in slate grey")
    hand = _urdf_inertials(file)
    vmodel, _ = scene.visual_model(system.robot)
    model = system.robot.model
    data, gdata = model.createData(), pin.GeometryData(vmodel)
    q = system.pin_configuration(np.zeros(system.n))
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    pin.updateGeometryPlacements(model, data, vmodel, gdata)
    objects = _objects(commands)
    checked = 0
    for gi, g in enumerate(vmodel.geometryObjects):
        link = model.frames[g.parentFrame].name
        m, inertia, com = hand[link]
        moments = np.linalg.eigvalsh(inertia)
        if subs[link] == "marker":  # only where the URDF's inertia has no box
            assert moments.min() <= 0
            continue
        assert subs[link] == "inertial box" and moments.min() > 0
        path = f"/meshcat/nhplan/dc/robot/g{gi:03d}/{g.name}"
        geom = objects[path]["geometries"][0]
        assert geom["type"] == "BoxGeometry"
        sides = np.array([geom["width"], geom["height"], geom["depth"]])
        # muted colour, not the URDF's
        rgb = [int(255 * c) for c in STAND_IN_RGBA[:3]]
        assert objects[path]["materials"][0]["color"] == rgb[0] * 65536 + rgb[1] * 256 + rgb[2]
        Mf = data.oMf[g.parentFrame]
        rel = Mf.actInv(gdata.oMg[gi])
        assert rel.translation == pytest.approx(com, abs=1e-9)  # at the centre of mass
        if np.all(moments.sum() - 2 * moments > 1e-12):  # a box exists: the same inertia
            a2 = sides**2
            box = m / 12 * np.diag([a2[1] + a2[2], a2[0] + a2[2], a2[0] + a2[1]])
            assert rel.rotation @ box @ rel.rotation.T == pytest.approx(inertia, abs=1e-9)
            checked += 1
    assert checked >= 15


def test_collision_cylinders_are_drawn_at_the_urdfs_sizes():
    car = _load("mit_racecar.urdf")
    commands, meta = build_commands(car, _still(car))
    assert meta["substituted"]["left_rear_wheel"] == "collision geometry"
    root = ET.parse(DATA / "mit_racecar.urdf").getroot()
    link = next(lk for lk in root.findall("link") if lk.get("name") == "left_rear_wheel")
    cyl = link.find("collision/geometry/cylinder")
    vmodel, _ = scene.visual_model(car.robot)
    frames = car.robot.model.frames
    objects = _objects(commands)
    found = [
        objects[f"/meshcat/nhplan/dc/robot/g{gi:03d}/{g.name}"]["geometries"][0]
        for gi, g in enumerate(vmodel.geometryObjects)
        if frames[g.parentFrame].name == "left_rear_wheel"
    ]
    assert len(found) == 1 and found[0]["type"] == "CylinderGeometry"
    assert found[0]["radiusTop"] == pytest.approx(float(cyl.get("radius")), abs=1e-12)
    assert found[0]["height"] == pytest.approx(float(cyl.get("length")), abs=1e-12)


def test_goal_marker_a_flat_arrow_for_a_base_pose():
    bot = _load("turtlebot3_burger.urdf")
    goal = (0.6, 0.4, 0.7)
    commands, meta = build_commands(bot, _still(bot), goal=goal)
    marker = meta["goal"]
    assert marker["kind"] == "pose" and marker["node"] == meta["nodes"]["goal"]
    T = _transforms(commands)["/meshcat/nhplan/world/goal"]
    assert T[:2, 3] == pytest.approx(goal[:2], abs=1e-12) and 0 < T[2, 3] < 0.01
    assert math.atan2(T[1, 0], T[0, 0]) == pytest.approx(goal[2], abs=1e-12)
    geom = _objects(commands)["/meshcat/nhplan/world/goal"]["geometries"][0]
    packed = geom["data"]["attributes"]["position"]["array"]  # a msgpack Float32Array
    v = np.frombuffer(packed.data, dtype=np.float32).astype(float).reshape(-1, 3)
    # the tip lies on +x at half the arrow's length, the tail at -half; flat
    size = scene.GOAL_SIZE * meta["extent"]
    assert v[:, 0].max() == pytest.approx(0.5 * size, rel=1e-6)
    assert v[:, 0].min() == pytest.approx(-0.5 * size, rel=1e-6)
    assert v[np.argmax(v[:, 0]), 1] == pytest.approx(0.0, abs=1e-7)
    assert v[:, 2].max() == pytest.approx(0.5 * scene.OBSTACLE_HEIGHT, rel=1e-6)
    _, without = build_commands(bot, _still(bot))  # no goal (e.g. immobilization): no marker
    assert "goal" not in without and "goal" not in without["nodes"]
    _, bad = build_commands(bot, _still(bot), goal=(math.nan, 0.0, 0.0))
    assert "goal" not in bad  # nothing non-finite into the page
    _, short = build_commands(bot, _still(bot), goal=(0.6, 0.4))  # not the outputs: no marker
    assert "goal" not in short


def test_goal_marker_a_sphere_for_a_position():
    fetch = _load("fetch.urdf")
    assert tuple(fetch.output_names[:3]) == ("x [m]", "y [m]", "z [m]")
    goal = (1.0, -0.5, 0.8)[: len(fetch.output_names)]
    commands, meta = build_commands(fetch, _still(fetch), goal=goal)
    assert meta["goal"]["kind"] == "position"
    T = _transforms(commands)["/meshcat/nhplan/world/goal"]
    assert T[:3, 3] == pytest.approx(goal[:3], abs=1e-12)
    geom = _objects(commands)["/meshcat/nhplan/world/goal"]["geometries"][0]
    assert geom["type"] == "SphereGeometry"
    assert geom["radius"] == pytest.approx(0.5 * scene.GOAL_SIZE * meta["extent"])


def _luminance(rgb) -> float:
    """WCAG 2 relative luminance of an sRGB colour (0..1 channels)."""
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgb]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def _contrast(a, b) -> float:
    lo, hi = sorted((_luminance(a), _luminance(b)))
    return (hi + 0.05) / (lo + 0.05)


def _rgb(h: int):
    return ((h >> 16 & 255) / 255, (h >> 8 & 255) / 255, (h & 255) / 255)


def test_paths_and_goal_contrast_with_the_floor_and_differ_from_the_grid():
    floor = (scene.FLOOR_TOP, scene.FLOOR_BOTTOM)
    for colour in (*scene.TRACE_COLORS, scene.GOAL_COLOR):
        # WCAG's 3:1 for graphics against the whole floor gradient
        assert min(_contrast(_rgb(colour), f) for f in floor) >= 3.0, hex(colour)
    for colour in scene.TRACE_COLORS:  # saturated against the grey grid lines ...
        rgb = _rgb(colour)
        assert max(rgb) - min(rgb) >= 0.4
        assert all(max(_rgb(g)) == min(_rgb(g)) for g in scene.GRID_COLORS)
        assert _contrast(rgb, _rgb(scene.GRID_COLORS[1])) >= 1.5  # ... and apart in lightness
    # the grid itself shows on the floor
    assert min(_contrast(_rgb(g), f) for g in scene.GRID_COLORS for f in floor) >= 1.8
    # the old blue on Meshcat's own (blue) floor is below the 3:1 the colours now meet
    meshcat_floor = ((135 / 255, 206 / 255, 250 / 255), (25 / 255, 25 / 255, 112 / 255))
    assert min(_contrast(_rgb(0x1F77B4), f) for f in meshcat_floor) < 3.0


def test_page_sets_the_floor_and_names_the_grid_spacing():
    bot = _load("turtlebot3_burger.urdf")
    commands, meta = build_commands(bot, _still(bot), goal=(0.6, 0.4, 0.7))
    assert meta["floor"] == {"top_color": list(scene.FLOOR_TOP),
                             "bottom_color": list(scene.FLOOR_BOTTOM)}  # fmt: skip
    assert meta["legend"][0]["path_color"] == f"#{scene.TRACE_COLORS[0]:06x}"
    text = render_html(commands, meta, title="t")
    cell = meta["grid"]["cell"]
    assert grid_note(meta) == f"grid {cell:g} m"
    found = re.search(r'<div id="nhplan-grid" class="note">([^<]*)</div>', text)
    assert found and found.group(1) == f"grid {cell:g} m"
    assert grid_note({"grid": {"cell": 0.5}}) == "grid 0.5 m" and grid_note({}) == ""
    assert 'set_property(["Background"], "top_color", meta.floor.top_color)' in text


@pytest.fixture(scope="module")
def turtlebot_run(tmp_path_factory):
    """A short TurtleBot3 plan (published URDF, meshes absent) through the CLI: its folder."""
    from conftest import CONFIGS, absolute_run

    from nhplan.cli import main

    tmp = tmp_path_factory.mktemp("first_hour_page")
    data = absolute_run(CONFIGS / "turtlebot3_plan.yaml",
                        {"steps": 50, "task.inverse": ["dc"], "output.plots": False})  # fmt: skip
    run = tmp / "turtlebot3_plan.yaml"
    run.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp / "out"
    assert main(["run", str(run), "--out", str(out), "-q"]) == 0
    return out, data["task"]["goal"]


def _page_meta(html: str) -> dict:
    import json

    found = re.search(r'<script type="application/json" id="nhplan-meta">(.*?)</script>', html,
                      re.S)  # fmt: skip
    return json.loads(found.group(1))


def test_a_runs_page_marks_the_plans_goal(turtlebot_run):
    out, goal = turtlebot_run
    meta = _page_meta((out / "animation.html").read_text())
    assert meta["goal"]["kind"] == "pose" and meta["goal"]["node"] == "/meshcat/nhplan/world/goal"
    assert meta["goal"]["position"][:2] == pytest.approx([0.6, 0.4], abs=1e-12)
    assert meta["goal"]["heading"] == pytest.approx(math.pi / 2, abs=1e-12)
    assert goal[:2] == [0.6, 0.4]


@pytest.mark.browser
def test_page_in_chromium_goal_floor_legend_and_a_path_that_shows(turtlebot_run, browser):
    from conftest import ARTIFACTS
    from helpers import changed_pixels, open_page, screenshots_hiding

    out, _ = turtlebot_run
    page, left, errors = open_page(browser, out / "animation.html")
    try:
        meta = page.evaluate("nhplan.meta")
        page.evaluate("nhplan.seek(0)")
        x, y, _ = page.evaluate("nhplan.worldPosition('/meshcat/nhplan/world/goal')")
        assert [x, y] == pytest.approx([0.6, 0.4], abs=1e-6)
        grid = page.inner_text("#nhplan-grid")
        assert grid == f"grid {meta['grid']['cell']:g} m"
        bottom = page.evaluate("nhplan.viewer.scene_tree.find(['Background']).object.bottom_color")
        assert bottom == pytest.approx([255 * c for c in scene.FLOOR_BOTTOM], abs=1e-9)
        # the DC path shows on the floor: hiding it changes pixels, which differ from the floor
        # behind them by at least 2:1 in contrast at the median
        import io

        from PIL import Image

        shot, hidden = screenshots_hiding(page, [meta["nodes"]["dc"]["trace"]])
        ARTIFACTS.mkdir(exist_ok=True)
        (ARTIFACTS / "first_hour_page_turtlebot3.png").write_bytes(shot)
        assert changed_pixels(shot, hidden) > 50
        a = np.asarray(Image.open(io.BytesIO(shot)).convert("RGB"), dtype=float) / 255
        b = np.asarray(Image.open(io.BytesIO(hidden)).convert("RGB"), dtype=float) / 255
        moved = np.abs(a - b).sum(axis=2) > 30 / 255
        ratios = [_contrast(p, q) for p, q in zip(a[moved], b[moved], strict=True)]
        assert float(np.median(ratios)) >= 2.0, float(np.median(ratios))
        assert errors == [] and left == []
    finally:
        page.close()
