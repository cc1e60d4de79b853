r"""A holonomic manipulator: ``G = I``, ``F = M(q)``, output the position of a named frame.

State ``q``: the moving joints (by default every 1-DoF joint on the chain from the root to
the output frame, or the ``joints`` option); the others are held at neutral or at the
``fixed`` values. ``y = k(q)`` is the frame origin in the world: ``(x, y)`` when the arm is
planar (every moving joint keeps the frame in a horizontal plane: the Jacobian rows of
``z`` and of the rotations about ``x`` and ``y`` vanish), else ``(x, y, z)``.

For the holonomic immobilization of eq. (41) the system also gives, exactly from Pinocchio:
``M(q)``, :math:`\dot M(q, \dot q) = C + C^T` (``computeCoriolisMatrix``), ``J(q) = C(q)``
and :math:`\dot J \dot q` (the frame's classical acceleration at zero joint acceleration).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..exceptions import ConfigError
from ..robot import Robot
from . import kernels
from .base import System
from .joints import (
    arm_joints,
    frame_position,
    frame_position_jacobian,
    joint_label,
    joint_limits,
    joint_selection,
    set_joint,
)


class Manipulator(System):
    """A fixed-base arm (e.g. the planar 3R arm of paper sec. 5.1)."""

    kind = "manipulator"
    holonomic = True
    options = ("frame", "joints", "fixed")

    def __init__(self, robot: Robot, frame: str | None = None, joints=None, fixed=None):
        super().__init__(robot)
        source = robot.source
        if frame is None:
            raise ConfigError("robot.frame", "the name of the output frame", None, source)
        self.frame = str(frame)
        self.frame_index = robot.frame_id(self.frame)
        self.joints, self._q_template = arm_joints(robot, self.frame_index, joints, fixed, source)
        self.set_constant_velocity_map(joint_selection(robot, self.joints))
        self.state_names = tuple(joint_label(j) for j in self.joints)
        self.control_names = tuple(joint_label(j, rate=True) for j in self.joints)
        self.planar = self._is_planar()
        self._dims = 2 if self.planar else 3
        self.output_names = ("x [m]", "y [m]", "z [m]")[: self._dims]
        self.detect_constant_M()

    def _is_planar(self) -> bool:
        rng = np.random.default_rng(7)
        for q in [np.zeros(self.n), *rng.uniform(-1.5, 1.5, size=(2, self.n))]:
            q_pin = self.pin_configuration(q)
            J = (
                pin.computeFrameJacobian(
                    self.robot.model,
                    self.robot.data,
                    q_pin,
                    self.frame_index,
                    pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
                )
                @ self._V
            )
            if np.abs(J[[2, 3, 4]]).max() > 1e-12:
                return False
        return True

    # -- the control system ---------------------------------------------------------------
    def G(self, q):
        return np.eye(self.n)

    def dGu_dq(self, q, u):
        return np.zeros((self.n, self.n))

    def k(self, q):
        return frame_position(self.robot, self.pin_configuration(q), self.frame_index)[: self._dims]

    def C(self, q):
        J = frame_position_jacobian(self.robot, self.pin_configuration(q), self.frame_index)
        return J[: self._dims] @ self._V

    def constraint_matrix(self, q):
        return np.zeros((0, self.n))

    def pin_configuration(self, q):
        q_pin = self._q_template.copy()
        for info, value in zip(self.joints, q, strict=True):
            set_joint(q_pin, info, value)
        return q_pin

    def state_limits(self):
        return joint_limits(self.robot, self.joints)

    # -- holonomic extras (eq. (41)) -------------------------------------------------------
    def M(self, q) -> np.ndarray:
        """Inertia matrix ``M(q)`` in joint coordinates (``= F(q)``), ``(n, n)``."""
        return self.F(q)

    def M_dot(self, q, qdot) -> np.ndarray:
        r""":math:`\dot M = C + C^T` along ``qdot`` (Pinocchio's Coriolis matrix), ``(n, n)``."""
        T = self._V
        Cc = pin.computeCoriolisMatrix(
            self.robot.model,
            self.robot.data,
            self.pin_configuration(q),
            T @ np.asarray(qdot, float),
        )
        Md = T.T @ (Cc + Cc.T) @ T
        return 0.5 * (Md + Md.T)

    def J(self, q) -> np.ndarray:
        """Output Jacobian ``dk/dq`` (``= C(q)``), ``(r, n)``."""
        return self.C(q)

    def Jdot_qdot(self, q, qdot) -> np.ndarray:
        r""":math:`\dot J \dot q`: the frame's classical acceleration for zero joint
        acceleration, world axes, ``(r,)``."""
        model, data = self.robot.model, self.robot.data
        v = self._V @ np.asarray(qdot, float)
        pin.forwardKinematics(model, data, self.pin_configuration(q), v, np.zeros(model.nv))
        acc = pin.getFrameClassicalAcceleration(
            model, data, self.frame_index, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return np.array(acc.linear[: self._dims])

    # -- drawing, compiled form and report ----------------------------------------------
    def planar_path(self, Q):
        """The output frame's ``(x, y)`` along ``Q`` (the arm's base does not move)."""
        return self.output_xy(Q)

    def display_frame(self):
        """The animation follows the output frame."""
        return "frame", self.frame_index

    def kinematics_kernel(self):
        return kernels.IDENTITY, np.array([], dtype=float)

    def describe(self, q0=None) -> dict:
        q0 = self._q0(q0)
        out = super().describe()
        out.update(
            frame=self.frame,
            joints=[j.name for j in self.joints],
            planar=self.planar,
            mass=self.robot.total_mass,
            **self.describe_at(q0, output=True),
        )
        return out
