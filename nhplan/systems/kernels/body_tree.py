r"""``F(q) = V(q)^T M(q_pin) V(q)`` and the metric for a posture-dependent ``M``
(:mod:`nhplan.systems.inertia_tree`), and for a constant ``M`` with a ``V`` that changes.

As the kinetic energy of a reduced body tree: ``F = sum_b v_b^T I_b v_b`` with the body
velocities ``v_b`` (6 x m, per unit control) propagated from the root (:func:`tree_F`). The
kind's map (:func:`~nhplan.systems.kernels.maps.tree_map`) gives the moving joints' values
``jv`` and the velocity map ``V`` at each state. With Pinocchio's ``M`` constant (the car with
axisymmetric wheels, whose ``F`` changes with ``delta`` through ``V`` only), ``F = V^T M V``
(:func:`vmv`).
"""

from __future__ import annotations

import math

import numpy as np

from .compiler import jit as _jit
from .maps import tree_map
from .rows import copy_from


def _tree_F(jv, V, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, F, vel):
    # one function for its whole length: it runs at every grid node of the metric, where a
    # call between kernels passing arrays costs ~70 ns unless LLVM inlines it (as in rk4)
    # vel: (B, 6, m) scratch; writes F (m, m). Body b moves with the controls 0..ncol[b]-1
    # only (the columns of its ancestors' rows of V): the other columns are skipped
    B = parent.shape[0]
    m = V.shape[1]
    R = np.empty((3, 3))
    p = np.empty(3)
    for c in range(m):
        vel[0, 0, c] = V[0, c]
        vel[0, 1, c] = V[1, c]
        vel[0, 2, c] = 0.0
        vel[0, 3, c] = 0.0
        vel[0, 4, c] = 0.0
        vel[0, 5, c] = V[2, c]
    for b in range(1, B):
        jt = jtype[b]
        if jt == 1:
            # R = P_R Rot(axis, theta) (Rodrigues)
            th = jv[qsrc[b]]
            ct = math.cos(th)
            st = math.sin(th)
            vt = 1.0 - ct
            x = axis[b, 0]
            y = axis[b, 1]
            z = axis[b, 2]
            r00 = ct + x * x * vt
            r01 = x * y * vt - z * st
            r02 = x * z * vt + y * st
            r10 = y * x * vt + z * st
            r11 = ct + y * y * vt
            r12 = y * z * vt - x * st
            r20 = z * x * vt - y * st
            r21 = z * y * vt + x * st
            r22 = ct + z * z * vt
            for i in range(3):
                R[i, 0] = P_R[b, i, 0] * r00 + P_R[b, i, 1] * r10 + P_R[b, i, 2] * r20
                R[i, 1] = P_R[b, i, 0] * r01 + P_R[b, i, 1] * r11 + P_R[b, i, 2] * r21
                R[i, 2] = P_R[b, i, 0] * r02 + P_R[b, i, 1] * r12 + P_R[b, i, 2] * r22
                p[i] = P_p[b, i]
        elif jt == 2:
            d = jv[qsrc[b]]
            for i in range(3):
                for k in range(3):
                    R[i, k] = P_R[b, i, k]
                along = P_R[b, i, 0] * axis[b, 0] + P_R[b, i, 1] * axis[b, 1]
                p[i] = P_p[b, i] + d * (along + P_R[b, i, 2] * axis[b, 2])
        else:
            for i in range(3):
                for k in range(3):
                    R[i, k] = P_R[b, i, k]
                p[i] = P_p[b, i]
        a = parent[b]
        row = vrow[b]
        rev = jt == 1 or jt == -1
        for c in range(ncol[b]):
            if c >= ncol[a]:  # a control that moves this joint and not its parent
                for i in range(6):
                    vel[b, i, c] = 0.0
                if row >= 0:
                    off = 3 if rev else 0
                    for i in range(3):
                        vel[b, off + i, c] = V[row, c] * axis[b, i]
                continue
            v0 = vel[a, 0, c]
            v1 = vel[a, 1, c]
            v2 = vel[a, 2, c]
            w0 = vel[a, 3, c]
            w1 = vel[a, 4, c]
            w2 = vel[a, 5, c]
            # the parent's motion seen at this joint's origin (v - p x w), in its axes (R^T)
            u0 = v0 - (p[1] * w2 - p[2] * w1)
            u1 = v1 - (p[2] * w0 - p[0] * w2)
            u2 = v2 - (p[0] * w1 - p[1] * w0)
            for i in range(3):
                vel[b, i, c] = R[0, i] * u0 + R[1, i] * u1 + R[2, i] * u2
                vel[b, 3 + i, c] = R[0, i] * w0 + R[1, i] * w1 + R[2, i] * w2
            if row >= 0:
                g = V[row, c]
                if g != 0.0:
                    off = 3 if rev else 0
                    for i in range(3):
                        vel[b, off + i, c] += g * axis[b, i]
    for i in range(m):
        for j in range(m):
            F[i, j] = 0.0
    for b in range(B):
        for j in range(ncol[b]):
            for r in range(6):
                acc = 0.0
                for k in range(6):
                    acc += Ib[b, r, k] * vel[b, k, j]
                if acc != 0.0:
                    for i in range(j + 1):
                        F[i, j] += vel[b, r, i] * acc
    for i in range(m):
        for j in range(i + 1, m):
            F[j, i] = F[i, j]


tree_F = _jit(_tree_F)


def _tree_scratch(V_const, parent, qsrc, m):
    # the moving joints' count and the work arrays of tree_map/tree_F: (nmov, jv, V, F, vel)
    nmov = 0
    for b in range(qsrc.shape[0]):
        if qsrc[b] >= 0:
            nmov += 1
    jv = np.empty(max(nmov, 1))
    V = np.empty(V_const.shape)
    F = np.empty((m, m))
    vel = np.empty((parent.shape[0], 6, m))
    return nmov, jv, V, F, vel


tree_scratch = _jit(_tree_scratch)


def _tree_F_at(map_kind, prm, V_const, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, q):
    # F at one state (the load-time check against Pinocchio's crba)
    nmov, jv, V, F, vel = tree_scratch(V_const, parent, qsrc, V_const.shape[1])
    tree_map(map_kind, prm, V_const, q, jv[:nmov], V)
    tree_F(jv, V, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, F, vel)
    return F


def _map_F_at(map_kind, prm, V_const, nmov, M, q):
    # F = V^T M V at one state, constant M (the load-time check)
    jv = np.empty(max(nmov, 1))
    V = np.empty(V_const.shape)
    F = np.empty((V_const.shape[1], V_const.shape[1]))
    tree_map(map_kind, prm, V_const, q, jv[:nmov], V)
    vmv(V, M, F)
    return F


def _accumulate_metric(R, wk, F, p, m):
    # R[(a, i), (b, j)] += w_k F[a, b] p_i p_j for a <= b (upper blocks; mirrored at the end)
    sp = p.shape[0]
    for a in range(m):
        for b in range(a, m):
            c = wk * F[a, b]
            for i in range(sp):
                ci = c * p[i]
                for j in range(sp):
                    R[a * sp + i, b * sp + j] += ci * p[j]


def _mirror_metric(R, m, sp):
    # the diagonal blocks symmetrised ((c p_i) p_j and (c p_j) p_i differ by rounding), then
    # the upper blocks copied below
    for a in range(m):
        for i in range(sp):
            for j in range(i + 1, sp):
                x = 0.5 * (R[a * sp + i, a * sp + j] + R[a * sp + j, a * sp + i])
                R[a * sp + i, a * sp + j] = x
                R[a * sp + j, a * sp + i] = x
    for a in range(m):
        for b in range(a + 1, m):
            for i in range(sp):
                for j in range(sp):
                    R[b * sp + j, a * sp + i] = R[a * sp + i, b * sp + j]


accumulate_metric = _jit(_accumulate_metric)
mirror_metric = _jit(_mirror_metric)


def _tree_metric(
    map_kind, prm, V_const, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, Q, w, p_nodes, m
):
    r"""``R = sum_k w_k P_k^T F(q_k) P_k`` with ``F`` from the reduced tree, ``(m sp, m sp)``."""
    K = Q.shape[0]
    sp = p_nodes.shape[1]
    nmov, jv, V, F, vel = tree_scratch(V_const, parent, qsrc, m)
    R = np.zeros((m * sp, m * sp))
    jm = jv[:nmov]
    qk = np.empty(Q.shape[1])
    pk = np.empty(sp)
    for k in range(K):
        # rows copied, not viewed (as in the rollout)
        copy_from(Q, k, qk)
        copy_from(p_nodes, k, pk)
        tree_map(map_kind, prm, V_const, qk, jm, V)
        tree_F(jv, V, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, F, vel)
        accumulate_metric(R, w[k], F, pk, m)
    mirror_metric(R, m, sp)
    return R


tree_F_at = _jit(_tree_F_at)
tree_metric = _jit(_tree_metric)


def _vmv(V, M, F):
    # F = V^T M V, symmetrised (M: Pinocchio's constant mass matrix)
    nv = V.shape[0]
    m = V.shape[1]
    F[:, :] = 0.0
    for b in range(m):
        for i in range(nv):
            acc = 0.0
            for k in range(nv):
                acc += M[i, k] * V[k, b]
            if acc != 0.0:
                for a in range(b + 1):
                    F[a, b] += V[i, a] * acc
    for a in range(m):
        for b in range(a + 1, m):
            F[b, a] = F[a, b]


vmv = _jit(_vmv)


def _map_metric(map_kind, prm, V_const, nmov, M, Q, w, p_nodes, m):
    r"""``R = sum_k w_k P_k^T V_k^T M V_k P_k`` with ``V_k`` from :func:`tree_map`, constant
    ``M`` (the car, whose ``F`` changes with ``delta`` through ``V`` only)."""
    K = Q.shape[0]
    sp = p_nodes.shape[1]
    jv = np.empty(max(nmov, 1))
    V = np.empty(V_const.shape)
    F = np.empty((m, m))
    R = np.zeros((m * sp, m * sp))
    jm = jv[:nmov]
    qk = np.empty(Q.shape[1])
    pk = np.empty(sp)
    for k in range(K):
        copy_from(Q, k, qk)
        copy_from(p_nodes, k, pk)
        tree_map(map_kind, prm, V_const, qk, jm, V)
        vmv(V, M, F)
        accumulate_metric(R, w[k], F, pk, m)
    mirror_metric(R, m, sp)
    return R


map_metric = _jit(_map_metric)
map_F_at = _jit(_map_F_at)
