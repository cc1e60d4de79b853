r"""A car-like robot (kinematic bicycle with Ackermann steering) from a URDF.

The URDF has a rear axle of two driving wheels (revolute/continuous joints on the base with
collinear horizontal axes) and one or two steered front wheels: a revolute joint on the base
with a vertical axis (the steering pivot), carrying a wheel joint whose wheel is centred on
the steering axis -- or, as some files chain them, a spin joint on the base carrying the
vertical steering joint whose link is the wheel. (In that order the spin axis does not turn
with the steering in Pinocchio; the wheels' spin enters ``F`` about that axis, exact at
``delta = 0`` and for wheels whose inertia is the same about every diameter.) Angles within
``AXIS_TOL`` count as vertical/horizontal. The wheelbase ``L`` (rear axle to the steering
axes) and the radii are read from the file.

State ``q = (x, y, theta, delta)``: pose of the rear-axle frame and the bicycle's steering
angle; control ``u = (v, delta')``; output ``y = (x, y, theta)``:

.. math::  G(q) = \begin{bmatrix}\cos\theta & 0\\ \sin\theta & 0\\ \tan\delta / L & 0\\
           0 & 1\end{bmatrix},\qquad
           A(q) = \begin{bmatrix}-\sin\theta & \cos\theta & 0 & 0\\
           -\sin(\theta+\delta) & \cos(\theta+\delta) & L\cos\delta & 0\end{bmatrix}

(no lateral slip of the rear axle and of the virtual front wheel). Each steered wheel ``i`` at
lateral offset ``y_i`` turns by the Ackermann angle
:math:`\delta_i = \operatorname{atan2}(L\sin\delta,\ L\cos\delta - y_i \sin\delta)`
(:func:`nhplan.systems.kernels.ackermann.ackermann`, the one form of it), so every
wheel rolls without slipping about one instantaneous centre; all wheel spins and steering
rates enter ``F = V^T M V`` (eq. (10)) from Pinocchio.

The model holds for ``|delta| < pi/2`` only (``tan delta`` is singular at the boundary, and
beyond it the front wheel points backwards). Outside that domain ``G`` and ``dGu_dq`` are NaN,
so a rollout that steers across it is non-finite: the planner's adaptive line search then
backtracks into the domain, its fixed mode stops with "diverged (non-finite rollout after a
step ...)", and immobilization reports a singular configuration -- instead of an RK4 step
silently jumping over the singularity (see docs/systems-notes.md). The URDF's steering limits
hold in a plan when they are asked for (:class:`nhplan.JointLimits`, YAML
``task.constraints``); otherwise the run only reports where they are left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import ConstraintError
from ..robot import Robot
from . import kernels
from .base import System
from .inertia_tree import TreeMetric, build_tree
from .joints import JointInfo, joint_infos, set_joint
from .kernels.ackermann import ackermann
from .wheels import (
    AXIS_TOL,
    GEOMETRY_TOL,
    check_wheel_radius,
    driven_axle,
    unicycle_dGu_dq,
    wheel_radius,
    yaw_matrix,
)

#: the bicycle model's domain is |delta| < pi/2 (see the module docstring)
_HALF_PI = 0.5 * math.pi


@dataclass(frozen=True)
class SteeredWheel:
    steer: JointInfo
    wheel: JointInfo
    sign: float  # +1 when the steering axis is +z
    radius: float
    y: float  # lateral offset in the axle frame [m]
    axis0: np.ndarray  # wheel axis at zero steering, root frame (horizontal, unit)


class Car(System):
    """Kinematic bicycle / Ackermann car."""

    kind = "car"
    options = ("wheels", "wheel_radius")
    state_names = ("x [m]", "y [m]", "theta [rad]", "delta [rad]")
    control_names = ("v [m/s]", "delta' [rad/s]")
    output_names = ("x [m]", "y [m]", "theta [rad]")

    def __init__(self, robot: Robot, wheels=None, wheel_radius=None):
        super().__init__(robot)
        source = robot.source
        self._given_radius = check_wheel_radius(wheel_radius, source)
        self.axle = driven_axle(robot, source, self.kind, wheels, self._given_radius)
        self.base, self.rear = self.axle.base, self.axle.wheels
        self.steered = self._find_steering(source)
        Ls = [self.base.in_axle(sw.steer.origin)[0] for sw in self.steered]
        if max(Ls) - min(Ls) > GEOMETRY_TOL:
            raise ConstraintError(
                source, f"car: the steering axes are not on one line across the car (x = {Ls})"
            )
        self.wheelbase = float(np.mean(Ls))
        if not self.wheelbase > GEOMETRY_TOL:
            raise ConstraintError(
                source,
                f"car: expected the steering axes ahead of the rear axle; found wheelbase "
                f"{self.wheelbase:.6g} m",
            )
        self._V_rear = self.axle.velocity_map(robot.model.nv)  # coefficients of (v, omega)
        self.detect_constant_M()

    def _find_steering(self, source: str) -> tuple[SteeredWheel, ...]:
        """The steered wheels: ``(steer, spin)`` chains on the base, either order.

        Every other joint looked at is named in the refusal with why it is not one.
        """
        infos = joint_infos(self.robot)
        by_index = {i.index: i for i in infos.values()}
        rear = {w.joint for w in self.rear}
        given = self._given_radius

        def vertical(i: JointInfo) -> bool:
            return i.kind == "revolute" and math.acos(min(1.0, abs(i.axis[2]))) <= AXIS_TOL

        def horizontal(i: JointInfo) -> bool:
            return i.kind == "revolute" and abs(i.axis[2]) <= AXIS_TOL

        out, looked = [], []
        for info in infos.values():
            if info.parent != 1 or info.name in rear or info.kind != "revolute":
                continue
            children = [c for c in by_index.values() if c.parent == info.index]
            if vertical(info):  # steer, then spin
                spins = [c for c in children if horizontal(c)]
                if not spins:
                    looked.append(f"{info.name} (vertical, but carries no horizontal wheel joint)")
                for child in spins:
                    radius, why = wheel_radius(self.robot, child.name, given)
                    if radius is None:
                        looked.append(f"{info.name} -> {child.name} ({why})")
                        continue
                    out.append(self._steered(source, info, child, radius, child.axis))
                    break
            elif horizontal(info):  # spin, then steer
                steers = [c for c in children if vertical(c)]
                if not steers:
                    looked.append(f"{info.name} (horizontal, not on the rear axle, carries no "
                                  "vertical steering joint)")  # fmt: skip
                for child in steers:
                    # the wheel is the steering joint's link; it spins about the parent's axis
                    radius, why = wheel_radius(
                        self.robot, child.name, given, axis=self._in_joint_frame(child, info.axis)
                    )
                    if radius is None:
                        looked.append(f"{info.name} -> {child.name} ({why})")
                        continue
                    out.append(self._steered(source, child, info, radius, info.axis))
                    break
            else:
                tilt = math.asin(min(1.0, abs(float(info.axis[2]))))
                looked.append(
                    f"{info.name} (axis {tilt:.4g} rad from horizontal: neither horizontal nor "
                    f"vertical within {AXIS_TOL:g} rad)"
                )
        if not out:
            listed = (
                f"; looked at: {', '.join(looked)}" if looked else "; no other joint on the base"
            )
            raise ConstraintError(
                source,
                "car: expected a steered front wheel (a revolute joint on the base with a "
                "vertical axis carrying a wheel joint with a cylinder or sphere, or a wheel "
                f"joint on the base carrying a vertical steering joint); found none{listed}",
            )
        return tuple(out)

    def _in_joint_frame(self, joint: JointInfo, axis: np.ndarray) -> np.ndarray:
        """A root-frame direction (at neutral) in the frame of ``joint`` (= its child link)."""
        model = self.robot.model
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model))
        return np.asarray(data.oMi[joint.index].rotation, dtype=float).T @ axis

    def _steered(self, source, steer: JointInfo, wheel: JointInfo, radius, axis) -> SteeredWheel:
        offset = wheel.origin - steer.origin
        if np.linalg.norm(offset[:2]) > GEOMETRY_TOL:
            raise ConstraintError(
                source,
                f"car: wheel {wheel.name!r} is not centred on its steering axis "
                f"{steer.name!r} (horizontal offset {np.linalg.norm(offset[:2]):.3g} m)",
            )
        axis0 = np.array(axis, dtype=float)
        axis0[2] = 0.0
        return SteeredWheel(
            steer, wheel, float(np.sign(steer.axis[2])), radius,
            float(self.base.in_axle(steer.origin)[1]), axis0 / np.linalg.norm(axis0),
        )  # fmt: skip

    # -- Ackermann -----------------------------------------------------------------------
    def steering_angles(self, delta: float) -> np.ndarray:
        """Ackermann angle of each steered wheel [rad] for the bicycle angle ``delta``."""
        L, s, c = self.wheelbase, math.sin(delta), math.cos(delta)
        return np.array([ackermann(L, sw.y, s, c)[0] for sw in self.steered])

    def steering_rates(self, delta: float) -> np.ndarray:
        r""":math:`d\delta_i / d\delta = L^2 / ((L s)^2 + (L c - y_i s)^2)`."""
        L, s, c = self.wheelbase, math.sin(delta), math.cos(delta)
        return np.array([ackermann(L, sw.y, s, c)[1] for sw in self.steered])

    def limit_violations(self, Q, tol: float = 1e-9) -> list[str]:
        """The steered wheels' Ackermann angles against their steering joints' URDF limits."""
        out = super().limit_violations(Q, tol)
        deltas = np.asarray(Q, dtype=float)[:, 3]
        angles = np.array([self.steering_angles(d) for d in deltas])  # (N, wheels)
        model = self.robot.model
        for i, sw in enumerate(self.steered):
            if sw.steer.nq != 1:
                continue  # a continuous hinge: no limits
            lo = model.lowerPositionLimit[sw.steer.idx_q]
            hi = model.upperPositionLimit[sw.steer.idx_q]
            amin, amax = float(angles[:, i].min()), float(angles[:, i].max())
            if amin < lo - tol or amax > hi + tol:
                out.append(
                    f"{sw.steer.name} spans [{amin:.4g}, {amax:.4g}] rad, outside the URDF "
                    f"limits [{lo:.4g}, {hi:.4g}]"
                )
        return out

    # -- the control system ---------------------------------------------------------------
    def G(self, q):
        if not abs(q[3]) < _HALF_PI:
            return np.full((4, 2), np.nan)
        c, s = math.cos(q[2]), math.sin(q[2])
        return np.array([[c, 0.0], [s, 0.0], [math.tan(q[3]) / self.wheelbase, 0.0], [0.0, 1.0]])

    def dGu_dq(self, q, u):
        if not abs(q[3]) < _HALF_PI:
            return np.full((4, 4), np.nan)
        out = unicycle_dGu_dq(q, u, 4)
        out[2, 3] = u[0] / (self.wheelbase * math.cos(q[3]) ** 2)
        return out

    def k(self, q):
        return np.array(q[:3], dtype=float)

    def C(self, q):
        return np.eye(3, 4)

    def constraint_matrix(self, q):
        th, de = q[2], q[3]
        return np.array(
            [
                [-math.sin(th), math.cos(th), 0.0, 0.0],
                [-math.sin(th + de), math.cos(th + de), self.wheelbase * math.cos(de), 0.0],
            ]
        )

    def pin_configuration(self, q):
        q_pin = self.robot.neutral()
        q_pin[0:4] = self.base.root_configuration(q[0], q[1], q[2])
        for sw, angle in zip(self.steered, self.steering_angles(q[3]), strict=True):
            set_joint(q_pin, sw.steer, sw.sign * angle)
        return q_pin

    def pin_velocity_map(self, q):
        delta = q[3]
        rho = math.tan(delta) / self.wheelbase  # yaw rate per unit forward speed
        V = np.zeros((self.robot.model.nv, 2))
        V[:, 0] = self._V_rear @ np.array([1.0, rho])
        ez = np.array([0.0, 0.0, 1.0])
        for sw, angle, rate in zip(
            self.steered, self.steering_angles(delta), self.steering_rates(delta), strict=True
        ):
            V[sw.steer.idx_v, 1] = sw.sign * rate
            vc = (1.0 - sw.y * rho) * self.base.forward + self.wheelbase * rho * self.base.left
            axis = yaw_matrix(angle) @ sw.axis0
            V[sw.wheel.idx_v, 0] = np.cross(axis, ez) @ vc / sw.radius
        return V

    # -- compiled form and report ---------------------------------------------------------
    def output_selection(self):
        return np.array([0, 1, 2])

    def kinematics_kernel(self):
        return kernels.CAR, np.array([self.wheelbase], dtype=float)

    def tree_metric_kernel(self):
        """``F`` compiled over the reduced body tree, the Ackermann angles and ``V(delta)``
        from :data:`~nhplan.systems.kernels.MAP_CAR` (the same formulas as
        :meth:`steering_angles`, :meth:`steering_rates` and :meth:`pin_velocity_map`), with
        its parameters from :func:`~nhplan.systems.kernels.car_map_params`."""
        nv = self.robot.model.nv
        moving = {sw.steer.index: i for i, sw in enumerate(self.steered)}
        rows = set(np.flatnonzero(np.any(self._V_rear != 0.0, axis=1)).tolist())
        for sw in self.steered:
            rows |= {sw.steer.idx_v, sw.wheel.idx_v}
        wheels = [
            kernels.CarWheel(sw.y, sw.sign, sw.radius, sw.steer.idx_v, sw.wheel.idx_v, sw.axis0)
            for sw in self.steered
        ]
        prm = kernels.car_map_params(
            self.wheelbase, self.base.forward, self.base.left, self._V_rear, wheels
        )
        V0 = np.zeros((nv, 2))
        if self._M_const is not None:  # axisymmetric wheels: F changes through V only
            return TreeMetric(kernels.MAP_CAR, prm, V0, M_const=self._M_const, n_moving=len(moving))
        columns = np.zeros((nv, 2), dtype=bool)
        columns[:, 0] = np.any(self._V_rear != 0.0, axis=1)
        for sw in self.steered:
            columns[sw.steer.idx_v, 1] = columns[sw.wheel.idx_v, 0] = True
        tree = build_tree(self.robot, self.robot.neutral(), moving, sorted(rows), columns)
        return None if tree is None else TreeMetric(kernels.MAP_CAR, prm, V0, tree)

    def describe(self, q0=None) -> dict:
        q0 = self._q0(q0)
        out = super().describe()
        out.update(
            rear_wheels=[
                {"side": side, "joint": w.joint, "radius": w.radius}
                for side, w in zip(("left", "right"), self.rear, strict=True)
            ],
            steered_wheels=[
                {
                    "steering_joint": sw.steer.name,
                    "wheel_joint": sw.wheel.name,
                    "radius": sw.radius,
                    "lateral_offset": sw.y,
                }
                for sw in self.steered
            ],  # fmt: skip
            wheelbase=self.wheelbase,
            track=self.axle.track,
            radius=self.axle.radius,
            mass=self.robot.total_mass,
            **self.describe_at(q0),
        )
        return out
