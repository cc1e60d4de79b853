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

from ..exceptions import ConfigError, ConstraintError, ModelError
from ..robot import Robot
from .joints import JointInfo, joint_infos

GEOMETRY_TOL = 1e-6  # length tolerance [m] for reading a URDF's layout
#: angle tolerance [rad]: published files round pi/2 (1.57, 1.5708, 1.570795) (docs/robots.md)
AXIS_TOL = 1e-3


def _line_tol(length: float) -> float:
    """Off-line distance [m] allowed for points ``length`` apart on a rounded-angle line."""
    return GEOMETRY_TOL + AXIS_TOL * float(length)


def check_wheel_radius(value, source: str) -> float | None:
    """The ``wheel_radius`` option: None, or a finite radius > 0 [m].

    Raises:
        ConfigError: naming ``robot.wheel_radius``.
    """
    if value is None:
        return None
    try:
        r = float(value)
    except (TypeError, ValueError):
        raise ConfigError("robot.wheel_radius", "a radius > 0 [m]", value, source) from None
    if isinstance(value, bool) or not (math.isfinite(r) and r > 0.0):
        raise ConfigError("robot.wheel_radius", "a radius > 0 [m]", value, source)
    return r


def _urdf_joint(robot: Robot, name: str):
    return robot.urdf.joint_map.get(name)


def _origin(element) -> np.ndarray:
    T = getattr(element, "origin", None)
    return np.eye(4) if T is None else np.asarray(T, dtype=float)


def wheel_radius(
    robot: Robot, joint_name: str, given: float | None = None, axis: np.ndarray | None = None
) -> tuple[float | None, str]:
    r"""Radius [m] of the wheel turned by ``joint_name``.

    ``given`` (the ``wheel_radius`` option) wins when the link has any geometry; else a cylinder
    (axis along the joint axis within ``AXIS_TOL``) or a sphere centred on the joint axis,
    collision geometry first, then visual; else the bounding box of a mesh that resolves
    (:func:`nhplan.urdf_source.mesh_radius`).

    Returns:
        ``(radius, "")`` or ``(None, reason)``.
    """
    joint = _urdf_joint(robot, joint_name)
    if joint is None:
        return None, f"joint {joint_name!r} is not in the URDF"
    link = robot.urdf.link_map.get(joint.child)
    if link is None:
        return None, f"joint {joint_name!r} has no child link"
    if not (link.collisions or link.visuals):
        return None, f"link {link.name!r} has no geometry"
    if given is not None:
        return float(given), ""
    if axis is None:  # the spin axis in the link's frame (default: the joint's own axis)
        axis = joint.axis if joint.axis is not None else (1.0, 0.0, 0.0)
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    reasons = []
    meshes = []
    for group in (link.collisions, link.visuals):
        for element in group:
            geom = element.geometry
            T = _origin(element)
            centre = T[:3, 3]
            along = centre @ axis
            off_axis = centre - axis * along
            if geom.cylinder is not None:
                cyl_axis = T[:3, 2]
                tilt = float(np.linalg.norm(np.cross(cyl_axis, axis)))
                if tilt > AXIS_TOL:
                    reasons.append(
                        f"its cylinder's axis is {math.asin(min(tilt, 1.0)):.3g} rad off the "
                        f"joint axis (tolerance {AXIS_TOL:g} rad)"
                    )
                    continue
                if np.linalg.norm(off_axis) > _line_tol(abs(along)):
                    reasons.append("its cylinder is not centred on the joint axis")
                    continue
                return _positive_radius(robot, link.name, joint_name, geom.cylinder), ""
            if geom.sphere is not None:
                if np.linalg.norm(off_axis) > GEOMETRY_TOL:
                    reasons.append("its sphere is not centred on the joint axis")
                    continue
                return _positive_radius(robot, link.name, joint_name, geom.sphere), ""
            if geom.mesh is not None and geom.mesh.filename:
                meshes.append((element, T))
    from ..urdf_source import mesh_file, mesh_radius

    missing = []
    for element, T in meshes:
        mesh = element.geometry.mesh
        found, _where = mesh_file(str(mesh.filename), robot.path, robot.package_dirs)
        if found is None:
            missing.append(str(mesh.filename))
            continue
        try:
            return mesh_radius(found, T, mesh.scale, axis), ""
        except Exception as exc:  # noqa: BLE001 -- trimesh raises many kinds on odd files
            reasons.append(f"its mesh {str(mesh.filename)!r} cannot be read ({exc})")
    if missing:
        files = list(dict.fromkeys(missing))
        which = "mesh" if len(files) == 1 else "meshes"
        verb = "does" if len(files) == 1 else "do"
        reasons.append(
            f"link {link.name!r} has no cylinder or sphere and its {which} "
            f"{', '.join(map(repr, files))} {verb} not resolve: give the radius "
            "with robot.wheel_radius (--wheel-radius for inspect) or the mesh's package with "
            "robot.package_dirs (--package-dir)"
        )
    if not reasons:
        reasons.append(f"link {link.name!r} has no cylinder or sphere geometry")
    return None, "; ".join(dict.fromkeys(reasons))


def _positive_radius(robot: Robot, link: str, joint: str, shape) -> float:
    """The radius of a wheel's cylinder or sphere.

    Raises:
        ModelError: a radius that is not a finite number > 0, naming the link and the joint.
    """
    radius = float(shape.radius)
    if not (math.isfinite(radius) and radius > 0.0):
        what = type(shape).__name__.lower()
        raise ModelError(
            robot.source,
            f"link {link!r} (wheel of joint {joint!r}): {what} radius: expected a radius "
            f"> 0 [m], found {radius:g}",
        )
    return radius


@dataclass(frozen=True)
class Wheel:
    """A rolling wheel: joint, radius [m], centre in the root frame, unit axis (root frame)."""

    joint: str
    info: JointInfo
    radius: float
    centre: np.ndarray
    axis: np.ndarray


def base_wheel_candidates(
    robot: Robot, given_radius: float | None = None
) -> tuple[list[Wheel], list[str]]:
    """Revolute/continuous joints on the root body with a horizontal axis (within
    ``AXIS_TOL``) and a round wheel (or a radius from ``given_radius`` or the mesh).

    Returns:
        the candidates and, for every other 1-DoF joint of the robot, why it was rejected
        (not on the base, prismatic, tilted axis with the tilt in rad, no wheel geometry).
    """
    infos = joint_infos(robot)
    names = robot.model.names
    wheels, rejected = [], []
    for info in infos.values():
        if info.nv != 1:
            continue
        if info.kind != "revolute":
            rejected.append(f"{info.name} ({info.kind}, not a wheel)")
            continue
        if info.parent != 1:
            rejected.append(
                f"{info.name} (not on the base body: it moves with joint {names[info.parent]!r})"
            )
            continue
        tilt = math.asin(min(1.0, abs(float(info.axis[2]))))
        if tilt > AXIS_TOL:
            rejected.append(
                f"{info.name} (axis tilted {tilt:.4g} rad from horizontal, more than "
                f"{AXIS_TOL:g} rad)"
            )
            continue
        radius, why = wheel_radius(robot, info.name, given_radius)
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
    """Pairs of wheels whose axes lie on one line (parallel axes, centres on the line; angles
    within ``AXIS_TOL``)."""
    pairs = []
    for i, a in enumerate(wheels):
        for b in wheels[i + 1 :]:
            if np.linalg.norm(np.cross(a.axis, b.axis)) > AXIS_TOL:
                continue
            sep = b.centre - a.centre
            dist = float(np.linalg.norm(sep))
            if dist < GEOMETRY_TOL or np.linalg.norm(np.cross(sep, a.axis)) > _line_tol(dist):
                continue
            pairs.append((a, b))
    return pairs


def _skid_pairs(pairs):
    """Two disjoint parallel pairs (a skid-steer base), or None."""
    if len(pairs) != 2:
        return None
    (a, b), (c, d) = pairs
    if len({a.joint, b.joint, c.joint, d.joint}) != 4:
        return None
    if np.linalg.norm(np.cross(a.axis, c.axis)) > AXIS_TOL:
        return None
    return pairs


def find_axle(
    robot: Robot,
    source: str,
    kind: str,
    names: list[str] | None = None,
    given_radius: float | None = None,
    skid: bool = False,
):
    """The driven (or rear) wheel pairs of a wheeled base: ``[(a, b)]``, or with ``skid`` two
    coaxial pairs ``[(a, b), (c, d)]`` of a skid-steer base (four driven wheels).

    Raises:
        ConstraintError: no pair, one wheel, or an ambiguous choice; the message names the
            file and every joint looked at, with why each was rejected.
    """
    wheels, rejected = base_wheel_candidates(robot, given_radius)
    rejected_txt = f"; rejected: {', '.join(rejected)}" if rejected else ""
    need = (
        "a pair of revolute or continuous joints on the base link with collinear horizontal "
        f"axes (within {AXIS_TOL:g} rad), each turning a link with a cylinder or sphere "
        "geometry, a mesh that resolves, or a given wheel_radius"
    )
    if names is not None:
        if len(names) != 2:
            raise ConfigError("robot.wheels", "two joint names [left, right]", names, source)
        by_name = {w.joint: w for w in wheels}
        missing = [n for n in names if n not in by_name]
        if missing:
            from ..config.yaml_io import did_you_mean

            near = did_you_mean(str(missing[0]), by_name, n=3).removeprefix("; ")
            raise ConstraintError(
                source,
                f"{kind}: {missing[0]!r} is not a wheel joint on the base"
                f"{f' ({near})' if near else ''}; "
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
        if skid and _skid_pairs(pairs) is not None:
            return pairs
        pair_names = [(a.joint, b.joint) for a, b in pairs]
        what = (
            "two coaxial pairs, which a car cannot drive on (name its rear pair)"
            if kind == "car" and _skid_pairs(pairs) is not None
            else "several wheel pairs share an axle line"
        )
        raise ConstraintError(
            source, f"{kind}: {what}: {pair_names}; name one with robot.wheels: [left, right]"
        )
    return pairs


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
    def from_axle(cls, a: Wheel, b: Wheel, centre: np.ndarray | None = None) -> PlanarBase:
        """``A`` at the midpoint of ``a`` and ``b`` (or at ``centre``), ``x`` across their axle."""
        mid = 0.5 * (a.centre + b.centre) if centre is None else np.array(centre, dtype=float)
        mid[2] = 0.0
        forward = np.cross(a.axis, [0.0, 0.0, 1.0])
        forward[2] = 0.0
        forward /= np.linalg.norm(forward)
        if forward[0] < -AXIS_TOL or (abs(forward[0]) <= AXIS_TOL and forward[1] < 0):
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
    ``left`` on the base's +y side; for a skid-steer base, ``extra`` is the other coaxial
    pair ``(left, right)``, whose wheels turn with those of their side."""

    base: PlanarBase
    left: Wheel
    right: Wheel
    extra: tuple[Wheel, Wheel] | None = None

    @property
    def wheels(self) -> tuple[Wheel, Wheel]:
        return (self.left, self.right)

    @property
    def rolling(self) -> tuple[Wheel, ...]:
        """Every driven wheel (two, or four on a skid-steer base)."""
        return self.wheels + (self.extra or ())

    @property
    def sides(self) -> list[tuple[str, Wheel]]:
        """``(side, wheel)`` of every driven wheel."""
        return list(zip(("left", "right") * 2, self.rolling, strict=False))

    @property
    def skid_steer(self) -> bool:
        return self.extra is not None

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
        for w in self.rolling:
            V[w.info.idx_v] = self.base.spin_row(w)
        return V


def driven_axle(
    robot: Robot,
    source: str,
    kind: str,
    names: list[str] | None = None,
    given_radius: float | None = None,
    skid: bool = False,
) -> Axle:
    """The :class:`Axle` of :func:`find_axle`, wheels ordered so that ``left`` is on the +y side.

    A skid-steer base (``skid`` and two coaxial pairs, no ``names``) puts the axle frame at
    the centre of its four wheels, ``x`` across their axles; ``left``/``right`` are the rear
    pair and ``extra`` the front pair.
    """
    pairs = find_axle(robot, source, kind, names, given_radius, skid)
    left, right = pairs[0]
    if len(pairs) == 1:
        base = PlanarBase.from_axle(left, right)
        if base.in_axle(left.centre)[1] < base.in_axle(right.centre)[1]:
            left, right = right, left
        return Axle(base, left, right)
    centre = np.mean([w.centre for pair in pairs for w in pair], axis=0)
    base = PlanarBase.from_axle(left, right, centre)
    ordered = []
    for a, b in pairs:
        if base.in_axle(a.centre)[1] < base.in_axle(b.centre)[1]:
            a, b = b, a
        ordered.append((a, b))
    ordered.sort(key=lambda p: base.in_axle(p[0].centre)[0])  # rear pair first
    (left, right), extra = ordered
    return Axle(base, left, right, extra)


def unicycle_dGu_dq(q: np.ndarray, u: np.ndarray, n: int) -> np.ndarray:
    r"""``(n, n)``: :math:`\partial (G u)/\partial q` of a base ``(x, y, theta, ...)`` driven by
    ``v = u[0]`` whose other states (arm joints, steering) do not enter ``G``'s first rows."""
    c, s = math.cos(q[2]), math.sin(q[2])
    out = np.zeros((n, n))
    out[0, 2] = -s * u[0]
    out[1, 2] = c * u[0]
    return out
