r"""Simple polygons in the plane: checks, convex pieces, exact signed distances, hulls.

A polygon is a ``(k, 2)`` array of vertices ``v_0 .. v_{k-1}``; edge ``i`` runs from ``v_i``
to ``v_{i+1 mod k}``. Everything here is plain double-precision geometry on numpy arrays.

Check (:func:`check_polygon`). A polygon is *simple* when no two edges meet except
neighbouring edges at their shared vertex. The check refuses fewer than 3 vertices, non-finite
numbers, two coinciding vertices, a zero area (shoelace formula), and two edges whose distance
is within :math:`10^{-9} L` (``L`` the diagonal of the bounding box), neighbouring edges
excepted (one folding back onto the other makes the edge after it touch, or, with 3
vertices, the area zero). Counter-clockwise is the positive orientation (area > 0); a
clockwise input is reversed keeping its first vertex first. Edge numbers in messages are the
input's. The test is all pairs of edges after a bounding-box filter, :math:`O(k^2)` at worst.

Signed distance (:func:`point_distance`). For a simple polygon :math:`P` with boundary
:math:`\partial P`,

.. math::  d(p) = \pm \min_i \operatorname{dist}(p, e_i), \qquad
           \operatorname{dist}(p, [a, b]) = |p - a - t^* (b - a)|, \quad
           t^* = \operatorname{clip}\Big(\frac{(p - a)\cdot(b - a)}{|b - a|^2}, 0, 1\Big),

negative inside. Inside/outside is the crossing number: the number of edges crossed by the ray
from ``p`` towards :math:`+x` is odd exactly inside. Both are exact up to rounding (no
sampling, no grid). The gradient is :math:`\nabla d = \pm (p - c) / |p - c|` with ``c`` the
nearest boundary point (``+`` outside); it is the exact derivative wherever the nearest point
is unique. :math:`d` is :math:`C^1` outside a convex polygon; a concave polygon's distance has
kinks outside too (points equidistant from two non-neighbouring edges, e.g. in the mouth of a
U), and every polygon's has them on the medial axis inside. There the gradient returned is a
one-sided one (the lowest-numbered nearest edge wins). On the boundary it is the outward
normal of the nearest edge. Coordinates are differences from vertices, so map-sized
coordinates (:math:`10^9` m) keep the precision of their input.

Decomposition (:func:`convex_pieces`). Collinear vertices are dropped, the polygon is
triangulated by ear clipping (a convex vertex is an ear when no other remaining vertex lies in
the closed triangle of it and its neighbours; by the two-ears theorem a simple polygon always
has one), and the diagonals are removed one by one where both vertices of a diagonal stay
convex in the merged piece (Hertel-Mehlhorn): at most four times the least number of convex
pieces. The union of the pieces is the polygon, their interiors are disjoint, each is convex
and counter-clockwise. A convex polygon is its own single piece.

Also: :func:`convex_hull` (Andrew's monotone chain), :func:`disc_polygon` (the regular polygon
circumscribed about a disc, so it contains the disc), :func:`segments_distance` (segment to
segment) and :func:`signed_area`.
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import GeometryError

#: relative tolerance of the checks, times the bounding-box diagonal [m]
REL_TOL = 1e-9
#: point-edge pairs evaluated at once by point_distance (memory bound of one chunk)
_CHUNK = 1 << 18


def _pt(p) -> str:
    return f"({round(float(p[0]), 6)!r}, {round(float(p[1]), 6)!r})"


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace area [m^2] of a polygon ``(k, 2)``: positive counter-clockwise."""
    V = np.asarray(vertices, dtype=float)
    rel = V - V[0]
    return 0.5 * float(np.sum(_cross(rel, np.roll(rel, -1, axis=0))))


def _point_segment(P, A, B):
    """Distance from points ``P`` to segments ``[A, B]`` (broadcast) and the nearest points."""
    e = B - A
    ee = np.sum(e * e, axis=-1)
    t = np.sum((P - A) * e, axis=-1) / np.where(ee > 0.0, ee, 1.0)
    t = np.clip(t, 0.0, 1.0)
    C = A + t[..., None] * e
    return np.hypot(*np.moveaxis(P - C, -1, 0)), C


def segments_distance(A0, A1, B0, B1) -> np.ndarray:
    """Least distance [m] between segments ``[A0, A1]`` and ``[B0, B1]`` (arrays ``(..., 2)``,
    broadcast): 0 when they cross or touch."""
    A0, A1, B0, B1 = (np.asarray(x, dtype=float) for x in (A0, A1, B0, B1))
    d = np.minimum(
        np.minimum(_point_segment(A0, B0, B1)[0], _point_segment(A1, B0, B1)[0]),
        np.minimum(_point_segment(B0, A0, A1)[0], _point_segment(B1, A0, A1)[0]),
    )
    ea, eb = A1 - A0, B1 - B0
    o1, o2 = _cross(ea, B0 - A0), _cross(ea, B1 - A0)
    o3, o4 = _cross(eb, A0 - B0), _cross(eb, A1 - B0)
    crossing = (o1 * o2 < 0.0) & (o3 * o4 < 0.0)
    return np.where(crossing, 0.0, d)


def _as_vertices(vertices, what: str) -> np.ndarray:
    expected = "a list of at least 3 vertices [x, y] [m]"
    if isinstance(vertices, (str, bytes, dict)) or not hasattr(vertices, "__len__"):
        raise GeometryError(what, expected, vertices)
    rows = []
    for i, v in enumerate(vertices):
        if isinstance(v, (str, bytes, dict)) or not hasattr(v, "__len__") or len(v) != 2:
            raise GeometryError(f"{what}[{i}]", "a vertex [x, y] [m]", v)
        for j, x in enumerate(v):
            if isinstance(x, (bool, np.bool_)):
                raise GeometryError(f"{what}[{i}][{j}]", "a number", x)
            try:
                float(x)
            except (TypeError, ValueError):
                raise GeometryError(f"{what}[{i}][{j}]", "a number", x) from None
        rows.append([float(v[0]), float(v[1])])
    if len(rows) < 3:
        raise GeometryError(what, expected, f"{len(rows)} vertices")
    V = np.array(rows, dtype=float)
    bad = np.flatnonzero(~np.all(np.isfinite(V), axis=1))
    if bad.size:
        raise GeometryError(f"{what}[{bad[0]}]", "finite numbers", V[bad[0]].tolist())
    return V


def _edge_pairs(V: np.ndarray, tol: float):
    """The first pair ``(i, j, point, crossing)`` of non-neighbouring edges closer than
    ``tol``, or None."""
    k = len(V)
    A, B = V, np.roll(V, -1, axis=0)
    lo, hi = np.minimum(A, B) - tol, np.maximum(A, B) + tol
    rows = max(1, _CHUNK // k)
    for start in range(0, k, rows):
        i = np.arange(start, min(k, start + rows))[:, None]
        j = np.arange(k)[None, :]
        cand = (j > i + 1) & ~((i == 0) & (j == k - 1))
        cand &= np.all((lo[i] <= hi[j]) & (lo[j] <= hi[i]), axis=-1)
        ii, jj = np.nonzero(cand)
        if not ii.size:
            continue
        ii = ii + start
        d = segments_distance(A[ii], B[ii], A[jj], B[jj])
        hit = np.flatnonzero(d <= tol)
        if hit.size:
            a, b = int(ii[hit[0]]), int(jj[hit[0]])
            ea, eb = B[a] - A[a], B[b] - A[b]
            o = (_cross(ea, A[b] - A[a]), _cross(ea, B[b] - A[a]))
            o += (_cross(eb, A[a] - A[b]), _cross(eb, B[a] - A[b]))
            crossing = bool(o[0] * o[1] < 0.0 and o[2] * o[3] < 0.0)
            return a, b, _meeting_point(A[a], B[a], A[b], B[b]), crossing
    return None


def _meeting_point(a0, a1, b0, b1) -> np.ndarray:
    ea, eb = a1 - a0, b1 - b0
    den = float(_cross(ea, eb))
    if den != 0.0:
        t = float(_cross(b0 - a0, eb)) / den
        if 0.0 <= t <= 1.0:
            return a0 + t * ea
    cands = [
        (_point_segment(p, s0, s1)[0], p)
        for p, s0, s1 in ((a0, b0, b1), (a1, b0, b1), (b0, a0, a1), (b1, a0, a1))
    ]
    return min(cands, key=lambda c: float(c[0]))[1]


def check_polygon(vertices, what: str = "vertices") -> np.ndarray:
    """The vertices of a simple polygon as a counter-clockwise ``(k, 2)`` float array.

    Args:
        vertices: ``[[x, y], ...]`` [m], either orientation, convex or not.
        what: the argument's name in messages (``vertices``, a key path).

    Raises:
        GeometryError: not a list of ``[x, y]`` pairs, fewer than 3 vertices, non-finite
            numbers, two coinciding vertices, zero area, or two edges that cross or touch
            (``found`` names them, e.g. ``edges 1 and 4 cross at (1.2, 0.5)``).
    """
    V = _as_vertices(vertices, what)
    k = len(V)
    tol = REL_TOL * max(float(np.hypot(*(V.max(axis=0) - V.min(axis=0)))), 1e-300)
    simple = "a simple polygon (no two edges crossing or touching)"
    order = np.lexsort((V[:, 1], V[:, 0]))
    same = np.flatnonzero(np.all(V[order[1:]] == V[order[:-1]], axis=1))
    if same.size:
        i, j = sorted((int(order[same[0]]), int(order[same[0] + 1])))
        raise GeometryError(what, simple, f"vertices {i} and {j} coincide at {_pt(V[i])}")
    edge = np.hypot(*(np.roll(V, -1, axis=0) - V).T)
    short = np.flatnonzero(edge <= tol)
    if short.size:
        i = int(short[0])
        raise GeometryError(what, simple, f"vertices {i} and {(i + 1) % k} coincide at {_pt(V[i])}")
    hit = _edge_pairs(V, tol)
    if hit is not None:
        i, j, p, crossing = hit
        verb = "cross" if crossing else "touch"
        raise GeometryError(what, simple, f"edges {i} and {j} {verb} at {_pt(p)}")
    area = signed_area(V)
    if abs(area) <= tol * tol / REL_TOL:
        raise GeometryError(what, "a polygon of non-zero area", f"area {area:.3g} m^2")
    if area < 0.0:
        V = np.vstack([V[:1], V[:0:-1]])
    return V


def point_distance(P, ccw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact signed distance [m] from points ``P`` ``(..., 2)`` to a simple polygon (negative
    inside) and its gradient ``(..., 2)``, a unit vector (module doc).

    Args:
        P: points ``(..., 2)`` [m].
        ccw: the polygon's vertices ``(k, 2)`` (as :func:`check_polygon` returns them; the
            orientation only matters for the gradient on the boundary).
    """
    P = np.asarray(P, dtype=float)
    V = np.asarray(ccw, dtype=float)
    shape = P.shape[:-1]
    flat = P.reshape(-1, 2)
    A, B = V[None, :, :], np.roll(V, -1, axis=0)[None, :, :]
    d = np.empty(flat.shape[0])
    grad = np.empty((flat.shape[0], 2))
    rows = max(1, _CHUNK // len(V))
    for s in range(0, flat.shape[0], rows):
        p = flat[s : s + rows, None, :]
        dist, C = _point_segment(p, A, B)
        e = np.argmin(dist, axis=1)
        idx = np.arange(dist.shape[0])
        dmin, c = dist[idx, e], C[idx, e]
        ya, yb = A[..., 1], B[..., 1]
        straddle = (ya > p[..., 1]) != (yb > p[..., 1])
        dy = np.where(straddle, yb - ya, 1.0)
        xcut = A[..., 0] + (p[..., 1] - ya) * (B[..., 0] - A[..., 0]) / dy
        inside = (np.count_nonzero(straddle & (p[..., 0] < xcut), axis=1) % 2) == 1
        sign = np.where(inside, -1.0, 1.0)
        rel = p[:, 0, :] - c
        on = dmin <= 0.0
        ed = (B - A)[0, e]
        normal = np.stack([ed[:, 1], -ed[:, 0]], axis=-1)
        normal /= np.hypot(normal[:, 0], normal[:, 1])[:, None]
        unit = rel / np.where(on, 1.0, dmin)[:, None]
        d[s : s + rows] = sign * dmin
        grad[s : s + rows] = np.where(on[:, None], normal, sign[:, None] * unit)
    return d.reshape(shape), grad.reshape(shape + (2,))


#: relative tolerance of "convex" and "collinear": |cross(u, v)| <= ANGLE_TOL |u| |v|
ANGLE_TOL = 1e-12


def _turns(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per vertex of a closed polygon: cross of its two edges, and that cross's tolerance."""
    u = V - np.roll(V, 1, axis=0)
    w = np.roll(V, -1, axis=0) - V
    scale = np.hypot(u[:, 0], u[:, 1]) * np.hypot(w[:, 0], w[:, 1])
    return _cross(u, w), ANGLE_TOL * scale


def is_convex(ccw: np.ndarray) -> bool:
    """Whether a counter-clockwise polygon ``(k, 2)`` turns left (or goes straight) at every
    vertex (to :data:`ANGLE_TOL`)."""
    turn, tol = _turns(np.asarray(ccw, dtype=float))
    return bool(np.all(turn >= -tol))


def _drop_straight(V: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """The indices ``idx`` of a closed polygon without its collinear (straight) vertices."""
    turn, tol = _turns(V[idx])
    keep = np.abs(turn) > tol
    return idx[keep] if np.count_nonzero(keep) >= 3 else idx


def _ear_blocked(V, alive, a, b, c) -> bool:
    """Whether a remaining vertex other than ``a, b, c`` lies in the closed triangle."""
    others = alive.copy()
    others[[a, b, c]] = False
    X = V[others]
    if not len(X):
        return False
    A, B, C = V[a], V[b], V[c]
    inside = (_cross(B - A, X - A) >= 0.0) & (_cross(C - B, X - B) >= 0.0)
    inside &= _cross(A - C, X - C) >= 0.0
    return bool(np.any(inside))


def _triangulate(V: np.ndarray, order: np.ndarray):
    """Ear clipping of the CCW polygon ``V[order]``: triangles (index triples, CCW) and the
    diagonals ``(a, b)`` between them."""
    k = len(order)
    nxt = {int(order[i]): int(order[(i + 1) % k]) for i in range(k)}
    prv = {b: a for a, b in nxt.items()}
    alive = np.zeros(len(V), dtype=bool)
    alive[order] = True
    tris, diags = [], []
    i, misses, count = int(order[0]), 0, k
    while count > 3:
        p, n = prv[i], nxt[i]
        turn = float(_cross(V[i] - V[p], V[n] - V[i]))
        stalled = misses > count
        if stalled:  # rounding: clip the most convex vertex left
            cand = [j for j in nxt if alive[j]]
            i = max(cand, key=lambda j: float(_cross(V[j] - V[prv[j]], V[nxt[j]] - V[j])))
            p, n = prv[i], nxt[i]
            turn = 1.0
        if turn > 0.0 and (stalled or not _ear_blocked(V, alive, p, i, n)):
            tris.append((p, i, n))
            diags.append((p, n))
            nxt[p], prv[n] = n, p
            alive[i] = False
            del nxt[i], prv[i]
            count -= 1
            i, misses = p, 0
        else:
            i, misses = n, misses + 1
    a = next(iter(nxt))
    tris.append((prv[a], a, nxt[a]))
    return tris, diags


def _merge(pieces: dict, owner: dict, a: int, b: int, V: np.ndarray, new_id: int) -> bool:
    """Remove the diagonal ``a-b`` between two pieces when the union stays convex."""
    x, y = owner.get((a, b)), owner.get((b, a))
    if x is None or y is None or x == y:
        return False
    P, Q = pieces[x], pieces[y]
    i, j = P.index(b), Q.index(a)
    P1 = P[i:] + P[:i]  # b ... a
    Q1 = Q[j:] + Q[:j]  # a ... b
    for prev, cur, nxt in ((P1[-2], a, Q1[1]), (Q1[-2], b, P1[1])):
        u, w = V[cur] - V[prev], V[nxt] - V[cur]
        if float(_cross(u, w)) < -ANGLE_TOL * float(np.hypot(*u) * np.hypot(*w)):
            return False
    merged = P1 + Q1[1:-1]
    del pieces[x], pieces[y], owner[(a, b)], owner[(b, a)]
    pieces[new_id] = merged
    for s, t in zip(merged, merged[1:] + merged[:1], strict=True):
        owner[(s, t)] = new_id
    return True


def convex_pieces(ccw: np.ndarray) -> tuple[np.ndarray, ...]:
    """Convex counter-clockwise pieces ``(k_i, 2)`` whose union is the simple CCW polygon
    ``ccw`` and whose interiors are disjoint (ear clipping, then Hertel-Mehlhorn merging; module
    doc). A convex polygon is returned as its one piece, unchanged."""
    V = np.asarray(ccw, dtype=float)
    if is_convex(V):
        return (V,)
    order = _drop_straight(V, np.arange(len(V)))
    tris, diags = _triangulate(V, order)
    pieces = {t: list(tri) for t, tri in enumerate(tris)}
    owner = {}
    for t, tri in pieces.items():
        for s, u in zip(tri, tri[1:] + tri[:1], strict=True):
            owner[(s, u)] = t
    new_id = len(tris)
    for a, b in diags:
        if _merge(pieces, owner, a, b, V, new_id):
            new_id += 1
    out = []
    for piece in pieces.values():
        idx = _drop_straight(V, np.array(piece))
        out.append(V[idx])
    return tuple(out)


def convex_hull(points) -> np.ndarray:
    """The convex hull of points ``(m, 2)`` as a counter-clockwise ``(k, 2)`` array without
    collinear vertices, starting at the least ``(x, y)`` (Andrew's monotone chain). Fewer than
    3 distinct or only collinear points give their 1 or 2 extreme points."""
    P = np.unique(np.asarray(points, dtype=float).reshape(-1, 2), axis=0)  # sorted by x, y
    if len(P) < 3:
        return P

    def chain(pts):
        out = []
        for p in pts:
            while len(out) >= 2 and float(_cross(out[-1] - out[-2], p - out[-1])) <= 0.0:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(P), chain(P[::-1])
    return np.array(lower[:-1] + upper[:-1])


def disc_polygon(center, r: float, sides: int = 16) -> np.ndarray:
    """The regular ``sides``-gon circumscribed about the disc ``(center, r)`` (it contains the
    disc; its edges touch the circle), counter-clockwise ``(sides, 2)``, a vertex at angle 0:
    circumradius ``r / cos(pi / sides)``.

    Raises:
        GeometryError: ``r`` not a finite number > 0, ``sides`` not an integer >= 3.
    """
    if isinstance(sides, bool) or not isinstance(sides, (int, np.integer)) or sides < 3:
        raise GeometryError("sides", "an integer >= 3", sides)
    if isinstance(r, bool) or not (isinstance(r, (int, float, np.number)) and math.isfinite(r)):
        raise GeometryError("r", "a finite number > 0 [m]", r)
    if not r > 0.0:
        raise GeometryError("r", "a finite number > 0 [m]", r)
    c = np.asarray(center, dtype=float).reshape(2)
    R = float(r) / math.cos(math.pi / sides)
    ang = 2.0 * math.pi * np.arange(sides) / sides
    return c + R * np.column_stack([np.cos(ang), np.sin(ang)])
