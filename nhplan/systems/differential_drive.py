r"""Differential drive (unicycle) from a URDF with a pair of driven wheels.

State ``q = (x, y, theta)``: pose of the axle frame (midpoint of the driven axle on the
ground, ``x`` forward) in the world; control ``u = (v, omega)``; output ``y = q``. The wheels
roll without slipping and do not slip sideways, which gives the single Pfaffian constraint
of eq. (1) in these coordinates and its null space (eq. (2)):

.. math::  A(q) = [-\sin\theta,\ \cos\theta,\ 0], \qquad
           G(q) = \begin{bmatrix}\cos\theta & 0\\ \sin\theta & 0\\ 0 & 1\end{bmatrix}.

The wheels' spin rates follow from rolling (:mod:`.wheels` module doc), so the kinetic energy
``1/2 u^T F u`` with ``F = V^T M V`` (eq. (10)) counts every body of the URDF as Pinocchio
sees it: chassis, casters (fixed links), the wheels' translation and spin, and any other
joints held fixed (at neutral, or at the ``fixed`` values). Wheel angles are not states: they
are held at 0 in Pinocchio's configuration, which does not change ``M`` for wheels whose
inertia is symmetric about their axle (``describe()`` reports whether ``M`` is constant).
"""

from __future__ import annotations

import math

import numpy as np

from ..robot import Robot
from . import kernels
from .base import System, matrix_list
from .joints import fixed_configuration
from .wheels import check_wheel_radius, driven_axle, unicycle_dGu_dq


class DifferentialDrive(System):
    """A two-wheeled differential-drive base (e.g. Pioneer 2DX, TIAGo's PMB-2), or a skid-steer
    base with two coaxial pairs (Husky, Jackal) whose wheels on each side turn together."""

    kind = "differential_drive"
    options = ("wheels", "fixed", "wheel_radius")
    state_names = ("x [m]", "y [m]", "theta [rad]")
    control_names = ("v [m/s]", "omega [rad/s]")
    output_names = ("x [m]", "y [m]", "theta [rad]")

    def __init__(
        self,
        robot: Robot,
        wheels: list[str] | None = None,
        fixed: dict | None = None,
        wheel_radius: float | None = None,
    ):
        super().__init__(robot)
        source = robot.source
        radius = check_wheel_radius(wheel_radius, source)
        self.axle = driven_axle(robot, source, self.kind, wheels, radius, skid=True)
        self.base, self.wheels = self.axle.base, self.axle.wheels
        self.radius, self.track = self.axle.radius, self.axle.track
        names = {w.joint for w in self.axle.rolling}
        self._q_template = fixed_configuration(robot, fixed, source, names)
        self.set_constant_velocity_map(self.axle.velocity_map(robot.model.nv))
        self.detect_constant_M()

    # -- the control system ---------------------------------------------------------------
    def G(self, q):
        c, s = math.cos(q[2]), math.sin(q[2])
        return np.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])

    def dGu_dq(self, q, u):
        return unicycle_dGu_dq(q, u, self.n)

    def k(self, q):
        return np.array(q[:3], dtype=float)

    def C(self, q):
        return np.eye(3)

    def constraint_matrix(self, q):
        return np.array([[-math.sin(q[2]), math.cos(q[2]), 0.0]])

    def pin_configuration(self, q):
        q_pin = self._q_template.copy()
        q_pin[0:4] = self.base.root_configuration(q[0], q[1], q[2])
        return q_pin

    # -- compiled forms and report --------------------------------------------------------
    def kinematics_kernel(self):
        return kernels.UNICYCLE_CHAIN, np.array([], dtype=float)

    def metric_kernel(self):
        """``F`` is constant when Pinocchio's M is (checked at load): pass it as is."""
        return kernels.CONST_F, self.F(np.zeros(self.n)).ravel()

    def describe(self, q0=None) -> dict:
        q0 = self._q0(q0)
        out = super().describe()
        out["wheels"] = [
            {
                "side": side,
                "joint": w.joint,
                "radius": w.radius,
                "centre_in_base": matrix_list(self.base.in_axle(w.centre)),
                "axis_in_root": matrix_list(w.axis),
            }
            for side, w in self.axle.sides
        ]
        out.update(
            skid_steer=self.axle.skid_steer,
            radius=self.radius,
            track=self.track,
            mass=self.robot.total_mass,
            root_link=self.robot.root_link,
            axle_origin_in_root=matrix_list(self.base.origin),
            **self.describe_at(q0),
        )
        return out
