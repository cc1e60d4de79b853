r"""The paper's fixed iteration, whole (:mod:`nhplan.endogenous.fixed_compiled`).

``lam <- lam - gamma J# (K(lam) - y_d)`` with the rollout, the metric (constant-``M`` inertia
kernel) and the right inverse (Cholesky of ``R`` and of ``D``, ``cond(D)`` from Jacobi
eigenvalues) in one compiled loop: the same steps, tests and stops as
:mod:`nhplan.endogenous.planner` with ``mode="fixed"``, no damping. :func:`fixed_plan` returns
one of the ``FIXED_*`` statuses below.
"""

from __future__ import annotations

import math

import numpy as np

from .compiler import jit as _jit
from .constant_inertia import metric
from .linalg import cho_solve, cholesky, sym_eig_range
from .rk4 import rollout
from .rows import copy_row

FIXED_CONVERGED, FIXED_MAX_ITER, FIXED_SINGULAR_METRIC, FIXED_SINGULAR_COND = 0, 1, 2, 3
FIXED_SINGULAR_CHOL, FIXED_NONFINITE, FIXED_DIVERGED, FIXED_NONFINITE_START = 4, 5, 6, 7
FIXED_CHUNK = 8
_STEPPED = -1  # fixed_step: no stop, the trial point is set


def _fixed_evaluate(
    kind, prm, mkind, mprm, dc, sel, q0, h, p_nodes, p_mid, w, lam, m, Q, S1, y, J, with_sens
):  # fmt: skip
    # one evaluation: fills Q, S1 (1, n, s), y, J; returns (R or an empty array, finite)
    sp = p_nodes.shape[1]
    K = p_nodes.shape[0]
    u_nodes = np.empty((K, m))
    u_mid = np.empty((K - 1, m))
    for k in range(K):
        for j in range(m):
            acc = 0.0
            for i in range(sp):
                acc += p_nodes[k, i] * lam[j * sp + i]
            u_nodes[k, j] = acc
    for k in range(K - 1):
        for j in range(m):
            acc = 0.0
            for i in range(sp):
                acc += p_mid[k, i] * lam[j * sp + i]
            u_mid[k, j] = acc
    # ``with_sens`` from the caller's (non-literal) flag: a literal True would be a second
    # specialisation of the rollout, compiled apart from the one the endpoint map calls
    rollout(kind, prm, q0, h, u_nodes, u_mid, p_nodes, p_mid, with_sens, Q, S1)
    r = sel.shape[0]
    for a in range(r):
        y[a] = Q[K - 1, sel[a]]
        for b in range(J.shape[1]):
            J[a, b] = S1[0, sel[a], b]
    finite = np.isfinite(Q.sum()) and np.isfinite(J.sum())
    if dc:
        R = metric(mkind, mprm, Q, w, p_nodes, m)
        finite = finite and np.isfinite(R.sum())
    else:
        R = np.empty((0, 0))
    return R, finite


fixed_evaluate = _jit(_fixed_evaluate)


def _fixed_step(J, R, dc, y, goal, lam, gamma, cond_limit, LW, LD, X, D, e, trial, info):
    # the step of one iteration from its evaluation (J, R, y): trial = lam - gamma J# (y - goal)
    # with J# = W^-1 J^T (J W^-1 J^T)^-1, W = R (dc) or I; returns (status, cond(D)), the status
    # _STEPPED or the singular stop. info gets (sigma_min, cond(D)). Called once per iteration
    # (an evaluation's cost is a rollout's): apart from the loop for its length, not for speed.
    r = J.shape[0]
    s = J.shape[1]
    # the right inverse: X = W^-1 J^T, D = J X
    for a in range(r):
        for b in range(s):
            X[b, a] = J[a, b]
    if dc:
        if not cholesky(R, LW):
            return FIXED_SINGULAR_METRIC, 0.0
        cho_solve(LW, X)
    for a in range(r):
        for b in range(r):
            acc = 0.0
            for c in range(s):
                acc += J[a, c] * X[c, b]
            D[a, b] = acc
    for a in range(r):
        for b in range(a + 1, r):
            d = 0.5 * (D[a, b] + D[b, a])
            D[a, b] = d
            D[b, a] = d
    if np.isfinite(D.sum()):
        lmin, lmax = sym_eig_range(D)
    else:
        lmin = math.nan
        lmax = math.nan
    if not np.isfinite(lmin) or lmax <= 0.0:
        cond = math.inf
        smin = 0.0
    else:
        smin = math.sqrt(max(lmin, 0.0))
        cond = lmax / lmin if lmin > 0.0 else math.inf
    info[0] = smin
    info[1] = cond
    if not cond <= cond_limit:
        return FIXED_SINGULAR_COND, cond
    if not np.isfinite(D.sum()) or not cholesky(D, LD):
        return FIXED_SINGULAR_CHOL, cond
    # direction X D^-1 e; the trial point lam - gamma direction
    for a in range(r):
        e[a, 0] = y[a] - goal[a]
    cho_solve(LD, e)
    for b in range(s):
        acc = 0.0
        for a in range(r):
            acc += X[b, a] * e[a, 0]
        trial[b] = lam[b] - gamma * acc
    return _STEPPED, cond


fixed_step = _jit(_fixed_step)


def _fixed_plan(
    kind, prm, mkind, mprm, dc, sel, q0, h, p_nodes, p_mid, w, m, lam, goal, gamma, tol,
    it_start, it_stop, max_iterations, err0, divergence_factor, cond_limit, errs, conds,
    lam_hist, info, restart,
):  # fmt: skip
    """Iterate from ``lam`` (updated in place) at iteration ``it_start`` until a stop or
    ``it_stop`` (``restart``: ``lam`` was evaluated by the previous call, its evaluation is
    not counted again); ``errs[i]``/``conds[i]``/``lam_hist[i]`` of each iteration
    (``lam_hist`` with one row: not kept). Returns ``(status, iterations, evaluations)``;
    ``info`` gets the numbers of the stop's words (sigma_min, cond(D)), ``info[2]`` the last
    error.

    One call site of :func:`fixed_evaluate` (the start point, then each trial point): the
    compile is then about that of one evaluation."""
    K = p_nodes.shape[0]
    n = q0.shape[0]
    s = lam.shape[0]
    r = sel.shape[0]
    keep = lam_hist.shape[0] > 1
    Q = np.empty((K, n))
    S1 = np.empty((1, n, s))
    y = np.empty(r)
    J = np.empty((r, s))
    LW = np.zeros((s, s))
    LD = np.zeros((r, r))
    X = np.empty((s, r))
    D = np.empty((r, r))
    e = np.empty((r, 1))
    trial = lam.copy()
    with_sens = s > 0  # always: a computed flag, not the literal True (see fixed_evaluate)
    n_eval = 0
    it = it_start
    first = True
    while True:
        if not (first and restart):
            n_eval += 1  # a restarted chunk re-evaluates its start point: not counted
        R, finite = fixed_evaluate(kind, prm, mkind, mprm, dc, sel, q0, h, p_nodes, p_mid, w,
                                   trial, m, Q, S1, y, J, with_sens)  # fmt: skip
        if not finite:  # lam stays the last finite iterate
            return (FIXED_NONFINITE_START if first else FIXED_NONFINITE), it, n_eval
        err = 0.0
        for a in range(r):
            err += (y[a] - goal[a]) ** 2
        err = math.sqrt(err)
        info[2] = err
        if first:
            if it == 0:
                errs[0] = err
                err0 = err
                if keep:
                    copy_row(lam, lam_hist, 0)
            if err < tol:
                return FIXED_CONVERGED, it, n_eval
        else:
            for b in range(s):
                lam[b] = trial[b]
            it += 1
            errs[it] = err
            if keep:
                copy_row(lam, lam_hist, it)
            if err < tol:
                return FIXED_CONVERGED, it, n_eval
            if err > divergence_factor * max(err0, tol):
                return FIXED_DIVERGED, it, n_eval
        first = False
        if it >= max_iterations:
            return FIXED_MAX_ITER, it, n_eval
        if it >= it_stop:
            return FIXED_CHUNK, it, n_eval
        status, cond = fixed_step(J, R, dc, y, goal, lam, gamma, cond_limit, LW, LD, X, D, e,
                                  trial, info)  # fmt: skip
        if status != _STEPPED:
            return status, it, n_eval
        conds[it] = cond


fixed_plan = _jit(_fixed_plan)
