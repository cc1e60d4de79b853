r"""The inertia matrix ``F(q) = V(q)^T M V(q)`` of eq. (10) with Pinocchio's constant ``M``,
the ids that name its kernels, and the metric :func:`metric` over the grid nodes.

Used only when Pinocchio's mass matrix was found constant at load time
(:meth:`nhplan.systems.System.detect_constant_M`), so ``M`` is Pinocchio's own; the kernels
only evaluate the velocity map ``V(q)`` and the product. Each has the signature
``kernel(q, prm, F, work)``; :func:`metric` branches on the id itself and calls the kernel
directly, as the rollout does with the kinds' kinematics (:func:`inertia` is the same look-up
from Python).
"""

from __future__ import annotations

import math

import numpy as np

from .compiler import jit as _jit
from .rows import copy_from


def _const_F(q, prm, F, work):
    # F itself is constant (planar base, axisymmetric wheels): prm = F row-major
    m = F.shape[0]
    for i in range(m):
        for j in range(m):
            F[i, j] = prm[i * m + j]


def _ball_F(q, prm, F, work):
    # prm = (radius, centre_x, centre_y, centre_z, M (6x6 row-major)); free-flyer body velocity
    # v_pin = (R^T v_c - w_loc x c, R^T w) per unit control, R = Rz(psi) Ry(theta) Rz(phi);
    # work: scratch of >= 12 floats holding V (6 x 2, row-major)
    Rr = prm[0]
    cx = prm[1]
    cy = prm[2]
    cz = prm[3]
    c1 = math.cos(q[2])
    s1 = math.sin(q[2])
    c2 = math.cos(q[3])
    s2 = math.sin(q[3])
    c3 = math.cos(q[4])
    s3 = math.sin(q[4])
    r00 = c3 * c2 * c1 - s3 * s1
    r01 = -c3 * c2 * s1 - s3 * c1
    r02 = c3 * s2
    r10 = s3 * c2 * c1 + c3 * s1
    r11 = -s3 * c2 * s1 + c3 * c1
    r12 = s3 * s2
    for j in range(2):
        # world angular velocity per unit control j (vertical part zero)
        if j == 0:
            w0 = s2 * c3
            w1 = s2 * s3
        else:
            w0 = -s3
            w1 = c3
        wl0 = r00 * w0 + r10 * w1
        wl1 = r01 * w0 + r11 * w1
        wl2 = r02 * w0 + r12 * w1
        vx = Rr * w1
        vy = -Rr * w0
        work[0 * 2 + j] = r00 * vx + r10 * vy - (wl1 * cz - wl2 * cy)
        work[1 * 2 + j] = r01 * vx + r11 * vy - (wl2 * cx - wl0 * cz)
        work[2 * 2 + j] = r02 * vx + r12 * vy - (wl0 * cy - wl1 * cx)
        work[3 * 2 + j] = wl0
        work[4 * 2 + j] = wl1
        work[5 * 2 + j] = wl2
    for a in range(2):
        for b in range(2):
            acc = 0.0
            for i in range(6):
                vi = work[i * 2 + a]
                for k in range(6):
                    acc += vi * prm[4 + i * 6 + k] * work[k * 2 + b]
            F[a, b] = acc
    off = 0.5 * (F[0, 1] + F[1, 0])
    F[0, 1] = off
    F[1, 0] = off


const_F = _jit(_const_F)
ball_F = _jit(_ball_F)


# -- ids, branched on by the metric itself (as the rollout on the kinds' kinematics ids)
CONST_F, BALL_F = 0, 1
INERTIA = {CONST_F: const_F, BALL_F: ball_F}


def inertia(kind, q, prm, F, work) -> None:
    """Call the ``F`` kernel of id ``kind`` (the one :func:`metric` calls)."""
    INERTIA[int(kind)](q, prm, F, work)


def _metric(kind, prm, Q, w, p_nodes, m):
    r"""``R = sum_k w_k P_k^T F(q_k) P_k`` with ``F`` from :func:`inertia`, ``(m sp, m sp)``."""
    K = Q.shape[0]
    sp = p_nodes.shape[1]
    R = np.zeros((m * sp, m * sp))
    F = np.empty((m, m))
    work = np.empty(64)
    qk = np.empty(Q.shape[1])
    for k in range(K):
        # as in the rollout: the row copied and the kernel called here
        copy_from(Q, k, qk)
        if kind == CONST_F:
            const_F(qk, prm, F, work)
        else:
            ball_F(qk, prm, F, work)
        p = p_nodes[k]
        for a in range(m):
            for b in range(a, m):
                c = w[k] * F[a, b]
                for i in range(sp):
                    ci = c * p[i]
                    for j in range(sp):
                        R[a * sp + i, b * sp + j] += ci * p[j]
    for a in range(m):
        for b in range(a + 1, m):
            for i in range(sp):
                for j in range(sp):
                    R[b * sp + j, a * sp + i] = R[a * sp + i, b * sp + j]
    return R


metric = _jit(_metric)
