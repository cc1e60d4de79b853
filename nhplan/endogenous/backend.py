r"""How a space computes: its rollout and its metric, chosen once when the space is built.

An :class:`~nhplan.endogenous.endpoint.EndogenousSpace` holds a :class:`Backend`, a pair of
strategies that :func:`choose_backend` picks from the system when the space is built:

* the **rollout** -- RK4 on the grid and the exact discrete sensitivity, returning one
  :class:`Rollout`: :class:`CompiledRollout`, the numba kernel
  :func:`nhplan.systems.kernels.rollout` with the kind's kinematics kernel called by its id
  (:meth:`~nhplan.systems.System.numba_kernel`: every URDF kind when numba is importable), or
  :class:`NumpyRollout`, the reference in NumPy (any
  :class:`~nhplan.systems.base.ControlSystem`);
* the **metric** :math:`\mathscr R = \sum_k w_k P_k^T F(q_k) P_k` on the nodes (trapezoid):
  :class:`KernelMetric` for a constant Pinocchio ``M`` (the kind's compiled ``F`` kernel,
  :meth:`~nhplan.systems.System.numba_metric_kernel`), :class:`TreeMetric` for a
  posture-dependent one (car, mobile manipulator: ``F`` compiled over the reduced body tree
  of :mod:`nhplan.systems.inertia_tree`), else :class:`BatchMetric` (``crba`` per node through
  :meth:`~nhplan.systems.System.F_batch`) or, for a plain ``ControlSystem``,
  :class:`PointMetric` (its ``F(q)`` per node).

:func:`reference_backend` is the NumPy pair, what the compiled one is tested against. Both
rollouts compute the same discrete map; the NumPy one is written as its named steps
(:func:`_rk4_nodes`, :func:`_rk4_stages`, :func:`_step_derivatives`, :func:`_sensitivities`,
:func:`_stage_sensitivities`). The space's :class:`Grid` holds the time grid and the basis
on it that both strategies take.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from ..systems import kernels
from ..systems.base import System


class Grid(NamedTuple):
    """The time grid of a space and its one-input basis on it.

    Attributes:
        h: step ``T / steps`` [s].
        p_nodes: basis values on the ``steps + 1`` nodes, ``(steps + 1, sp)``.
        p_mid: basis values at the step midpoints, ``(steps, sp)``.
        weights: trapezoid weights on the nodes [s], ``(steps + 1,)``.
        pp: ``p_k p_k^T`` on the nodes, ``(steps + 1, sp * sp)`` (the NumPy metric's product).
    """

    h: float
    p_nodes: np.ndarray
    p_mid: np.ndarray
    weights: np.ndarray
    pp: np.ndarray


class Rollout(NamedTuple):
    """What one rollout gives.

    Attributes:
        Q: states on the nodes, ``(N + 1, n)``.
        S_T: final sensitivity ``dq(T)/dlam``, ``(n, s)``; None without sensitivities.
        S_all: sensitivities on every node ``(N + 1, n, s)`` when kept, else None.
        Q_stage: with stages, the RK4 stage states ``(N, 4, n)``; else None.
        S_stage: with stages and sensitivities, the stage sensitivities ``(N, 4, n, s)``.
    """

    Q: np.ndarray
    S_T: np.ndarray | None = None
    S_all: np.ndarray | None = None
    Q_stage: np.ndarray | None = None
    S_stage: np.ndarray | None = None


class RolloutBackend(Protocol):
    """RK4 on the grid (the protocol of :class:`CompiledRollout` and :class:`NumpyRollout`)."""

    def __call__(
        self, q0, grid: Grid, u_nodes, u_mid, with_sens: bool, keep_sens: bool, stages=False
    ) -> Rollout:
        """The states from ``q0`` under the node and midpoint controls ``u_nodes``
        ``(N + 1, m)``, ``u_mid`` ``(N, m)``; with ``with_sens`` the final sensitivity, with
        ``keep_sens`` every node's, with ``stages`` the stage arrays."""


class MetricBackend(Protocol):
    """The metric from node states (the protocol of the four metric strategies)."""

    def __call__(self, Q, grid: Grid, m: int) -> np.ndarray:
        """``R`` ``(s, s)`` for the node states ``Q`` ``(N + 1, n)`` and ``m`` inputs."""


# -- the rollouts ---------------------------------------------------------------------------
@dataclass(frozen=True)
class CompiledRollout:
    """The numba rollout :func:`nhplan.systems.kernels.rollout` of kinematics kernel ``kind``
    with packed parameters ``prm`` (:meth:`~nhplan.systems.System.numba_kernel`)."""

    kind: int
    prm: np.ndarray

    def __call__(
        self, q0, grid: Grid, u_nodes, u_mid, with_sens: bool, keep_sens: bool, stages=False
    ) -> Rollout:
        N = u_mid.shape[0]
        n = q0.shape[0]
        s = u_nodes.shape[1] * grid.p_nodes.shape[1]
        Q = np.empty((N + 1, n))
        S_all = np.empty((N + 1 if keep_sens else 1, n, s if with_sens else 0))
        args = (
            self.kind,
            self.prm,
            np.ascontiguousarray(q0, dtype=float),
            float(grid.h),
            np.ascontiguousarray(u_nodes),
            np.ascontiguousarray(u_mid),
            np.ascontiguousarray(grid.p_nodes),
            np.ascontiguousarray(grid.p_mid),
            bool(with_sens),
            Q,
            S_all,
        )
        Q_stage = S_stage = None
        if stages:
            Q_stage = np.empty((N, 4, n))
            S_stage = np.empty((N, 4, n, s if with_sens else 0))
            kernels.rollout(*args, Q_stage, S_stage)
        else:
            # the unconstrained call passes no stage arrays: the kernel stays the same
            kernels.rollout(*args)
        if not with_sens:
            return Rollout(Q, None, None, Q_stage, None)
        if keep_sens:
            return Rollout(Q, S_all[-1].copy(), S_all, Q_stage, S_stage)
        return Rollout(Q, S_all[0], None, Q_stage, S_stage)


@dataclass(frozen=True)
class NumpyRollout:
    r"""RK4 on the grid in NumPy, with the exact discrete sensitivity (the reference).

    Stage ``i`` of step ``k`` uses ``u`` at ``t_k`` (stage 1), ``t_k + h/2`` (stages 2, 3) and
    ``t_{k+1}`` (stage 4); the basis values are at the same times.

    Without sensitivities, one sequential RK4 pass (:func:`_rk4_nodes`). With them, three
    steps. (1) The sequential forward pass stores the stage states ``q_{k,i}`` and
    ``G(q_{k,i})`` (:func:`_rk4_stages`). (2) The linearisation, batched over the grid
    (:func:`_step_derivatives`): with ``A_i = dGu_dq`` at the stages, the step map
    ``q_{k+1} = Psi(q_k, lam)`` has the exact derivatives

    .. math::
        D_1 = A_1,\ D_2 = A_2 (I + \tfrac h2 D_1),\ D_3 = A_3 (I + \tfrac h2 D_2),\
        D_4 = A_4 (I + h D_3), \quad \Phi_k = I + \tfrac h6 (D_1 + 2D_2 + 2D_3 + D_4),

        E_1 = G_1 P_1,\ E_2 = A_2 \tfrac h2 E_1 + G_2 P_2,\ E_3 = A_3 \tfrac h2 E_2 + G_3 P_3,\
        E_4 = A_4 h E_3 + G_4 P_4, \quad \Gamma_k = \tfrac h6 (E_1 + 2E_2 + 2E_3 + E_4).

    (3) The sequential recursion ``S_{k+1} = Phi_k S_k + Gamma_k`` (:func:`_sensitivities`,
    the chain rule through every stage) is the exact sensitivity of the discrete map.

    With ``stages`` (constraints) the stage states and, with sensitivities, the stage
    sensitivities ``S_{k,i} = S_k + c_i h (D_{i-1} S_k + E_{i-1})`` are returned too
    (:func:`_stage_sensitivities`, one batched product after the recursion, which then keeps
    every node's sensitivity); without, every operation is as before.
    """

    system: object

    def __call__(
        self, q0, grid: Grid, u_nodes, u_mid, with_sens: bool, keep_sens: bool, stages=False
    ) -> Rollout:
        system, h = self.system, grid.h
        N = u_mid.shape[0]
        Q = np.empty((N + 1, q0.shape[0]))
        Q[0] = q0
        if not with_sens:
            Qs = _rk4_nodes(system.G, q0, h, u_nodes, u_mid, Q, stages)
            return Rollout(Q, None, None, Qs, None)
        Qs, Gs = _rk4_stages(system.G, q0, h, u_nodes, u_mid, Q)
        Phi, Gam, D, E = _step_derivatives(
            system.dGu_dq, Qs, Gs, u_nodes, u_mid, grid.p_nodes, grid.p_mid, h
        )
        S, S_all = _sensitivities(Phi, Gam, keep_sens or stages)
        if not stages:
            return Rollout(Q, S, S_all)
        return Rollout(Q, S, S_all, Qs, _stage_sensitivities(S_all, h, D, E))


def _rk4_nodes(G, q0, h, u_nodes, u_mid, Q, stages):
    """The RK4 pass without sensitivities: fills the node states ``Q`` from ``Q[0]``; returns
    the stage states ``(N, 4, n)`` with ``stages``, else None."""
    N, n = u_mid.shape[0], q0.shape[0]
    h2 = 0.5 * h
    h6 = h / 6.0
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
    return Qs


def _rk4_stages(G, q0, h, u_nodes, u_mid, Q):
    """Step (1): the RK4 pass keeping the stage states ``(N, 4, n)`` and control matrices
    ``G(q_{k,i})`` ``(N, 4, n, m)``; fills the node states ``Q``."""
    N, n, m = u_mid.shape[0], q0.shape[0], u_nodes.shape[1]
    h2 = 0.5 * h
    h6 = h / 6.0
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
    return Qs, Gs


def _step_derivatives(A, Qs, Gs, u_nodes, u_mid, p_nodes, p_mid, h):
    """Step (2): the step maps' derivatives ``Phi`` ``(N, n, n)`` and ``Gamma`` ``(N, n, s)``,
    batched over the grid, with ``(D_1, D_2, D_3)`` and ``(E_1, E_2, E_3)`` (the stage
    sensitivities need them); ``A(q, u)`` is the system's ``dGu_dq``."""
    N, _, n, m = Gs.shape
    s = m * p_nodes.shape[1]
    h2 = 0.5 * h
    h6 = h / 6.0
    Us = np.empty((N, 4, m))
    Us[:, 0] = u_nodes[:-1]
    Us[:, 1] = Us[:, 2] = u_mid
    Us[:, 3] = u_nodes[1:]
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
    return Phi, Gam, (D1, D2, D3), (E1, E2, E3)


def _sensitivities(Phi, Gam, keep: bool):
    """Step (3): ``S_{k+1} = Phi_k S_k + Gamma_k`` from ``S_0 = 0``; ``(S_T, S_all)``, every
    node's ``(N + 1, n, s)`` when ``keep`` (else None)."""
    N, n, s = Gam.shape
    S = np.zeros((n, s))
    if not keep:
        for k in range(N):
            S = Phi[k] @ S + Gam[k]
        return S, None
    S_all = np.empty((N + 1, n, s))
    S_all[0] = S
    for k in range(N):
        S = Phi[k] @ S + Gam[k]
        S_all[k + 1] = S
    return S, S_all


def _stage_sensitivities(S_all, h, D, E):
    """The stage sensitivities ``S_{k,i} = S_k + c_i h (D_{i-1} S_k + E_{i-1})``,
    ``(N, 4, n, s)``."""
    h2 = 0.5 * h
    Sk = S_all[:-1]
    N, n, s = Sk.shape
    S_stage = np.empty((N, 4, n, s))
    S_stage[:, 0] = Sk
    D1, D2, D3 = D
    E1, E2, E3 = E
    for i, (c, Di, Ei) in enumerate(((h2, D1, E1), (h2, D2, E2), (h, D3, E3)), start=1):
        S_stage[:, i] = Sk + c * (Di @ Sk + Ei)
    return S_stage


# -- the metrics ----------------------------------------------------------------------------
@dataclass(frozen=True)
class KernelMetric:
    """``R`` through the compiled constant-``M`` ``F`` kernel ``kind`` with parameters ``prm``
    (:meth:`~nhplan.systems.System.numba_metric_kernel`)."""

    kind: int
    prm: np.ndarray

    def __call__(self, Q, grid: Grid, m: int) -> np.ndarray:
        return kernels.metric(
            self.kind,
            self.prm,
            np.ascontiguousarray(Q),
            np.ascontiguousarray(grid.weights),
            np.ascontiguousarray(grid.p_nodes),
            int(m),
        )


@dataclass(frozen=True)
class TreeMetric:
    """``R`` with ``F`` compiled over the reduced body tree (a
    :class:`~nhplan.systems.inertia_tree.TreeMetric`, ``M`` changing with ``q``)."""

    tree: object

    def __call__(self, Q, grid: Grid, m: int) -> np.ndarray:
        return self.tree.metric(Q, grid.weights, grid.p_nodes, m)


@dataclass(frozen=True)
class BatchMetric:
    """``R`` from :meth:`~nhplan.systems.System.F_batch` on the nodes (``crba`` per node)."""

    system: System

    def __call__(self, Q, grid: Grid, m: int) -> np.ndarray:
        return _assemble(np.asarray(self.system.F_batch(Q), dtype=float), grid, m)


@dataclass(frozen=True)
class PointMetric:
    """``R`` from a :class:`~nhplan.systems.base.ControlSystem`'s ``F(q)`` at each node."""

    system: object

    def __call__(self, Q, grid: Grid, m: int) -> np.ndarray:
        return _assemble(np.stack([np.asarray(self.system.F(q), dtype=float) for q in Q]), grid, m)


def _assemble(Fs, grid: Grid, m: int) -> np.ndarray:
    """``R[(a, i), (b, j)] = sum_k w_k F_k[a, b] p_k[i] p_k[j]`` from ``F`` on the nodes."""
    sp = grid.p_nodes.shape[1]
    Fw = (Fs * grid.weights[:, None, None]).reshape(Fs.shape[0], m * m)
    R4 = (Fw.T @ grid.pp).reshape(m, m, sp, sp)  # [a, b, i, j]
    R = R4.transpose(0, 2, 1, 3).reshape(m * sp, m * sp)
    return 0.5 * (R + R.T)


# -- the choice -----------------------------------------------------------------------------
class Backend(NamedTuple):
    """A space's rollout and metric strategies (``_replace`` one to swap it in a test)."""

    rollout: RolloutBackend
    metric: MetricBackend


def choose_backend(system) -> Backend:
    """The fastest forms the system has: compiled rollout and metric where it gives them."""
    if not isinstance(system, System):
        return Backend(NumpyRollout(system), PointMetric(system))
    spec = system.numba_kernel()
    rollout = NumpyRollout(system) if spec is None else CompiledRollout(*_kernel(spec))
    metric_spec = system.numba_metric_kernel()
    if metric_spec is not None:
        return Backend(rollout, KernelMetric(*_kernel(metric_spec)))
    # M changing with q (car, mobile manipulator): F compiled over the body tree
    tree = system.numba_tree_metric()
    return Backend(rollout, BatchMetric(system) if tree is None else TreeMetric(tree))


def reference_backend(system) -> Backend:
    """The NumPy rollout and metric (``F_batch``, or ``F`` per node): the reference."""
    if isinstance(system, System):
        return Backend(NumpyRollout(system), BatchMetric(system))
    return Backend(NumpyRollout(system), PointMetric(system))


def _kernel(spec) -> tuple[int, np.ndarray]:
    """``(kernel id, params)`` as the kernels take them."""
    kind, prm = spec
    return int(kind), np.asarray(prm, dtype=float)


# -- the compiled form ----------------------------------------------------------------------
class CompiledSpace(NamedTuple):
    """A space in the form the compiled kernels take (``space.compiled``).

    Attributes:
        kind: the kinematics kernel id of :func:`nhplan.systems.kernels.rollout`.
        prm: its packed parameters.
        metric: the constant-``M`` metric kernel, or None when ``M`` changes with ``q``.
        selection: state indices ``i`` with ``k(q) = q[i]`` (int64), or None when the
            output is not a selection of the state.
        q0: the initial state ``(n,)``.
        grid: the space's :class:`Grid`.
        m: the number of inputs.
    """

    kind: int
    prm: np.ndarray
    metric: KernelMetric | None
    selection: np.ndarray | None
    q0: np.ndarray
    grid: Grid
    m: int


def compiled_space(backend: Backend, system, q0, grid: Grid, m: int) -> CompiledSpace | None:
    """The compiled form of a space with ``backend``; None when its rollout is NumPy's."""
    rollout = backend.rollout
    if not isinstance(rollout, CompiledRollout):
        return None
    sel = system.output_selection()
    return CompiledSpace(
        kind=rollout.kind,
        prm=rollout.prm,
        metric=backend.metric if isinstance(backend.metric, KernelMetric) else None,
        selection=None if sel is None else np.asarray(sel, dtype=np.int64),
        q0=q0,
        grid=grid,
        m=int(m),
    )
