r"""Joint, steering and velocity limits from the URDF, as inequalities :math:`g \le 0`.

Position limits (:class:`JointLimits`). For every state coordinate ``q_i`` that is a joint with
``<limit lower upper>`` in the URDF (``system.state_limits()``: torso, arm joints),

.. math::  g = q_i - q_i^{max} \le 0, \qquad g = q_i^{min} - q_i \le 0 \quad [m\ or\ rad].

The car's state ``delta`` is the bicycle's virtual steering angle, not a joint: the URDF limits
the steering joints of the real front wheels, which turn by the Ackermann angles
:math:`\delta_j(\delta) = \operatorname{atan2}(L \sin\delta,\ L\cos\delta - y_j \sin\delta)`
(:mod:`nhplan.systems.car`; the formula, once, in :mod:`nhplan.systems.kernels.ackermann`). Their
joint values :math:`\sigma_j \delta_j(\delta)` (:math:`\sigma_j = \pm 1` the axis sign) are
bounded, with the exact derivative
:math:`d\delta_j / d\delta = L^2 / ((L \sin\delta)^2 + (L\cos\delta - y_j\sin\delta)^2)`; the
inner wheel turns more than ``delta``, so ``|delta| <= 0.7`` follows from a 0.7 rad joint limit.

Velocity limits (:class:`VelocityLimits`). Every 1-DoF joint that the system moves has a
Pinocchio velocity :math:`\dot\theta_j = V_j(q)\, u` (row ``j`` of ``system.pin_velocity_map``;
for a wheel the no-slip spin rate, for the car's steering joint
:math:`\sigma_j\, \delta_j'(\delta)\, \dot\delta`). With the URDF's ``<limit velocity=...>``
:math:`w_j` [rad/s or m/s],

.. math::  g = \pm V_j(q)\, u - w_j \le 0 .

For a differential drive with wheel radius ``r`` and track ``b`` this is
:math:`|v \pm \omega b / 2| \le w_j r`; for arm joints :math:`|\dot q_j| \le w_j`. ``V`` is
constant for the unicycle kinds and the manipulators (checked at construction), and depends on
``delta`` for the car (closed-form derivative below).

Joints a user asks to limit but the URDF sets no limit for (continuous joints) get no
constraint; they are listed in ``missing`` and one
:class:`~nhplan.constraints.base.ConstraintWarning` line names them. The base pose (``x, y,
theta``) is no URDF joint and never has position limits: it is neither limited nor warned about.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..exceptions import ConstraintError
from ..systems.kernels.ackermann import ackermann, ackermann_rate_slope
from .base import Constraint, ConstraintWarning, as_batch

_BIG = 1e300  # Pinocchio's "no limit" is +-DBL_MAX


def _finite(x: float) -> bool:
    return bool(np.isfinite(x) and abs(x) < _BIG)


def _warn(system, what: str, missing) -> None:
    """One warning line naming the joints without limits."""
    if not missing:
        return
    src = system.robot.source
    text = f"{src}: the URDF sets no {what} for {', '.join(missing)}; planning without them"
    warnings.warn(ConstraintWarning(text, tuple(missing)), stacklevel=3)


def _ackermann(system, delta: np.ndarray):
    r"""Ackermann angles :math:`\delta_j(\delta)` ``(N, w)`` and :math:`d\delta_j/d\delta`,
    :math:`d^2\delta_j/d\delta^2` of the car's steered wheels (vectorised
    ``Car.steering_angles`` / ``steering_rates``, the same formula)."""
    L = system.wheelbase
    y = np.array([sw.y for sw in system.steered])[None, :]
    s, c = np.sin(delta)[:, None], np.cos(delta)[:, None]
    angle, rate = ackermann(L, y, s, c, np.arctan2)
    return angle, rate, ackermann_rate_slope(L, y, s, c)


def _is_car(system) -> bool:
    from ..systems.car import Car

    return isinstance(system, Car)


class JointLimits(Constraint):
    r"""The URDF's position limits of the system's joint coordinates (module doc).

    Args:
        system: an :class:`~nhplan.systems.base.System`.

    Attributes:
        missing: joint coordinates without URDF position limits (no constraint for them).
    """

    kind = "limit"

    def __init__(self, system):
        self.system = system
        lo, hi = (np.asarray(a, dtype=float) for a in system.state_limits())
        rows, names = [], []  # (state index, sign, bound): g = sign * (q_i - bound)
        for i, label in enumerate(system.state_names):
            if _finite(hi[i]):
                rows.append((i, 1.0, hi[i]))
                names.append(f"{label} <= {hi[i]:.6g}")
            if _finite(lo[i]):
                rows.append((i, -1.0, lo[i]))
                names.append(f"{label} >= {lo[i]:.6g}")
        joints = tuple(getattr(system, "joints", ()))  # joint coordinates end the state
        off = system.n - len(joints)
        missing = [
            system.state_names[i]
            for i in range(off, system.n)
            if not (_finite(lo[i]) or _finite(hi[i]))
        ]
        self._rows = rows
        self._steer = []  # car: (wheel index, sign, joint lower, joint upper)
        if _is_car(system):
            model = system.robot.model
            for j, sw in enumerate(system.steered):
                a = model.lowerPositionLimit[sw.steer.idx_q]
                b = model.upperPositionLimit[sw.steer.idx_q]
                if not (_finite(a) or _finite(b)):
                    missing.append(sw.steer.name)
                    continue
                self._steer.append((j, sw.sign, a, b))
                if _finite(b):
                    names.append(f"{sw.steer.name} <= {b:.6g} [rad]")
                if _finite(a):
                    names.append(f"{sw.steer.name} >= {a:.6g} [rad]")
        self.names = tuple(names)
        # the base pose (x, y, theta) is no URDF joint and never has limits: not warned about
        self.missing = tuple(missing)
        _warn(system, "position limits", self.missing)

    def values(self, Q, U):
        Q, U = as_batch(Q, U)
        cols = [s * (Q[:, i] - b) for i, s, b in self._rows]
        if self._steer:
            angle = _ackermann(self.system, Q[:, 3])[0]
            for j, sign, a, b in self._steer:
                joint = sign * angle[:, j]
                if _finite(b):
                    cols.append(joint - b)
                if _finite(a):
                    cols.append(a - joint)
        return np.stack(cols, axis=1) if cols else np.zeros((Q.shape[0], 0))

    def jacobians(self, Q, U):
        Q, U = as_batch(Q, U)
        N, n = Q.shape
        dq = np.zeros((N, self.size, n))
        row = 0
        for i, s, _ in self._rows:
            dq[:, row, i] = s
            row += 1
        if self._steer:
            rate = _ackermann(self.system, Q[:, 3])[1]
            for j, sign, a, b in self._steer:
                if _finite(b):
                    dq[:, row, 3] = sign * rate[:, j]
                    row += 1
                if _finite(a):
                    dq[:, row, 3] = -sign * rate[:, j]
                    row += 1
        return dq, np.zeros((N, self.size, U.shape[1]))


class VelocityLimits(Constraint):
    r"""The URDF's joint velocity limits mapped to the controls (module doc):
    :math:`\pm V_j(q) u \le w_j` for every limited joint the system moves.

    Args:
        system: an :class:`~nhplan.systems.base.System`.

    Attributes:
        joints: the limited joints, in order (two constraint functions each: ``+`` then ``-``).
        limits: their limits :math:`w_j` [rad/s or m/s].
        missing: joints the system moves without a URDF velocity limit.

    Raises:
        ConstraintError: the system's velocity map depends on the state and nhplan has no
            derivative for it (kinds other than the car).
    """

    kind = "limit"

    def __init__(self, system):
        self.system = system
        model = system.robot.model
        first = 1 if system.robot.root == "fixed" else 2
        rng = np.random.default_rng(7)
        samples = rng.uniform(-1.0, 1.0, size=(6, system.n))
        V0 = np.asarray(system.pin_velocity_map(np.zeros(system.n)), dtype=float)
        moved = np.zeros(model.nv, dtype=bool)
        constant = True
        for q in samples:
            V = np.asarray(system.pin_velocity_map(q), dtype=float)
            moved |= np.abs(V).max(axis=1) > 0.0
            constant &= bool(np.allclose(V, V0, rtol=0.0, atol=1e-12))
        moved |= np.abs(V0).max(axis=1) > 0.0
        self._car = _is_car(system)
        if not constant and not self._car:
            raise ConstraintError(
                system.robot.source,
                f"velocity limits: the {system.kind} kind's velocity map depends on the state "
                "and has no derivative in nhplan; expected a unicycle, car or manipulator kind",
            )
        joints, limits, missing, idx = [], [], [], []
        for j in range(first, model.njoints):
            if model.nvs[j] != 1 or not moved[model.idx_vs[j]]:
                continue
            w = float(model.velocityLimit[model.idx_vs[j]])
            if _finite(w) and w > 0.0:
                joints.append(model.names[j])
                limits.append(w)
                idx.append(model.idx_vs[j])
            else:
                missing.append(model.names[j])
        self.joints = tuple(joints)
        self.limits = np.array(limits, dtype=float)
        self._idx = np.array(idx, dtype=int)
        self._V = V0[self._idx] if constant else None  # (k, m)
        prismatic = {j: model.joints[model.getJointId(j)].shortname() for j in joints}
        unit = {j: "m/s" if s.startswith("JointModelP") else "rad/s" for j, s in prismatic.items()}
        self.names = tuple(
            f"{sgn}{j}' <= {w:.6g} [{unit[j]}]"
            for j, w in zip(joints, limits, strict=True)
            for sgn in ("+", "-")
        )
        self.missing = tuple(missing)
        _warn(system, "velocity limits", self.missing)
        if self._car:
            self._car_rows()

    # -- rows of V(q) and their derivatives -----------------------------------------------
    def _car_rows(self):
        """Per limited joint of the car: how its row of ``V(q)`` depends on ``delta``."""
        sysm = self.system
        spec = []
        for i in self._idx:
            rear = [w for w in sysm.rear if w.info.idx_v == i]
            if rear:
                a, b = sysm.base.spin_row(rear[0])  # spin = a v + b omega, omega = v tan(delta)/L
                spec.append(("rear", a, b))
                continue
            for j, sw in enumerate(sysm.steered):
                if sw.steer.idx_v == i:
                    spec.append(("steer", j, sw.sign))
                    break
                if sw.wheel.idx_v == i:
                    spec.append(("wheel", j, sw))
                    break
        self._spec = spec

    def rows(self, Q):
        r"""``(V_j(q), dV_j/dq)``: ``(N, k, m)`` and ``(N, k, m, n)`` for the limited joints."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        N, n = Q.shape
        m = self.system.m
        k = len(self._idx)
        if self._V is not None:
            return np.broadcast_to(self._V, (N, k, m)), np.zeros((N, k, m, n))
        sysm = self.system
        L = sysm.wheelbase
        delta = Q[:, 3]
        angle, rate, drate = _ackermann(sysm, delta)
        rho = np.tan(delta) / L
        drho = 1.0 / (L * np.cos(delta) ** 2)
        fwd, left = sysm.base.forward, sysm.base.left
        R = np.zeros((N, k, m))
        dR = np.zeros((N, k, m, n))
        for row, spec in enumerate(self._spec):
            if spec[0] == "rear":
                _, a, b = spec
                R[:, row, 0] = a + b * rho
                dR[:, row, 0, 3] = b * drho
            elif spec[0] == "steer":
                _, j, sign = spec
                R[:, row, 1] = sign * rate[:, j]
                dR[:, row, 1, 3] = sign * drate[:, j]
            else:
                _, j, sw = spec
                # axis a = yaw(angle) axis0; (a x e_z) . vc / r with vc = (1 - y rho) f + L rho l
                ca, sa = np.cos(angle[:, j]), np.sin(angle[:, j])
                ax = ca * sw.axis0[0] - sa * sw.axis0[1]
                ay = sa * sw.axis0[0] + ca * sw.axis0[1]
                vc = (1.0 - sw.y * rho)[:, None] * fwd[None, :2] + (L * rho)[:, None] * left[
                    None, :2
                ]
                dvc = (-sw.y * drho)[:, None] * fwd[None, :2] + (L * drho)[:, None] * left[None, :2]
                R[:, row, 0] = (ay * vc[:, 0] - ax * vc[:, 1]) / sw.radius
                dR[:, row, 0, 3] = (
                    (ax * vc[:, 0] + ay * vc[:, 1]) * rate[:, j] + ay * dvc[:, 0] - ax * dvc[:, 1]
                ) / sw.radius
        return R, dR

    def values(self, Q, U):
        Q, U = as_batch(Q, U)
        R, _ = self.rows(Q)
        w = np.einsum("nkm,nm->nk", R, U)  # joint rates (N, k)
        out = np.empty((Q.shape[0], 2 * w.shape[1]))
        out[:, 0::2] = w - self.limits
        out[:, 1::2] = -w - self.limits
        return out

    def jacobians(self, Q, U):
        Q, U = as_batch(Q, U)
        R, dR = self.rows(Q)
        N, k = Q.shape[0], R.shape[1]
        dwdq = np.einsum("nkmi,nm->nki", dR, U)
        dq = np.empty((N, 2 * k, Q.shape[1]))
        du = np.empty((N, 2 * k, U.shape[1]))
        dq[:, 0::2], dq[:, 1::2] = dwdq, -dwdq
        du[:, 0::2], du[:, 1::2] = R, -R
        return dq, du
