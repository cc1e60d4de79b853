r"""Is the footprint at a pose clear of the obstacles? The separating-axis test, compiled.

A global route (:mod:`nhplan.routes.search`) asks it of every state OMPL samples and of every
state along its motions, hundreds of thousands of times a search: in Python (shapely) one
answer costs ~100 us, here ~1 us.

Shapes, all in the plane: the footprint's convex pieces (counter-clockwise vertices, base
frame) and discs ``(x, y, r)``; the obstacles' convex pieces (world frame) with a bounding
circle each, and disc obstacles. Two convex polygons are at least ``pad`` apart when an edge
normal of either separates them by more than ``pad`` (the test is exact for a touching pair
and conservative at distances below ``pad`` between two corners: it may call such a pose
blocked, never a blocked pose clear). A disc is clear of a polygon when its centre lies
outside and farther than ``r + pad`` from every edge.
"""

from __future__ import annotations

import math

import numpy as np

from .compiler import jit


def _separated(P, p0, p1, Q, q0, q1, pad):
    """An edge normal of ``P[p0:p1]`` separates it from ``Q[q0:q1]`` by more than ``pad``."""
    n = p1 - p0
    for i in range(n):
        ax, ay = P[p0 + i, 0], P[p0 + i, 1]
        bx, by = P[p0 + (i + 1) % n, 0], P[p0 + (i + 1) % n, 1]
        ex, ey = bx - ax, by - ay
        norm = math.sqrt(ex * ex + ey * ey)
        if norm == 0.0:
            continue
        nx, ny = ey / norm, -ex / norm  # outward for counter-clockwise vertices
        gap = np.inf
        for j in range(q0, q1):
            d = (Q[j, 0] - ax) * nx + (Q[j, 1] - ay) * ny
            if d < gap:
                gap = d
        if gap > pad:
            return True
    return False


def _disc_clear(P, p0, p1, cx, cy, r, pad):
    """The disc ``(cx, cy, r)`` is outside the convex polygon ``P[p0:p1]`` by more than
    ``pad``."""
    n = p1 - p0
    inside = True
    best = np.inf
    for i in range(n):
        ax, ay = P[p0 + i, 0], P[p0 + i, 1]
        bx, by = P[p0 + (i + 1) % n, 0], P[p0 + (i + 1) % n, 1]
        ex, ey = bx - ax, by - ay
        ll = ex * ex + ey * ey
        if (cx - ax) * ey - (cy - ay) * ex > 0.0:  # right of the edge: outside
            inside = False
        s = 0.0 if ll == 0.0 else ((cx - ax) * ex + (cy - ay) * ey) / ll
        s = min(max(s, 0.0), 1.0)
        dx, dy = cx - (ax + s * ex), cy - (ay + s * ey)
        d = math.sqrt(dx * dx + dy * dy)
        if d < best:
            best = d
    return (not inside) and best > r + pad


def _pose_clear(x, y, theta, F, F_off, F_disc, Ov, O_off, O_circ, O_disc, reach, pad):
    c, s = math.cos(theta), math.sin(theta)
    W = np.empty_like(F)  # the footprint's pieces at the pose
    for k in range(F.shape[0]):
        W[k, 0] = x + c * F[k, 0] - s * F[k, 1]
        W[k, 1] = y + s * F[k, 0] + c * F[k, 1]
    Wd = np.empty_like(F_disc)
    for k in range(F_disc.shape[0]):
        Wd[k, 0] = x + c * F_disc[k, 0] - s * F_disc[k, 1]
        Wd[k, 1] = y + s * F_disc[k, 0] + c * F_disc[k, 1]
        Wd[k, 2] = F_disc[k, 2]
    for j in range(O_circ.shape[0]):  # obstacle pieces, culled by their bounding circles
        dx, dy = O_circ[j, 0] - x, O_circ[j, 1] - y
        if math.sqrt(dx * dx + dy * dy) > O_circ[j, 2] + reach + pad:
            continue
        o0, o1 = O_off[j], O_off[j + 1]
        for i in range(F_off.shape[0] - 1):
            f0, f1 = F_off[i], F_off[i + 1]
            if _separated(W, f0, f1, Ov, o0, o1, pad):
                continue
            if not _separated(Ov, o0, o1, W, f0, f1, pad):
                return False
        for k in range(Wd.shape[0]):
            if not _disc_clear(Ov, o0, o1, Wd[k, 0], Wd[k, 1], Wd[k, 2], pad):
                return False
    for j in range(O_disc.shape[0]):  # disc obstacles
        cx, cy, r = O_disc[j, 0], O_disc[j, 1], O_disc[j, 2]
        if math.hypot(cx - x, cy - y) > r + reach + pad:
            continue
        for i in range(F_off.shape[0] - 1):
            if not _disc_clear(W, F_off[i], F_off[i + 1], cx, cy, r, pad):
                return False
        for k in range(Wd.shape[0]):
            if math.hypot(cx - Wd[k, 0], cy - Wd[k, 1]) <= r + Wd[k, 2] + pad:
                return False
    return True


_separated_c = jit(_separated)
_disc_clear_c = jit(_disc_clear)
if _separated_c is not None:  # the compiled pose test calls the compiled helpers
    _separated, _disc_clear = _separated_c, _disc_clear_c  # noqa: F811
#: ``pose_clear(x, y, theta, F, F_off, F_disc, Ov, O_off, O_circ, O_disc, reach, pad)``:
#: the compiled test, or None without numba
pose_clear = jit(_pose_clear)
#: the same test in Python (the reference of the tests, and the path without numba)
pose_clear_py = _pose_clear
