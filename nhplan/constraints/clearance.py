r"""Exact clearance between a polygonal footprint and the world's obstacles, with spatial
culling.

Footprint. The robot is the union of convex counter-clockwise pieces :math:`A_f` with vertices
:math:`v` in the *base frame*, the frame whose world pose is ``q[0:3] = (x, y, theta)``; a
vertex is in the world at :math:`a(q) = p + R(\theta) v`, :math:`p = (x, y)`.

Signed distance of two convex polygons ``A`` (moving) and ``B`` (fixed). The separation along
a unit direction ``u`` is :math:`s_u = \min_{b \in B} u \cdot b - \max_{a \in A} u \cdot a`; the
signed distance is :math:`d = \max_u s_u`: the Euclidean distance when they are apart and minus
the penetration depth when they overlap. By the separating-axis theorem the edge normals of the
two polygons hold the maximum when ``d <= 0``; when ``d > 0`` the closest pair of points has a
vertex of one polygon and a point of an edge of the other, so

.. math::  d = \begin{cases} \min_{\text{vertex-edge pairs}} |a - b| & \text{if }
           \sigma > 0, \\ \sigma = \max_{\text{edge normals } n} \min_{\text{vertices}}
           n \cdot (\dots) & \text{otherwise,} \end{cases}

exact and continuous (both are 0 at contact). A disc obstacle (centre ``c``, radius ``r``) is
the point ``c`` with ``d = d(A, \{c\}) - r``.

Derivative. Every case is :math:`d = n \cdot (w_A - w_B)` locally, ``n`` a unit vector and
``w_A`` a *material* point of ``A`` (a vertex, the closest point of an edge, or the point of
the supporting line of ``A``'s edge that faces ``B``'s vertex); moving ``A`` rigidly,

.. math::  \frac{\partial d}{\partial (x, y)} = n, \qquad
           \frac{\partial d}{\partial \theta} = n \cdot J (w_A - p), \qquad
           J = \begin{bmatrix} 0 & -1 \\ 1 & 0 \end{bmatrix},

with ``n = (w_A - w_B) / |w_A - w_B|`` apart, ``n = -n_k`` and ``w_A = b_j`` for the axis of
``A``'s edge ``k`` (outward normal ``n_k``, ``b_j`` the vertex of ``B`` that attains the
minimum), ``n = n_l`` and ``w_A = a_i`` for ``B``'s edge ``l``. This is the exact gradient of
the active term; where two terms tie (parallel edges in contact, a closest point switching)
the derivative is that of one of them (a set of measure zero along a motion).

Constraints. One function per (obstacle piece, footprint piece) pair,
:math:`g = \text{clearance} - d \le 0`, ordered obstacle, obstacle piece, footprint piece.

Culling. Each piece has a bounding circle (centre the mean of its vertices, which lies inside a
convex piece). With centre distance :math:`\rho`, :math:`\rho - r_A - r_B \le d \le \rho` (a
disc obstacle: minus its radius on both sides). A pair whose lower bound exceeds
``clearance + cull`` is not computed: its value is ``clearance - (rho - r_A - r_B) < -cull``
and its derivative 0, exact for the penalty (zero with its derivative for
``g + margin < 0`` whenever the planner's margin is below ``cull``). :meth:`Clearance.min_clearance`
computes every pair whose lower bound is below the least upper bound, so it stays exact.

The clearance over the motion between checked points is certified in :mod:`.certify`, from
:meth:`Clearance.pair_table` and :meth:`Clearance.swept_bound`.
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import GeometryError
from .base import Constraint, as_batch
from .obstacles import _number

#: default culling margin [m]: pairs farther apart than ``clearance + cull`` are bounds only
CULL = 0.25
#: rows of vertex-edge work per vectorised chunk
_CHUNK = 2048


def _rot(v: np.ndarray) -> np.ndarray:
    """``J v``: ``v`` turned by +90 degrees, ``(..., 2)``."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _area2(P: np.ndarray) -> float:
    """Twice the signed area, about the first vertex (exact for map-sized coordinates)."""
    R = P - P[0]
    return float(np.sum(R[:, 0] * np.roll(R[:, 1], -1) - np.roll(R[:, 0], -1) * R[:, 1]))


def convex_ccw(piece, what: str = "footprint piece") -> np.ndarray:
    """A convex polygon ``(k, 2)`` as a counter-clockwise float array (a clockwise one is
    reversed).

    Raises:
        GeometryError: not ``k >= 3`` finite ``[x, y]`` pairs, zero area, or not convex.
    """
    try:
        P = np.array(piece, dtype=float)
    except (TypeError, ValueError):
        raise GeometryError(what, "a list of [x, y] vertices [m]", piece) from None
    if P.ndim != 2 or P.shape[1] != 2 or P.shape[0] < 3:
        raise GeometryError(what, "at least 3 vertices [x, y] [m]", piece)
    if not np.all(np.isfinite(P)):
        raise GeometryError(what, "finite numbers", piece)
    a2 = _area2(P)
    if not abs(a2) > 1e-12 * max(1.0, float(np.max(np.abs(P - P[0])))) ** 2:
        raise GeometryError(what, "a polygon of non-zero area", piece)
    if a2 < 0.0:
        P = P[::-1].copy()
    e = np.roll(P, -1, axis=0) - P
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    if np.any(cross < -1e-12 * float(np.max(np.abs(e))) ** 2):
        raise GeometryError(what, "a convex polygon", piece)
    return P


class _Pieces:
    """Convex pieces padded to a common vertex count: vertices ``V`` ``(p, K, 2)``, valid
    vertices ``vm`` and edges ``em`` ``(p, K)``, next-vertex index ``nxt`` ``(p, K)``,
    bounding circles ``centre`` ``(p, 2)`` and ``rad`` ``(p,)``, disc radii ``r`` ``(p,)``."""

    def __init__(self, polys, discs=()):
        counts = [len(P) for P in polys] + [1] * len(discs)
        K = max(counts) if counts else 1
        p = len(counts)
        self.V = np.zeros((p, K, 2))
        self.vm = np.zeros((p, K), dtype=bool)
        self.em = np.zeros((p, K), dtype=bool)
        self.nxt = np.zeros((p, K), dtype=int)
        self.centre = np.zeros((p, 2))
        self.rad = np.zeros(p)
        self.r = np.zeros(p)
        for i, P in enumerate(polys):
            k = len(P)
            self.V[i, :k], self.V[i, k:] = P, P[-1]
            self.vm[i, :k] = self.em[i, :k] = True
            self.nxt[i] = np.minimum(np.arange(1, K + 1), k) % k
            self.centre[i] = P.mean(axis=0)
            self.rad[i] = np.max(np.hypot(*(P - self.centre[i]).T))
        for j, (c, r) in enumerate(discs):
            i = len(polys) + j
            self.V[i, :] = self.centre[i] = c
            self.vm[i, 0] = True
            self.r[i] = self.rad[i] = r


class Footprint:
    """The robot's footprint: convex counter-clockwise pieces ``(k_i, 2)`` [m] in the base
    frame (module doc); clockwise pieces are reversed.

    Attributes:
        pieces: the pieces, a tuple of read-only ``(k_i, 2)`` arrays.
        radius: the largest vertex distance from the base origin [m].

    Raises:
        GeometryError: no piece, or a piece that is not a convex polygon of finite numbers.
    """

    def __init__(self, pieces):
        if isinstance(pieces, np.ndarray) and pieces.ndim == 2:
            pieces = [pieces]
        pieces = list(pieces)
        if not pieces:
            raise GeometryError("footprint", "at least one convex polygon", "none")
        out = []
        for i, P in enumerate(pieces):
            A = convex_ccw(P, f"footprint piece {i}")
            A.setflags(write=False)
            out.append(A)
        self.pieces = tuple(out)
        self.radius = float(max(np.max(np.hypot(P[:, 0], P[:, 1])) for P in self.pieces))
        self._padded = _Pieces(self.pieces)

    def world(self, q) -> list[np.ndarray]:
        """The pieces in the world at the pose ``q[0:3] = (x, y, theta)``."""
        q = np.asarray(q, dtype=float)
        c, s = math.cos(q[2]), math.sin(q[2])
        R = np.array([[c, -s], [s, c]])
        return [P @ R.T + q[:2] for P in self.pieces]

    def outline(self) -> list[np.ndarray]:
        """Outline polygons ``(k, 2)`` (counter-clockwise, not closed) of the union of the
        pieces, for drawing and printing."""
        import shapely
        import shapely.geometry

        union = shapely.union_all([shapely.Polygon(P) for P in self.pieces])
        parts = getattr(union, "geoms", [union])
        out = []
        for g in parts:
            ring = shapely.geometry.polygon.orient(g, 1.0).exterior
            out.append(np.asarray(ring.coords, dtype=float)[:-1])
        return out

    def __repr__(self) -> str:
        return f"Footprint({len(self.pieces)} pieces, radius={self.radius:.4g})"


def _world_vertices(V, Q, fi):
    """World vertices ``(R, K, 2)`` of base-frame pieces ``V[fi]`` at the poses ``Q``."""
    c, s = np.cos(Q[:, 2])[:, None], np.sin(Q[:, 2])[:, None]
    v = V[fi]
    return np.stack(
        [Q[:, :1] + c * v[..., 0] - s * v[..., 1], Q[:, 1:2] + s * v[..., 0] + c * v[..., 1]],
        axis=-1,
    )


def _vertex_edge(P, pm, E0, E1, em):
    """Least distance from the vertices ``P`` ``(R, K, 2)`` (valid ``pm``) to the edges
    ``E0 -> E1`` ``(R, L, 2)`` (valid ``em``): ``(dist, vertex, closest point)``, ``(R,)``,
    ``(R, 2)``, ``(R, 2)``."""
    e = E1 - E0  # (R, L, 2)
    ee = np.einsum("rlj,rlj->rl", e, e)
    rel = P[:, :, None, :] - E0[:, None, :, :]  # (R, K, L, 2)
    t = np.einsum("rklj,rlj->rkl", rel, e) / np.where(ee > 0.0, ee, 1.0)[:, None, :]
    t = np.clip(t, 0.0, 1.0)
    diff = rel - t[..., None] * e[:, None, :, :]
    dist = np.hypot(diff[..., 0], diff[..., 1])
    dist = np.where(pm[:, :, None] & em[:, None, :], dist, np.inf)
    R, K, L = dist.shape
    flat = np.argmin(dist.reshape(R, -1), axis=1)
    k, j = np.divmod(flat, L)
    rows = np.arange(R)
    near = E0[rows, j] + t[rows, k, j, None] * e[rows, j]
    return dist[rows, k, j], P[rows, k], near


def _separation(E0, E1, em, P, pm):
    """Largest separation over the outward normals of the CCW edges ``E0 -> E1`` ``(R, K, 2)``
    of the points ``P`` ``(R, L, 2)``: ``(sep, normal, attaining point)``."""
    e = E1 - E0
    ln = np.hypot(e[..., 0], e[..., 1])
    n = np.stack([e[..., 1], -e[..., 0]], axis=-1) / np.where(ln > 0.0, ln, 1.0)[..., None]
    s = np.einsum("rkj,rklj->rkl", n, P[:, None, :, :] - E0[:, :, None, :])
    s = np.where(pm[:, None, :], s, np.inf)
    j = np.argmin(s, axis=2)  # (R, K)
    smin = np.take_along_axis(s, j[..., None], axis=2)[..., 0]
    smin = np.where(em & (ln > 0.0), smin, -np.inf)
    k = np.argmax(smin, axis=1)
    rows = np.arange(len(k))
    return smin[rows, k], n[rows, k], P[rows, j[rows, k]]


def pair_distance(F: _Pieces, W: _Pieces, Q, fi, oi, gradient: bool = True):
    """Exact signed distances ``(R,)`` between footprint pieces ``fi`` at the poses ``Q``
    ``(R, >=3)`` and obstacle pieces ``oi`` (module doc), and ``d d / d(x, y, theta)``
    ``(R, 3)`` (None without ``gradient``)."""
    A = _world_vertices(F.V, Q, fi)
    A1 = np.take_along_axis(A, F.nxt[fi][..., None], axis=1)
    am, aem = F.vm[fi], F.em[fi]
    B = W.V[oi]
    B1 = np.take_along_axis(B, W.nxt[oi][..., None], axis=1)
    bm, bem = W.vm[oi], W.em[oi]
    d1, wa1, wb1 = _vertex_edge(A, am, B, B1, bem)  # A's vertices, B's edges
    d2, wb2, wa2 = _vertex_edge(B, bm, A, A1, aem)  # B's vertices, A's edges
    use1 = d1 <= d2
    dist = np.where(use1, d1, d2)
    sa, na, pb = _separation(A, A1, aem, B, bm)  # A's edge normals
    sb, nb, pa = _separation(B, B1, bem, A, am)  # B's edge normals
    on_a = sa >= sb
    sep = np.where(on_a, sa, sb)
    apart = sep > 0.0
    d = np.where(apart, dist, sep) - W.r[oi]
    if not gradient:
        return d, None
    wa = np.where(use1[:, None], wa1, wa2)
    diff = wa - np.where(use1[:, None], wb1, wb2)
    n_ap = diff / np.where(dist > 0.0, dist, 1.0)[:, None]
    n_sep = np.where(on_a[:, None], -na, nb)
    w_sep = np.where(on_a[:, None], pb, pa)
    n = np.where(apart[:, None], n_ap, n_sep)
    w = np.where(apart[:, None], wa, w_sep)
    grad = np.column_stack([n, np.einsum("rj,rj->r", n, _rot(w - Q[:, :2]))])
    return d, grad


def _obstacle_parts(obstacles):
    """Polygon pieces and discs of the obstacles, with per piece its obstacle index and a
    label: ``(polys, discs, owner, labels)``."""
    polys, discs, owner, labels = [], [], [], []
    disc_owner, disc_labels = [], []
    for j, ob in enumerate(obstacles):
        if ob.kind == "disc":
            discs.append((np.asarray(ob.center, dtype=float), float(ob.radius)))
            disc_owner.append(j)
            disc_labels.append(ob.label)
            continue
        pieces = tuple(ob.pieces)
        if not pieces:
            raise GeometryError(f"obstacles[{j}]", "a disc or convex pieces", ob.label)
        for p, P in enumerate(pieces):
            polys.append(convex_ccw(P, f"obstacles[{j}] piece {p}"))
            owner.append(j)
            labels.append(f"{ob.label} piece {p}")
    return polys, discs, owner + disc_owner, labels + disc_labels


class Clearance(Constraint):
    r"""Exact clearance between a polygonal :class:`Footprint` and obstacles (module doc):
    one function per (obstacle piece, footprint piece) pair, ordered obstacle, its pieces,
    footprint piece.

    Args:
        obstacles: obstacle objects (``kind``, and ``pieces`` or ``center``/``radius``).
        footprint: a :class:`Footprint` (or its pieces).
        clearance: the margin [m] >= 0.
        cull: the culling margin [m] >= 0 (module doc; larger than the planner's
            ``constraint_margin``).

    Attributes:
        pairs_computed: number of (point, pair) distances computed exactly so far.

    Raises:
        GeometryError: a bad footprint, clearance or obstacle.
    """

    kind = "obstacle"

    def __init__(self, obstacles, footprint, clearance=0.0, cull: float = CULL):
        self.obstacles = tuple(obstacles)
        self.footprint = footprint if isinstance(footprint, Footprint) else Footprint(footprint)
        self.clearance = _number("clearance", clearance, nonneg=True)
        self.cull = _number("cull", cull, nonneg=True)
        polys, discs, owner, labels = _obstacle_parts(self.obstacles)
        self._O = _Pieces(polys, discs)
        order = np.argsort(np.asarray(owner, dtype=int), kind="stable")
        self._O = _take(self._O, order)
        self._owner = np.asarray(owner, dtype=int)[order]
        labels = [labels[i] for i in order]
        nf = len(self.footprint.pieces)
        self._nf = nf
        self.names = tuple(
            f"{lab} - footprint piece {i} >= {self.clearance:g} [m]"
            for lab in labels
            for i in range(nf)
        )
        self.pairs_computed = 0
        self._memo = None

    @property
    def width(self) -> float:
        """The footprint's radius [m] (a half-extent bound, used by the detour escape)."""
        return self.footprint.radius

    def _bounds(self, Q):
        """Centre distances ``(N, P)`` and the lower and upper bounds of every pair's distance
        (``P = pieces x footprint pieces``, obstacle-major)."""
        F, W = self.footprint._padded, self._O
        c, s = np.cos(Q[:, 2:3]), np.sin(Q[:, 2:3])
        fx, fy = F.centre[None, :, 0], F.centre[None, :, 1]
        cx = (Q[:, :1] + c * fx - s * fy)[:, None, :]  # (N, 1, nf)
        cy = (Q[:, 1:2] + s * fx + c * fy)[:, None, :]
        dx, dy = cx - W.centre[None, :, None, 0], cy - W.centre[None, :, None, 1]
        rho = np.sqrt(dx * dx + dy * dy)  # (N, no, nf)
        lo = rho - (F.rad[None, None, :] + W.rad[None, :, None])
        hi = rho - W.r[None, :, None]
        N = len(Q)
        return lo.reshape(N, -1), hi.reshape(N, -1)

    def _exact(self, Q, rows, pairs, gradient):
        """Exact distances (and gradients) of the (point ``rows``, pair ``pairs``) list."""
        self.pairs_computed += len(rows)
        d = np.empty(len(rows))
        g = np.zeros((len(rows), 3)) if gradient else None
        for a in range(0, len(rows), _CHUNK):
            r, pr = rows[a : a + _CHUNK], pairs[a : a + _CHUNK]
            oi, fi = np.divmod(pr, self._nf)
            dd, gg = pair_distance(self.footprint._padded, self._O, Q[r], fi, oi, gradient)
            d[a : a + _CHUNK] = dd
            if gradient:
                g[a : a + _CHUNK] = gg
        return d, g

    def distances(self, Q, gradient: bool = True):
        """Pair distances ``(N, P)`` [m] (exact for the pairs within ``clearance + cull``,
        the lower bound elsewhere) and their gradients ``(N, P, 3)`` (0 where culled)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        memo = self._memo
        if memo is not None and memo[0].shape == Q.shape and np.array_equal(memo[0], Q):
            if memo[2] is not None or not gradient:
                return memo[1], memo[2]
        lo, _ = self._bounds(Q)
        d = lo.copy()
        grad = np.zeros(d.shape + (3,)) if gradient else None
        rows, pairs = np.nonzero(lo <= self.clearance + self.cull)
        de, ge = self._exact(Q, rows, pairs, gradient)
        d[rows, pairs] = de
        if gradient:
            grad[rows, pairs] = ge
        self._memo = (Q.copy(), d, grad)
        return d, grad

    def values(self, Q, U):
        Q, U = as_batch(Q, U)
        # with the gradient: the integrand asks for the Jacobians at the same points next
        return self.clearance - self.distances(Q)[0]

    def jacobians(self, Q, U):
        Q, U = as_batch(Q, U)
        N, n = Q.shape
        _, grad = self.distances(Q)
        dq = np.zeros((N, self.size, n))
        dq[:, :, :3] = -grad
        return dq, np.zeros((N, self.size, U.shape[1]))

    def pair_table(self, Q, normals: bool = False):
        """Every pair's distance at each state ``(N, P)`` [m]: exact for the pairs whose lower
        bound is below the least upper bound at that state (they hold the minimum), the
        bounding-circle lower bound elsewhere; with ``normals`` also the unit directions
        ``dd/d(x, y)`` ``(N, P, 2)`` of the exact ones (zero elsewhere)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        lo, hi = self._bounds(Q)
        rows, pairs = np.nonzero(lo <= hi.min(axis=1, keepdims=True))
        d, g = self._exact(Q, rows, pairs, normals)
        lo[rows, pairs] = d
        if not normals:
            return lo, None
        n = np.zeros(lo.shape + (2,))
        n[rows, pairs] = g[:, :2]
        return lo, n

    def point_min(self, Q) -> np.ndarray:
        """Exact least signed distance [m] over every pair at each state, ``(N,)`` (only
        the pairs whose lower bound is below the least upper bound are computed)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        if not self.size:
            return np.full(len(Q), np.inf)
        return self.pair_table(Q)[0].min(axis=1)

    def swept_bound(self, C, n) -> np.ndarray:
        r"""Lower bounds ``(S, P)`` [m] of every pair's distance over Bezier segments ``C``
        ``(S, 4, 3)`` of ``(x, y, theta)``, along fixed directions ``n`` ``(S, P, 2)`` (unit,
        from the obstacle to the footprint; zero rows give ``-inf``): the separation
        :math:`\min_i n \cdot a_i(t) - \max_b n \cdot b - r` bounded below by the control
        points' least :math:`n \cdot p` (the curve lies in their hull) and each vertex's least
        :math:`n \cdot R(\theta) v` over the hull's range of :math:`\theta`."""
        F, W = self.footprint._padded, self._O
        oi, fi = np.divmod(np.arange(self.size), self._nf)
        lo_t, hi_t = C[:, :, 2].min(axis=1), C[:, :, 2].max(axis=1)  # (S,)
        np_ = np.einsum("spj,skj->spk", n, C[:, :, :2]).min(axis=2)  # (S, P)
        V = F.V[fi]  # (P, K, 2)
        rv = np.hypot(V[..., 0], V[..., 1])
        beta = np.arctan2(V[..., 1], V[..., 0])[None] - np.arctan2(n[..., 1], n[..., 0])[..., None]
        x0, x1 = lo_t[:, None, None] + beta, hi_t[:, None, None] + beta  # cos(theta + beta)
        k = np.ceil((x0 - math.pi) / (2.0 * math.pi))
        wraps = math.pi + 2.0 * math.pi * k <= x1
        cmin = np.where(wraps, -1.0, np.minimum(np.cos(x0), np.cos(x1)))
        rot = (rv[None] * cmin).min(axis=2)  # (S, P)
        B = W.V[oi]  # (P, L, 2)
        hb = np.where(W.vm[oi][None], np.einsum("spj,plj->spl", n, B), -np.inf).max(axis=2)
        out = np_ + rot - hb - W.r[oi][None]
        return np.where(np.any(n != 0.0, axis=2), out, -np.inf)

    def min_clearance(self, Q) -> float | None:
        """Least footprint-obstacle signed distance [m] over the states ``Q`` (exact), None
        without obstacles."""
        if not self.obstacles:
            return None
        return float(np.min(self.point_min(Q)))

    def per_obstacle(self, Q) -> np.ndarray:
        """Exact least signed distance [m] to each obstacle at each state, ``(N, M)``."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        N, P = len(Q), self.size
        rows, pairs = np.divmod(np.arange(N * P), P)
        d, _ = self._exact(Q, rows, pairs, False)
        out = np.full((N, len(self.obstacles)), np.inf)
        np.minimum.at(out, (rows, self._owner[pairs // self._nf]), d)
        return out


def _take(P: _Pieces, order) -> _Pieces:
    for name in ("V", "vm", "em", "nxt", "centre", "rad", "r"):
        setattr(P, name, getattr(P, name)[order])
    return P
