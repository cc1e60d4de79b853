r"""The augmented state through the planner's RK4 rollout: :math:`z(T)` and its exact
derivative from the stage states and stage sensitivities (docs/constraints.md).

With :math:`\dot z = c(q, u)` (:func:`~nhplan.constraints.base.integrand`) appended to
:math:`\dot q = G(q) u`, RK4 on the augmented system advances ``q`` exactly as before (``z``
does not feed back) and ``z`` by the quadrature of ``c`` at the stage points,

.. math::  z(T) = \sum_{k=0}^{N-1} \sum_{i=1}^{4} w_i\, c(q_{k,i}, u_{k,i}), \qquad
           w = \tfrac h6 (1, 2, 2, 1),

with :math:`q_{k,1} = q_k`, :math:`q_{k,2} = q_k + \tfrac h2 k_1`,
:math:`q_{k,3} = q_k + \tfrac h2 k_2`, :math:`q_{k,4} = q_k + h k_3` and the stage controls
:math:`u(t_k), u(t_k + h/2), u(t_k + h/2), u(t_{k+1})`. Its exact discrete derivative is

.. math::  \frac{dz(T)}{d\lambda} = \sum_{k, i} w_i \Big(
           \frac{\partial c}{\partial q}(q_{k,i}, u_{k,i})\, S_{k,i}
           + \frac{\partial c}{\partial u}(q_{k,i}, u_{k,i})\, P(t_{k,i}) \Big),

:math:`S_{k,i} = \partial q_{k,i} / \partial \lambda` the stage sensitivities
(:math:`S_{k,1} = S_k`, :math:`S_{k,i} = S_k + c_i h\, dk_{i-1}`) and
:math:`P(t) = I_m \otimes p(t)^T` (``u_j = p(t) \cdot \lambda_j``). Since every weight is
positive and :math:`\varphi` vanishes exactly on the feasible side, :math:`z(T) = 0` exactly
when every constraint holds at every RK4 stage point (the final node :math:`q_N` is not a stage
point; the dense check adds it).
"""

from __future__ import annotations

import math

import numpy as np

from .base import Constraint, integrand

#: RK4 stage weights, times h
RK4_WEIGHTS = np.array([1.0, 2.0, 2.0, 1.0]) / 6.0


class Tightened(Constraint):
    """``g + margin <= 0``: the constraint ``con`` with its feasible set shrunk by ``margin``
    [units of g, a number or one per function] (the planner's hysteresis,
    docs/constraints.md sec. 3); same derivatives."""

    def __init__(self, con: Constraint, margin):
        self.con = con
        self.margin = margin
        self.kind = con.kind
        self.rate = con.rate
        self.names = con.names

    def values(self, Q, U):
        return self.con.values(Q, U) + self.margin

    def jacobians(self, Q, U):
        return self.con.jacobians(Q, U)


def tightened(constraints, margin: float, q0=None, m: int | None = None):
    """The list ``constraints`` tightened by ``margin`` (the list itself when ``margin == 0``).

    With the start state ``q0`` (and the number of controls ``m``), each function's margin is
    at most half its slack at ``(q0, u = 0)``: a start on (or near) a limit -- TIAGo's torso
    and first arm joint start at their lower limits -- must not make the tightened set empty
    at ``t = 0``, where no control can move it.
    """
    if not margin:
        return list(constraints)
    if q0 is None:
        return [Tightened(c, margin) for c in constraints]
    Q0 = np.asarray(q0, dtype=float)[None, :]
    U0 = np.zeros((1, int(m)))
    out = []
    for c in constraints:
        g0 = np.asarray(c.values(Q0, U0), dtype=float)[0]
        out.append(Tightened(c, np.clip(-0.5 * g0, 0.0, margin)))
    return out


def augmented_state(constraints, Q_stage, U_stage, h, P_stage=None, S_stage=None, pen=None):
    r"""``z(T)`` and, given the stage sensitivities, ``dz(T)/dlambda`` (module doc).

    Args:
        constraints: the :class:`~nhplan.constraints.base.Constraint` list.
        Q_stage: stage states ``(N, 4, n)``.
        U_stage: stage controls ``(N, 4, m)``.
        h: step [s].
        P_stage: one-input basis values at the stage times ``(N, 4, sp)`` (with ``S_stage``).
        S_stage: stage sensitivities ``(N, 4, n, s)``, ``s = m sp``; None: no derivative.
        pen: the :class:`~nhplan.constraints.base.Penalty` (default ``p = 2``).

    Returns:
        ``(z, dz)``: ``z(T)`` [penalty units x s] and ``(s,)`` (None without ``S_stage``).
    """
    Q_stage = np.asarray(Q_stage, dtype=float)
    U_stage = np.asarray(U_stage, dtype=float)
    N, _, n = Q_stage.shape
    m = U_stage.shape[2]
    c, cq, cu = integrand(constraints, Q_stage.reshape(4 * N, n), U_stage.reshape(4 * N, m), pen)
    w = h * RK4_WEIGHTS
    z = float((c.reshape(N, 4) @ w).sum())
    if S_stage is None:
        return z, None
    wq = cq.reshape(N, 4, n) * w[None, :, None]
    wu = cu.reshape(N, 4, m) * w[None, :, None]
    dz = np.einsum("kia,kias->s", wq, np.asarray(S_stage, dtype=float))
    dz += np.einsum("kij,kip->jp", wu, np.asarray(P_stage, dtype=float)).reshape(-1)
    return z, dz


def augmented_windows(
    constraints, Q_stage, U_stage, h, P_stage=None, S_stage=None, windows=1, pen=None
):
    r""":func:`augmented_state` split over ``windows`` consecutive time windows of the grid
    (the steps ``k`` with ``k windows // N = j`` form window ``j``): one augmented state per
    window, :math:`\dot z_j = c(q, u) 1_{[t_j, t_{j+1})}(t)`, so ``sum_j z_j = z(T)``.

    Returns:
        ``(z, dz)``: ``(windows,)`` and ``(windows, s)`` (None without ``S_stage``).
    """
    Q_stage = np.asarray(Q_stage, dtype=float)
    U_stage = np.asarray(U_stage, dtype=float)
    N, _, n = Q_stage.shape
    m = U_stage.shape[2]
    W = max(1, min(int(windows), N))
    c, cq, cu = integrand(constraints, Q_stage.reshape(4 * N, n), U_stage.reshape(4 * N, m), pen)
    w = h * RK4_WEIGHTS
    starts = (np.arange(W) * N) // W
    zk = c.reshape(N, 4) @ w
    z = np.add.reduceat(zk, starts)
    if S_stage is None:
        return z, None
    wq = cq.reshape(N, 4, n) * w[None, :, None]
    wu = cu.reshape(N, 4, m) * w[None, :, None]
    active = np.flatnonzero(zk > 0.0)  # steps where the penalty is zero add nothing
    s = S_stage.shape[3]
    dzk = np.zeros((N, s))
    if active.size:
        a = active
        dzk[a] = np.einsum("kia,kias->ks", wq[a], np.asarray(S_stage)[a])
        dzk[a] += np.einsum("kij,kip->kjp", wu[a], np.asarray(P_stage)[a]).reshape(a.size, -1)
    return z, np.add.reduceat(dzk, starts, axis=0)


def violation_norm(z: float, dz: np.ndarray | None = None):
    r"""The task output :math:`\sigma = \sqrt{2 z(T)}` proposed for the extended task (for
    ``p = 2`` the quadrature's :math:`L^2(0, T)` norm of the violations
    :math:`\max(g, 0)` [units of g x sqrt(s)]) and
    :math:`d\sigma/d\lambda = (dz/d\lambda) / \sigma`.

    Unlike ``z``, whose gradient vanishes linearly with the violation, ``sigma`` is positively
    homogeneous of degree one in the violation, so its Jacobian row stays of order one as the
    iterate approaches feasibility (docs/constraints.md). At ``z = 0`` the row is zero.
    """
    sigma = math.sqrt(max(2.0 * z, 0.0))
    if dz is None:
        return sigma, None
    return sigma, (np.asarray(dz) / sigma if sigma > 0.0 else np.zeros_like(dz))
