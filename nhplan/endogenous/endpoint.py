r"""The endogenous configuration space of a driftless system: endpoint map, Jacobian, metric.

For :math:`\dot q = G(q) u`, :math:`y = k(q)`, :math:`q(0) = q_0` on :math:`[0, T]` and the
controls :math:`u(t) = P(t)\lambda` (paper eq. after (43)), this module computes

* the endpoint map :math:`K(\lambda) = k(q(T))` (eq. (3)),
* its Jacobian :math:`J(\lambda) = C(q(T))\, S(T)`, :math:`S = \partial q / \partial \lambda`
  (eq. (5)-(7) in the parametrised form after (43)),
* the inertia metric :math:`\mathscr R(\lambda) = \int_0^T P^T F(q(t)) P \, dt`.

Discretisation (SPEC sec. 1): fixed-step RK4 on ``steps`` equal steps ``h = T / steps``,
the control sampled at the RK4 stage times ``t_k, t_k + h/2, t_k + h`` from the basis. The
sensitivity ``S`` is propagated through every RK4 stage by the chain rule
(``dk_i = A(q_i, u_i) S_i + G(q_i) P(t_i)``), so ``J`` is the *exact* derivative of the
discrete endpoint map that is actually computed, not an approximation of the continuous one.

The metric uses the trapezoid rule on the ``steps + 1`` grid nodes. For the trigonometric
basis the products of basis functions are trigonometric polynomials of degree ``<= 2H`` and
the (periodic) trapezoid rule on ``N`` intervals is exact for them when ``N > 2H``: with
constant ``F`` the computed :math:`\mathscr R` is exactly ``blockdiag(F_{ij} I)``.

Two implementations of the same discrete map: :func:`_rollout` in NumPy (the reference, and
the path of any :class:`~nhplan.systems.base.ControlSystem` without a compiled form) and
:func:`fast_rollout`, the numba kernel :func:`nhplan.systems.kernels.rollout` (the path of
every URDF kind when numba is importable), fused in one loop over preallocated arrays, with
the kind's kinematics kernel called by its id (:meth:`~nhplan.systems.System.numba_kernel`).
The basis on all stage times is computed once per space, and controls, metric and quadrature
are vectorised. The metric is compiled too: for a constant Pinocchio ``M`` by the kind's
``F`` kernel (:meth:`~nhplan.systems.System.numba_metric_kernel`), for a posture-dependent
one (car, mobile manipulator) over the reduced body tree of
:mod:`nhplan.systems.inertia_tree` (:meth:`~nhplan.systems.System.numba_tree_metric`), else
through :meth:`~nhplan.systems.System.F_batch` (``crba`` per node).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InputError
from ..systems import kernels
from ..systems.base import ControlSystem, System
from .basis import Basis
from .results import Trajectory


@dataclass(frozen=True)
class Evaluation:
    """Everything one pass over the grid gives at ``lam`` (the planner's hot path).

    Attributes:
        lam: coefficients, ``(s,)``.
        y: endpoint ``K(lam)``, ``(r,)``.
        J: Jacobian ``dK/dlam``, ``(r, s)``, or None when not requested.
        R: inertia metric, ``(s, s)``, or None when not requested.
        q: states on the grid nodes, ``(steps + 1, n)``.
        u: controls on the grid nodes, ``(steps + 1, m)``.
        S: sensitivities ``dq/dlam`` on the grid nodes, ``(steps + 1, n, s)``, when requested.
        z: with constraints (issue 12), the augmented states ``z_j(T)`` of the constraints
            tightened by the margin, one per time window, ``(windows,)``
            (docs/constraints.md); ``z.sum()`` is ``z(T)``; None without.
        dz: ``dz_j(T)/dlam``, ``(windows, s)``, with constraints and the Jacobian; else None.
        Q_stage: with constraints, the RK4 stage states ``(steps, 4, n)`` (the dense check).
        U_stage: with constraints, the stage controls ``(steps, 4, m)``.
    """

    lam: np.ndarray
    y: np.ndarray
    J: np.ndarray | None
    R: np.ndarray | None
    q: np.ndarray
    u: np.ndarray
    S: np.ndarray | None = None
    z: np.ndarray | None = None
    dz: np.ndarray | None = None
    Q_stage: np.ndarray | None = None
    U_stage: np.ndarray | None = None

    @property
    def finite(self) -> bool:
        """True when every computed array is finite."""
        # one reduction per array: a sum is finite exactly when every entry is (no overflow
        # at the magnitudes a rollout can reach without already being non-finite)
        arrays = [self.y, self.q] + [a for a in (self.J, self.R, self.dz) if a is not None]
        if self.z is not None and not np.isfinite(self.z.sum()):
            return False
        return all(np.isfinite(a.sum()) or bool(np.all(np.isfinite(a))) for a in arrays)


def _rollout(system, q0, h, u_nodes, u_mid, p_nodes, p_mid, with_sens, keep_sens, stages=False):
    r"""RK4 on the grid, with the exact discrete sensitivity when ``with_sens``.

    Stage ``i`` of step ``k`` uses ``u`` at ``t_k`` (stage 1), ``t_k + h/2`` (stages 2, 3) and
    ``t_{k+1}`` (stage 4); ``p_*`` are the one-input basis values at the same times.

    Two passes. (1) The sequential forward pass of RK4 stores the stage states ``q_{k,i}`` and
    ``G(q_{k,i})``. (2) The linearisation, batched over the grid: with ``A_i = dGu_dq`` at the
    stages, the step map
    ``q_{k+1} = Psi(q_k, lam)`` has the exact derivatives

    .. math::
        D_1 = A_1,\ D_2 = A_2 (I + \tfrac h2 D_1),\ D_3 = A_3 (I + \tfrac h2 D_2),\
        D_4 = A_4 (I + h D_3), \quad \Phi_k = I + \tfrac h6 (D_1 + 2D_2 + 2D_3 + D_4),

        E_1 = G_1 P_1,\ E_2 = A_2 \tfrac h2 E_1 + G_2 P_2,\ E_3 = A_3 \tfrac h2 E_2 + G_3 P_3,\
        E_4 = A_4 h E_3 + G_4 P_4, \quad \Gamma_k = \tfrac h6 (E_1 + 2E_2 + 2E_3 + E_4),

    so ``S_{k+1} = Phi_k S_k + Gamma_k`` (the chain rule through every stage) is the exact
    sensitivity of the discrete map; only this last recursion is sequential.

    With ``stages`` (constraints, issue 12) the stage states ``Q_stage`` ``(N, 4, n)`` and,
    with ``with_sens``, the stage sensitivities
    ``S_{k,i} = S_k + c_i h (D_{i-1} S_k + E_{i-1})`` ``(N, 4, n, s)`` are returned too, one
    batched product after the recursion; without, every operation is as before.

    Returns:
        ``(Q, S_T, S_all)``: states ``(N+1, n)``, final sensitivity ``(n, s)`` (or None) and
        all sensitivities ``(N+1, n, s)`` when ``keep_sens`` (else None); with ``stages``,
        ``(Q, S_T, S_all, (Q_stage, S_stage or None))``.
    """
    N = u_mid.shape[0]
    n = q0.shape[0]
    m = u_nodes.shape[1]
    sp = p_nodes.shape[1]
    s = m * sp
    G = system.G
    Q = np.empty((N + 1, n))
    Q[0] = q0
    h2 = 0.5 * h
    h6 = h / 6.0
    if not with_sens:
        q = q0.copy()
        Qs = np.empty((N, 4, n)) if stages else None
        for k in range(N):
            um = u_mid[k]
            k1 = G(q) @ u_nodes[k]
            k2 = G(q + h2 * k1) @ um
            k3 = G(q + h2 * k2) @ um
            k4 = G(q + h * k3) @ u_nodes[k + 1]
            if stages:
                Qs[k] = (q, q + h2 * k1, q + h2 * k2, q + h * k3)
            q = q + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            Q[k + 1] = q
        if stages:
            return Q, None, None, (Qs, None)
        return Q, None, None

    # (1) forward pass, keeping the stage states and control matrices
    Qs = np.empty((N, 4, n))
    Gs = np.empty((N, 4, n, m))
    q = q0.copy()
    for k in range(N):
        um = u_mid[k]
        Qs[k, 0] = q
        G1 = Gs[k, 0] = G(q)
        k1 = G1 @ u_nodes[k]
        q2 = Qs[k, 1] = q + h2 * k1
        G2 = Gs[k, 1] = G(q2)
        k2 = G2 @ um
        q3 = Qs[k, 2] = q + h2 * k2
        G3 = Gs[k, 2] = G(q3)
        k3 = G3 @ um
        q4 = Qs[k, 3] = q + h * k3
        G4 = Gs[k, 3] = G(q4)
        k4 = G4 @ u_nodes[k + 1]
        q = q + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        Q[k + 1] = q

    # (2) linearisation at every stage, batched over the grid
    Us = np.empty((N, 4, m))
    Us[:, 0] = u_nodes[:-1]
    Us[:, 1] = Us[:, 2] = u_mid
    Us[:, 3] = u_nodes[1:]
    A = system.dGu_dq
    pairs = zip(Qs.reshape(-1, n), Us.reshape(-1, m), strict=True)
    As = np.array([A(qq, uu) for qq, uu in pairs])
    As = As.reshape(N, 4, n, n)
    Ps = (p_nodes[:-1], p_mid, p_mid, p_nodes[1:])
    GP = [(Gs[:, i, :, :, None] * Ps[i][:, None, None, :]).reshape(N, n, s) for i in range(4)]
    eye = np.eye(n)
    A1, A2, A3, A4 = (As[:, i] for i in range(4))
    D1 = A1
    D2 = A2 + h2 * (A2 @ D1)
    D3 = A3 + h2 * (A3 @ D2)
    D4 = A4 + h * (A4 @ D3)
    Phi = eye + h6 * (D1 + 2.0 * D2 + 2.0 * D3 + D4)
    E1 = GP[0]
    E2 = h2 * (A2 @ E1) + GP[1]
    E3 = h2 * (A3 @ E2) + GP[2]
    E4 = h * (A4 @ E3) + GP[3]
    Gam = h6 * (E1 + 2.0 * E2 + 2.0 * E3 + E4)

    # (3) the sequential sensitivity recursion S_{k+1} = Phi_k S_k + Gamma_k
    S = np.zeros((n, s))
    S_all = None
    if stages:
        keep_sens = True
    if keep_sens:
        S_all = np.empty((N + 1, n, s))
        S_all[0] = S
        for k in range(N):
            S = Phi[k] @ S + Gam[k]
            S_all[k + 1] = S
    else:
        for k in range(N):
            S = Phi[k] @ S + Gam[k]
    if stages:
        Sk = S_all[:-1]
        S_stage = np.empty((N, 4, n, s))
        S_stage[:, 0] = Sk
        for i, (c, Di, Ei) in enumerate(((h2, D1, E1), (h2, D2, E2), (h, D3, E3)), start=1):
            S_stage[:, i] = Sk + c * (Di @ Sk + Ei)
        return Q, S, S_all, (Qs, S_stage)
    return Q, S, S_all


def fast_rollout(
    kernel_spec, q0, h, u_nodes, u_mid, p_nodes, p_mid, with_sens, keep_sens, stages=False
):
    """Drop-in for ``endpoint._rollout``: returns ``(Q, S_T, S_all)`` the same way (and the
    stage arrays with ``stages``)."""
    kind, prm = kernel_spec
    N = u_mid.shape[0]
    n = q0.shape[0]
    s = u_nodes.shape[1] * p_nodes.shape[1]
    Q = np.empty((N + 1, n))
    S_all = np.empty((N + 1 if keep_sens else 1, n, s if with_sens else 0))
    args = (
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
    if stages:
        Q_stage = np.empty((N, 4, n))
        S_stage = np.empty((N, 4, n, s if with_sens else 0))
        kernels.rollout(*args, Q_stage, S_stage)
        S_T = S_all[-1].copy() if keep_sens else S_all[0]
        if not with_sens:
            return Q, None, None, (Q_stage, None)
        return Q, S_T, S_all if keep_sens else None, (Q_stage, S_stage)
    kernels.rollout(*args)
    if not with_sens:
        return Q, None, None
    if keep_sens:
        return Q, S_all[-1].copy(), S_all
    return Q, S_all[0], None


def fast_metric(metric_spec, Q, weights, p_nodes, m):
    """``R`` on the nodes through a compiled ``F`` kernel (see
    :meth:`~nhplan.systems.System.numba_metric_kernel`)."""
    kind, prm = metric_spec
    return kernels.metric(
        int(kind),
        np.asarray(prm, dtype=float),
        np.ascontiguousarray(Q),
        np.ascontiguousarray(weights),
        np.ascontiguousarray(p_nodes),
        int(m),
    )


def check_positive(source: str, name: str, value, allow_none: bool = False):
    """``float(value)`` when it is a finite number ``> 0`` (or None when allowed), else
    :class:`InputError` naming ``source: name``."""
    if value is None and allow_none:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{source}: {name}: expected a number > 0, found {value!r}") from exc
    if not np.isfinite(v) or v <= 0.0:
        raise InputError(f"{source}: {name}: expected a finite number > 0, found {value!r}")
    return v


def _check_vector(name: str, value, length: int, source: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{source}: {name}: expected {length} numbers, found {value!r}") from exc
    if arr.ndim != 1 or arr.shape[0] != length:
        raise InputError(
            f"{source}: {name}: expected a vector of length {length}, found shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{source}: {name}: expected finite numbers, found {arr.tolist()}")
    return arr


class EndogenousSpace:
    r"""The parametrised endogenous configuration space :math:`\lambda \in \mathbf R^s`.

    Args:
        system: a :class:`~nhplan.systems.base.ControlSystem` (``n, m, r, G(q),
            dGu_dq(q, u), k(q), C(q), F(q)``); a :class:`~nhplan.systems.System` also gives
            its compiled forms and ``F_batch``.
        q0: initial state, ``(n,)``.
        horizon: control horizon ``T`` [s], ``> 0``.
        basis: the control basis (e.g. :class:`~nhplan.endogenous.basis.TrigonometricBasis`).
        steps: number of RK4 steps ``N >= 1`` on ``[0, T]``.

    Raises:
        InputError: on a wrong ``q0`` length, non-finite values, ``horizon <= 0`` or
            ``steps < 1``.
    """

    def __init__(self, system: ControlSystem, q0, horizon: float, basis: Basis, steps: int = 200):
        src = "EndogenousSpace"
        if not isinstance(basis, Basis):
            raise InputError(f"{src}: basis: expected a Basis, found {type(basis).__name__}")
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise InputError(f"{src}: steps: expected an integer >= 1, found {steps!r}")
        T = check_positive(src, "horizon [s]", horizon)
        self.system = system
        self.n, self.m, self.r = int(system.n), int(system.m), int(system.r)
        self.q0 = _check_vector("q0", q0, self.n, src)
        self.horizon = T
        self.basis = basis
        self.steps = int(steps)
        self.s = basis.size(self.m)

        N = self.steps
        self.h = T / N
        self.t = np.linspace(0.0, T, N + 1)
        t_mid = self.t[:-1] + 0.5 * self.h
        self._p_nodes = basis.evaluate(self.t, T)
        self._p_mid = basis.evaluate(t_mid, T)
        w = np.full(N + 1, self.h)
        w[0] = w[-1] = 0.5 * self.h
        self.weights = w
        self._wp = self._p_nodes * w[:, None]
        # p_k p_k^T on the nodes, (K, sp^2): the metric is then one small matrix product
        self._pp = (self._p_nodes[:, :, None] * self._p_nodes[:, None, :]).reshape(N + 1, -1)
        # the compiled rollout when the system has a kernel (numba), else the NumPy one
        urdf_kind = isinstance(system, System)
        spec = system.numba_kernel() if urdf_kind else None
        if spec is not None:
            self._rollout, self._rollout_arg = fast_rollout, spec
        else:
            self._rollout, self._rollout_arg = _rollout, system
        self.compiled = self._rollout is fast_rollout
        self._metric_spec = system.numba_metric_kernel() if urdf_kind else None
        # M changing with q (car, mobile manipulator): F compiled over the body tree
        self._tree_metric = (
            system.numba_tree_metric() if urdf_kind and self._metric_spec is None else None
        )

    # -- inputs -----------------------------------------------------------------------------
    def check_lam(self, lam, name: str = "lam") -> np.ndarray:
        """Validate a coefficient vector: length ``s``, finite. Raises :class:`InputError`."""
        return _check_vector(name, lam, self.s, "EndogenousSpace")

    def controls(self, lam) -> np.ndarray:
        """Controls ``u(t)`` on the grid nodes, ``(steps + 1, m)``."""
        lam = self.check_lam(lam)
        return self.basis.controls(self._p_nodes, lam, self.m)

    # -- the hot path -----------------------------------------------------------------------
    def evaluate(
        self,
        lam,
        jacobian: bool = True,
        metric: bool = False,
        sensitivities: bool = False,
        constraints=None,
        margin: float = 0.0,
        windows: int = 1,
    ) -> Evaluation:
        """One pass over the grid: endpoint, and on request Jacobian, metric, sensitivities.

        Args:
            lam: coefficients ``(s,)``.
            jacobian: compute ``J`` (propagates ``S``).
            metric: compute ``R`` from the states on the grid.
            sensitivities: keep ``S`` on every node (implies ``jacobian``).
            constraints: a list of :class:`~nhplan.constraints.Constraint` (issue 12): also
                the augmented state ``z(T)`` of the constraints tightened to
                ``g + margin <= 0`` and, with the Jacobian, its exact ``dz/dlam`` through the
                RK4 stages (:func:`~nhplan.constraints.augmented_state`); None or empty: the
                evaluation is exactly the one without.
            margin: the tightening ``>= 0`` [units of g] of the penalised constraints.
            windows: number of consecutive time windows, one augmented state each.
        """
        constrained = bool(constraints)
        lam = self.check_lam(lam)
        m = self.m
        u_nodes = self.basis.controls(self._p_nodes, lam, m)
        u_mid = self.basis.controls(self._p_mid, lam, m)
        with_sens = jacobian or sensitivities
        # the unconstrained call passes no ``stages`` so the compiled rollout stays the same
        out = self._rollout(
            self._rollout_arg,
            self.q0,
            self.h,
            u_nodes,
            u_mid,
            self._p_nodes,
            self._p_mid,
            with_sens,
            sensitivities,
            **({"stages": True} if constrained else {}),
        )
        aug = {}
        if constrained:
            Q, S_T, S_all, (Q_stage, S_stage) = out
            aug = self._augmented(
                constraints, margin, windows, Q_stage, S_stage, u_nodes, u_mid, with_sens
            )
        else:
            Q, S_T, S_all = out
        qT = Q[-1]
        y = np.asarray(self.system.k(qT), dtype=float)
        J = np.asarray(self.system.C(qT), dtype=float) @ S_T if with_sens else None
        R = self.metric_from_states(Q) if metric else None
        return Evaluation(lam=lam, y=y, J=J, R=R, q=Q, u=u_nodes, S=S_all, **aug)

    def _augmented(self, constraints, margin, windows, Q_stage, S_stage, u_nodes, u_mid, with_sens):
        """The augmented states ``z`` (one per window) and ``dz/dlam`` from the stage arrays."""
        from ..constraints.augment import augmented_windows, tightened

        N, m = self.steps, self.m
        U_stage = np.empty((N, 4, m))
        U_stage[:, 0] = u_nodes[:-1]
        U_stage[:, 1] = U_stage[:, 2] = u_mid
        U_stage[:, 3] = u_nodes[1:]
        P_stage = None
        if with_sens:
            P_stage = np.empty((N, 4, self._p_nodes.shape[1]))
            P_stage[:, 0] = self._p_nodes[:-1]
            P_stage[:, 1] = P_stage[:, 2] = self._p_mid
            P_stage[:, 3] = self._p_nodes[1:]
        cons = tightened(constraints, margin, self.q0, m)
        z, dz = augmented_windows(cons, Q_stage, U_stage, self.h, P_stage, S_stage, windows)
        return {"z": z, "dz": dz, "Q_stage": Q_stage, "U_stage": U_stage}

    def metric_from_states(self, Q: np.ndarray) -> np.ndarray:
        r""":math:`\mathscr R = \sum_k w_k P_k^T F(q_k) P_k` (trapezoid) for node states ``Q``."""
        system = self.system
        if self._metric_spec is not None:
            return fast_metric(self._metric_spec, Q, self.weights, self._p_nodes, self.m)
        if self._tree_metric is not None:
            return self._tree_metric.metric(Q, self.weights, self._p_nodes, self.m)
        if isinstance(system, System):
            Fs = np.asarray(system.F_batch(Q), dtype=float)
        else:
            Fs = np.stack([np.asarray(system.F(q), dtype=float) for q in Q])
        sp, m = self.basis.s_per_input, self.m
        # R[(a, i), (b, j)] = sum_k w_k F_k[a, b] p_k[i] p_k[j]
        Fw = (Fs * self.weights[:, None, None]).reshape(Fs.shape[0], m * m)
        R4 = (Fw.T @ self._pp).reshape(m, m, sp, sp)  # [a, b, i, j]
        R = R4.transpose(0, 2, 1, 3).reshape(m * sp, m * sp)
        return 0.5 * (R + R.T)

    # -- convenience (SPEC sec. 2) ----------------------------------------------------------
    def endpoint(self, lam) -> np.ndarray:
        r"""Endpoint map :math:`K(\lambda) = k(q(T))`, eq. (3), ``(r,)``."""
        return self.evaluate(lam, jacobian=False).y

    def jacobian(self, lam) -> tuple[np.ndarray, np.ndarray]:
        r"""``(K(lam), J(lam))``: the endpoint and its exact ``(r, s)`` Jacobian."""
        ev = self.evaluate(lam, jacobian=True)
        return ev.y, ev.J

    def metric(self, lam) -> np.ndarray:
        r"""Inertia metric :math:`\mathscr R(\lambda) = \int_0^T P^T F(q(t)) P\,dt`, ``(s, s)``."""
        return self.evaluate(lam, jacobian=False, metric=True).R

    def rollout(self, lam) -> Trajectory:
        """The motion under ``lam``: ``t`` [s], ``q(t)`` and ``u(t)`` on the grid nodes."""
        ev = self.evaluate(lam, jacobian=False)
        return Trajectory(t=self.t.copy(), q=ev.q, u=ev.u)

    def trajectory(self, ev: Evaluation) -> Trajectory:
        """The :class:`Trajectory` of an :class:`Evaluation` (no new rollout)."""
        return Trajectory(t=self.t.copy(), q=ev.q.copy(), u=ev.u.copy())

    def __repr__(self) -> str:
        return (
            f"EndogenousSpace(n={self.n}, m={self.m}, r={self.r}, s={self.s}, "
            f"T={self.horizon}, steps={self.steps}, basis={self.basis!r})"
        )
