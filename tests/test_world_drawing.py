"""Polygons, maps and exact footprints in path.png, comparison.png and on the page's floor:
patch vertices, the map's extent and rotation against their closed forms, footprint polygons
at their poses, the page's prism mesh and textured map plane (an inline PNG, decoded back).

The obstacle, map and footprint objects here are small local stand-ins with the attributes the
drawing reads (``kind``, ``vertices``, ``pieces``, ``bounds()``; ``image_rgba()``,
``resolution``, ``origin``; ``footprint.pieces``, ``outline()``, ``radius``)."""

from __future__ import annotations

import base64
import io
import json
import math
import re
import types

import matplotlib.pyplot as plt
import numpy as np
import pytest
from conftest import ROOT
from helpers import unicycle_trajectory
from PIL import Image

import nhplan
from nhplan.endogenous.results import PlanResult
from nhplan.viz import floor, meshcat_export, plots, scene

# an L (CCW, 6 vertices) and its two convex pieces
L_VERTICES = np.array([[0, 0], [2, 0], [2, 0.2], [0.2, 0.2], [0.2, 2], [0, 2]], dtype=float)
L_PIECES = (
    np.array([[0, 0], [2, 0], [2, 0.2], [0, 0.2]], dtype=float),
    np.array([[0, 0.2], [0.2, 0.2], [0.2, 2], [0, 2]], dtype=float),
)


class _Polygon:
    kind = "polygon"

    def __init__(self, vertices, pieces, offset=(0.0, 0.0)):
        self.vertices = np.asarray(vertices, dtype=float) + offset
        self.pieces = tuple(np.asarray(p, dtype=float) + offset for p in pieces)

    def bounds(self):
        return (*self.vertices.min(axis=0), *self.vertices.max(axis=0))


class _Map:
    """Row 0 is the image's top row; the bottom-left pixel sits at ``origin``."""

    def __init__(self, occupied, resolution, origin):
        self.occupied = np.asarray(occupied, dtype=bool)
        self.resolution = resolution
        self.origin = origin

    def image_rgba(self):
        h, w = self.occupied.shape
        img = np.full((h, w, 4), 255, dtype=np.uint8)
        img[self.occupied, :3] = 20
        return img


class _Footprint:
    def __init__(self, pieces):
        self.pieces = tuple(np.asarray(p, dtype=float) for p in pieces)
        self.radius = max(float(np.max(np.hypot(*p.T))) for p in self.pieces)

    def outline(self):
        return [np.array([[-0.3, -0.2], [0.5, -0.2], [0.5, 0.2], [-0.3, 0.2]])]


class _Clearance:
    kind = "obstacle"

    def __init__(self, obstacles, footprint):
        self.obstacles = tuple(obstacles)
        self.footprint = footprint


RECT = _Footprint([[[-0.3, -0.2], [0.5, -0.2], [0.5, 0.2], [-0.3, 0.2]]])

FAKE = types.SimpleNamespace(
    kind="differential_drive",
    state_names=("x [m]", "y [m]", "theta [rad]"),
    control_names=("v [m/s]", "omega [rad/s]"),
    output_names=("x [m]", "y [m]", "theta [rad]"),
    holonomic=False,
    planar_path=lambda Q: np.atleast_2d(Q)[:, :2],
    output_path=lambda Q: None,
    state_markers=lambda: {},
    state_limits=lambda: (np.full(3, -np.inf), np.full(3, np.inf)),
)


def _plan(inverse="dc"):
    traj = unicycle_trajectory()
    return PlanResult(
        converged=True, iterations=4, jacobian_evaluations=5, error=1e-5, lam=np.zeros(6),
        y=traj.q[-1], goal=traj.q[-1], error_history=np.array([1.0, 1e-5]), trajectory=traj,
        inverse=inverse, mode="fixed", reason="converged",
    )  # fmt: skip


def _by_gid(ax, gid):
    return [p for p in ax.patches if p.get_gid() == gid]


def test_polygon_patch_has_its_ccw_vertices_next_to_disc_and_box():
    fig, ax = plt.subplots()
    obstacles = [
        nhplan.Disc([5.0, 0.0], 0.4),
        nhplan.Box([3.0, 1.0], [1.0, 0.5], yaw=0.5),
        _Polygon(L_VERTICES, L_PIECES, offset=(1.0, 2.0)),
    ]
    patches = plots.draw_obstacles(ax, obstacles)
    assert [p.get_gid() for p in patches] == ["obstacle0", "obstacle1", "obstacle2"]
    # matplotlib closes the ring by repeating the first vertex
    xy = patches[2].get_xy()
    np.testing.assert_array_equal(xy[:-1], L_VERTICES + [1.0, 2.0])
    np.testing.assert_array_equal(xy[-1], xy[0])
    assert patches[2].get_fill() and patches[0].radius == 0.4
    c, s = math.cos(0.5), math.sin(0.5)
    np.testing.assert_allclose(patches[1].get_xy()[2], [3 + 0.5 * c - 0.25 * s,
                                                        1 + 0.5 * s + 0.25 * c])  # fmt: skip


@pytest.mark.parametrize("yaw", [0.0, 0.7])
def test_map_image_at_its_closed_form_extent_and_yaw(yaw):
    occ = np.zeros((30, 50), dtype=bool)
    occ[0, 0] = True  # the top-left cell
    world_map = _Map(occ, 0.05, (-1.0, 2.0, yaw))
    fig, ax = plt.subplots()
    (line,) = ax.plot([0, 1], [0, 1])
    image = plots.draw_map(ax, world_map)
    assert image.get_gid() == "map" and image.get_zorder() < line.get_zorder()
    np.testing.assert_allclose(image.get_extent(), [-1.0, -1.0 + 50 * 0.05, 2.0, 2.0 + 30 * 0.05])
    to_data = image.get_transform() - ax.transData  # the image's frame -> data coordinates
    c, s = math.cos(yaw), math.sin(yaw)
    for local, world in (((-1.0, 2.0), (-1.0, 2.0)),  # the origin stays
                         ((1.5, 2.0), (-1.0 + 2.5 * c, 2.0 + 2.5 * s)),
                         ((-1.0, 3.5), (-1.0 - 1.5 * s, 2.0 + 1.5 * c))):  # fmt: skip
        np.testing.assert_allclose(to_data.transform([local])[0], world, atol=1e-12)
    np.testing.assert_allclose(floor.map_corners(world_map)[2],
                               [-1 + 2.5 * c - 1.5 * s, 2 + 2.5 * s + 1.5 * c])  # fmt: skip
    img = image.get_array()
    assert img[0, 0, 0] == 20 and img[-1, -1, 0] == 255  # row 0 drawn at the top (origin=upper)
    assert image.origin == "upper"


def test_large_map_image_is_reduced_keeping_a_thin_wall():
    occ = np.zeros((5000, 3000), dtype=bool)
    occ[:, 1234] = True  # a wall one cell thick
    rgba = _Map(occ, 0.05, (0, 0, 0)).image_rgba()
    small = floor.reduced_image(rgba, 2048)
    assert small.shape == (math.ceil(5000 / 3), 1000, 4)  # a whole factor 3: 5000 -> 1667
    assert np.all(small[:, 1234 // 3, 0] == 20) and np.all(small[:, 0, 0] == 255)
    np.testing.assert_array_equal(floor.reduced_image(rgba[:100, :100], 2048), rgba[:100, :100])


def test_exact_footprint_drawn_at_the_poses():
    Q = np.array([[0, 0, 0], [1, 0.5, 0.3], [2, 1, 1.2], [3, 0, -2.0], [4, 4, math.pi]], float)
    fig, ax = plt.subplots()
    con = _Clearance([_Polygon(L_VERTICES, L_PIECES, offset=(6, 6))], RECT)
    patches = plots.draw_footprints(ax, con, Q, count=5)
    assert len(patches) == 5 and {p.get_gid() for p in patches} == {"footprint"}
    v = RECT.outline()[0]
    for patch, q in zip(patches, Q, strict=True):
        c, s = math.cos(q[2]), math.sin(q[2])
        want = v @ np.array([[c, -s], [s, c]]).T + q[:2]  # R(theta) v + p
        np.testing.assert_allclose(patch.get_xy()[:-1], want, atol=1e-12)
        assert not patch.get_fill()
    # without outline(): the convex pieces themselves
    bare = types.SimpleNamespace(pieces=L_PIECES, radius=2.0)
    patches = plots.draw_footprints(ax, _Clearance([], bare), Q[1:2], count=1)
    c, s = math.cos(0.3), math.sin(0.3)
    want = L_PIECES[1] @ np.array([[c, -s], [s, c]]).T + [1, 0.5]
    np.testing.assert_allclose(patches[1].get_xy()[:-1], want, atol=1e-12)


def test_path_and_comparison_draw_polygon_map_and_footprint(tmp_path):
    world_map = _Map(np.eye(40, dtype=bool), 0.1, (-1.0, -1.0, 0.0))  # 4 x 4 m
    con = _Clearance([_Polygon(L_VERTICES, L_PIECES, offset=(0.5, 1.5))], RECT)
    files = plots.write_plan_plots(tmp_path, FAKE, _plan(), constraints=[con],
                                   world_map=world_map)  # fmt: skip
    assert "path.png" in files and Image.open(tmp_path / "path.png").size[0] > 300
    fig = plots.plan_path(FAKE, _plan(), constraints=[con], world_map=world_map)
    (ax,) = fig.axes
    assert [im.get_gid() for im in ax.images] == ["map"]
    assert len(_by_gid(ax, "obstacle0")) == 1 and len(_by_gid(ax, "footprint")) == 5
    # a map not much larger than the path: all of it in view
    x0, x1 = ax.get_xlim()
    assert x0 <= -1.0 and x1 >= 3.0
    cmp = plots.compare_plans(FAKE, [_plan("dc"), _plan("pinv")], constraints=[con],
                              world_map=world_map)  # fmt: skip
    for top in cmp.axes[:2]:
        assert [im.get_gid() for im in top.images] == ["map"]
        assert {p.get_gid() for p in top.patches} == {"obstacle0", "footprint"}
    plots.save(cmp, tmp_path / "comparison.png")
    assert (tmp_path / "comparison.png").stat().st_size > 5000


def test_large_map_does_not_shrink_the_path_to_a_dot():
    """A 400 m map and a far obstacle: the view is the path plus a few footprint widths, and
    the obstacle near the path (cut to the window) but not the far one."""
    world_map = _Map(np.zeros((4000, 4000), dtype=bool), 0.1, (-200.0, -200.0, 0.0))
    near = _Polygon(L_VERTICES, L_PIECES, offset=(0.5, 1.2))
    far = _Polygon(L_VERTICES, L_PIECES, offset=(150.0, 150.0))
    con = _Clearance([near, far], RECT)
    fig = plots.plan_path(FAKE, _plan(), constraints=[con], world_map=world_map)
    (ax,) = fig.axes
    fig.canvas.draw()  # the aspect is applied on drawing
    path = unicycle_trajectory().q[:, :2]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 <= path[:, 0].min() and x1 >= path[:, 0].max()
    assert y0 <= path[:, 1].min() and y1 >= near.bounds()[3]
    assert max(x1 - x0, y1 - y0) < 20.0
    # only what is in view is drawn: the near obstacle, not the far one (a map's many cells)
    assert len(_by_gid(ax, "obstacle0")) == 1 and not _by_gid(ax, "obstacle1")
    # the window: closed form of floor.view_limits
    s = max(np.ptp(path[:, 0]), np.ptp(path[:, 1]), 2 * RECT.radius, 1.0)
    m = max(3 * RECT.radius, 0.1 * s)
    got = floor.view_limits(path, [near.bounds(), far.bounds()], (-200, -200, 200, 200),
                            RECT.radius)  # fmt: skip
    want = [path[:, 0].min() - m, path[:, 0].max() + m, path[:, 1].min() - m,
            max(path[:, 1].max() + m, near.bounds()[3])]  # fmt: skip
    np.testing.assert_allclose(got, want, atol=1e-12)
    # a small world, no map: None (the axes' autoscale, as before)
    assert floor.view_limits(path, [near.bounds()], None, RECT.radius) is None


def test_frame_offset_labels_the_axes():
    con = _Clearance([_Polygon(L_VERTICES, L_PIECES)], RECT)
    fig = plots.plan_path(FAKE, _plan(), constraints=[con], frame_offset=(4.5e9, -12.25))
    (ax,) = fig.axes
    assert ax.get_xlabel() == "x - 4500000000 [m]" and ax.get_ylabel() == "y - -12.25 [m]"
    fig = plots.plan_path(FAKE, _plan(), constraints=[con], frame_offset=(0.0, 0.0))
    assert fig.axes[0].get_xlabel() == "x [m]"


# -- the page -------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pioneer():
    return nhplan.load_system(str(ROOT / "urdf" / "pioneer2dx.urdf"), kind="differential_drive")


def _motion(system):
    t = np.linspace(0, 1, 5)
    q = np.column_stack([t, 0 * t, 0 * t])
    return meshcat_export.motions_from_trajectories(
        system, {"dc": nhplan.Trajectory(t=t, q=q, u=np.zeros((5, 2)))}
    )


def _array(attr, dtype, rows):
    return np.frombuffer(attr["array"].data, dtype=dtype).reshape(rows, -1, order="F").T


def test_page_has_polygon_prism_on_the_floor(pioneer):
    polygon = _Polygon(L_VERTICES, L_PIECES, offset=(1.0, -1.0))
    obstacles = [nhplan.Disc([1.5, 0.0], 0.4), polygon]
    cmds, meta = meshcat_export.build_commands(pioneer, _motion(pioneer), obstacles=obstacles)
    assert meta["nodes"]["world"] == ["/meshcat/nhplan/world/obstacle000",
                                      "/meshcat/nhplan/world/obstacle001"]  # fmt: skip
    obj = next(c for c in cmds if c["type"] == "set_object"
               and c["path"] == "/meshcat/nhplan/world/obstacle001")  # fmt: skip
    geo = obj["object"]["geometries"][0]
    assert geo["type"] == "BufferGeometry"
    attrs = geo["data"]["attributes"]
    pos = _array(attrs["position"], np.float32, 3)
    normal = _array(attrs["normal"], np.float32, 3)
    faces = _array(geo["data"]["index"], np.uint32, 3)
    assert len(pos) == 4 + 4 + 4 * 6 and len(normal) == len(pos)  # top pieces + 4 per edge
    assert len(faces) == 2 + 2 + 2 * 6 and faces.max() == len(pos) - 1
    h = meshcat_export.OBSTACLE_HEIGHT
    assert np.all((pos[:, 2] == 0.0) | (pos[:, 2] == np.float32(h)))  # from the floor to h
    assert np.count_nonzero(pos[:, 2] == 0.0) == 2 * 6  # the sides' bottom edges
    top = pos[:8]
    np.testing.assert_allclose(top[:, 2], h)
    np.testing.assert_allclose(top[:4, :2], L_PIECES[0] + [1, -1], atol=1e-6)
    np.testing.assert_allclose(normal[:8], np.tile([0, 0, 1], (8, 1)))
    # the top triangles cover the polygon's area exactly (shoelace: 2*0.2 + 0.2*1.8)
    tri = top[faces[:4]][:, :, :2]
    u, w = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = 0.5 * (u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])
    assert np.all(area > 0) and area.sum() == pytest.approx(0.4 + 0.36, abs=1e-6)
    # each side's normal is horizontal and points out of the polygon
    sides = pos[8:].reshape(6, 4, 3)
    mid = sides[:, :2, :2].mean(axis=1)
    outward = mid + 0.01 * normal[8::4, :2]
    from matplotlib.path import Path as MPath

    assert not MPath(L_VERTICES + [1, -1]).contains_points(outward).any()
    assert MPath(L_VERTICES + [1, -1]).contains_points(mid - 0.01 * normal[8::4, :2]).all()
    tf = next(c for c in cmds if c["type"] == "set_transform"
              and c["path"] == "/meshcat/nhplan/world/obstacle001")  # fmt: skip
    np.testing.assert_allclose(np.array(tf["matrix"]).reshape(4, 4), np.eye(4))


def _png_of(url: str) -> np.ndarray:
    assert url.startswith("data:image/png;base64,")
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))))


def test_page_has_the_map_as_an_inline_texture_on_the_floor(pioneer, tmp_path):
    occ = np.zeros((20, 30), dtype=bool)
    occ[2:5, 3:9] = True
    occ[10:, 20:] = np.random.default_rng(1).random((10, 10)) > 0.5  # a PNG over 1 kB: a blob
    yaw = 0.4
    world_map = _Map(occ, 0.1, (-1.0, -0.5, yaw))
    cmds, meta = meshcat_export.build_commands(pioneer, _motion(pioneer), world_map=world_map)
    assert meta["nodes"]["world"] == ["/meshcat/nhplan/world/map"]
    obj = next(c for c in cmds if c["type"] == "set_object"
               and c["path"] == "/meshcat/nhplan/world/map")["object"]  # fmt: skip
    geo = obj["geometries"][0]
    assert geo["type"] == "PlaneGeometry" and (geo["width"], geo["height"]) == (3.0, 2.0)
    (material,) = obj["materials"]
    (texture,) = obj["textures"]
    (image,) = obj["images"]
    assert material["type"] == "MeshBasicMaterial" and material["map"] == texture["uuid"]
    assert texture["image"] == image["uuid"]
    np.testing.assert_array_equal(_png_of(image["url"]), world_map.image_rgba())
    tf = next(c for c in cmds if c["type"] == "set_transform"
              and c["path"] == "/meshcat/nhplan/world/map")  # fmt: skip
    T = np.array(tf["matrix"]).reshape(4, 4).T
    c, s = math.cos(yaw), math.sin(yaw)
    centre = np.array([-1.0, -0.5]) + [1.5 * c - 1.0 * s, 1.5 * s + 1.0 * c]
    np.testing.assert_allclose(T[:2, 3], centre, atol=1e-12)
    assert T[2, 3] == scene.MAP_Z and abs(T[2, 3]) < 0.01  # on the floor
    np.testing.assert_allclose(T[:2, 0], [c, s], atol=1e-12)
    # the plane's corner (-w/2, -h/2) lands on the map's origin
    np.testing.assert_allclose((T @ [-1.5, -1.0, 0, 1])[:2], [-1.0, -0.5], atol=1e-12)
    # the self-contained page carries the texture (no request): decode it back from the page
    html_path = tmp_path / "animation.html"
    meshcat_export.write_animation(html_path, pioneer, _motion(pioneer), "t", world_map=world_map)
    assert _texture_in_page(html_path.read_text()) == image["url"]


def _texture_in_page(text: str) -> str:
    """The map's image URL as the page holds it: inline in a command or one of its shared
    blobs (each msgpack, base64)."""
    import umsgpack

    def strings(value):
        if isinstance(value, dict):
            value = list(value.values())
        if isinstance(value, list | tuple):
            return [s for v in value for s in strings(v)]
        return [value] if isinstance(value, str) else []

    def field(name):
        pattern = f'<script type="application/json" id="nhplan-{name}">(.*?)</script>'
        return json.loads(re.search(pattern, text).group(1))

    packed = field("commands") + field("blobs")["blobs"]
    found = [s for b in packed for s in strings(umsgpack.unpackb(base64.b64decode(b)))]
    urls = [s for s in found if s.startswith("data:image/png")]
    assert len(urls) == 1, "one PNG texture in the page"
    return urls[0]


def test_huge_map_frames_the_motion_not_the_map(pioneer):
    world_map = _Map(np.zeros((2000, 2000), dtype=bool), 0.5, (-500.0, -500.0, 0.0))
    _, meta = meshcat_export.build_commands(pioneer, _motion(pioneer), world_map=world_map)
    assert meta["extent"] < 20.0
    # a map a few times the motion's size (1 m): all of it, 3.5 x 3 m
    small = _Map(np.zeros((30, 35), dtype=bool), 0.1, (-1.0, -1.2, 0.0))
    _, meta = meshcat_export.build_commands(pioneer, _motion(pioneer), world_map=small)
    assert meta["extent"] == pytest.approx(3.5)
    np.testing.assert_allclose(meta["centre"][:2], [0.75, 0.3])


def test_run_passes_the_map_and_frame_offset_to_the_drawing(monkeypatch):
    """``nhplan.run.world_drawing``: nothing for a run without a map or offset; the map loaded
    from ``config.map`` and shifted into the plan's frame, and the offset for the labels."""
    import sys

    from nhplan import run

    loaded = []

    class _Shiftable(_Map):
        def shifted(self, offset):
            x, y, yaw = self.origin
            return _Map(self.occupied, self.resolution, (x - offset[0], y - offset[1], yaw))

    def load_map(path):
        loaded.append(path)
        return _Shiftable(np.zeros((4, 4), dtype=bool), 0.5, (1e6 + 1.0, 2.0, 0.0))

    fake = types.ModuleType("nhplan.geometry.occupancy")
    fake.load_map = load_map
    monkeypatch.setitem(sys.modules, "nhplan.geometry.occupancy", fake)
    if "nhplan.geometry" not in sys.modules:
        monkeypatch.setitem(sys.modules, "nhplan.geometry", types.ModuleType("nhplan.geometry"))
    assert run.world_drawing(types.SimpleNamespace()) == {}
    assert run.world_drawing(types.SimpleNamespace(map=None, frame_offset=(0.0, 0.0))) == {}
    world = run.world_drawing(types.SimpleNamespace(map="/m/floor.yaml", frame_offset=(1e6, 0)))
    assert loaded == ["/m/floor.yaml"] and world["frame_offset"] == (1e6, 0.0)
    assert world["world_map"].origin == (1.0, 2.0, 0.0)
