r"""The fused RK4 rollout with exact discrete sensitivities.

:func:`rollout` is the same discrete map as :func:`nhplan.endogenous.endpoint._rollout` --
RK4 on the grid with ``u`` at ``t_k, t_k + h/2, t_k + h`` -- and the same exact chain rule
through every stage,

.. math::
    k_i = G(q_i) u_i, \qquad dk_i = A(q_i, u_i)\, S_i + G(q_i) P(t_i), \qquad
    S_i = S_k + c_i h\, dk_{i-1},

    q_{k+1} = q_k + \tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4), \qquad
    S_{k+1} = S_k + \tfrac h6 (dk_1 + 2dk_2 + 2dk_3 + dk_4),

fused in one loop over preallocated arrays. ``G P`` is applied through its block structure
(``u_j = p(t) . lam_j``), so a stage costs ``O(n^2 s)``.

It branches on the kind id itself and calls the kind's kernel directly, which LLVM inlines:
a compiled dispatcher between them passed its seven arrays field by field at every stage
(about 70 ns, two thirds of a ball rollout without sensitivities).
"""

from __future__ import annotations

import numpy as np

from .compiler import jit as _jit
from .kinds import BALL, CAR, UNICYCLE_CHAIN, ball, car, identity, unicycle_chain
from .rows import copy_block, copy_from, copy_row, zero_rows


def _rollout(
    kind, prm, q0, h, u_nodes, u_mid, p_nodes, p_mid, with_sens, Q, S_all,
    Q_stage=None, S_stage=None,
):  # fmt: skip
    """Fill ``Q`` ``(N+1, n)`` and, when ``with_sens``, ``S_all`` ``(N+1 or 1, n, s)``.

    ``S_all`` with one row keeps only the running sensitivity (the final one on return);
    with ``N+1`` rows it keeps every node's. The optional outputs (for the constraints,
    docs/constraints.md) ``Q_stage`` ``(N, 4, n)`` and, with ``with_sens``, ``S_stage``
    ``(N, 4, n, s)`` receive the RK4 stage states and stage sensitivities
    ``S_k + c_i h dk_{i-1}``; omitted, the compiled loop is the one without them (numba prunes
    the branches).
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
    uu = np.empty(m)
    pp = np.empty(sp)
    S = np.zeros((n, s))
    q = q0.copy()
    copy_row(q, Q, 0)
    if with_sens:
        zero_rows(S_all, 0)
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
            if Q_stage is not None:
                Q_stage[k, st] = qs
            if S_stage is not None and with_sens:
                if st == 0:
                    S_stage[k, 0] = S
                else:
                    for a in range(n):
                        for b in range(s):
                            S_stage[k, st, a, b] = S[a, b] + c * dk[st - 1, a, b]
            # the stage's control and basis row copied, not viewed (a view costs its
            # reference count), and the kind's kernel called here (see the kind ids)
            if st == 0:
                copy_from(u_nodes, k, uu)
                copy_from(p_nodes, k, pp)
            elif st == 3:
                copy_from(u_nodes, k + 1, uu)
                copy_from(p_nodes, k + 1, pp)
            else:
                copy_from(u_mid, k, uu)
                copy_from(p_mid, k, pp)
            if kind == BALL:
                ball(qs, uu, prm, f, A, G)
            elif kind == CAR:
                car(qs, uu, prm, f, A, G)
            elif kind == UNICYCLE_CHAIN:
                unicycle_chain(qs, uu, prm, f, A, G)
            else:
                identity(qs, uu, prm, f, A, G)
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
        copy_row(q, Q, k + 1)
        if with_sens:
            for a in range(n):
                for b in range(s):
                    S[a, b] += h6 * (
                        dk[0, a, b] + 2.0 * dk[1, a, b] + 2.0 * dk[2, a, b] + dk[3, a, b]
                    )
            if keep:
                copy_block(S, S_all, k + 1)
    if with_sens and not keep:
        copy_block(S, S_all, 0)


rollout = _jit(_rollout)
