r"""Joints as the constraint kinds use them: what Pinocchio says about each 1-DoF joint
(:class:`JointInfo`), resolving the YAML ``joints`` and ``fixed`` options, URDF limits,
labels with units, and a frame's position as an output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import ConfigError
from ..robot import Robot, not_found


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


def joint_limits(robot: Robot, joints) -> tuple[np.ndarray, np.ndarray]:
    """URDF position limits of one-coordinate joints (``+-inf`` for the others)."""
    lo = np.full(len(joints), -np.inf)
    hi = np.full(len(joints), np.inf)
    for i, info in enumerate(joints):
        if info.nq == 1:
            lo[i] = robot.model.lowerPositionLimit[info.idx_q]
            hi[i] = robot.model.upperPositionLimit[info.idx_q]
    return lo, hi


def fixed_configuration(
    robot: Robot, fixed: dict | None, source: str, exclude: set[str] = frozenset()
) -> np.ndarray:
    """Pinocchio's neutral configuration with the ``fixed`` joint values written in.

    Raises:
        FrameNotFound: a joint name is unknown.
        ConfigError: a value is not a finite number, or names a joint that the system moves.
    """

    q = pin.neutral(robot.model)
    if not fixed:
        return q
    if not isinstance(fixed, dict):
        raise ConfigError("robot.fixed", "a mapping {joint name: value}", fixed, source)
    infos = joint_infos(robot)
    for name, value in fixed.items():
        if name not in infos:
            raise not_found(source, str(name), sorted(infos), "joint")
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

    if isinstance(names, str) or not isinstance(names, (list, tuple)) or not names:
        raise ConfigError("robot.joints", "a non-empty list of joint names", names, source)
    infos = joint_infos(robot)
    out = []
    for name in names:
        if name not in infos:
            raise not_found(source, str(name), sorted(infos), "joint")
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


def arm_joints(
    robot: Robot,
    frame_id: int,
    joints,
    fixed,
    source: str,
    exclude: set[str] = frozenset(),
    start: str = "root",
) -> tuple[list[JointInfo], np.ndarray]:
    """The moving joints of an arm whose output is frame ``frame_id`` and the Pinocchio
    template holding the others: ``(joints, q_template)``.

    ``joints`` None takes the 1-DoF joints on the chain from the ``start`` (words for the
    message: the root, the base) to the frame, ``exclude`` (e.g. the wheels) left out; the
    ``fixed`` values are written into the template and may not name a moving joint.

    Raises:
        ConfigError, FrameNotFound: as :func:`resolve_joints` and :func:`fixed_configuration`.
    """
    if joints is None:
        joints = [j for j in chain_joints(robot, frame_id) if j not in exclude]
        if not joints:
            frame = robot.model.frames[frame_id].name
            raise ConfigError(
                "robot.joints", f"moving joints between the {start} and {frame!r}", [], source
            )
    infos = resolve_joints(robot, joints, source, exclude=exclude)
    moving = set(exclude) | {j.name for j in infos}
    return infos, fixed_configuration(robot, fixed, source, moving)
