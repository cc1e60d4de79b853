r"""The rolling ball of paper sec. 5.2, from a URDF whose body is a sphere.

State ``q = (x, y, phi, theta, psi)`` (``q1..q5``): contact point in the plane, spherical
coordinates of the contact point on the ball, orientation angle; control
``u = (phi', theta')``; output ``y = (x, y, psi)``. The paper's control matrix,

.. math::  G(q) = \begin{bmatrix} R s_4 s_5 & R c_5\\ -R s_4 c_5 & R s_5\\ 1 & 0\\ 0 & 1\\
           -c_4 & 0\end{bmatrix},

is realised by the ball pose: centre at ``(x, y, R)`` and orientation
:math:`R_{ball} = R_z(\psi) R_y(\theta) R_z(\varphi)` (ZYZ Euler angles). Its world angular
velocity is :math:`\omega = u_1 s_4 (c_5, s_5, 0) + u_2 (-s_5, c_5, 0)` -- no spin about the
vertical exactly because :math:`\dot\psi = -c_4 \dot\varphi` -- and rolling without slipping,
:math:`v_{centre} = \omega \times R e_z`, reproduces the first two rows. Hence
:math:`|\omega|^2 = s_4^2 u_1^2 + u_2^2` and, for a homogeneous ball,
``F = (I + m R^2) diag(s4^2, 1)``; here ``F`` comes from Pinocchio (free-flyer root, velocity
in the body frame: ``v_pin = (R^T v, R^T omega)``).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..exceptions import ConstraintError
from ..robot import Robot
from . import kernels
from .base import System, matrix_list


def rot_zyz(phi, theta, psi) -> np.ndarray:
    r"""``Rz(psi) Ry(theta) Rz(phi)``; arrays broadcast to ``(..., 3, 3)``."""
    phi, theta, psi = np.broadcast_arrays(*(np.asarray(a, float) for a in (phi, theta, psi)))
    c1, s1 = np.cos(phi), np.sin(phi)
    c2, s2 = np.cos(theta), np.sin(theta)
    c3, s3 = np.cos(psi), np.sin(psi)
    R = np.empty((*phi.shape, 3, 3))
    R[..., 0, 0] = c3 * c2 * c1 - s3 * s1
    R[..., 0, 1] = -c3 * c2 * s1 - s3 * c1
    R[..., 0, 2] = c3 * s2
    R[..., 1, 0] = s3 * c2 * c1 + c3 * s1
    R[..., 1, 1] = -s3 * c2 * s1 + c3 * c1
    R[..., 1, 2] = s3 * s2
    R[..., 2, 0] = -s2 * c1
    R[..., 2, 1] = s2 * s1
    R[..., 2, 2] = c2
    return R


def _sphere_of(robot: Robot):
    """Largest sphere among the root link's collision, then visual, geometries."""
    link = robot.urdf.link_map[robot.root_link]
    for group in (link.collisions, link.visuals):
        spheres = [e for e in group if e.geometry.sphere is not None]
        if spheres:
            best = max(spheres, key=lambda e: e.geometry.sphere.radius)
            T = np.eye(4) if best.origin is None else np.asarray(best.origin, float)
            return float(best.geometry.sphere.radius), T[:3, 3].copy()
    return None, None


class RollingBall(System):
    """A ball rolling without slipping or spinning on the plane (paper sec. 5.2)."""

    kind = "rolling_ball"
    options = ()
    rolling_markers = True
    state_names = ("x [m]", "y [m]", "phi [rad]", "theta [rad]", "psi [rad]")
    control_names = ("phi' [rad/s]", "theta' [rad/s]")
    output_names = ("x [m]", "y [m]", "psi [rad]")

    def __init__(self, robot: Robot):
        super().__init__(robot)
        source = robot.source
        moving = [robot.model.names[j] for j in range(2, robot.model.njoints)]
        if moving:
            raise ConstraintError(
                source,
                f"rolling_ball: expected a single rigid body (fixed joints only); "
                f"found moving joints {moving}",
            )
        radius, centre = _sphere_of(robot)
        if radius is None:
            raise ConstraintError(
                source,
                f"rolling_ball: expected a <sphere> geometry (collision or visual) on the root "
                f"link {robot.root_link!r}; found none",
            )
        if not radius > 0:
            raise ConstraintError(
                source, f"rolling_ball: sphere radius must be > 0, found {radius}"
            )
        self.radius = radius
        self.centre = centre  # sphere centre in the link frame [m]
        inertia = robot.model.inertias[1]
        self.mass = float(inertia.mass)
        # inertia about the sphere centre, in the body frame
        off = np.asarray(inertia.lever) - centre
        self.inertia = np.asarray(inertia.inertia) + self.mass * (
            float(off @ off) * np.eye(3) - np.outer(off, off)
        )
        self.detect_constant_M()

    # -- the control system ---------------------------------------------------------------
    def G(self, q):
        R = self.radius
        q4, q5 = float(q[3]), float(q[4])
        s4, c4 = math.sin(q4), math.cos(q4)
        s5, c5 = math.sin(q5), math.cos(q5)
        # flat tuple then reshape: one call per RK4 stage in the NumPy rollout
        flat = (R * s4 * s5, R * c5, -R * s4 * c5, R * s5, 1.0, 0.0, 0.0, 1.0, -c4, 0.0)
        return np.array(flat).reshape(5, 2)

    def dGu_dq(self, q, u):
        R = self.radius
        s4, c4 = math.sin(q[3]), math.cos(q[3])
        s5, c5 = math.sin(q[4]), math.cos(q[4])
        u1, u2 = u[0], u[1]
        out = np.zeros((5, 5))
        out[0, 3] = R * c4 * s5 * u1
        out[0, 4] = R * s4 * c5 * u1 - R * s5 * u2
        out[1, 3] = -R * c4 * c5 * u1
        out[1, 4] = R * s4 * s5 * u1 + R * c5 * u2
        out[4, 3] = s4 * u1
        return out

    def k(self, q):
        return np.array([q[0], q[1], q[4]], dtype=float)

    def C(self, q):
        out = np.zeros((3, 5))
        out[0, 0] = out[1, 1] = out[2, 4] = 1.0
        return out

    def constraint_matrix(self, q):
        R = self.radius
        s4, c4 = math.sin(q[3]), math.cos(q[3])
        s5, c5 = math.sin(q[4]), math.cos(q[4])
        return np.array(
            [
                [1.0, 0.0, -R * s4 * s5, -R * c5, 0.0],
                [0.0, 1.0, R * s4 * c5, -R * s5, 0.0],
                [0.0, 0.0, c4, 0.0, 1.0],
            ]
        )

    # -- the ball in Pinocchio ------------------------------------------------------------
    def orientation(self, q) -> np.ndarray:
        """``R_ball = Rz(psi) Ry(theta) Rz(phi)`` of state ``q``."""
        return rot_zyz(q[2], q[3], q[4])

    def pin_configuration(self, q):
        Rb = self.orientation(q)
        p = np.array([q[0], q[1], self.radius]) - Rb @ self.centre
        return np.concatenate([p, pin.Quaternion(Rb).coeffs()])

    def pin_velocity_map_batch(self, Q):
        Q = np.atleast_2d(np.asarray(Q, float))
        R = self.radius
        s4, s5, c5 = np.sin(Q[:, 3]), np.sin(Q[:, 4]), np.cos(Q[:, 4])
        # world angular velocity per unit control (N, 3, 2); its vertical part is zero
        w = np.zeros((Q.shape[0], 3, 2))
        w[:, 0, 0], w[:, 0, 1] = s4 * c5, -s5
        w[:, 1, 0], w[:, 1, 1] = s4 * s5, c5
        # centre velocity (no slip): v = omega x (R e_z) = R (w_y, -w_x, 0)
        vc = np.zeros_like(w)
        vc[:, 0], vc[:, 1] = R * w[:, 1], -R * w[:, 0]
        Rt = np.swapaxes(rot_zyz(Q[:, 2], Q[:, 3], Q[:, 4]), 1, 2)
        w_loc = Rt @ w
        # body-frame velocity of the root frame origin: v_c - w x c  (c: centre in body frame)
        cx, cy, cz = self.centre
        wx, wy, wz = w_loc[:, 0], w_loc[:, 1], w_loc[:, 2]
        v_loc = Rt @ vc
        v_loc[:, 0] -= wy * cz - wz * cy
        v_loc[:, 1] -= wz * cx - wx * cz
        v_loc[:, 2] -= wx * cy - wy * cx
        return np.concatenate([v_loc, w_loc], axis=1)

    def pin_velocity_map(self, q):
        return self.pin_velocity_map_batch(np.asarray(q, float)[None, :])[0]

    # -- compiled forms and report --------------------------------------------------------
    def output_selection(self):
        return np.array([0, 1, 4])

    def kinematics_kernel(self):
        return kernels.BALL, np.array([self.radius], dtype=float)

    def metric_kernel(self):
        """``F`` compiled from Pinocchio's (constant, cached) body mass matrix."""
        return kernels.BALL_F, np.concatenate([[self.radius], self.centre, self._M_const.ravel()])

    def state_markers(self) -> dict[int, list[tuple[float, str]]]:
        """The north pole ``q4 = theta = 0``: the representation singularity of the spherical
        coordinates (``F`` is singular there), which the DC inverse avoids (paper sec. 5.2)."""
        return {3: [(0.0, "north pole (q4 = 0), singular")]}

    def describe(self, q0=None) -> dict:
        q0 = self._q0(q0)
        out = super().describe()
        out.update(
            radius=self.radius,
            mass=self.mass,
            inertia_about_centre=matrix_list(self.inertia),
            sphere_centre_in_link=matrix_list(self.centre),
            root_link=self.robot.root_link,
            **self.describe_at(q0),
        )
        return out
