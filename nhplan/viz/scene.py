r"""What the Meshcat page draws: the robot's links, the floor grid, obstacles, paths and the
motion tracks, as meshcat's own lowered commands.

The scene is described with meshcat's command objects (``SetObject``, ``SetTransform``,
``SetAnimation``) recorded by a stand-in window (:func:`nhplan.viz.meshcat_import.
recording_viewer`), each lowered exactly as meshcat's server would send it;
:mod:`nhplan.viz.page` packs them into the offline page.

Scene layout (paths under ``/meshcat/nhplan/<label>/``, one ``<label>`` per motion, e.g.
``dc`` and ``pinv``):

* ``robot/gNNN`` -- one animated node per visual geometry of the URDF (Pinocchio's visual
  model, meshes included), carrying the geometry's world placement ``oMg`` at each sample;
  the geometry itself (with its mesh scale) is its child;
* ``base`` -- an animated node at the frame ``system.display_frame()`` names (the root joint
  of a mobile robot, the output frame of a fixed-base arm), with a small triad;
* ``markers`` -- for a rolling body (``system.rolling_markers``: the ball), small spheres on
  its surface that roll with it;
* ``trace`` -- the tracked frame's path (on the floor for a mobile robot).

With obstacles (docs/constraints.md), ``/meshcat/nhplan/world/obstacleNNN`` holds one flat
shape per ``world.obstacles`` entry lying on the floor: a thin cylinder for a disc, a thin box
for a box (:func:`add_obstacles`); ``meta["nodes"]["world"]`` lists them. A plan's goal is
marked at ``/meshcat/nhplan/world/goal`` (:func:`goal_marker`, ``meta["nodes"]["goal"]``).
Links whose meshes are missing are drawn from stand-ins (:mod:`nhplan.viz.stand_ins`,
``meta["substituted"]``). The page's light floor (``meta["floor"]``, :data:`FLOOR_TOP`,
:data:`FLOOR_BOTTOM`) is what the path colours :data:`TRACE_COLORS` contrast with.

The base pose over time comes from the system's ``pin_configuration(q)`` for each sample of
``trajectory.q``; Pinocchio's forward kinematics gives every geometry's placement.
A second motion is drawn translucent in another colour. The floor grid is Meshcat's ``/Grid``
scaled and moved under the motion (:func:`floor_grid`); the page sets it from ``meta["grid"]``.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass

import numpy as np

from . import floor
from .meshcat_import import import_meshcat, recording_viewer
from .stand_ins import visual_model

log = logging.getLogger(__name__)

#: colours (RGBA) of the motions, in order; the first is drawn in the URDF's own colours.
MOTION_COLORS = ((None, 1.0), ((0.85, 0.35, 0.1, 0.45), 0.45), ((0.1, 0.4, 0.85, 0.45), 0.45))
TRACE_COLORS = (0x0050D0, 0xC0161B, 0x0B7B0B, 0x6A2C9E)
#: the same colours in words, for the page's legend
MOTION_COLOR_NAMES = ("the URDF's colours", "translucent orange", "translucent blue")
TRACE_COLOR_NAMES = ("blue", "red", "green", "purple")
#: the page's background (Meshcat's ``/Background`` gradient, top and bottom of the view), which
#: is the floor the grid and the paths lie on: light grey, so the paths' colours (each at least
#: 3:1 in contrast against both ends) and the URDF's colours show
FLOOR_TOP, FLOOR_BOTTOM = (0.94, 0.95, 0.96), (0.78, 0.80, 0.83)
#: the floor grid's line colours (three.js ``GridHelper``'s defaults: centre lines, cells)
GRID_COLORS = (0x444444, 0x888888)
#: the goal marker: colour, and size as a fraction of the view's extent
GOAL_COLOR = 0x202020
GOAL_SIZE = 0.08
#: Meshcat's floor grid: ``THREE.GridHelper(20, 40)``, 20 m wide in 40 cells
_GRID_SIZE, _GRID_CELLS = 20.0, 40
#: the round cell sizes [m] the floor grid chooses from
NICE_CELLS = (0.01, 0.02, 0.025, 0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0)
#: thickness [m] and colour of the obstacles drawn on the floor
OBSTACLE_HEIGHT = 0.02
OBSTACLE_COLOR = 0x8C8C8C
#: height [m] of a map's image (just under the floor grid, which stays visible) and its largest
#: side [pixels] on the page (WebGL's textures are bounded)
MAP_Z = -0.001
MAP_MAX_SIDE = 4096
#: the rolling body's markers: directions from its centre and colours
_MARKER_DIRS = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
_MARKER_COLORS = (0xFF0000, 0xFFFF00, 0x00AA00, 0x00FFFF, 0x0000FF, 0xFF00FF)


@dataclass(frozen=True)
class Motion:
    """One motion to play: a label, sample times ``t`` [s] and Pinocchio configurations."""

    label: str
    t: np.ndarray
    q_pin: np.ndarray
    extra_traces: tuple[np.ndarray, ...] = ()  # more (N, 3) paths to draw thin (e.g. over theta)
    name: str = ""  # the page's legend: what the label stands for, e.g. "J#DC (dynamically ...)"
    summary: str = ""  # the page's legend: how it ended, e.g. "final error 9.9e-05 (converged)"


@dataclass(frozen=True)
class _Rig:
    """The robot as drawn: its Pinocchio models and workspaces and what the scene tracks.

    Attributes:
        model: the Pinocchio model; ``data`` its workspace.
        vmodel: the visual geometry model (substitutes included); ``gdata`` its workspace.
        mobile: whether the robot has a mobile root (not ``"fixed"``).
        track: ``(kind, id)`` of the frame ``system.display_frame()`` names.
        radius: the rolling body's sphere radius [m] (markers drawn), else None.
    """

    model: object
    vmodel: object
    data: object
    gdata: object
    mobile: bool
    track: tuple[str, int]
    radius: float | None


def _homogeneous(M) -> np.ndarray:
    return np.asarray(M.homogeneous, dtype=float)


def _ball_radius(visual_model) -> float | None:
    try:
        import coal
    except ImportError:  # pragma: no cover - older pinocchio wheels
        import hppfcl as coal
    for g in visual_model.geometryObjects:
        if isinstance(g.geometry, coal.Sphere):
            return float(g.geometry.radius)
    return None


def floor_grid(centre, extent: float) -> dict:
    """Meshcat's floor grid under the motion at its scale: 40 cells of a round size [m] (the
    smallest of :data:`NICE_CELLS` for a grid 1.5 times the motion's ``extent``), centred on
    the motion's ``centre`` snapped to the cells, on the floor ``z = 0``.

    Returns:
        ``{"cell", "size", "scale", "position"}``: the cell and grid size [m], the scale of
        Meshcat's 20 m ``/Grid`` and its position (set by the page).
    """
    want = 1.5 * float(extent) / _GRID_CELLS
    cell = next((c for c in NICE_CELLS if c >= want), NICE_CELLS[-1])
    size = cell * _GRID_CELLS
    x, y = (round(float(v) / cell) * cell for v in centre[:2])
    return {"cell": cell, "size": size, "scale": size / _GRID_SIZE, "position": [x, y, 0.0]}


def _legend(k: int, motion: Motion) -> dict:
    """One entry of the page's legend: label, name, how it ended, and its colours."""
    body, _ = MOTION_COLORS[min(k, len(MOTION_COLORS) - 1)]
    trace = TRACE_COLORS[k % len(TRACE_COLORS)]
    return {
        "label": motion.label,
        "name": motion.name or motion.label,
        "summary": motion.summary,
        "path_color": f"#{trace:06x}",
        "path_color_name": TRACE_COLOR_NAMES[k % len(TRACE_COLOR_NAMES)],
        "body_color": None
        if body is None
        else "rgba({:.0f}, {:.0f}, {:.0f}, {:.2f})".format(*(255 * c for c in body[:3]), body[3]),
        "body_color_name": MOTION_COLOR_NAMES[min(k, len(MOTION_COLOR_NAMES) - 1)],
    }


def add_obstacles(vis, obstacles) -> tuple[list[str], np.ndarray]:
    """Flat shapes on the floor for :class:`~nhplan.constraints.Disc` / ``Box`` / ``Polygon``
    obstacles: a cylinder of height :data:`OBSTACLE_HEIGHT` (meshcat's cylinders stand along
    their ``y`` axis, turned up to ``z``), a box of that height turned by its yaw, or a prism
    of that height on the polygon (its convex ``pieces`` on top, its outline's edges as sides,
    :func:`nhplan.viz.floor.prism`).

    Returns:
        The node paths (``/meshcat/nhplan/world/obstacleNNN``) and the ``(k, 3)`` points the
        camera should frame.
    """
    import meshcat.geometry as mg

    nodes, points = [], []
    h = OBSTACLE_HEIGHT
    for i, ob in enumerate(obstacles):
        node = f"nhplan/world/obstacle{i:03d}"
        T = np.eye(4)
        material = mg.MeshLambertMaterial(color=OBSTACLE_COLOR, opacity=0.85)
        if ob.kind == "disc":
            T[:2, 3] = ob.center
            T[2, 3] = 0.5 * h
            geometry = mg.Cylinder(h, ob.radius)
            T[:3, :3] = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # y up -> z up
            r = ob.radius
            points.extend([[*(ob.center + [dx, dy]), 0.0] for dx in (-r, r) for dy in (-r, r)])
        elif ob.kind == "box":
            T[:2, 3] = ob.center
            T[2, 3] = 0.5 * h
            geometry = mg.Box([float(ob.size[0]), float(ob.size[1]), h])
            c, s = np.cos(ob.yaw), np.sin(ob.yaw)
            T[:2, :2] = [[c, -s], [s, c]]
            points.extend([x, y, 0.0] for x, y in floor.outline(ob))
        else:  # a polygon: its vertices in the world, T the identity
            ring = floor.outline(ob)
            geometry = _flat_mesh(*floor.prism(ob.pieces, ring, h))
            points.extend([x, y, 0.0] for x, y in ring)
        vis[node].set_object(geometry, material)
        vis[node].set_transform(T)
        nodes.append(f"/meshcat/{node}")
    return nodes, np.array(points, dtype=float).reshape(-1, 3)


def _flat_mesh(vertices, faces, normals):
    """A meshcat geometry of triangles with their own normals (``TriangularMeshGeometry``
    sends none, and three.js would light the faces black)."""
    import meshcat.geometry as mg

    class FlatMesh(mg.TriangularMeshGeometry):
        def lower(self, object_data):
            data = super().lower(object_data)
            data["data"]["attributes"]["normal"] = mg.pack_numpy_array(self.normals.T)
            return data

    mesh = FlatMesh(vertices, faces)
    mesh.normals = np.asarray(normals, dtype=np.float32)
    return mesh


def add_map(vis, world_map) -> tuple[str, np.ndarray]:
    """A map's image as a textured plane on the floor (``/meshcat/nhplan/world/map``): three.js'
    ``PlaneGeometry`` of the map's size, centred on it and turned by its yaw, just under the
    floor grid (``z`` = :data:`MAP_Z`), in an unlit material whose texture is the image as an
    inline PNG (``data:image/png;base64,...``; the page fetches nothing), reduced to at most
    :data:`MAP_MAX_SIDE` pixels a side (the darkest pixel of each block kept).

    Returns:
        The node path and the map's four corners ``(4, 3)`` on the floor.
    """
    import io

    import meshcat.geometry as mg
    from PIL import Image

    rgba = np.asarray(world_map.image_rgba(), dtype=np.uint8)
    x0, x1, y0, y1 = floor.map_extent(world_map, rgba.shape[:2])
    corners = floor.map_corners(world_map, rgba.shape[:2])
    buffer = io.BytesIO()
    Image.fromarray(floor.reduced_image(rgba, MAP_MAX_SIDE), "RGBA").save(buffer, "PNG")
    texture = mg.ImageTexture(mg.PngImage(buffer.getvalue()), magFilter=1003, minFilter=1006)

    class Plane(mg.Geometry):
        def lower(self, object_data):
            return {"uuid": self.uuid, "type": "PlaneGeometry", "width": x1 - x0,
                    "height": y1 - y0, "widthSegments": 1, "heightSegments": 1}  # fmt: skip

    T = np.eye(4)
    c, s = np.cos(floor.map_yaw(world_map)), np.sin(floor.map_yaw(world_map))
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = corners.mean(axis=0)
    T[2, 3] = MAP_Z
    node = "nhplan/world/map"
    vis[node].set_object(Plane(), mg.MeshBasicMaterial(map=texture))
    vis[node].set_transform(T)
    return f"/meshcat/{node}", np.column_stack([corners, np.zeros(4)])


def goal_marker(vis, output_names, goal, extent: float) -> dict | None:
    """A marker at a plan's ``goal`` under ``/meshcat/nhplan/world/goal``, in
    :data:`GOAL_COLOR`, sized :data:`GOAL_SIZE` times the view's ``extent`` [m]: a flat arrow
    on the floor centred on ``(x, y)`` and pointing along the heading for a base pose (outputs
    ``x, y`` and a heading in radians), a sphere at ``(x, y, z)`` (``z = 0`` without one) for a
    position. Nothing for other outputs.

    Returns:
        ``{"node", "kind" ("pose" or "position"), "position", "heading" (pose only), "size"}``
        or None.
    """
    import meshcat.geometry as mg

    names = tuple(output_names)
    goal = [float(v) for v in (goal if goal is not None else ())]
    if (
        len(goal) < 2
        or names[:2] != ("x [m]", "y [m]")
        or len(goal) != len(names)
        or not all(np.isfinite(goal))
    ):
        return None
    size = GOAL_SIZE * float(extent)
    node = "nhplan/world/goal"
    material = mg.MeshLambertMaterial(color=GOAL_COLOR)
    T = np.eye(4)
    if len(names) >= 3 and names[2].endswith("[rad]"):
        pieces, ring = _arrow(size)
        vis[node].set_object(_flat_mesh(*floor.prism(pieces, ring, 0.5 * OBSTACLE_HEIGHT)),
                             material)  # fmt: skip
        c, s = np.cos(goal[2]), np.sin(goal[2])
        T[:2, :2] = [[c, -s], [s, c]]
        T[:3, 3] = [goal[0], goal[1], 0.003]  # just over the paths
        info = {"kind": "pose", "position": T[:3, 3].tolist(), "heading": goal[2]}
    else:
        vis[node].set_object(mg.Sphere(0.5 * size), material)
        T[:3, 3] = goal[:3] if len(goal) >= 3 and names[2] == "z [m]" else [*goal[:2], 0.0]
        info = {"kind": "position", "position": T[:3, 3].tolist()}
    vis[node].set_transform(T)
    return {"node": f"/meshcat/{node}", **info, "size": size}


def _arrow(length: float) -> tuple[list[np.ndarray], np.ndarray]:
    """A flat arrow along ``+x`` centred on the origin, ``length`` [m] tip to tail: a shaft
    (width ``length / 4``) and a head (width ``0.6 length``, ``0.4 length`` long) as two convex
    CCW pieces, and its CCW outline."""
    a, w, h = 0.5 * length, 0.125 * length, 0.3 * length
    neck = a - 0.4 * length
    shaft = np.array([[-a, -w], [neck, -w], [neck, w], [-a, w]])
    head = np.array([[neck, -h], [a, 0.0], [neck, h]])
    ring = np.array([[-a, -w], [neck, -w], [neck, -h], [a, 0.0], [neck, h], [neck, w], [-a, w]])
    return [shaft, head], ring


def _rig(system) -> tuple[_Rig, dict]:
    """The robot of ``system`` as drawn, and the links drawn from substitutes."""
    import pinocchio as pin

    robot = system.robot
    model = robot.model
    vmodel, substituted = visual_model(robot)
    data = model.createData()
    gdata = pin.GeometryData(vmodel)
    radius = _ball_radius(vmodel) if system.rolling_markers else None
    rig = _Rig(model, vmodel, data, gdata, robot.root != "fixed", system.display_frame(), radius)
    return rig, substituted


def _add_geometries(vis, rig: _Rig, root: str, color) -> list[str]:
    """Every visual geometry under ``<root>/robot/gNNN``, in ``color`` (None: the URDF's own),
    with its mesh scale; returns the node paths (without ``/meshcat/``)."""
    import pinocchio as pin

    from .meshcat_import import pinocchio_meshcat_visualizer

    # reuse Pinocchio's converter (primitives, STL, DAE with textures inlined)
    pviz = pinocchio_meshcat_visualizer()(rig.model, None, rig.vmodel)
    pviz.viewer = vis
    geom_nodes = []
    for gi, g in enumerate(rig.vmodel.geometryObjects):
        node = f"{root}/robot/g{gi:03d}"
        pviz.viewerVisualGroupName = node
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pviz.loadViewerGeometryObject(g, pin.GeometryType.VISUAL, color)
        scale = np.eye(4)
        scale[:3, :3] = np.diag(np.asarray(g.meshScale, dtype=float))
        vis[node][g.name].set_transform(scale)
        geom_nodes.append(node)
    return geom_nodes


def _add_markers(vis, root: str, radius: float, opacity: float) -> str:
    """Small spheres on the rolling body's surface under ``<root>/markers``; returns the node."""
    import meshcat.geometry as mg

    marker_node = f"{root}/markers"
    dirs = np.array(_MARKER_DIRS)
    for j, (d, c) in enumerate(zip(dirs, _MARKER_COLORS, strict=True)):
        T = np.eye(4)
        T[:3, 3] = d * radius
        vis[f"{marker_node}/m{j}"].set_object(
            mg.Sphere(0.18 * radius), mg.MeshLambertMaterial(color=c, opacity=opacity)
        )
        vis[f"{marker_node}/m{j}"].set_transform(T)
    return marker_node


def quaternions(R: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(N, 4)`` as ``[x, y, z, w]`` (three.js' order), ``w >= 0``, of the
    rotation matrices ``R`` ``(N, 3, 3)``: Shepperd's method, the largest of the four
    candidates per matrix (no eigen-decomposition per key, as ``meshcat.transformations``
    does; equal to it to rounding)."""
    R = np.asarray(R, dtype=float)
    tr = R[:, 0, 0] + R[:, 1, 1] + R[:, 2, 2]
    diag = np.stack([R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]], axis=1)
    q = np.zeros((len(R), 4))
    pick = np.argmax(np.column_stack([tr, diag]), axis=1)
    for case in range(4):
        m = pick == case
        if not np.any(m):
            continue
        r = R[m]
        if case == 0:  # w the largest
            s = 2.0 * np.sqrt(1.0 + tr[m])
            q[m] = np.column_stack([(r[:, 2, 1] - r[:, 1, 2]) / s, (r[:, 0, 2] - r[:, 2, 0]) / s,
                                    (r[:, 1, 0] - r[:, 0, 1]) / s, 0.25 * s])  # fmt: skip
            continue
        i = case - 1
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(np.maximum(1.0 + r[:, i, i] - r[:, j, j] - r[:, k, k], 0.0))
        v = np.zeros((len(r), 4))
        v[:, i] = 0.25 * s
        v[:, j] = (r[:, j, i] + r[:, i, j]) / s
        v[:, k] = (r[:, k, i] + r[:, i, k]) / s
        v[:, 3] = (r[:, k, j] - r[:, j, k]) / s
        q[m] = v
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0.0] *= -1.0
    return q


def _clip(times: list[float], T: np.ndarray):
    """The animation clip of one node: its positions and quaternions at ``times`` [s] from
    its poses ``T`` ``(N, 4, 4)``, built in one go (``AnimationClip.set_property`` inserts
    key by key, quadratic in the keys)."""
    from meshcat.animation import AnimationClip, AnimationTrack

    position = AnimationTrack("position", "vector3", list(times), T[:, :3, 3].tolist())
    rotation = AnimationTrack("quaternion", "quaternion", list(times),
                              quaternions(T[:, :3, :3]).tolist())  # fmt: skip
    return AnimationClip(tracks={"position": position, "quaternion": rotation}, fps=1)


def _track(rig: _Rig, motion: Motion, root: str, geom_nodes: list[str], marker_node):
    """The motion's animation tracks: every geometry, the base and the markers at each sample.

    Returns:
        ``(clips, base_path, points)``: ``{node: AnimationClip}``, the ``(N, 3)`` path of the
        tracked frame [m] and the geometries' positions at the first and last sample (which
        frame the camera, too).
    """
    import pinocchio as pin

    model, data, vmodel, gdata = rig.model, rig.data, rig.vmodel, rig.gdata
    track_kind, track_id = rig.track
    points: list = []
    t = np.asarray(motion.t, dtype=float)
    qs = np.asarray(motion.q_pin, dtype=float)
    nodes = [*geom_nodes, f"{root}/base"] + ([marker_node] if marker_node is not None else [])
    poses = np.zeros((len(nodes), len(t), 4, 4))
    for i, q in enumerate(qs):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.updateGeometryPlacements(model, data, vmodel, gdata)
        for gi in range(len(geom_nodes)):
            poses[gi, i] = _homogeneous(gdata.oMg[gi])
        tracked = data.oMi[track_id] if track_kind == "joint" else data.oMf[track_id]
        poses[len(geom_nodes), i] = _homogeneous(tracked)
        if marker_node is not None:
            poses[-1, i] = _homogeneous(data.oMi[1])
        if i == 0 or i == len(t) - 1:  # the robot's own extent frames the camera, too
            points.extend(gdata.oMg[gi].translation.copy() for gi in range(len(geom_nodes)))
    times = t.tolist()
    clips = {node: _clip(times, poses[n]) for n, node in enumerate(nodes)}
    base_path = poses[len(geom_nodes), :, :3, 3].copy()
    return clips, base_path, points


def _add_traces(vis, root: str, k: int, base_path, extra_traces, mobile: bool) -> None:
    """The tracked frame's path (on the floor for a mobile robot, thick) and the motion's
    ``extra_traces`` (thin) under ``<root>/trace/pJ``, in the ``k``-th trace colour."""
    import meshcat.geometry as mg

    trace = base_path.copy()
    if mobile:
        trace[:, 2] = 0.002
    traces = [trace] + [np.asarray(p, dtype=float) for p in extra_traces]
    tc = TRACE_COLORS[k % len(TRACE_COLORS)]
    for j, p in enumerate(traces):
        if len(p) < 2:
            continue
        vis[f"{root}/trace/p{j}"].set_object(
            mg.Line(
                mg.PointsGeometry(p.T.astype(np.float32)),
                mg.LineBasicMaterial(color=tc, linewidth=3 if j == 0 else 1),
            )
        )


def _add_motion(vis, anim, rig: _Rig, k: int, motion: Motion) -> tuple[dict, list, float]:
    """Draw the ``k``-th motion (robot, triad, markers, traces) and add its tracks to ``anim``.

    Returns:
        ``(nodes, points, duration)``: its node paths for the page's metadata, the points the
        camera should frame and its duration [s].
    """
    import meshcat.geometry as mg

    root = f"nhplan/{motion.label}"
    color, opacity = MOTION_COLORS[min(k, len(MOTION_COLORS) - 1)]
    geom_nodes = _add_geometries(vis, rig, root, color)
    vis[f"{root}/base/axes"].set_object(mg.triad(0.15 if rig.mobile else 0.1))
    marker_node = None
    if rig.radius is not None:
        marker_node = _add_markers(vis, root, rig.radius, opacity)
    clips, base_path, points = _track(rig, motion, root, geom_nodes, marker_node)
    for path, clip in clips.items():
        anim.clips[vis[path].path] = clip
    _add_traces(vis, root, k, base_path, motion.extra_traces, rig.mobile)
    points.append(base_path)
    nodes = {
        "base": f"/meshcat/{root}/base",
        "robot": f"/meshcat/{root}/robot",
        "geometries": [f"/meshcat/{n}" for n in geom_nodes],
        "markers": f"/meshcat/{marker_node}" if marker_node else None,
        "trace": f"/meshcat/{root}/trace/p0",
    }
    t = np.asarray(motion.t, dtype=float)
    return nodes, points, float(t[-1] - t[0]) if len(t) else 0.0


def _framing(points: list, mobile: bool) -> dict:
    """``{"centre", "extent", "grid"}`` of the page's camera and floor grid for ``points``
    [m] (the camera framing is done by the page: it knows three.js' frames)."""
    pts = np.vstack([np.atleast_2d(p) for p in points]) if points else np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (0.5 * (lo + hi)).tolist()
    extent = max(float(np.max(hi - lo)), 1.0 if mobile else 1.5)
    return {"centre": centre, "extent": extent, "grid": floor_grid(centre, extent)}


def _map_view(points: list, world_points: list, corners: np.ndarray) -> np.ndarray:
    """What the camera frames of a map: its ``corners`` when it is not much larger than the
    motions' ``points`` (and the obstacles ``world_points``), else the corners of the view
    :func:`nhplan.viz.floor.view_limits` gives."""
    path = np.vstack([np.atleast_2d(p)[:, :2] for p in points]) if points else np.zeros((1, 2))
    boxes = [(*w[:, :2].min(axis=0), *w[:, :2].max(axis=0)) for w in world_points if len(w)]
    map_box = (*corners[:, :2].min(axis=0), *corners[:, :2].max(axis=0))
    view = floor.view_limits(path, boxes, map_box)
    if view is None:
        return corners
    x0, x1, y0, y1 = view
    return np.array([[x0, y0, 0.0], [x1, y1, 0.0]])


def _rename_deprecated_meshfile(commands: list[dict]) -> None:
    """meshcat-python still lowers STL/OBJ as ``_meshfile``; the viewer wants the new name."""
    for cmd in commands:
        obj = cmd.get("object") if cmd.get("type") == "set_object" else None
        for geom in (obj or {}).get("geometries", []) if isinstance(obj, dict) else []:
            if geom.get("type") == "_meshfile":
                geom["type"] = "_meshfile_geometry"


def build_commands(
    system, motions: list[Motion], obstacles=(), world_map=None, goal=None
) -> tuple[list[dict], dict]:
    """Build the meshcat commands (lowered dicts) and the page metadata for ``motions``.

    Args:
        system: a :class:`~nhplan.systems.System` (its ``robot``, ``display_frame()`` and
            ``rolling_markers``).
        motions: the motions to play (same robot), the first in the URDF's colours.
        obstacles: :class:`~nhplan.constraints.Disc` / ``Box`` / ``Polygon`` obstacles drawn
            on the floor.
        world_map: a map (``image_rgba()``, ``resolution``, ``origin``) drawn as an image on
            the floor (:func:`add_map`); the camera frames it unless it is much larger than
            the motions (then the motions and the obstacles near them,
            :func:`nhplan.viz.floor.view_limits`).
        goal: a plan's goal (the system's outputs), marked on the page (:func:`goal_marker`).

    Returns:
        ``(commands, meta)``; ``meta`` holds ``duration`` [s], ``labels``, node paths, the
        floor's colours (``floor``) and the goal marker (``goal`` and ``nodes["goal"]``, when
        drawn; ``nodes["world"]`` stays the obstacles and the map).
    """
    import_meshcat()
    from meshcat.animation import Animation
    from meshcat.commands import SetAnimation

    rig, substituted = _rig(system)
    vis, window = recording_viewer()
    anim = Animation(default_framerate=1)
    meta: dict = {"labels": [], "nodes": {}, "duration": 0.0, "kind": system.kind}
    meta["mobile"] = rig.mobile
    if substituted:
        meta["substituted"] = substituted
    all_points = []
    for k, motion in enumerate(motions):
        nodes, points, duration = _add_motion(vis, anim, rig, k, motion)
        all_points.extend(points)
        meta["labels"].append(motion.label)
        meta.setdefault("legend", []).append(_legend(k, motion))
        meta["nodes"][motion.label] = nodes
        meta["duration"] = max(meta["duration"], duration)
    for entry in meta.get("legend", []) if substituted else ():
        if entry["body_color"] is None:  # the URDF's own colours, stand-ins apart
            entry["body_color_name"] += ", links without meshes in slate grey"
    world_points = []
    if obstacles:
        meta["nodes"]["world"], corners = add_obstacles(vis, obstacles)
        world_points.append(corners)
    if world_map is not None:
        node, corners = add_map(vis, world_map)
        meta["nodes"].setdefault("world", []).append(node)
        world_points.append(_map_view(all_points, world_points, corners))
    meta.update(_framing(all_points + world_points, rig.mobile))
    meta["floor"] = {"top_color": list(FLOOR_TOP), "bottom_color": list(FLOOR_BOTTOM)}
    marked = goal_marker(vis, getattr(system, "output_names", ()), goal, meta["extent"])
    if marked is not None:
        meta["goal"] = marked
        meta["nodes"]["goal"] = marked["node"]
    window.commands.append(SetAnimation(anim, play=True, repetitions=1000).lower())
    _rename_deprecated_meshfile(window.commands)
    return window.commands, meta
