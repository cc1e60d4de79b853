r"""The endogenous configuration space of a driftless system: endpoint map, Jacobian, metric.

For :math:`\dot q = G(q) u`, :math:`y = k(q)`, :math:`q(0) = q_0` on :math:`[0, T]` and the
controls :math:`u(t) = P(t)\lambda` (paper eq. after (43)), this module computes

* the endpoint map :math:`K(\lambda) = k(q(T))` (eq. (3)),
* its Jacobian :math:`J(\lambda) = C(q(T))\, S(T)`, :math:`S = \partial q / \partial \lambda`
  (eq. (5)-(7) in the parametrised form after (43)),
* the inertia metric :math:`\mathscr R(\lambda) = \int_0^T P^T F(q(t)) P \, dt`.

Discretisation: fixed-step RK4 on ``steps`` equal steps ``h = T / steps``, the control
sampled at the RK4 stage times ``t_k, t_k + h/2, t_k + h`` from the basis. The sensitivity
``S`` is propagated through every RK4 stage by the chain rule
(``dk_i = A(q_i, u_i) S_i + G(q_i) P(t_i)``), so ``J`` is the *exact* derivative of the
discrete endpoint map that is actually computed, not an approximation of the continuous one.

The metric uses the trapezoid rule on the ``steps + 1`` grid nodes. For the trigonometric
basis the products of basis functions are trigonometric polynomials of degree ``<= 2H`` and
the (periodic) trapezoid rule on ``N`` intervals is exact for them when ``N > 2H``: with
constant ``F`` the computed :math:`\mathscr R` is exactly ``blockdiag(F_{ij} I)``.

The space computes through its :attr:`EndogenousSpace.backend`, the pair of strategies of
:mod:`nhplan.endogenous.backend` chosen once when it is built: the compiled rollout and
metric where the system has them (every URDF kind when numba is importable), else the NumPy
reference. Each rollout returns one :class:`~nhplan.endogenous.backend.Rollout`; the basis on
all stage times is computed once per space (:class:`~nhplan.endogenous.backend.Grid`). A space
with a compiled rollout also gives its compiled form, :attr:`EndogenousSpace.compiled` (the
kernel ids and arrays the compiled fixed loop of :mod:`nhplan.endogenous.fixed_compiled`
takes). With constraints, :meth:`EndogenousSpace.evaluate` adds the augmented state of
:mod:`nhplan.constraints.augment` from the rollout's stage arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InputError
from ..systems.base import ControlSystem
from .backend import Backend, CompiledSpace, Grid, choose_backend, compiled_space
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
        z: with constraints (docs/constraints.md), the augmented states ``z_j(T)`` of the
            constraints tightened by the margin, one per time window, ``(windows,)``;
            ``z.sum()`` is ``z(T)``; None without.
        dz: ``dz_j(T)/dlam``, ``(windows, s)``, with constraints and the Jacobian; else None.
        Q_stage: with constraints, the RK4 stage states ``(steps, 4, n)`` (the dense check).
        U_stage: with constraints, the stage controls ``(steps, 4, m)``.
        Ud_stage: with a constraint on the controls' rates (``rate``), ``u'`` at the stage
            times ``(steps, 4, m)``; else None.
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
    Ud_stage: np.ndarray | None = None

    @property
    def finite(self) -> bool:
        """True when every computed array is finite."""
        # one reduction per array: a sum is finite exactly when every entry is (no overflow
        # at the magnitudes a rollout can reach without already being non-finite)
        arrays = [self.y, self.q] + [a for a in (self.J, self.R, self.dz) if a is not None]
        if self.z is not None and not np.isfinite(self.z.sum()):
            return False
        return all(np.isfinite(a.sum()) or bool(np.all(np.isfinite(a))) for a in arrays)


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


def _stages(nodes: np.ndarray, mid: np.ndarray) -> np.ndarray:
    """Values on the nodes ``(N + 1, k)`` and the midpoints ``(N, k)`` at the four RK4 stage
    times of each step, ``(N, 4, k)``: ``t_k, t_k + h/2, t_k + h/2, t_{k+1}``."""
    out = np.empty((mid.shape[0], 4, mid.shape[1]))
    out[:, 0] = nodes[:-1]
    out[:, 1] = out[:, 2] = mid
    out[:, 3] = nodes[1:]
    return out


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
        # p_k p_k^T on the nodes, (K, sp^2): the NumPy metric is then one small matrix product
        pp = (self._p_nodes[:, :, None] * self._p_nodes[:, None, :]).reshape(N + 1, -1)
        self.grid = Grid(self.h, self._p_nodes, self._p_mid, w, pp)
        # the compiled rollout and metric where the system has them, else NumPy's
        self.backend = choose_backend(system)

    # -- how it computes --------------------------------------------------------------------
    @property
    def backend(self) -> Backend:
        """The rollout and metric strategies (:mod:`nhplan.endogenous.backend`), chosen when
        the space is built; assigning another one (a test's reference) sets :attr:`compiled`
        anew."""
        return self._backend

    @backend.setter
    def backend(self, backend: Backend) -> None:
        self._backend = backend
        self._compiled = compiled_space(backend, self.system, self.q0, self.grid, self.m)

    @property
    def compiled(self) -> CompiledSpace | None:
        """The space in the form the compiled kernels take (kernel ids, packed parameters,
        grid arrays; :class:`~nhplan.endogenous.backend.CompiledSpace`), or None when its
        rollout is the NumPy one."""
        return self._compiled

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
            constraints: a list of :class:`~nhplan.constraints.Constraint`: also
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
        ro = self.backend.rollout(
            self.q0, self.grid, u_nodes, u_mid, with_sens, sensitivities, stages=constrained
        )
        aug = {}
        if constrained:
            aug = self._augmented(
                lam, constraints, (margin, windows), ro, (u_nodes, u_mid), with_sens
            )
        Q = ro.Q
        qT = Q[-1]
        y = np.asarray(self.system.k(qT), dtype=float)
        J = np.asarray(self.system.C(qT), dtype=float) @ ro.S_T if with_sens else None
        R = self.metric_from_states(Q) if metric else None
        return Evaluation(lam=lam, y=y, J=J, R=R, q=Q, u=u_nodes, S=ro.S_all, **aug)

    def _augmented(self, lam, constraints, how, ro, u, with_sens):
        """The augmented states ``z`` (one per window) and ``dz/dlam`` from the stage arrays;
        the constraints on ``u'`` (``rate``) take ``u' = P'(t) lam`` at the stage times."""
        from ..constraints.augment import augmented_windows, tightened

        (margin, windows), (u_nodes, u_mid) = how, u
        Q_stage, S_stage, m = ro.Q_stage, ro.S_stage, self.m
        U_stage = _stages(u_nodes, u_mid)
        P_stage = _stages(self._p_nodes, self._p_mid) if with_sens else None
        cons = tightened(constraints, margin, self.q0, m)
        plain = [c for c in cons if not c.rate]
        rates = [c for c in cons if c.rate]
        if len(plain) == len(cons):  # the path of every run without a rate constraint
            z, dz = augmented_windows(cons, Q_stage, U_stage, self.h, P_stage, S_stage, windows)
            return {"z": z, "dz": dz, "Q_stage": Q_stage, "U_stage": U_stage}
        z, dz = augmented_windows(plain, Q_stage, U_stage, self.h, P_stage, S_stage, windows)
        pd_nodes, pd_mid = self._rate_basis()
        Ud_stage = _stages(self.basis.controls(pd_nodes, lam, m),
                           self.basis.controls(pd_mid, lam, m))  # fmt: skip
        Pd_stage = _stages(pd_nodes, pd_mid) if with_sens else None
        zr, dzr = augmented_windows(rates, Q_stage, Ud_stage, self.h, Pd_stage, S_stage, windows)
        z = z + zr
        dz = None if dz is None else dz + dzr
        return {"z": z, "dz": dz, "Q_stage": Q_stage, "U_stage": U_stage, "Ud_stage": Ud_stage}

    def _rate_basis(self):
        """``P'`` of one input on the grid nodes and the midpoints, computed once."""
        if getattr(self, "_pd", None) is None:
            t_mid = self.t[:-1] + 0.5 * self.h
            self._pd = (self.basis.derivative(self.t, self.horizon),
                        self.basis.derivative(t_mid, self.horizon))  # fmt: skip
        return self._pd

    def metric_from_states(self, Q: np.ndarray) -> np.ndarray:
        r""":math:`\mathscr R = \sum_k w_k P_k^T F(q_k) P_k` (trapezoid) for node states ``Q``."""
        return self.backend.metric(Q, self.grid, self.m)

    # -- convenience ------------------------------------------------------------------------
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
