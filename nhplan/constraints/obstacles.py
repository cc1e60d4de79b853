r"""Obstacles in the plane of the base (discs and boxes) against the robot's footprint.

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

    def __repr__(self) -> str:
        return f"Box(center={self.center.tolist()}, size={self.size.tolist()}, yaw={self.yaw})"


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
        obstacles: :class:`Disc` and :class:`Box` objects (world frame).
        footprint: discs ``[[x, y, r], ...]`` [m] in the base frame
            (see :func:`footprint_from_robot`).
        clearance: the margin [m] >= 0.

    Raises:
        GeometryError: a bad footprint or clearance, or an obstacle that is not a Disc/Box.
    """

    kind = "obstacle"

    def __init__(self, obstacles, footprint, clearance=0.0):
        obstacles = list(obstacles)
        for i, ob in enumerate(obstacles):
            if not isinstance(ob, (Disc, Box)):
                raise GeometryError(f"obstacles[{i}]", "a Disc or a Box", type(ob).__name__)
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


# -- footprint from the URDF -----------------------------------------------------------------
def cover_rectangle(center, half, yaw: float) -> np.ndarray:
    r"""Discs ``(k, 3)`` covering a rectangle of half sizes ``half = (a, b)`` [m], centre and
    yaw: ``k = ceil(a_max / a_min)`` discs along the long side, each covering a
    ``(2 a_max / k) x (2 a_min)`` cell from its centre, radius
    :math:`\sqrt{(a_{max}/k)^2 + a_{min}^2} \le \sqrt 2\, a_{min}`."""
    a, b = float(half[0]), float(half[1])
    long_x = a >= b
    big, small = (a, b) if long_x else (b, a)
    k = max(1, math.ceil(big / small - 1e-9)) if small > 0.0 else 1
    r = math.hypot(big / k, small)
    offsets = (2.0 * np.arange(k) + 1.0) * big / k - big
    local = (
        np.stack([offsets, np.zeros(k)], axis=1)
        if long_x
        else np.stack([np.zeros(k), offsets], axis=1)
    )
    c, s = math.cos(yaw), math.sin(yaw)
    world = local @ np.array([[c, s], [-s, c]]) + np.asarray(center, dtype=float)[:2]
    return np.column_stack([world, np.full(k, r)])


def _geometry_outline(geometry, M: np.ndarray):
    """A planar outline of a collision geometry placed at ``M`` (4x4) in the root frame:
    ``("disc", centre, r)`` or ``("rect", centre, half, yaw)`` covering its projection, or None."""
    R, t = M[:3, :3], M[:3, 3]
    name = type(geometry).__name__
    if name == "Sphere":
        return ("disc", t[:2], float(geometry.radius))
    if name == "Cylinder" and abs(abs(R[2, 2]) - 1.0) < 1e-9:
        return ("disc", t[:2], float(geometry.radius))
    if name == "Box":
        h = np.asarray(geometry.halfSide, dtype=float)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts = (corners * h) @ R.T + t
    elif name == "Cylinder":
        r, hl = float(geometry.radius), float(geometry.halfLength)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts = (corners * [r, r, hl]) @ R.T + t
    elif hasattr(geometry, "vertices"):
        pts = np.asarray(geometry.vertices(), dtype=float) @ R.T + t
        if pts.size == 0:
            return None
    else:
        return None
    yaw = math.atan2(R[1, 0], R[0, 0]) if math.hypot(R[0, 0], R[1, 0]) > 1e-9 else 0.0
    c, s = math.cos(yaw), math.sin(yaw)
    local = pts[:, :2] @ np.array([[c, -s], [s, c]])  # coordinates along the yawed axes
    lo, hi = local.min(axis=0), local.max(axis=0)
    mid = 0.5 * (lo + hi)
    centre = np.array([c * mid[0] - s * mid[1], s * mid[0] + c * mid[1]])
    return ("rect", centre, 0.5 * (hi - lo), yaw)


def footprint_from_robot(robot, base_link: str | None = None) -> np.ndarray:
    r"""Covering discs ``(k, 3)`` [m] of the base from the URDF's collision geometry, in the
    frame of the URDF root link at the ground (Pinocchio's root joint frame).

    Every collision geometry attached to the base body (the root joint; with ``base_link`` only
    the link of that name) is projected onto the ground plane: spheres and vertical cylinders
    give their disc, boxes, other cylinders and meshes their bounding rectangle along the
    geometry's own yaw, covered by :func:`cover_rectangle`. To express the discs in the base
    frame of the state (the axle frame), use :func:`footprint_from_system`.

    Raises:
        GeometryError: no usable collision geometry on the base.
    """
    model = robot.model
    root_joint = 0 if robot.root == "fixed" else 1
    discs = []
    for geom in robot.collision_model.geometryObjects:
        if geom.parentJoint != root_joint:
            continue
        if base_link is not None and model.frames[geom.parentFrame].name != base_link:
            continue
        outline = _geometry_outline(geom.geometry, np.asarray(geom.placement.homogeneous))
        if outline is None:
            continue
        if outline[0] == "disc":
            discs.append(np.array([[*outline[1], outline[2]]]))
        else:
            discs.append(cover_rectangle(outline[1], outline[2], outline[3]))
    if not discs:
        where = f"link {base_link!r}" if base_link else "the base body"
        raise GeometryError(
            "robot.footprint",
            f"collision geometry (box, cylinder, sphere or mesh) on {where} of {robot.source}, "
            "or an explicit robot.footprint",
            "none",
        )
    return np.concatenate(discs, axis=0)


def footprint_from_system(system, base_link: str | None = None) -> np.ndarray:
    """:func:`footprint_from_robot` expressed in the base frame of the state ``q[0:3]`` (the
    axle frame of a wheeled system, ``system.base``)."""
    F = footprint_from_robot(system.robot, base_link)
    base = getattr(system, "base", None)
    if base is None:
        return F
    pts = np.column_stack([F[:, :2], np.zeros(len(F))])
    local = np.array([base.in_axle(p) for p in pts])
    return np.column_stack([local, F[:, 2]])
