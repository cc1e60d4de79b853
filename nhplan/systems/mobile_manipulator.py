r"""A differential-drive base carrying holonomic joints (e.g. TIAGo: base + torso + arm).

State ``q = (x, y, theta, q_arm...)`` (axle-frame pose as in :mod:`.differential_drive`, then
the ``joints`` chosen in the config, by default the 1-DoF joints on the chain from the base to
the output frame); control ``u = (v, omega, q_arm'...)``; the other joints are held at neutral
or at the ``fixed`` values, the wheel angles at 0. With ``G_base`` of the unicycle,

.. math::  G(q) = \operatorname{blockdiag}(G_{base}(\theta), I), \qquad
           A(q) = [-\sin\theta,\ \cos\theta,\ 0,\ 0 \dots 0],

and ``F(q) = V^T M(q_{pin}) V`` over the whole robot (eq. (10)), so ``F`` changes with the
arm's posture. Output: the world position ``(x, y, z)`` of the named ``frame``, followed by
the base heading ``theta`` when ``heading: true``.
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import ConfigError
from ..robot import Robot
from . import kernels
from .base import System, matrix_list
from .joints import (
    arm_joints,
    frame_position,
    frame_position_jacobian,
    joint_label,
    joint_limits,
    set_joint,
)
from .wheels import check_wheel_radius, driven_axle, unicycle_dGu_dq


class MobileManipulator(System):
    """Differential-drive base + arm joints from one URDF."""

    kind = "mobile_manipulator"
    options = ("frame", "joints", "fixed", "wheels", "heading", "wheel_radius")

    def __init__(
        self,
        robot: Robot,
        frame: str | None = None,
        joints=None,
        fixed=None,
        wheels=None,
        heading: bool = False,
        wheel_radius: float | None = None,
    ):
        super().__init__(robot)
        source = robot.source
        if frame is None:
            raise ConfigError("robot.frame", "the name of the output frame", None, source)
        if not isinstance(heading, bool):
            raise ConfigError("robot.heading", "true or false", heading, source)
        self.frame = str(frame)
        self.frame_index = robot.frame_id(self.frame)
        radius = check_wheel_radius(wheel_radius, source)
        self.axle = driven_axle(robot, source, self.kind, wheels, radius, skid=True)
        self.base, self.wheels = self.axle.base, self.axle.wheels
        self.radius, self.track = self.axle.radius, self.axle.track
        wheel_names = {w.joint for w in self.axle.rolling}
        self.joints, self._q_template = arm_joints(
            robot, self.frame_index, joints, fixed, source, exclude=wheel_names, start="base"
        )
        self.heading = heading
        na = len(self.joints)
        self.state_names = ("x [m]", "y [m]", "theta [rad]") + tuple(
            joint_label(j) for j in self.joints
        )
        self.control_names = ("v [m/s]", "omega [rad/s]") + tuple(
            joint_label(j, rate=True) for j in self.joints
        )
        self.output_names = ("x [m]", "y [m]", "z [m]") + (("theta [rad]",) if heading else ())
        nv = robot.model.nv
        V = np.zeros((nv, 2 + na))
        V[:, 0:2] = self.axle.velocity_map(nv)
        for col, info in enumerate(self.joints):
            V[info.idx_v, 2 + col] = 1.0
        self.set_constant_velocity_map(V)
        self.detect_constant_M()

    # -- the control system ---------------------------------------------------------------
    def G(self, q):
        out = np.eye(self.n, self.m, k=-1)
        c, s = math.cos(q[2]), math.sin(q[2])
        out[0, 0], out[1, 0], out[2, 0], out[2, 1] = c, s, 0.0, 1.0
        return out

    def dGu_dq(self, q, u):
        return unicycle_dGu_dq(q, u, self.n)

    def constraint_matrix(self, q):
        out = np.zeros((1, self.n))
        out[0, 0], out[0, 1] = -math.sin(q[2]), math.cos(q[2])
        return out

    def pin_configuration(self, q):
        q_pin = self._q_template.copy()
        q_pin[0:4] = self.base.root_configuration(q[0], q[1], q[2])
        for info, value in zip(self.joints, q[3:], strict=True):
            set_joint(q_pin, info, value)
        return q_pin

    def state_limits(self):
        lo, hi = joint_limits(self.robot, self.joints)
        inf = np.full(3, np.inf)
        return np.concatenate([-inf, lo]), np.concatenate([inf, hi])

    def tangent_map(self, q) -> np.ndarray:
        r"""``(nv, n)``: Pinocchio velocity for an arbitrary ``q'`` (wheel angles fixed)."""
        T = np.zeros((self.robot.model.nv, self.n))
        T[0:3, 0:3] = self.base.tangent_map(q[2])
        for col, info in enumerate(self.joints):
            T[info.idx_v, 3 + col] = 1.0
        return T

    def k(self, q):
        p = frame_position(self.robot, self.pin_configuration(q), self.frame_index)
        return np.append(p, q[2]) if self.heading else p

    def C(self, q):
        J = frame_position_jacobian(self.robot, self.pin_configuration(q), self.frame_index)
        C = J @ self.tangent_map(q)
        if self.heading:
            C = np.vstack([C, np.eye(1, self.n, 2)])
        return C

    # -- drawing, compiled form and report ----------------------------------------------
    def output_path(self, Q):
        """The output frame's ``(x, y)`` along ``Q`` (drawn beside the base's path)."""
        return self.output_xy(Q)

    def kinematics_kernel(self):
        return kernels.UNICYCLE_CHAIN, np.array([], dtype=float)

    def describe(self, q0=None) -> dict:
        q0 = self._q0(q0)
        out = super().describe()
        out["wheels"] = [
            {"side": side, "joint": w.joint, "radius": w.radius,
             "centre_in_base": matrix_list(self.base.in_axle(w.centre))}
            for side, w in self.axle.sides
        ]  # fmt: skip
        out.update(
            frame=self.frame,
            joints=[j.name for j in self.joints],
            radius=self.radius,
            track=self.track,
            mass=self.robot.total_mass,
            **self.describe_at(q0, output=True),
        )
        return out
