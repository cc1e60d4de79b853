r"""Wheels read from a URDF and the planar base they drive: detection, the driven axle, radius,
track, and the velocity map of a base moving with forward speed ``v`` and yaw rate ``omega``
(shared by the differential drive, the mobile manipulator and the car's rear axle).

Planar base geometry. A wheeled robot's state ``(x, y, theta)`` is the pose in the world of
its *axle frame* ``A``: origin at the midpoint of the driven (rear) axle projected on the
ground plane, ``x`` axis forward (perpendicular to the axle), ``z`` up. The URDF root link
``B`` sits at a constant planar offset from ``A``: ``B``'s origin is ``d`` in ``A``'s axes and
``B``'s heading is ``theta + beta``. Pinocchio's planar joint moves ``B`` with the body-frame
velocity ``(vx, vy, omega)``; for ``A`` moving with forward speed ``v`` and yaw rate ``omega``

.. math::  (v_x, v_y) = R(-\beta)\,\big((v, 0) + \omega\,(-d_y, d_x)\big),
           \qquad \omega_B = \omega .

A driven wheel ``i`` with unit axis ``a_i``, centre ``p_i`` (axle frame) and radius ``r_i``
rolls without slipping when its spin rate is
:math:`\dot\varphi_i = (a_i \times e_z) \cdot v_{c,i} / r_i`, where :math:`v_{c,i}` is the
velocity of its centre (the contact point then has zero velocity, which the tests check in
Pinocchio).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import ConfigError, ConstraintError
from ..robot import Robot
from .joints import JointInfo, joint_infos

GEOMETRY_TOL = 1e-6  # geometric tolerance [m] / [rad] for reading a URDF's layout


def _urdf_joint(robot: Robot, name: str):
    return robot.urdf.joint_map.get(name)


def _origin(element) -> np.ndarray:
    T = getattr(element, "origin", None)
    return np.eye(4) if T is None else np.asarray(T, dtype=float)


def wheel_radius(robot: Robot, joint_name: str) -> tuple[float | None, str]:
    r"""Radius [m] of the wheel turned by ``joint_name``, from a cylinder (axis along the joint
    axis) or sphere centred on the joint axis, collision geometry first, then visual.

    Returns:
        ``(radius, "")`` or ``(None, reason)``.
    """
    joint = _urdf_joint(robot, joint_name)
    if joint is None:
        return None, f"joint {joint_name!r} is not in the URDF"
    link = robot.urdf.link_map.get(joint.child)
    if link is None:
        return None, f"joint {joint_name!r} has no child link"
    axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
    axis = axis / np.linalg.norm(axis)
    reasons = []
    for group in (link.collisions, link.visuals):
        for element in group:
            geom = element.geometry
            T = _origin(element)
            centre = T[:3, 3]
            off_axis = centre - axis * (centre @ axis)
            if geom.cylinder is not None:
                cyl_axis = T[:3, 2]
                if np.linalg.norm(np.cross(cyl_axis, axis)) > GEOMETRY_TOL:
                    reasons.append("its cylinder's axis is not the joint axis")
                    continue
                if np.linalg.norm(off_axis) > GEOMETRY_TOL:
                    reasons.append("its cylinder is not centred on the joint axis")
                    continue
                return float(geom.cylinder.radius), ""
            if geom.sphere is not None:
                if np.linalg.norm(off_axis) > GEOMETRY_TOL:
                    reasons.append("its sphere is not centred on the joint axis")
                    continue
                return float(geom.sphere.radius), ""
    if not reasons:
        reasons.append(f"link {link.name!r} has no cylinder or sphere geometry")
    return None, "; ".join(dict.fromkeys(reasons))


@dataclass(frozen=True)
class Wheel:
    """A rolling wheel: joint, radius [m], centre in the root frame, unit axis (root frame)."""

    joint: str
    info: JointInfo
    radius: float
    centre: np.ndarray
    axis: np.ndarray


def base_wheel_candidates(robot: Robot) -> tuple[list[Wheel], list[str]]:
    """Revolute/continuous joints on the root body with a horizontal axis and a round wheel.

    Returns:
        the candidates and, for joints on the body that were rejected, why.
    """
    infos = joint_infos(robot)
    wheels, rejected = [], []
    for info in infos.values():
        if info.parent != 1 or info.kind != "revolute":
            continue
        if abs(info.axis[2]) > GEOMETRY_TOL:
            continue  # vertical or tilted axis: a steering or pan joint, not a driven wheel
        radius, why = wheel_radius(robot, info.name)
        if radius is None:
            rejected.append(f"{info.name} ({why})")
            continue
        axis = info.axis.copy()
        axis[2] = 0.0
        wheels.append(
            Wheel(info.name, info, radius, info.origin.copy(), axis / np.linalg.norm(axis))
        )
    return wheels, rejected


def collinear_pairs(wheels: list[Wheel]) -> list[tuple[Wheel, Wheel]]:
    """Pairs of wheels whose axes lie on one line (same axis direction, centres on it)."""
    pairs = []
    for i, a in enumerate(wheels):
        for b in wheels[i + 1 :]:
            if np.linalg.norm(np.cross(a.axis, b.axis)) > GEOMETRY_TOL:
                continue
            sep = b.centre - a.centre
            if (
                np.linalg.norm(sep) < GEOMETRY_TOL
                or np.linalg.norm(np.cross(sep, a.axis)) > GEOMETRY_TOL
            ):
                continue
            pairs.append((a, b))
    return pairs


def find_axle(robot: Robot, source: str, kind: str, names: list[str] | None = None):
    """The driven (or rear) wheel pair of a wheeled base, as ``(left, right)``.

    Raises:
        ConstraintError: no pair, one wheel, or an ambiguous choice (message names the file).
    """
    wheels, rejected = base_wheel_candidates(robot)
    rejected_txt = f"; rejected: {', '.join(rejected)}" if rejected else ""
    need = (
        "a pair of revolute or continuous joints on the base link with collinear horizontal "
        "axes, each turning a link with a cylinder or sphere geometry"
    )
    if names is not None:
        if len(names) != 2:
            raise ConfigError("robot.wheels", "two joint names [left, right]", names, source)
        by_name = {w.joint: w for w in wheels}
        missing = [n for n in names if n not in by_name]
        if missing:
            raise ConstraintError(
                source,
                f"{kind}: {missing[0]!r} is not a wheel joint on the base; "
                f"wheel candidates: {sorted(by_name) or 'none'}{rejected_txt}",
            )
        pairs = [p for p in collinear_pairs([by_name[n] for n in names])]
        if not pairs:
            raise ConstraintError(source, f"{kind}: wheels {names} do not share one axle line")
    else:
        pairs = collinear_pairs(wheels)
    if not wheels:
        raise ConstraintError(
            source,
            f"{kind}: no wheel pair found; expected {need}; found no wheel joint{rejected_txt}",
        )
    if len(wheels) == 1 and not pairs:
        raise ConstraintError(
            source,
            f"{kind}: no wheel pair found; expected {need}; found only one wheel joint "
            f"{wheels[0].joint!r}{rejected_txt}",
        )
    if not pairs:
        raise ConstraintError(
            source,
            f"{kind}: no wheel pair found; expected {need}; wheel joints "
            f"{[w.joint for w in wheels]} do not share an axle line{rejected_txt}",
        )
    if len(pairs) > 1:
        raise ConstraintError(
            source,
            f"{kind}: several wheel pairs share an axle line: "
            f"{[(a.joint, b.joint) for a, b in pairs]}; name one with robot.wheels: [left, right]",
        )
    return pairs[0]


@dataclass(frozen=True)
class PlanarBase:
    r"""Geometry of a planar base: axle frame ``A`` versus the root link ``B`` (module doc).

    Attributes:
        forward, left: unit vectors of ``A``'s x and y axes in ``B``'s frame (horizontal).
        origin: ``A``'s origin in ``B``'s frame (on ``B``'s ground plane z = 0).
        beta: heading of ``B`` relative to ``A`` [rad].
        d: ``B``'s origin in ``A``'s axes, ``(2,)`` [m].
    """

    forward: np.ndarray
    left: np.ndarray
    origin: np.ndarray
    beta: float
    d: np.ndarray

    @classmethod
    def from_axle(cls, a: Wheel, b: Wheel) -> PlanarBase:
        mid = 0.5 * (a.centre + b.centre)
        mid[2] = 0.0
        forward = np.cross(a.axis, [0.0, 0.0, 1.0])
        forward[2] = 0.0
        forward /= np.linalg.norm(forward)
        if forward[0] < -GEOMETRY_TOL or (abs(forward[0]) <= GEOMETRY_TOL and forward[1] < 0):
            forward = -forward
        left = np.cross([0.0, 0.0, 1.0], forward)
        alpha = math.atan2(forward[1], forward[0])  # heading of A in B
        ca, sa = math.cos(alpha), math.sin(alpha)
        # B's origin in A's axes: -R(-alpha) mid
        d = -np.array([ca * mid[0] + sa * mid[1], -sa * mid[0] + ca * mid[1]])
        return cls(forward, left, mid, -alpha, d)

    def in_axle(self, p: np.ndarray) -> np.ndarray:
        """Coordinates ``(x, y)`` in ``A`` of a point ``p`` given in ``B``."""
        rel = np.asarray(p, float) - self.origin
        return np.array([rel @ self.forward, rel @ self.left])

    def root_configuration(self, x: float, y: float, th: float) -> np.ndarray:
        """Pinocchio planar ``(x_B, y_B, cos, sin)`` of ``B`` when ``A`` is at ``(x, y, th)``."""
        c, s = math.cos(th), math.sin(th)
        thb = th + self.beta
        return np.array(
            [x + c * self.d[0] - s * self.d[1], y + s * self.d[0] + c * self.d[1],
             math.cos(thb), math.sin(thb)]
        )  # fmt: skip

    def body_velocity_map(self) -> np.ndarray:
        r"""``(3, 2)``: Pinocchio's planar velocity ``(vx, vy, omega)`` of ``B`` from ``(v, w)``."""
        cb, sb = math.cos(self.beta), math.sin(self.beta)
        Rt = np.array([[cb, sb], [-sb, cb]])  # R(-beta)
        out = np.zeros((3, 2))
        out[:2, 0] = Rt @ np.array([1.0, 0.0])
        out[:2, 1] = Rt @ np.array([-self.d[1], self.d[0]])
        out[2, 1] = 1.0
        return out

    def tangent_map(self, th: float) -> np.ndarray:
        r"""``(3, 3)``: Pinocchio's planar velocity of ``B`` from an arbitrary ``(x', y', th')``."""
        c, s = math.cos(th + self.beta), math.sin(th + self.beta)
        cb, sb = math.cos(self.beta), math.sin(self.beta)
        out = np.zeros((3, 3))
        out[:2, :2] = [[c, s], [-s, c]]  # R(-(th + beta))
        out[:2, 2] = np.array([[cb, sb], [-sb, cb]]) @ np.array([-self.d[1], self.d[0]])
        out[2, 2] = 1.0
        return out

    def spin_row(self, wheel: Wheel, axis: np.ndarray | None = None) -> np.ndarray:
        r"""``(2,)``: coefficients of ``(v, omega)`` in the no-slip spin rate of a wheel of the
        axle frame's rigid body (centre fixed in ``A``):
        :math:`\dot\varphi = (a \times e_z) \cdot ((v - \omega y) e_x + \omega x e_y) / r`."""
        a = wheel.axis if axis is None else axis
        roll = np.cross(a, [0.0, 0.0, 1.0])
        x, y = self.in_axle(wheel.centre)
        f, lft = roll @ self.forward, roll @ self.left
        return np.array([f, -y * f + x * lft]) / wheel.radius


def yaw_matrix(th: float) -> np.ndarray:
    """Rotation by ``th`` [rad] about the vertical."""
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Axle:
    """The driven (rear) axle of a wheeled base: its :class:`PlanarBase` and the two wheels,
    ``left`` on the base's +y side."""

    base: PlanarBase
    left: Wheel
    right: Wheel

    @property
    def wheels(self) -> tuple[Wheel, Wheel]:
        return (self.left, self.right)

    @property
    def radius(self) -> float:
        """Radius [m] of the left driven wheel (the right one is in ``describe()``)."""
        return self.left.radius

    @property
    def track(self) -> float:
        """Distance [m] between the driven wheels' centres (``2 l`` of the paper)."""
        a, b = (self.base.in_axle(w.centre) for w in self.wheels)
        return float(np.linalg.norm(a - b))

    def velocity_map(self, nv: int) -> np.ndarray:
        r"""``(nv, 2)``: Pinocchio velocity of the base and the rolling wheels per ``(v, omega)``
        (every other joint at rest)."""
        V = np.zeros((nv, 2))
        V[0:3] = self.base.body_velocity_map()
        for w in self.wheels:
            V[w.info.idx_v] = self.base.spin_row(w)
        return V


def driven_axle(robot: Robot, source: str, kind: str, names: list[str] | None = None) -> Axle:
    """The :class:`Axle` of :func:`find_axle`, wheels ordered so that ``left`` is on the +y side."""
    left, right = find_axle(robot, source, kind, names)
    base = PlanarBase.from_axle(left, right)
    if base.in_axle(left.centre)[1] < base.in_axle(right.centre)[1]:
        left, right = right, left
    return Axle(base, left, right)


def unicycle_dGu_dq(q: np.ndarray, u: np.ndarray, n: int) -> np.ndarray:
    r"""``(n, n)``: :math:`\partial (G u)/\partial q` of a base ``(x, y, theta, ...)`` driven by
    ``v = u[0]`` whose other states (arm joints, steering) do not enter ``G``'s first rows."""
    c, s = math.cos(q[2]), math.sin(q[2])
    out = np.zeros((n, n))
    out[0, 2] = -s * u[0]
    out[1, 2] = c * u[0]
    return out
