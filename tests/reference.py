r"""Obviously-correct reference implementations for the solver tests (plain loops, closed forms).

* :class:`Unicycle`: the Pioneer 2DX model of paper sec. 5.2, ``F = diag(8.67, 0.256)``.
* :class:`Ball`: the rolling ball of paper sec. 5.2, ``F = (I + m R^2) diag(sin^2 q4, 1)``.
* :class:`Planar3R`: three uniform rods (unit length and mass, ``I = m l^2 / 12`` about the
  centre), closed-form ``M(q)``, the end-effector position as output (holonomic).
* :func:`slow_rollout`, :func:`slow_metric`: the RK4 endpoint map and the metric written as
  plain loops over scalars, independent of :mod:`nhplan.endogenous.endpoint`.
"""

from __future__ import annotations

import math

import numpy as np


class Unicycle:
    """``q = (x, y, theta)``, ``u = (v, omega)``, ``y = q``, ``F = diag(m, I)``."""

    n, m, r = 3, 2, 3
    holonomic = False

    def __init__(self, mass: float = 8.67, inertia: float = 0.256):
        self.mass, self.inertia = mass, inertia

    def G(self, q):
        c, s = math.cos(q[2]), math.sin(q[2])
        return np.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])

    def dGu_dq(self, q, u):
        c, s = math.cos(q[2]), math.sin(q[2])
        A = np.zeros((3, 3))
        A[0, 2] = -s * u[0]
        A[1, 2] = c * u[0]
        return A

    def k(self, q):
        return np.array(q, dtype=float)

    def C(self, q):
        return np.eye(3)

    def F(self, q):
        return np.diag([self.mass, self.inertia])


class Ball:
    """Paper sec. 5.2: ``q = (x, y, phi, theta, psi)``, ``y = (q1, q2, q5)``."""

    n, m, r = 5, 2, 3
    holonomic = False

    def __init__(self, mass: float = 1.0, radius: float = 0.1):
        self.mass, self.radius = mass, radius
        self.inertia = 0.4 * mass * radius**2

    def G(self, q):
        R = self.radius
        s4, c4 = math.sin(q[3]), math.cos(q[3])
        s5, c5 = math.sin(q[4]), math.cos(q[4])
        return np.array(
            [[R * s4 * s5, R * c5], [-R * s4 * c5, R * s5], [1.0, 0.0], [0.0, 1.0], [-c4, 0.0]]
        )

    def dGu_dq(self, q, u):
        R = self.radius
        s4, c4 = math.sin(q[3]), math.cos(q[3])
        s5, c5 = math.sin(q[4]), math.cos(q[4])
        A = np.zeros((5, 5))
        A[0, 3] = R * c4 * s5 * u[0]
        A[1, 3] = -R * c4 * c5 * u[0]
        A[4, 3] = s4 * u[0]
        A[0, 4] = R * s4 * c5 * u[0] - R * s5 * u[1]
        A[1, 4] = R * s4 * s5 * u[0] + R * c5 * u[1]
        return A

    def k(self, q):
        return np.array([q[0], q[1], q[4]], dtype=float)

    def C(self, q):
        C = np.zeros((3, 5))
        C[0, 0] = C[1, 1] = C[2, 4] = 1.0
        return C

    def F(self, q):
        a = self.inertia + self.mass * self.radius**2
        return a * np.diag([math.sin(q[3]) ** 2, 1.0])


class Planar3R:
    """Three uniform rods, unit length and mass; joint axes z; output the tip (x, y)."""

    n, m, r = 3, 3, 2
    holonomic = True

    def G(self, q):
        return np.eye(3)

    def dGu_dq(self, q, u):
        return np.zeros((3, 3))

    def k(self, q):
        a1, a12, a123 = q[0], q[0] + q[1], q[0] + q[1] + q[2]
        return np.array(
            [
                math.cos(a1) + math.cos(a12) + math.cos(a123),
                math.sin(a1) + math.sin(a12) + math.sin(a123),
            ]
        )

    def J(self, q):
        a1, a12, a123 = q[0], q[0] + q[1], q[0] + q[1] + q[2]
        s1, s12, s123 = math.sin(a1), math.sin(a12), math.sin(a123)
        c1, c12, c123 = math.cos(a1), math.cos(a12), math.cos(a123)
        return np.array(
            [
                [-s1 - s12 - s123, -s12 - s123, -s123],
                [c1 + c12 + c123, c12 + c123, c123],
            ]
        )

    C = J

    def Jdot_qdot(self, q, qd):
        a = np.cumsum(q)
        w = np.cumsum(qd)
        # d/dt of J qdot with qddot = 0: the tip's centripetal acceleration
        return np.array(
            [
                -sum(math.cos(a[i]) * w[i] ** 2 for i in range(3)),
                -sum(math.sin(a[i]) * w[i] ** 2 for i in range(3)),
            ]
        )

    def M(self, q):
        c2, c3, c23 = math.cos(q[1]), math.cos(q[2]), math.cos(q[1] + q[2])
        m11 = 4.0 + 3.0 * c2 + c3 + c23
        m12 = 5.0 / 3.0 + 1.5 * c2 + c3 + 0.5 * c23
        m13 = 1.0 / 3.0 + 0.5 * c3 + 0.5 * c23
        m22 = 5.0 / 3.0 + c3
        m23 = 1.0 / 3.0 + 0.5 * c3
        m33 = 1.0 / 3.0
        return np.array([[m11, m12, m13], [m12, m22, m23], [m13, m23, m33]])

    def M_dot(self, q, qd):
        s2, s3, s23 = math.sin(q[1]), math.sin(q[2]), math.sin(q[1] + q[2])
        d2, d3, d23 = qd[1], qd[2], qd[1] + qd[2]
        m11 = -3.0 * s2 * d2 - s3 * d3 - s23 * d23
        m12 = -1.5 * s2 * d2 - s3 * d3 - 0.5 * s23 * d23
        m13 = -0.5 * s3 * d3 - 0.5 * s23 * d23
        m22 = -s3 * d3
        m23 = -0.5 * s3 * d3
        return np.array([[m11, m12, m13], [m12, m22, m23], [m13, m23, 0.0]])

    F = M


def slow_rollout(system, q0, horizon, harmonics, steps, lam):
    """RK4 of ``q' = G(q) P(t) lam`` written with scalar loops; returns the node states."""
    T = float(horizon)
    h = T / steps
    sp = 2 * harmonics + 1
    m, n = system.m, system.n

    def control(t):
        u = [0.0] * m
        for i in range(m):
            block = lam[i * sp : (i + 1) * sp]
            val = block[0] / math.sqrt(T)
            for k in range(1, harmonics + 1):
                val += block[2 * k - 1] * math.sqrt(2.0 / T) * math.sin(2.0 * math.pi * k * t / T)
                val += block[2 * k] * math.sqrt(2.0 / T) * math.cos(2.0 * math.pi * k * t / T)
            u[i] = val
        return u

    def f(q, t):
        G = system.G(np.array(q))
        u = control(t)
        return [sum(G[a][b] * u[b] for b in range(m)) for a in range(n)]

    q = [float(x) for x in q0]
    out = [list(q)]
    for k in range(steps):
        t = k * h
        k1 = f(q, t)
        k2 = f([q[a] + 0.5 * h * k1[a] for a in range(n)], t + 0.5 * h)
        k3 = f([q[a] + 0.5 * h * k2[a] for a in range(n)], t + 0.5 * h)
        k4 = f([q[a] + h * k3[a] for a in range(n)], t + h)
        q = [q[a] + h / 6.0 * (k1[a] + 2 * k2[a] + 2 * k3[a] + k4[a]) for a in range(n)]
        out.append(list(q))
    return np.array(out)


def slow_metric(system, Q, horizon, harmonics):
    """``R = int P^T F(q(t)) P dt`` by the trapezoid rule, entry by entry with loops."""
    T = float(horizon)
    steps = len(Q) - 1
    h = T / steps
    sp = 2 * harmonics + 1
    m = system.m
    s = m * sp

    def phi(j, t):
        if j == 0:
            return 1.0 / math.sqrt(T)
        k = (j + 1) // 2
        trig = math.sin if j % 2 == 1 else math.cos
        return math.sqrt(2.0 / T) * trig(2.0 * math.pi * k * t / T)

    R = np.zeros((s, s))
    for node in range(steps + 1):
        t = node * h
        w = h if 0 < node < steps else 0.5 * h
        F = system.F(Q[node])
        for a in range(m):
            for i in range(sp):
                for b in range(m):
                    for j in range(sp):
                        R[a * sp + i, b * sp + j] += w * F[a][b] * phi(i, t) * phi(j, t)
    return R
