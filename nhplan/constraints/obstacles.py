r"""Obstacles in the plane of the base (discs, boxes, polygons) against the robot's footprint.

Every obstacle has ``kind``, ``sdf(P) -> (d, grad)``, ``pieces`` (convex CCW ``(k, 2)`` arrays
in the world frame: a box its corners, a polygon its :func:`~nhplan.geometry.convex_pieces`, a
disc none), ``bounds()``, ``diameter``, ``shifted(offset)`` and ``label``. A polygon's signed
distance is the exact one of :mod:`nhplan.geometry.polygon` (:math:`C^1` outside a convex
polygon; kinks on the medial axis inside and, for a concave one, where two non-neighbouring
edges are equally near outside).

Footprint. The robot's base is covered by discs :math:`(x_i, y_i, r_i)` given in the *base
frame* -- the frame whose world pose is ``q[0:3] = (x, y, theta)`` for every wheeled kind (the
axle frame of :mod:`nhplan.systems`). Disc ``i`` is centred in the world at

.. math::  p_i(q) = (x, y) + R(\theta) (x_i, y_i), \qquad
           \frac{\partial p_i}{\partial (x, y, \theta)} =
           \begin{bmatrix} 1 & 0 & -\sin\theta\, x_i - \cos\theta\, y_i \\
                           0 & 1 & \ \ \cos\theta\, x_i - \sin\theta\, y_i \end{bmatrix}.

Constraints. For every pair of an obstacle ``O`` (signed distance function :math:`d_O`, negative
inside) and a footprint disc ``i``, with the margin ``clearance`` [m],

.. math::  g_{O,i}(q) = \text{clearance} - (d_O(p_i(q)) - r_i) \le 0, \qquad
           \frac{\partial g_{O,i}}{\partial q} = -\nabla d_O(p_i)^T
           \frac{\partial p_i}{\partial q}, \qquad
           \frac{\partial g_{O,i}}{\partial u} = 0 .

:math:`d_O(p) - r_i` is the exact signed distance between the disc and a convex obstacle when
they are apart (the closest point of the disc lies on the line to the centre) and a
penetration measure when they overlap.

Smoothness. A disc's :math:`d(p) = |p - c| - R` is :math:`C^\infty` except at its centre. A box's
exact SDF, in the box frame :math:`p' = R(-\psi)(p - c)`, :math:`e = |p'| - h` (``h`` the half
sizes),

.. math::  d(p) = \|\max(e, 0)\| + \min(\max(e_x, e_y), 0),

is :math:`C^1` everywhere outside the box, corners included (the distance to a convex set has
the continuous gradient "unit vector from the nearest point"), and its gradient is continuous
across the faces. It is not differentiable inside the box on the medial axis (the diagonal
segments where ``e_x = e_y`` and, for an oblong box, the middle segment between them), where the
nearest face switches. That does not hurt the augmentation: the penalty only acts where
``g > 0``, i.e. within ``clearance`` of the box or inside it; with ``clearance > 0`` the band
around the box is :math:`C^1`, and a footprint disc whose centre is on the medial axis is deep
inside an obstacle (a trajectory far from feasible), where a jump of the gradient on a set of
measure zero changes the integral :math:`z(T)` continuously anyway. At those points the
derivative returned is a one-sided one (the ``e_x >= e_y`` face wins).
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import GeometryError
from ..geometry.polygon import check_polygon, convex_hull, convex_pieces, point_distance
from .base import Constraint, as_batch


def _number(what: str, value, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(value, bool):
        raise GeometryError(what, "a number", value)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise GeometryError(what, "a number", value) from None
    if not math.isfinite(x):
        raise GeometryError(what, "a finite number", value)
    if positive and not x > 0.0:
        raise GeometryError(what, "a number > 0 [m]", value)
    if nonneg and not x >= 0.0:
        raise GeometryError(what, "a number >= 0 [m]", value)
    return x


def _vector2(what: str, value, positive: bool = False) -> np.ndarray:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise GeometryError(what, "two numbers [x, y] [m]", value)
    return np.array(
        [_number(f"{what}[{i}]", v, positive=positive) for i, v in enumerate(value)], dtype=float
    )


class Disc:
    r"""A disc obstacle: centre ``(x, y)`` [m] (world), radius [m].

    ``d(p) = |p - c| - R``, ``grad d = (p - c) / |p - c|`` (taken 0 at the centre).

    Raises:
        GeometryError: non-finite or malformed centre, radius < 0.
    """

    kind = "disc"

    def __init__(self, center, radius):
        self.center = _vector2("center", center)
        self.radius = _number("radius", radius, nonneg=True)

    def sdf(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance [m] and its gradient at points ``P`` ``(..., 2)``."""
        rel = P - self.center
        dist = np.hypot(rel[..., 0], rel[..., 1])
        safe = np.where(dist > 0.0, dist, 1.0)
        return dist - self.radius, np.where((dist > 0.0)[..., None], rel / safe[..., None], 0.0)

    pieces: tuple = ()  # a disc is handled as a disc

    @property
    def diameter(self) -> float:
        """Its diameter [m]."""
        return 2.0 * self.radius

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` [m]."""
        (x, y), r = self.center, self.radius
        return (float(x - r), float(y - r), float(x + r), float(y + r))

    def shifted(self, offset) -> Disc:
        """The same disc in a frame whose origin is at ``offset`` (world): centre - offset."""
        return Disc(self.center - _vector2("offset", offset), self.radius)

    @property
    def label(self) -> str:
        """Short text for messages."""
        return f"disc of radius {self.radius:g} m at {_point_text(self.center)}"

    def __repr__(self) -> str:
        return f"Disc(center={self.center.tolist()}, radius={self.radius})"


class Box:
    r"""A box obstacle: centre ``(x, y)`` [m], size ``(length, width)`` [m] along its own axes,
    yaw [rad] of its length axis from the world ``x`` axis. Exact SDF (module doc).

    Raises:
        GeometryError: non-finite numbers, a size that is not > 0.
    """

    kind = "box"

    def __init__(self, center, size, yaw=0.0):
        self.center = _vector2("center", center)
        self.size = _vector2("size", size, positive=True)
        self.yaw = _number("yaw", yaw)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        self._R = np.array([[c, -s], [s, c]])

    def sdf(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance [m] and its gradient at points ``P`` ``(..., 2)``."""
        local = (P - self.center) @ self._R  # R^T (p - c), row vectors
        sign = np.where(local >= 0.0, 1.0, -1.0)
        e = np.abs(local) - 0.5 * self.size
        out = np.maximum(e, 0.0)
        norm = np.hypot(out[..., 0], out[..., 1])
        inner = np.minimum(np.maximum(e[..., 0], e[..., 1]), 0.0)
        d = norm + inner
        outside = norm > 0.0
        g_out = out / np.where(outside, norm, 1.0)[..., None]
        xface = (e[..., 0] >= e[..., 1])[..., None]
        g_in = np.where(xface, [1.0, 0.0], [0.0, 1.0])
        grad_local = sign * np.where(outside[..., None], g_out, g_in)
        return d, grad_local @ self._R.T

    @property
    def pieces(self) -> tuple[np.ndarray, ...]:
        """Its 4 corners, counter-clockwise, as the one convex piece (world frame)."""
        half = 0.5 * self.size
        local = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]) * half
        return (local @ self._R.T + self.center,)

    @property
    def diameter(self) -> float:
        """Its diagonal [m]."""
        return float(np.hypot(*self.size))

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` [m] of its corners."""
        P = self.pieces[0]
        lo, hi = P.min(axis=0), P.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def shifted(self, offset) -> Box:
        """The same box in a frame whose origin is at ``offset`` (world): centre - offset."""
        return Box(self.center - _vector2("offset", offset), self.size, self.yaw)

    @property
    def label(self) -> str:
        """Short text for messages."""
        size = f"{self.size[0]:g} x {self.size[1]:g} m"
        return f"box {size} at {_point_text(self.center)}" + (
            f" yaw {self.yaw:g}" if self.yaw else ""
        )

    def __repr__(self) -> str:
        return f"Box(center={self.center.tolist()}, size={self.size.tolist()}, yaw={self.yaw})"


class Polygon:
    r"""A simple polygon obstacle: vertices ``[[x, y], ...]`` [m] (world), either orientation,
    convex or not. ``vertices`` is the counter-clockwise ``(k, 2)`` array (a clockwise input
    reversed, its first vertex kept first), read-only; ``pieces`` its convex pieces. Exact
    signed distance (:func:`~nhplan.geometry.point_distance`).

    Raises:
        GeometryError: see :func:`~nhplan.geometry.check_polygon` (``vertices...``).
    """

    kind = "polygon"

    def __init__(self, vertices):
        V = check_polygon(vertices, "vertices")
        self._set(V, convex_pieces(V))

    def _set(self, V: np.ndarray, pieces) -> None:
        V = np.array(V, dtype=float)
        V.setflags(write=False)
        self.vertices = V
        frozen = []
        for P in pieces:
            P = np.array(P, dtype=float)
            P.setflags(write=False)
            frozen.append(P)
        self.pieces = tuple(frozen)
        H = convex_hull(V)
        self._diameter = float(max(np.max(np.hypot(*(H - h).T)) for h in H))

    def sdf(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance [m] and its gradient at points ``P`` ``(..., 2)``."""
        return point_distance(P, self.vertices)

    @property
    def diameter(self) -> float:
        """Its diameter [m]: the largest distance between two vertices."""
        return self._diameter

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` [m] of its vertices."""
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def shifted(self, offset) -> Polygon:
        """The same polygon (same pieces) in a frame whose origin is at ``offset`` (world):
        vertices - offset."""
        o = _vector2("offset", offset)
        out = Polygon.__new__(Polygon)
        out._set(self.vertices - o, [P - o for P in self.pieces])
        return out

    @property
    def label(self) -> str:
        """Short text for messages (at its first vertex)."""
        return f"polygon of {len(self.vertices)} vertices at {_point_text(self.vertices[0])}"

    def __repr__(self) -> str:
        return f"Polygon(vertices={self.vertices.tolist()})"


def _point_text(p) -> str:
    return f"({round(float(p[0]), 6)!r}, {round(float(p[1]), 6)!r})"


def as_footprint(discs) -> np.ndarray:
    """Footprint discs ``[[x, y, r], ...]`` [m] in the base frame as a ``(k, 3)`` array.

    Raises:
        GeometryError: not a non-empty list of three finite numbers each, or a radius < 0.
    """
    try:
        F = np.array(discs, dtype=float)
    except (TypeError, ValueError):
        raise GeometryError("footprint", "a list of discs [x, y, r] [m]", discs) from None
    if F.ndim != 2 or F.shape[1] != 3 or F.shape[0] < 1:
        raise GeometryError("footprint", "a non-empty list of discs [x, y, r] [m]", discs)
    if not np.all(np.isfinite(F)):
        raise GeometryError("footprint", "finite numbers", discs)
    bad = np.flatnonzero(F[:, 2] < 0.0)
    if bad.size:
        raise GeometryError(f"footprint[{bad[0]}][2]", "a radius >= 0 [m]", F[bad[0], 2])
    return F


class Obstacles(Constraint):
    r"""Clearance between footprint discs and obstacles (module doc): ``k * M`` inequalities,
    obstacle-major (obstacle ``j``, disc ``i`` at column ``j k + i``).

    Args:
        obstacles: :class:`Disc`, :class:`Box` and :class:`Polygon` objects (world frame).
        footprint: discs ``[[x, y, r], ...]`` [m] in the base frame
            (see :func:`footprint_from_robot`).
        clearance: the margin [m] >= 0.

    Raises:
        GeometryError: a bad footprint or clearance, or an obstacle that is not a Disc, a Box
            or a Polygon.
    """

    kind = "obstacle"

    def __init__(self, obstacles, footprint, clearance=0.0):
        obstacles = list(obstacles)
        for i, ob in enumerate(obstacles):
            if not isinstance(ob, (Disc, Box, Polygon)):
                raise GeometryError(
                    f"obstacles[{i}]", "a Disc, a Box or a Polygon", type(ob).__name__
                )
        self.obstacles = tuple(obstacles)
        self.footprint = as_footprint(footprint)
        self.footprint.setflags(write=False)
        self.clearance = _number("clearance", clearance, nonneg=True)
        k = self.footprint.shape[0]
        self.names = tuple(
            f"{ob!r} - footprint disc {i} >= {self.clearance:g} [m]"
            for ob in self.obstacles
            for i in range(k)
        )

    @property
    def width(self) -> float:
        """The footprint's half-extent [m]: the largest ``hypot(x_i, y_i) + r_i`` of its discs
        (used by the detour escape)."""
        F = self.footprint
        return float(np.max(np.hypot(F[:, 0], F[:, 1]) + F[:, 2]))

    def centres(self, Q: np.ndarray) -> np.ndarray:
        """World centres of the footprint discs ``(N, k, 2)`` at states ``Q`` ``(N, n)``."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        c, s = np.cos(Q[:, 2])[:, None], np.sin(Q[:, 2])[:, None]
        fx, fy = self.footprint[None, :, 0], self.footprint[None, :, 1]
        return np.stack([Q[:, :1] + c * fx - s * fy, Q[:, 1:2] + s * fx + c * fy], axis=-1)

    def distances(self, Q) -> tuple[np.ndarray, np.ndarray]:
        """Signed distances ``(N, M, k)`` [m] between obstacles and discs, and their gradients
        with respect to the disc centres ``(N, M, k, 2)``."""
        P = self.centres(Q)
        N, k = P.shape[:2]
        d = np.empty((N, len(self.obstacles), k))
        grad = np.empty((N, len(self.obstacles), k, 2))
        for j, ob in enumerate(self.obstacles):
            dj, gj = ob.sdf(P)
            d[:, j] = dj - self.footprint[None, :, 2]
            grad[:, j] = gj
        return d, grad

    def values(self, Q, U):
        Q, U = as_batch(Q, U)
        d, _ = self.distances(Q)
        return (self.clearance - d).reshape(Q.shape[0], -1)

    def jacobians(self, Q, U):
        Q, U = as_batch(Q, U)
        N, n = Q.shape
        _, grad = self.distances(Q)  # (N, M, k, 2)
        c, s = np.cos(Q[:, 2]), np.sin(Q[:, 2])
        fx, fy = self.footprint[:, 0], self.footprint[:, 1]
        dpdth = np.stack(
            [-s[:, None] * fx - c[:, None] * fy, c[:, None] * fx - s[:, None] * fy], axis=-1
        )  # (N, k, 2)
        dq = np.zeros((N, self.size, n))
        dq[:, :, 0] = -grad[..., 0].reshape(N, -1)
        dq[:, :, 1] = -grad[..., 1].reshape(N, -1)
        dq[:, :, 2] = -np.einsum("nmkj,nkj->nmk", grad, dpdth).reshape(N, -1)
        return dq, np.zeros((N, self.size, U.shape[1]))

    def min_clearance(self, Q) -> float | None:
        """Least footprint-obstacle signed distance [m] over the states ``Q``, None without
        obstacles (negative: overlap)."""
        if not self.obstacles:
            return None
        return float(np.min(self.distances(Q)[0]))

    def per_obstacle(self, Q) -> np.ndarray:
        """Least footprint distance [m] to each obstacle at each state: ``(N, M)``."""
        return self.distances(Q)[0].min(axis=2)


# -- footprint from the URDF: moved to .footprint, the old names kept here ------------------
from .footprint import (  # noqa: E402, F401  (old imports of these names keep working)
    _geometry_outline,
    cover_rectangle,
    footprint_from_robot,
    footprint_from_system,
)
