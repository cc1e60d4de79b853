r"""Shared pieces of the constraint kinds: option checks, joint facts read from Pinocchio,
wheel detection from the URDF, the planar-base geometry and the vectorised ``F_batch``.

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
import pinocchio as pin

from ..exceptions import ConfigError, ConstraintError
from ..robot import Robot

_TOL = 1e-6  # geometric tolerance [m] / [rad] for reading a URDF's layout


# -- options ---------------------------------------------------------------------------------
def check_options(kind: str, options: dict, valid: tuple[str, ...], source: str) -> None:
    """Refuse unknown options (YAML ``robot:`` keys) of a system kind."""
    for key in options:
        if key not in valid:
            listed = ", ".join(valid) if valid else "none"
            raise ConfigError(
                f"robot.{key}",
                f"an option of system {kind!r} (valid: {listed})",
                key,
                source=source,
            )


# -- joints as Pinocchio sees them -------------------------------------------------------------
@dataclass(frozen=True)
class JointInfo:
    """A Pinocchio joint at the neutral configuration, base placed at the world origin."""

    name: str
    index: int
    parent: int
    idx_q: int
    idx_v: int
    nq: int
    nv: int
    kind: str  # "revolute", "prismatic" or "other"
    axis: np.ndarray  # unit axis in the root (world) frame at neutral
    origin: np.ndarray  # joint origin in the root (world) frame at neutral


def joint_infos(robot: Robot) -> dict[str, JointInfo]:
    """Facts about every joint of ``robot`` (the root joint excluded)."""
    model = robot.model
    data = model.createData()
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    Jw = data.J  # world-frame joint Jacobians, (6, nv)
    first = 1 if robot.root == "fixed" else 2
    infos = {}
    for j in range(first, model.njoints):
        nq, nv = model.nqs[j], model.nvs[j]
        origin = np.array(data.oMi[j].translation)
        axis = np.zeros(3)
        kind = "other"
        if nv == 1:
            col = Jw[:, model.idx_vs[j]]
            w, lin = col[3:], col[:3]
            if np.linalg.norm(w) > 0.5:
                kind, axis = "revolute", w / np.linalg.norm(w)
            elif np.linalg.norm(lin) > 0.5:
                kind, axis = "prismatic", lin / np.linalg.norm(lin)
        infos[model.names[j]] = JointInfo(
            model.names[j], j, model.parents[j], model.idx_qs[j], model.idx_vs[j], nq, nv, kind,
            axis, origin,
        )  # fmt: skip
    return infos


def set_joint(q_pin: np.ndarray, info: JointInfo, value: float) -> None:
    """Write a 1-DoF joint value into ``q_pin`` (``(cos, sin)`` for continuous joints)."""
    if info.nq == 1:
        q_pin[info.idx_q] = value
    else:
        q_pin[info.idx_q] = math.cos(value)
        q_pin[info.idx_q + 1] = math.sin(value)


def chain_joints(robot: Robot, frame_id: int) -> list[str]:
    """1-DoF joints from the root to a frame (root joint excluded), in order."""
    model = robot.model
    j = model.frames[frame_id].parentJoint
    first = 1 if robot.root == "fixed" else 2
    out = []
    while j >= first:
        if model.nvs[j] == 1:
            out.append(model.names[j])
        j = model.parents[j]
    return out[::-1]


# -- wheels --------------------------------------------------------------------------------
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
                if np.linalg.norm(np.cross(cyl_axis, axis)) > _TOL:
                    reasons.append("its cylinder's axis is not the joint axis")
                    continue
                if np.linalg.norm(off_axis) > _TOL:
                    reasons.append("its cylinder is not centred on the joint axis")
                    continue
                return float(geom.cylinder.radius), ""
            if geom.sphere is not None:
                if np.linalg.norm(off_axis) > _TOL:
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
        if abs(info.axis[2]) > _TOL:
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
            if np.linalg.norm(np.cross(a.axis, b.axis)) > _TOL:
                continue
            sep = b.centre - a.centre
            if np.linalg.norm(sep) < _TOL or np.linalg.norm(np.cross(sep, a.axis)) > _TOL:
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
        if forward[0] < -_TOL or (abs(forward[0]) <= _TOL and forward[1] < 0):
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
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# -- F over a grid ---------------------------------------------------------------------------
class BatchF:
    r"""Mixin giving :meth:`F_batch`: ``F`` of eq. (10) at many states in one call.

    When Pinocchio's mass matrix is the same at every Pinocchio configuration the system can
    reach (checked at load time by :meth:`_detect_constant_M`: ``crba`` at 8 seeded random
    states, 1e-12 relative), ``M`` is cached and ``F_batch`` is one ``einsum`` over
    ``V(q)`` -- with ``V`` vectorised by :meth:`pin_velocity_map_batch` where a kind provides it.
    """

    _M_const: np.ndarray | None = None

    def _sample_states(self, count: int, seed: int) -> np.ndarray:
        return np.random.default_rng(seed).uniform(-1.0, 1.0, size=(count, self.n))

    def _detect_constant_M(self) -> None:
        M0 = self.robot.mass_matrix(self.pin_configuration(np.zeros(self.n)))
        scale = max(1.0, float(np.abs(M0).max()))
        for q in self._sample_states(8, seed=2024):
            M = self.robot.mass_matrix(self.pin_configuration(q))
            if np.abs(M - M0).max() > 1e-12 * scale:
                self._M_const = None
                return
        M0 = np.array(M0)
        M0.setflags(write=False)
        self._M_const = M0

    @property
    def mass_matrix_is_constant(self) -> bool:
        """Whether ``M(q_pin(q))`` was found independent of ``q`` (then cached)."""
        return self._M_const is not None

    def pin_velocity_map_batch(self, Q: np.ndarray) -> np.ndarray:
        """``V(q)`` at each row of ``Q``: ``(N, nv, m)`` (loop; kinds may vectorise)."""
        return np.array([self.pin_velocity_map(q) for q in Q])

    def F(self, q: np.ndarray) -> np.ndarray:
        r"""Eq. (10), :math:`F = V^T M V`, using the cached ``M`` when it is constant."""
        if self._M_const is None:
            return super().F(q)
        V = self.pin_velocity_map(q)
        F = V.T @ self._M_const @ V
        return 0.5 * (F + F.T)

    def F_batch(self, Q: np.ndarray) -> np.ndarray:
        r"""``F(q)`` of eq. (10) at each row of ``Q`` ``(N, n)``: ``(N, m, m)``."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        if self._M_const is not None:
            V = self.pin_velocity_map_batch(Q)
            F = np.swapaxes(V, 1, 2) @ (self._M_const @ V)
        else:
            F = np.empty((Q.shape[0], self.m, self.m))
            for i, q in enumerate(Q):
                V = self.pin_velocity_map(q)
                F[i] = V.T @ self.robot.mass_matrix(self.pin_configuration(q)) @ V
        return 0.5 * (F + np.swapaxes(F, 1, 2))


class ConstantVelocityMap:
    """Mixin for kinds whose ``V(q)`` (``v_pin = V u``) does not depend on ``q``: ``self._V``."""

    _V: np.ndarray

    def pin_velocity_map(self, q):
        return np.array(self._V)

    def pin_velocity_map_batch(self, Q):
        return np.broadcast_to(self._V, (np.shape(Q)[0], *self._V.shape))


def ordered_axle(robot: Robot, source: str, kind: str, names: list[str] | None = None):
    """``(base, left, right)``: the axle of :func:`find_axle`, its :class:`PlanarBase`, and the
    wheels ordered so that ``left`` is on the base's +y side."""
    left, right = find_axle(robot, source, kind, names)
    base = PlanarBase.from_axle(left, right)
    if base.in_axle(left.centre)[1] < base.in_axle(right.centre)[1]:
        left, right = right, left
    return base, left, right


class UnicycleKinematics:
    """Mixin: ``d(G u)/dq`` of a differential-drive base ``(x, y, theta, ...)`` whose other
    states (arm joints, steering) do not enter ``G`` -- only ``theta`` and ``v = u[0]`` do."""

    def dGu_dq(self, q, u):
        c, s = math.cos(q[2]), math.sin(q[2])
        out = np.zeros((self.n, self.n))
        out[0, 2] = -s * u[0]
        out[1, 2] = c * u[0]
        return out

    def dGu_dq_batch(self, Q, U):
        """:meth:`dGu_dq` at each row of ``Q`` ``(N, n)`` and ``U`` ``(N, m)``: ``(N, n, n)``."""
        Q, U = np.atleast_2d(Q), np.atleast_2d(U)
        out = np.zeros((Q.shape[0], self.n, self.n))
        out[:, 0, 2] = -np.sin(Q[:, 2]) * U[:, 0]
        out[:, 1, 2] = np.cos(Q[:, 2]) * U[:, 0]
        return out


def joint_limits(robot: Robot, joints) -> tuple[np.ndarray, np.ndarray]:
    """URDF position limits of one-coordinate joints (``+-inf`` for the others)."""
    lo = np.full(len(joints), -np.inf)
    hi = np.full(len(joints), np.inf)
    for i, info in enumerate(joints):
        if info.nq == 1:
            lo[i] = robot.model.lowerPositionLimit[info.idx_q]
            hi[i] = robot.model.upperPositionLimit[info.idx_q]
    return lo, hi


class DrivenWheelPair:
    """Mixin for kinds driven by a detected wheel pair (``self.wheels``, ``self.base``)."""

    @property
    def radius(self) -> float:
        """Radius [m] of the left driven wheel (the right one is in ``describe()``)."""
        return self.wheels[0].radius

    @property
    def track(self) -> float:
        """Distance [m] between the driven wheels' centres (``2 l`` of the paper)."""
        a, b = (self.base.in_axle(w.centre) for w in self.wheels)
        return float(np.linalg.norm(a - b))


def matrix_list(a: np.ndarray) -> list:
    """JSON-safe nested lists of floats."""
    return np.asarray(a, dtype=float).tolist()


def fixed_configuration(
    robot: Robot, fixed: dict | None, source: str, exclude: set[str] = frozenset()
) -> np.ndarray:
    """Pinocchio's neutral configuration with the ``fixed`` joint values written in.

    Raises:
        FrameNotFound: a joint name is unknown.
        ConfigError: a value is not a finite number, or names a joint that the system moves.
    """
    from ..exceptions import FrameNotFound

    q = pin.neutral(robot.model)
    if not fixed:
        return q
    if not isinstance(fixed, dict):
        raise ConfigError("robot.fixed", "a mapping {joint name: value}", fixed, source)
    infos = joint_infos(robot)
    for name, value in fixed.items():
        if name not in infos:
            raise FrameNotFound(source, str(name), sorted(infos), what="joint")
        if name in exclude:
            raise ConfigError(
                f"robot.fixed.{name}", "a joint that the system does not move", name, source
            )
        info = infos[name]
        if info.nv != 1:
            raise ConfigError(f"robot.fixed.{name}", "a 1-DoF joint", info.kind, source)
        try:
            val = float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"robot.fixed.{name}", "a number", value, source) from None
        if not math.isfinite(val):
            raise ConfigError(f"robot.fixed.{name}", "a finite number", value, source)
        set_joint(q, info, val)
    return q


# -- a frame as output -----------------------------------------------------------------------
def frame_position(robot: Robot, q_pin: np.ndarray, fid: int) -> np.ndarray:
    """World position [m] of frame ``fid``."""
    pin.forwardKinematics(robot.model, robot.data, q_pin)
    return np.array(pin.updateFramePlacement(robot.model, robot.data, fid).translation)


def frame_position_jacobian(robot: Robot, q_pin: np.ndarray, fid: int) -> np.ndarray:
    """``(3, nv)``: frame origin velocity in world axes per Pinocchio velocity ``v_pin``."""
    J = pin.computeFrameJacobian(
        robot.model, robot.data, q_pin, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    return np.array(J[:3])


def joint_selection(robot: Robot, infos: list[JointInfo]) -> np.ndarray:
    """``(nv, len(infos))``: Pinocchio velocity of the listed 1-DoF joints' rates."""
    T = np.zeros((robot.model.nv, len(infos)))
    for col, info in enumerate(infos):
        T[info.idx_v, col] = 1.0
    return T


def resolve_joints(robot: Robot, names, source: str, exclude: set[str] = frozenset()):
    """The listed joints as :class:`JointInfo` (1-DoF, existing, not in ``exclude``)."""
    from ..exceptions import FrameNotFound

    if isinstance(names, str) or not isinstance(names, (list, tuple)) or not names:
        raise ConfigError("robot.joints", "a non-empty list of joint names", names, source)
    infos = joint_infos(robot)
    out = []
    for name in names:
        if name not in infos:
            raise FrameNotFound(source, str(name), sorted(infos), what="joint")
        if name in exclude:
            raise ConfigError("robot.joints", "joints other than the wheels", name, source)
        if infos[name].nv != 1 or infos[name].kind == "other":
            raise ConfigError("robot.joints", "1-DoF revolute or prismatic joints", name, source)
        out.append(infos[name])
    if len({i.name for i in out}) != len(out):
        raise ConfigError("robot.joints", "distinct joint names", list(names), source)
    return out


def joint_label(info: JointInfo, rate: bool = False) -> str:
    unit = "m" if info.kind == "prismatic" else "rad"
    return f"{info.name}' [{unit}/s]" if rate else f"{info.name} [{unit}]"
