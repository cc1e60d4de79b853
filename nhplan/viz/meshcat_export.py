r"""A self-contained Meshcat page (``animation.html``) that plays planned motions offline.

Meshcat's :class:`meshcat.Visualizer` talks to a server; here no server is started. The scene
is described with meshcat's own command objects (``SetObject``, ``SetTransform``,
``SetAnimation``) recorded by a stand-in window, each lowered and msgpack-encoded exactly as
the server would send it, then embedded -- with the viewer's ``main.min.js`` (three.js
included) -- in one HTML file that replays the commands at load time. This is what meshcat's
``static_html()`` does on the server side, without the server and without any ``fetch``: the
page makes no request at all.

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

With obstacles (SPEC sec. 7), ``/meshcat/nhplan/world/obstacleNNN`` holds one flat shape per
``world.obstacles`` entry lying on the floor: a thin cylinder for a disc, a thin box for a box
(:func:`add_obstacles`); ``meta["nodes"]["world"]`` lists them.

The base pose over time comes from the system's ``pin_configuration(q)`` for each sample of
``trajectory.q``; Pinocchio's forward kinematics gives every geometry's placement.
A second motion is drawn translucent in another colour.

On the page, over the scene: a legend (which motion is which inverse, its colours, the run's
name and how each ended: ``Motion.name`` and ``Motion.summary``), a play/pause button and a
time slider (driving Meshcat's animator). The floor grid is Meshcat's ``/Grid`` scaled and
moved under the motion (:func:`floor_grid`).

The page exposes ``window.nhplan`` with ``meta`` (duration, labels, node paths, legend,
grid), ``seek(t)``, ``time()``, ``playing()`` and ``worldPosition(path)`` so that tests and
users can drive it.
"""

from __future__ import annotations

import base64
import contextlib
import html
import json
import logging
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

#: colours (RGBA) of the motions, in order; the first is drawn in the URDF's own colours.
MOTION_COLORS = ((None, 1.0), ((0.85, 0.35, 0.1, 0.45), 0.45), ((0.1, 0.4, 0.85, 0.45), 0.45))
TRACE_COLORS = (0x1F77B4, 0xD62728, 0x2CA02C, 0x9467BD)
#: the same colours in words, for the page's legend
MOTION_COLOR_NAMES = ("the URDF's colours", "translucent orange", "translucent blue")
TRACE_COLOR_NAMES = ("blue", "red", "green", "purple")
#: Meshcat's floor grid: ``THREE.GridHelper(20, 40)``, 20 m wide in 40 cells
_GRID_SIZE, _GRID_CELLS = 20.0, 40
_NICE_CELLS = (0.01, 0.02, 0.025, 0.05, 0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0)


@dataclass(frozen=True)
class Motion:
    """One motion to play: a label, sample times ``t`` [s] and Pinocchio configurations."""

    label: str
    t: np.ndarray
    q_pin: np.ndarray
    extra_traces: tuple[np.ndarray, ...] = ()  # more (N, 3) paths to draw thin (e.g. over theta)
    name: str = ""  # the page's legend: what the label stands for, e.g. "J#DC (dynamically ...)"
    summary: str = ""  # the page's legend: how it ended, e.g. "final error 9.9e-05 (converged)"


class _RecordingWindow:
    """Stands in for meshcat's ViewerWindow: records the lowered commands instead of sending."""

    def __init__(self):
        self.commands: list[dict] = []

    def send(self, command):
        self.commands.append(command.lower())


def _import_meshcat():
    """``import meshcat`` without the DeprecationWarning its zmq server module emits, and
    without IPython (see :func:`_without_ipython`)."""
    with warnings.catch_warnings(), _without_ipython():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
    return meshcat


class _LazyHTML:
    """``IPython.display.HTML``, imported when first called (meshcat's notebook helpers)."""

    def __new__(cls, *args, **kwargs):
        from IPython.display import HTML

        return HTML(*args, **kwargs)


@contextlib.contextmanager
def _without_ipython():
    """meshcat's visualizer module imports ``IPython.display.HTML`` at import time for its
    notebook helpers, which the page never uses: about 0.4 s of CPU per run. While meshcat is
    first imported (and IPython is not loaded already), ``IPython.display`` is a stand-in whose
    ``HTML`` imports the real one when called; the stand-in is removed right after."""
    import sys
    import types

    if "meshcat.visualizer" in sys.modules or "IPython" in sys.modules:
        yield
        return
    pkg, disp = types.ModuleType("IPython"), types.ModuleType("IPython.display")
    disp.HTML = _LazyHTML
    pkg.display = disp
    sys.modules["IPython"], sys.modules["IPython.display"] = pkg, disp
    try:
        yield
    finally:
        for name, mod in (("IPython", pkg), ("IPython.display", disp)):
            if sys.modules.get(name) is mod:
                del sys.modules[name]


def _viewer():
    meshcat = _import_meshcat()

    window = _RecordingWindow()
    return meshcat.Visualizer(window=window), window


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
    smallest of :data:`_NICE_CELLS` for a grid 1.5 times the motion's ``extent``), centred on
    the motion's ``centre`` snapped to the cells, on the floor ``z = 0``.

    Returns:
        ``{"cell", "size", "scale", "position"}``: the cell and grid size [m], the scale of
        Meshcat's 20 m ``/Grid`` and its position (set by the page).
    """
    want = 1.5 * float(extent) / _GRID_CELLS
    cell = next((c for c in _NICE_CELLS if c >= want), _NICE_CELLS[-1])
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


#: thickness [m] and colour of the obstacles drawn on the floor
OBSTACLE_HEIGHT = 0.02
OBSTACLE_COLOR = 0x8C8C8C


def add_obstacles(vis, obstacles) -> tuple[list[str], np.ndarray]:
    """Flat shapes on the floor for :class:`~nhplan.constraints.Disc` / ``Box`` obstacles: a
    cylinder of height :data:`OBSTACLE_HEIGHT` (meshcat's cylinders stand along their ``y``
    axis, turned up to ``z``) or a box of that height turned by its yaw.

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
        T[:2, 3] = ob.center
        T[2, 3] = 0.5 * h
        material = mg.MeshLambertMaterial(color=OBSTACLE_COLOR, opacity=0.85)
        if ob.kind == "disc":
            geometry = mg.Cylinder(h, ob.radius)
            T[:3, :3] = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # y up -> z up
            r = ob.radius
            points.extend([[*(ob.center + [dx, dy]), 0.0] for dx in (-r, r) for dy in (-r, r)])
        else:
            geometry = mg.Box([float(ob.size[0]), float(ob.size[1]), h])
            c, s = np.cos(ob.yaw), np.sin(ob.yaw)
            T[:2, :2] = [[c, -s], [s, c]]
            half = 0.5 * np.asarray(ob.size, dtype=float)
            for sx in (-1, 1):
                for sy in (-1, 1):
                    p = T[:2, :2] @ (half * [sx, sy]) + ob.center
                    points.append([p[0], p[1], 0.0])
        vis[node].set_object(geometry, material)
        vis[node].set_transform(T)
        nodes.append(f"/meshcat/{node}")
    return nodes, np.array(points, dtype=float).reshape(-1, 3)


def _visual_model(robot):
    """Pinocchio's visual model and ``{link: substitute}`` for links whose meshes do not
    resolve (SPEC sec. 6): those are drawn from their collision geometry or as a small marker
    (:func:`nhplan.urdf_source.viewer_xml`), and a log line says so."""
    if not getattr(robot, "missing_meshes", None):
        return robot.visual_model, {}
    import pinocchio as pin

    from ..urdf_source import viewer_xml

    text = robot.xml if robot.xml is not None else Path(robot.path).read_text()
    xml, substituted = viewer_xml(text, robot.missing_meshes)
    vmodel = pin.buildGeomFromUrdfString(
        robot.model, xml, pin.GeometryType.VISUAL, package_dirs=robot.package_dirs
    )
    if substituted:
        by_how: dict[str, list[str]] = {}
        for link, how in substituted.items():
            by_how.setdefault(how, []).append(repr(link))
        listed = "; ".join(f"from {how}: {', '.join(links)}" if how != "marker"
                           else f"as markers: {', '.join(links)}"
                           for how, links in by_how.items())  # fmt: skip
        log.warning("animation: meshes not found, drawn instead %s", listed)
    return vmodel, substituted


def build_commands(system, motions: list[Motion], obstacles=()) -> tuple[list[dict], dict]:
    """Build the meshcat commands (lowered dicts) and the page metadata for ``motions``.

    Args:
        system: a :class:`~nhplan.systems.System` (its ``robot``, ``display_frame()`` and
            ``rolling_markers``).
        motions: the motions to play (same robot), the first in the URDF's colours.
        obstacles: :class:`~nhplan.constraints.Disc` / ``Box`` obstacles drawn on the floor.

    Returns:
        ``(commands, meta)``; ``meta`` holds ``duration`` [s], ``labels`` and node paths.
    """
    _import_meshcat()
    import meshcat.geometry as mg
    import pinocchio as pin
    from meshcat.animation import Animation, AnimationClip
    from meshcat.commands import SetAnimation
    from pinocchio.visualize import MeshcatVisualizer

    robot = system.robot
    model = robot.model
    vmodel, substituted = _visual_model(robot)
    data = model.createData()
    gdata = pin.GeometryData(vmodel)
    vis, window = _viewer()
    kind = system.kind
    mobile = robot.root != "fixed"
    track_kind, track_id = system.display_frame()
    radius = _ball_radius(vmodel) if system.rolling_markers else None

    anim = Animation(default_framerate=1)
    meta: dict = {"labels": [], "nodes": {}, "duration": 0.0, "kind": kind, "mobile": mobile}
    if substituted:
        meta["substituted"] = substituted
    all_points = []
    for k, motion in enumerate(motions):
        label = motion.label
        root = f"nhplan/{label}"
        color, opacity = MOTION_COLORS[min(k, len(MOTION_COLORS) - 1)]
        # geometry: reuse Pinocchio's converter (primitives, STL, DAE with textures inlined)
        pviz = MeshcatVisualizer(model, None, vmodel)
        pviz.viewer = vis
        geom_nodes = []
        for gi, g in enumerate(vmodel.geometryObjects):
            node = f"{root}/robot/g{gi:03d}"
            pviz.viewerVisualGroupName = node
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                pviz.loadViewerGeometryObject(g, pin.GeometryType.VISUAL, color)
            scale = np.eye(4)
            scale[:3, :3] = np.diag(np.asarray(g.meshScale, dtype=float))
            vis[node][g.name].set_transform(scale)
            geom_nodes.append(node)
        vis[f"{root}/base/axes"].set_object(mg.triad(0.15 if mobile else 0.1))
        marker_node = None
        if radius is not None:
            marker_node = f"{root}/markers"
            dirs = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
            colors = (0xFF0000, 0xFFFF00, 0x00AA00, 0x00FFFF, 0x0000FF, 0xFF00FF)
            for j, (d, c) in enumerate(zip(dirs, colors, strict=True)):
                T = np.eye(4)
                T[:3, 3] = d * radius
                vis[f"{marker_node}/m{j}"].set_object(
                    mg.Sphere(0.18 * radius), mg.MeshLambertMaterial(color=c, opacity=opacity)
                )
                vis[f"{marker_node}/m{j}"].set_transform(T)

        clips: dict[str, AnimationClip] = {}

        def key(path: str, time: float, T: np.ndarray, clips=clips) -> None:
            from meshcat.animation import js_position, js_quaternion

            clip = clips.setdefault(path, AnimationClip(fps=1))
            clip.set_property(time, "position", "vector3", js_position(T))
            clip.set_property(time, "quaternion", "quaternion", js_quaternion(T))

        t = np.asarray(motion.t, dtype=float)
        qs = np.asarray(motion.q_pin, dtype=float)
        base_path = np.zeros((len(t), 3))
        for i, (ti, q) in enumerate(zip(t, qs, strict=True)):
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            pin.updateGeometryPlacements(model, data, vmodel, gdata)
            for gi, node in enumerate(geom_nodes):
                key(node, float(ti), _homogeneous(gdata.oMg[gi]))
            if track_kind == "joint":
                Tb = _homogeneous(data.oMi[track_id])
            else:
                Tb = _homogeneous(data.oMf[track_id])
            key(f"{root}/base", float(ti), Tb)
            if marker_node is not None:
                key(marker_node, float(ti), _homogeneous(data.oMi[1]))
            base_path[i] = Tb[:3, 3]
            if i == 0 or i == len(t) - 1:  # the robot's own extent frames the camera, too
                all_points.extend(gdata.oMg[gi].translation.copy() for gi in range(len(geom_nodes)))
        for path, clip in clips.items():
            anim.clips[vis[path].path] = clip

        trace = base_path.copy()
        if mobile:
            trace[:, 2] = 0.002
        traces = [trace] + [np.asarray(p, dtype=float) for p in motion.extra_traces]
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
        all_points.append(base_path)
        meta["labels"].append(label)
        meta.setdefault("legend", []).append(_legend(k, motion))
        meta["nodes"][label] = {
            "base": f"/meshcat/{root}/base",
            "robot": f"/meshcat/{root}/robot",
            "geometries": [f"/meshcat/{n}" for n in geom_nodes],
            "markers": f"/meshcat/{marker_node}" if marker_node else None,
            "trace": f"/meshcat/{root}/trace/p0",
        }
        meta["duration"] = max(meta["duration"], float(t[-1] - t[0]) if len(t) else 0.0)

    if obstacles:
        meta["nodes"]["world"], corners = add_obstacles(vis, obstacles)
        all_points.append(corners)
    # camera framing is done by the page (it knows three.js' frames): centre and extent
    pts = np.vstack([np.atleast_2d(p) for p in all_points]) if all_points else np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    meta["centre"] = (0.5 * (lo + hi)).tolist()
    meta["extent"] = max(float(np.max(hi - lo)), 1.0 if mobile else 1.5)
    meta["grid"] = floor_grid(meta["centre"], meta["extent"])
    window.commands.append(SetAnimation(anim, play=True, repetitions=1000).lower())
    _rename_deprecated_meshfile(window.commands)
    return window.commands, meta


def _rename_deprecated_meshfile(commands: list[dict]) -> None:
    """meshcat-python still lowers STL/OBJ as ``_meshfile``; the viewer wants the new name."""
    for cmd in commands:
        obj = cmd.get("object") if cmd.get("type") == "set_object" else None
        for geom in (obj or {}).get("geometries", []) if isinstance(obj, dict) else []:
            if geom.get("type") == "_meshfile":
                geom["type"] = "_meshfile_geometry"


_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#nhplan-title {{ font: bold 14px sans-serif; margin-bottom: 4px; }}
#nhplan-legend {{ position: absolute; left: 8px; top: 6px; max-width: 46vw;
  font: 13px sans-serif; color: #222; background: rgba(255,255,255,0.82);
  padding: 6px 8px; border-radius: 4px; }}
#nhplan-legend .row {{ margin: 3px 0; }}
#nhplan-legend .sw {{ display: inline-block; width: 14px; height: 14px; margin-right: 4px;
  vertical-align: -2px; border: 1px solid #555; }}
#nhplan-legend .note {{ color: #555; font-size: 11px; }}
#nhplan-player {{ position: absolute; left: 50%; bottom: 12px; transform: translateX(-50%);
  width: min(640px, 90vw); display: flex; align-items: center; gap: 8px;
  font: 13px sans-serif; background: rgba(255,255,255,0.82); padding: 6px 10px;
  border-radius: 4px; }}
#nhplan-play {{ min-width: 64px; font: 13px sans-serif; }}
#nhplan-time {{ flex: 1; }}
#nhplan-clock {{ min-width: 118px; text-align: right; font-variant-numeric: tabular-nums; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="nhplan-legend"><div id="nhplan-title">{title}</div></div>
<div id="nhplan-player">
  <button id="nhplan-play" type="button">Pause</button>
  <input id="nhplan-time" type="range" min="0" max="1" step="0.001" value="0"
         aria-label="time [s]">
  <span id="nhplan-clock">t = 0.00 s</span>
</div>
<script>
{mainjs}
</script>
<script type="application/json" id="nhplan-meta">{meta}</script>
<script type="application/json" id="nhplan-commands">{commands}</script>
<script type="application/json" id="nhplan-blobs">{blobs}</script>
<script>
(function () {{
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  var meta = JSON.parse(document.getElementById("nhplan-meta").textContent);
  var commands = JSON.parse(document.getElementById("nhplan-commands").textContent);
  // meshes and textures are inlined once (nhplan-blobs) and spliced into each command that
  // uses them, at the byte offsets of their placeholders (see render_html)
  var shared = JSON.parse(document.getElementById("nhplan-blobs").textContent);
  function unb64(txt) {{
    var bin = atob(txt);
    var bytes = new Uint8Array(bin.length);
    for (var j = 0; j < bin.length; j++) bytes[j] = bin.charCodeAt(j);
    return bytes;
  }}
  var blobs = shared.blobs.map(unb64);
  for (var i = 0; i < commands.length; i++) {{
    var bytes = unb64(commands[i]);
    var refs = shared.refs[String(i)];
    if (refs) {{
      var size = bytes.length, at = 0, w = 0;
      refs.forEach(function (r) {{ size += blobs[r[1]].length - shared.width; }});
      var full = new Uint8Array(size);
      refs.forEach(function (r) {{
        full.set(bytes.subarray(at, r[0]), w); w += r[0] - at;
        full.set(blobs[r[1]], w); w += blobs[r[1]].length;
        at = r[0] + shared.width;
      }});
      full.set(bytes.subarray(at), w);
      bytes = full;
    }}
    viewer.handle_command_bytearray(bytes);
  }}
  // frame the motion: the scene is z-up inside three.js' y-up world (scene rotated about x)
  var T = MeshCat.THREE;
  viewer.scene.updateMatrixWorld(true);
  var c = meta.centre, d = 0.8 * meta.extent;
  var target = viewer.scene.localToWorld(new T.Vector3(c[0], c[1], c[2]));
  var eye = viewer.scene.localToWorld(
    new T.Vector3(c[0] + 0.9 * d, c[1] - 1.1 * d, c[2] + 0.9 * d));
  viewer.camera.position.copy(eye);
  viewer.controls.target.copy(target);
  viewer.controls.update();
  // the floor grid under the motion, at its scale (Meshcat's /Grid is 20 m wide)
  if (meta.grid) {{
    viewer.set_property(["Grid"], "scale", [meta.grid.scale, meta.grid.scale, meta.grid.scale]);
    viewer.set_property(["Grid"], "position", meta.grid.position);
  }}
  viewer.set_dirty();
  function node(path) {{
    var parts = path.split("/").filter(function (s) {{ return s.length > 0; }});
    return viewer.scene_tree.find(parts).object;
  }}
  window.nhplan = {{
    viewer: viewer,
    meta: meta,
    loaded: commands.length,
    duration: function () {{ return viewer.animator.duration; }},
    seek: function (t) {{ viewer.animator.pause(); viewer.animator.seek(t);
                         viewer.scene.updateMatrixWorld(true); }},
    // position of a node in the z-up world of the robot (not three.js' y-up world)
    worldPosition: function (path) {{
      var v = new T.Vector3();
      viewer.scene.updateMatrixWorld(true);
      node(path).getWorldPosition(v);
      viewer.scene.worldToLocal(v);
      return [v.x, v.y, v.z];
    }},
    childCount: function (path) {{ return node(path).children.length; }},
    setVisible: function (path, on) {{ node(path).visible = on; viewer.set_dirty(); }},
    time: currentTime,
    playing: function () {{ return viewer.animator.playing; }}
  }};

  // the legend: which motion is which inverse, its colours and how it ended
  var legend = document.getElementById("nhplan-legend");
  (meta.legend || []).forEach(function (e) {{
    var row = document.createElement("div");
    row.className = "row";
    row.setAttribute("data-label", e.label);
    var sw = document.createElement("span");
    sw.className = "sw";
    sw.style.background = e.path_color;
    row.appendChild(sw);
    if (e.body_color) {{
      var bw = document.createElement("span");
      bw.className = "sw";
      bw.style.background = e.body_color;
      row.appendChild(bw);
    }}
    var txt = document.createElement("span");
    txt.textContent = e.label + ": " + e.name + (e.summary ? ", " + e.summary : "");
    row.appendChild(txt);
    var note = document.createElement("div");
    note.className = "note";
    note.textContent = "path in " + e.path_color_name + ", robot in " + e.body_color_name;
    row.appendChild(note);
    legend.appendChild(row);
  }});

  // play / pause and a time slider, outside Meshcat's controls menu
  function currentTime() {{
    return viewer.animator.actions.reduce(function (m, a) {{ return Math.max(m, a.time); }}, 0);
  }}
  var button = document.getElementById("nhplan-play");
  var slider = document.getElementById("nhplan-time");
  var clock = document.getElementById("nhplan-clock");
  var total = viewer.animator.duration || meta.duration || 0;
  slider.max = String(total);
  slider.step = String(total > 0 ? total / 1000 : 0.001);
  var dragging = false;
  button.addEventListener("click", function () {{
    if (viewer.animator.playing) viewer.animator.pause(); else viewer.animator.play();
  }});
  slider.addEventListener("pointerdown", function () {{ dragging = true; }});
  window.addEventListener("pointerup", function () {{ dragging = false; }});
  slider.addEventListener("input", function () {{
    window.nhplan.seek(parseFloat(slider.value));
  }});
  function refresh() {{
    var now = currentTime();
    if (!dragging) slider.value = String(now);
    button.textContent = viewer.animator.playing ? "Pause" : "Play";
    clock.textContent = "t = " + now.toFixed(2) + " s / " + total.toFixed(2) + " s";
    requestAnimationFrame(refresh);
  }}
  refresh();
}})();
</script>
</body>
</html>
"""


def _main_js() -> str:
    meshcat = _import_meshcat()

    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


#: values (mesh files, textures, vertex buffers) at least this long [bytes] are inlined once
_BLOB_MIN = 1024
_PLACEHOLDER = "\x00nhplan-blob:{:08d}\x00"  # packs to a fixed width (msgpack fixstr)


def encode_commands(commands: list[dict]) -> tuple[list[str], dict]:
    """msgpack+base64 the commands, with every large value (a mesh file, a texture, a vertex
    buffer) packed once however many commands use it.

    Each large value is replaced in its command by a fixed-width placeholder string; the page
    splices the value's msgpack bytes back in at the placeholder's byte offset, so the viewer
    decodes exactly the bytes of the command packed whole (msgpack is concatenative: a value's
    encoding does not depend on where it sits). A robot drawn once per motion (``dc``,
    ``pinv``) carries its meshes once.

    Returns:
        ``(encoded, shared)``: base64 per command; ``shared`` = ``{"blobs": [base64, ...],
        "refs": {command index: [[byte offset, blob index], ...]}, "width": placeholder bytes}``.
    """
    import hashlib

    import umsgpack

    index: dict[bytes, int] = {}
    blobs: list[str] = []

    def swap(value):
        if isinstance(value, dict):
            return {k: swap(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            return type(value)(swap(v) for v in value)
        size = len(value.data) if isinstance(value, umsgpack.Ext) else None
        if isinstance(value, bytes | str):
            size = len(value)
        if size is None or size < _BLOB_MIN:
            return value
        packed = umsgpack.packb(value)
        digest = hashlib.sha256(packed).digest()
        if digest not in index:
            index[digest] = len(blobs)
            blobs.append(base64.b64encode(packed).decode("ascii"))
        return _PLACEHOLDER.format(index[digest])

    width = len(umsgpack.packb(_PLACEHOLDER.format(0)))  # header byte + 22 characters
    head = width - len(_PLACEHOLDER.format(0))
    marker = b"\x00nhplan-blob:"
    encoded: list[str] = []
    refs: dict[str, list[list[int]]] = {}
    for i, cmd in enumerate(commands):
        packed = umsgpack.packb(swap(cmd))
        found = []
        pos = packed.find(marker) if blobs else -1
        while pos >= 0:
            digits = packed[pos + len(marker) : pos + len(marker) + 8]
            found.append([pos - head, int(digits)])
            pos = packed.find(marker, pos + width - head)
        if found:
            refs[str(i)] = found
        encoded.append(base64.b64encode(packed).decode("ascii"))
    return encoded, {"blobs": blobs, "refs": refs, "width": width}


def render_html(commands: list[dict], meta: dict, title: str = "nhplan") -> str:
    """The page: viewer script, metadata and the msgpack+base64 commands, all inline (each
    mesh once, see :func:`encode_commands`)."""
    encoded, shared = encode_commands(commands)
    # JSON inside <script type=application/json>: escape '<' so no '</script>' can appear.
    meta_txt = json.dumps(meta).replace("<", "\\u003c")
    cmd_txt = json.dumps(encoded)
    return _PAGE.format(
        title=html.escape(title),
        mainjs=_main_js(),
        meta=meta_txt,
        commands=cmd_txt,
        blobs=json.dumps(shared),
    )


def motions_from_trajectories(system, trajectories: dict) -> list[Motion]:
    """``{label: Trajectory}`` -> :class:`Motion` via ``system.pin_configuration(q)``."""
    out = []
    for label, traj in trajectories.items():
        q = np.asarray(traj.q, dtype=float)
        qp = np.array([system.pin_configuration(qi) for qi in q])
        out.append(Motion(label, np.asarray(traj.t, dtype=float), qp))
    return out


def write_animation(
    path: str | os.PathLike, system, motions: list[Motion], title: str, obstacles=()
) -> dict:
    """Write ``animation.html`` atomically; returns the page metadata."""
    from ..atomic import write_text

    commands, meta = build_commands(system, motions, obstacles=obstacles)
    write_text(path, render_html(commands, meta, title=title))
    return meta
