r"""The world on the floor, as the plots and the page draw it (numpy only).

Shared by :mod:`nhplan.viz.plots` and :mod:`nhplan.viz.scene`:

* an obstacle's outline (:func:`outline`): a box's four corners, a polygon's CCW vertices;
* a polygon obstacle as a thin flat prism (:func:`prism`): its convex ``pieces`` fanned into
  triangles for the top, one quad per edge of its outline for the sides, each face with its own
  vertices and flat normal (three.js lights a mesh by its normals);
* a map (an object with ``image_rgba()`` ``(H, W, 4)`` uint8, ``resolution`` [m] and ``origin``
  ``(x, y, yaw)``; the image's bottom-left corner lies at ``origin``, the image turned by
  ``yaw`` about it, as ROS ``map_server`` places it): its extent in its own frame
  (:func:`map_extent`), its corners in the world (:func:`map_corners`) and its image reduced to
  a drawable size (:func:`reduced_image`, the darkest pixel of each block kept so a thin wall
  stays visible);
* the view of a path in a world much larger than it (:func:`view_limits`).
"""

from __future__ import annotations

import math

import numpy as np


def outline(ob) -> np.ndarray:
    """The outline ``(k, 2)`` [m] (world, counter-clockwise) of a box (its corners from
    ``(-, -)``) or of a polygon obstacle (its ``vertices``)."""
    if ob.kind != "box":
        return np.asarray(ob.vertices, dtype=float)
    half = 0.5 * np.asarray(ob.size, dtype=float)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * half
    c, s = math.cos(ob.yaw), math.sin(ob.yaw)
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(ob.center, dtype=float)


def prism(pieces, ring, height: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A flat prism from ``z = 0`` to ``z = height``: top = the convex CCW ``pieces``, sides =
    the edges of the CCW outline ``ring`` ``(k, 2)``.

    Returns:
        ``(vertices (V, 3), faces (F, 3), normals (V, 3))`` with
        ``V = sum(len(piece)) + 4 len(ring)`` and ``F = sum(len(piece) - 2) + 2 len(ring)``.
    """
    verts, faces, normals = [], [], []
    count = 0
    for piece in pieces:
        p = np.asarray(piece, dtype=float)
        k = len(p)
        verts.append(np.column_stack([p, np.full(k, height)]))
        normals.append(np.tile([0.0, 0.0, 1.0], (k, 1)))
        faces.extend([count, count + i, count + i + 1] for i in range(1, k - 1))
        count += k
    ring = np.asarray(ring, dtype=float)
    for a, b in zip(ring, np.roll(ring, -1, axis=0), strict=True):
        edge = b - a
        length = math.hypot(edge[0], edge[1])
        out = [edge[1] / length, -edge[0] / length, 0.0] if length > 0 else [0.0, 0.0, 1.0]
        verts.append(np.array([[*a, 0.0], [*b, 0.0], [*b, height], [*a, height]]))
        normals.append(np.tile(out, (4, 1)))
        faces.extend([[count, count + 1, count + 2], [count, count + 2, count + 3]])
        count += 4
    return (np.vstack(verts), np.array(faces, dtype=np.int64).reshape(-1, 3), np.vstack(normals))


def map_size(world_map) -> tuple[int, int]:
    """``(H, W)`` cells of a map (its image)."""
    shape = getattr(world_map, "occupied", None)
    shape = np.shape(shape) if shape is not None else np.shape(world_map.image_rgba())
    return int(shape[0]), int(shape[1])


def map_extent(world_map, size=None) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)`` [m] of the map's image in its own frame (before its yaw):
    ``x0, y0`` = the origin, ``x1 = x0 + W res``, ``y1 = y0 + H res``."""
    h, w = size if size is not None else map_size(world_map)
    x0, y0 = float(world_map.origin[0]), float(world_map.origin[1])
    res = float(world_map.resolution)
    return x0, x0 + w * res, y0, y0 + h * res


def map_corners(world_map, size=None) -> np.ndarray:
    """The map's four corners ``(4, 2)`` [m] in the world: bottom-left (the origin),
    bottom-right, top-right, top-left, turned by its yaw about the origin."""
    x0, x1, y0, y1 = map_extent(world_map, size)
    yaw = float(world_map.origin[2]) if len(world_map.origin) > 2 else 0.0
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[0.0, 0.0], [x1 - x0, 0.0], [x1 - x0, y1 - y0], [0.0, y1 - y0]])
    return local @ np.array([[c, s], [-s, c]]) + [x0, y0]


def map_yaw(world_map) -> float:
    """The map's yaw [rad] (0 when its origin gives none)."""
    return float(world_map.origin[2]) if len(world_map.origin) > 2 else 0.0


def reduced_image(rgba, max_side: int) -> np.ndarray:
    """``rgba`` ``(H, W, 4)`` uint8 reduced by a whole factor so that no side exceeds
    ``max_side`` pixels, each block replaced by its darkest value per channel (an occupied
    cell, dark, survives); returned unchanged when it already fits."""
    img = np.asarray(rgba, dtype=np.uint8)
    h, w = img.shape[:2]
    f = max(1, math.ceil(max(h, w) / max_side))
    if f == 1:
        return img
    hp, wp = -(-h // f) * f, -(-w // f) * f
    pad = np.full((hp, wp, img.shape[2]), 255, dtype=np.uint8)
    pad[:h, :w] = img
    return pad.reshape(hp // f, f, wp // f, f, -1).min(axis=(1, 3))


def _box_of(points) -> np.ndarray | None:
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    p = p[np.all(np.isfinite(p), axis=1)]
    if not len(p):
        return None
    return np.array([p[:, 0].min(), p[:, 1].min(), p[:, 0].max(), p[:, 1].max()])


def _grow(box, by: float) -> np.ndarray:
    return box + np.array([-by, -by, by, by])


def _inside(a, b) -> bool:
    return bool(a[0] >= b[0] and a[1] >= b[1] and a[2] <= b[2] and a[3] <= b[3])


def _meets(a, b) -> bool:
    return bool(a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3])


def in_view(box, view) -> bool:
    """Whether ``box`` ``(xmin, ymin, xmax, ymax)`` reaches into ``view``
    ``(xmin, xmax, ymin, ymax)`` (as :func:`view_limits` gives it)."""
    return _meets(box, (view[0], view[2], view[1], view[3]))


def view_limits(path_points, obstacle_boxes, map_box=None, reach: float = 0.0):
    """The view ``(xmin, xmax, ymin, ymax)`` [m] of a path in a world much larger than it, or
    None when the whole world fits (then everything is shown, as the axes' autoscale does).

    With ``s`` the path's size (its bounding box's larger side, at least ``1 m`` and the
    footprint's diameter ``2 reach``), ``m`` the margin (3 footprint ``reach``, at least
    ``0.1 s``): the world fits when every obstacle box ``(xmin, ymin, xmax, ymax)`` and the
    map's box lie within the path's box grown by ``2 s + m``; then the view is None without a
    map, and the box of the path and the whole world with one. Otherwise the view is the path's
    box grown by ``m``, widened to the obstacles that reach into it (each cut to the path's box
    grown by ``2 s + m``); the map is only a background there.
    """
    path = _box_of(path_points)
    if path is None:
        return None
    s = max(float(path[2] - path[0]), float(path[3] - path[1]), 2.0 * reach, 1.0)
    m = max(3.0 * reach, 0.1 * s)
    near, far = _grow(path, m), _grow(path, 2.0 * s + m)
    boxes = [np.asarray(b, dtype=float) for b in obstacle_boxes]
    world = boxes + ([np.asarray(map_box, dtype=float)] if map_box is not None else [])
    if all(_inside(b, far) for b in world):
        if map_box is None:
            return None
        view = np.array(path)
        for b in world:
            view = np.concatenate([np.minimum(view[:2], b[:2]), np.maximum(view[2:], b[2:])])
        return float(view[0]), float(view[2]), float(view[1]), float(view[3])
    view = near.copy()
    for b in boxes:
        if _meets(b, near):
            cut = np.concatenate([np.maximum(b[:2], far[:2]), np.minimum(b[2:], far[2:])])
            view = np.concatenate([np.minimum(view[:2], cut[:2]), np.maximum(view[2:], cut[2:])])
    return float(view[0]), float(view[2]), float(view[1]), float(view[3])
