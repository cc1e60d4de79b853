r"""The compiled RK4 rollout with exact discrete sensitivities (numba).

The same discrete map as :func:`nhplan.endogenous.endpoint._rollout` -- RK4 on the grid with
``u`` at ``t_k, t_k + h/2, t_k + h`` -- and the same exact chain rule through every stage,

.. math::
    k_i = G(q_i) u_i, \qquad dk_i = A(q_i, u_i)\, S_i + G(q_i) P(t_i), \qquad
    S_i = S_k + c_i h\, dk_{i-1},

    q_{k+1} = q_k + \tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4), \qquad
    S_{k+1} = S_k + \tfrac h6 (dk_1 + 2dk_2 + 2dk_3 + dk_4),

fused in one loop over preallocated arrays. ``G P`` is applied through its block structure
(``u_j = p(t) . lam_j``), so a stage costs ``O(n^2 s)``. The system's kinematics enter as a
kind id dispatched by :func:`nhplan.systems.kernels.kinematics`.
"""

from __future__ import annotations

import os

import numpy as np

from ..systems import kernels as _k
from ..systems.kernels import AVAILABLE


def _invalidate_stale_cache() -> None:
    """numba keys this module's on-disk cache on this file's mtime only, but the kernels of
    ``systems/kernels.py`` are compiled into it: when that file is newer, touch this one so
    an edited kernel is never served from a stale cache (a no-op for installed packages)."""
    try:
        mine, theirs = os.path.getmtime(__file__), os.path.getmtime(_k.__file__)
        if theirs > mine:
            os.utime(__file__, None)
    except OSError:  # read-only install: sources do not change there
        pass


_invalidate_stale_cache()

if AVAILABLE:
    import numba

    @numba.njit(cache=True, nogil=True)
    def rollout_kernel(kind, prm, q0, h, u_nodes, u_mid, p_nodes, p_mid, with_sens, Q, S_all):
        """Fill ``Q`` ``(N+1, n)`` and, when ``with_sens``, ``S_all`` ``(N+1 or 1, n, s)``.

        ``S_all`` with one row keeps only the running sensitivity (the final one on return);
        with ``N+1`` rows it keeps every node's.
        """
        N = u_mid.shape[0]
        n = q0.shape[0]
        m = u_nodes.shape[1]
        sp = p_nodes.shape[1]
        s = m * sp
        keep = S_all.shape[0] == N + 1
        f = np.empty(n)
        A = np.empty((n, n))
        G = np.empty((n, m))
        kq = np.empty((4, n))
        dk = np.empty((4, n, s))
        qs = np.empty(n)
        S = np.zeros((n, s))
        q = q0.copy()
        Q[0] = q
        if with_sens:
            S_all[0] = 0.0
        coef = (0.0, 0.5, 0.5, 1.0)
        for k in range(N):
            for st in range(4):
                c = coef[st] * h
                if st == 0:
                    for a in range(n):
                        qs[a] = q[a]
                else:
                    for a in range(n):
                        qs[a] = q[a] + c * kq[st - 1, a]
                if st == 0:
                    uu = u_nodes[k]
                    pp = p_nodes[k]
                elif st == 3:
                    uu = u_nodes[k + 1]
                    pp = p_nodes[k + 1]
                else:
                    uu = u_mid[k]
                    pp = p_mid[k]
                _k.kinematics(kind, qs, uu, prm, f, A, G)
                for a in range(n):
                    kq[st, a] = f[a]
                if with_sens:
                    # A is sparse for every kind (ball: 5 of 25 entries): skip its zeros, form
                    # the stage sensitivity S + c dk_{i-1} only where A needs it, and keep the
                    # contiguous s-loop innermost
                    for a in range(n):
                        for b in range(s):
                            dk[st, a, b] = 0.0
                        for e in range(n):
                            Aae = A[a, e]
                            if Aae != 0.0:
                                if st == 0:
                                    for b in range(s):
                                        dk[st, a, b] += Aae * S[e, b]
                                else:
                                    for b in range(s):
                                        dk[st, a, b] += Aae * (S[e, b] + c * dk[st - 1, e, b])
                        for j in range(m):
                            g = G[a, j]
                            if g != 0.0:
                                for c2 in range(sp):
                                    dk[st, a, j * sp + c2] += g * pp[c2]
            h6 = h / 6.0
            for a in range(n):
                q[a] = q[a] + h6 * (kq[0, a] + 2.0 * kq[1, a] + 2.0 * kq[2, a] + kq[3, a])
            Q[k + 1] = q
            if with_sens:
                for a in range(n):
                    for b in range(s):
                        S[a, b] += h6 * (
                            dk[0, a, b] + 2.0 * dk[1, a, b] + 2.0 * dk[2, a, b] + dk[3, a, b]
                        )
                if keep:
                    S_all[k + 1] = S
        if with_sens and not keep:
            S_all[0] = S

    @numba.njit(cache=True, nogil=True)
    def metric_kernel(kind, prm, Q, w, p_nodes, m):
        r"""``R = sum_k w_k P_k^T F(q_k) P_k`` with ``F`` from ``F_kernel``, ``(m sp, m sp)``."""
        K = Q.shape[0]
        sp = p_nodes.shape[1]
        R = np.zeros((m * sp, m * sp))
        F = np.empty((m, m))
        work = np.empty(64)
        for k in range(K):
            _k.inertia(kind, Q[k], prm, F, work)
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


def fast_rollout(kernel_spec, q0, h, u_nodes, u_mid, p_nodes, p_mid, with_sens, keep_sens):
    """Drop-in for ``endpoint._rollout``: returns ``(Q, S_T, S_all)`` the same way."""
    kind, prm = kernel_spec
    N = u_mid.shape[0]
    n = q0.shape[0]
    s = u_nodes.shape[1] * p_nodes.shape[1]
    Q = np.empty((N + 1, n))
    S_all = np.empty((N + 1 if keep_sens else 1, n, s if with_sens else 0))
    rollout_kernel(
        int(kind),
        np.asarray(prm, dtype=float),
        np.ascontiguousarray(q0, dtype=float),
        float(h),
        np.ascontiguousarray(u_nodes),
        np.ascontiguousarray(u_mid),
        np.ascontiguousarray(p_nodes),
        np.ascontiguousarray(p_mid),
        bool(with_sens),
        Q,
        S_all,
    )
    if not with_sens:
        return Q, None, None
    if keep_sens:
        return Q, S_all[-1].copy(), S_all
    return Q, S_all[0], None


def fast_metric(metric_spec, Q, weights, p_nodes, m):
    """``R`` on the nodes through a compiled ``F`` kernel (see ``numba_metric_kernel``)."""
    kind, prm = metric_spec
    return metric_kernel(
        int(kind),
        np.asarray(prm, dtype=float),
        np.ascontiguousarray(Q),
        np.ascontiguousarray(weights),
        np.ascontiguousarray(p_nodes),
        int(m),
    )
