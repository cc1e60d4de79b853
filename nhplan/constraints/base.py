r"""The common base of the planner's constraints: inequalities :math:`g(q, u) \le 0` on the
states and controls, a smooth exterior penalty, and the integrand of the augmented state.

State augmentation (Janiak & Tchoń 2011). The constraints of a plan are inequalities

.. math::  g_i(q(t), u(t)) \le 0, \qquad i = 1 \dots c,\ t \in [0, T],

in the units of what they bound ([m], [rad], [m/s] or [rad/s]). With a penalty
:math:`\varphi` that is zero exactly where :math:`g \le 0` and positive elsewhere, the extra
state

.. math::  \dot z = c(q, u) = \sum_i \varphi(g_i(q, u)), \qquad z(0) = 0,

is non-decreasing, and :math:`z(T) = 0` holds exactly when every constraint holds on the
whole (integration-grid) trajectory, so ``z(T) = 0`` is appended to the task.

Penalty. :math:`\varphi_p(g) = \max(g, 0)^p / p` with :math:`\varphi_p'(g) = \max(g, 0)^{p-1}`,
``p`` in ``{2, 3}``. ``p = 2`` (the default) is :math:`C^1` with a Lipschitz derivative: the
integrand ``c`` is then :math:`C^1` in ``(q, u)`` wherever the ``g_i`` are, so the Jacobian of
the augmented endpoint map is continuous (Lipschitz) in the coefficients -- what the Newton-type
iteration of the planner needs; its second derivative jumps at ``g = 0``, which only a
second-order method would see. ``p = 3`` is :math:`C^2` (continuous Hessian) at the price of a
flatter zero: near feasibility ``z(T)`` scales as the violation cubed instead of squared.
Either way :math:`\varphi'` is exact (no smoothing parameter) and zero on the feasible side, so
a trajectory strictly inside its constraints contributes nothing to ``z`` or its Jacobian.

A concrete constraint (one kind per module: :mod:`.limits`, :mod:`.obstacles`) gives its
values ``g`` and their exact derivatives over a batch of ``N`` points; :func:`stack`,
:func:`integrand` and :func:`check` work on any list of them.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from ..exceptions import InputError


class ConstraintWarning(UserWarning):
    """A requested constraint could not be formed for some coordinates (the URDF sets no limit
    for them); the plan goes on without those constraints. ``missing`` lists the names."""

    def __init__(self, message: str, missing: tuple[str, ...] = ()):
        self.missing = tuple(missing)
        super().__init__(message)


class Constraint(ABC):
    r"""Inequalities :math:`g(q, u) \le 0`, ``c`` of them, evaluated over batches.

    Attributes:
        names: one label per constraint function, with its unit (``"q[3] <= 0.7 [rad]"``).
        kind: ``"limit"`` (joint, steering and velocity limits) or ``"obstacle"`` (clearance to
            the world); :func:`check` reports the two separately.
        rate: True for a constraint on the controls' time derivative: its ``values`` and
            ``jacobians`` take ``u'`` where the others take ``u`` (``g(q, u') <= 0``;
            :class:`~nhplan.constraints.controls.AccelerationLimits`).
    """

    kind: str = "limit"
    rate: bool = False
    names: tuple[str, ...] = ()

    @property
    def size(self) -> int:
        """Number ``c`` of constraint functions."""
        return len(self.names)

    @abstractmethod
    def values(self, Q: np.ndarray, U: np.ndarray) -> np.ndarray:
        r"""Constraint functions :math:`g(q, u)` at each row of ``Q`` ``(N, n)`` and ``U``
        ``(N, m)``: ``(N, c)``, feasible where ``<= 0``."""

    @abstractmethod
    def jacobians(self, Q: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Exact :math:`(\partial g / \partial q, \partial g / \partial u)` at each row:
        ``(N, c, n)`` and ``(N, c, m)``."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(c={self.size})"


def as_batch(Q, U) -> tuple[np.ndarray, np.ndarray]:
    """``Q`` ``(N, n)`` and ``U`` ``(N, m)`` as float arrays (single points become one row).

    Raises:
        InputError: the row counts differ.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    U = np.atleast_2d(np.asarray(U, dtype=float))
    if Q.ndim != 2 or U.ndim != 2 or Q.shape[0] != U.shape[0]:
        raise InputError(
            f"constraints: expected states (N, n) and controls (N, m) with the same N; "
            f"found {Q.shape} and {U.shape}"
        )
    return Q, U


class Penalty(NamedTuple):
    r"""The exterior penalty :math:`\varphi_p(g) = \max(g, 0)^p / p` (module doc).

    Attributes:
        power: ``p``, 2 (:math:`C^1`, the default) or 3 (:math:`C^2`).
    """

    power: int = 2

    def value(self, g: np.ndarray) -> np.ndarray:
        """:math:`\\varphi(g)`, elementwise [unit of g to the power p]."""
        gp = np.maximum(g, 0.0)
        return gp**self.power / self.power

    def derivative(self, g: np.ndarray) -> np.ndarray:
        r""":math:`\varphi'(g) = \max(g, 0)^{p-1}`, elementwise (exact)."""
        gp = np.maximum(g, 0.0)
        return gp if self.power == 2 else gp ** (self.power - 1)


def penalty(power: int = 2) -> Penalty:
    """The penalty of order ``power`` (2 or 3).

    Raises:
        InputError: another order.
    """
    if isinstance(power, bool) or power not in (2, 3):
        raise InputError(f"constraints: penalty power: expected 2 or 3, found {power!r}")
    return Penalty(int(power))


def stack(constraints, Q, U, derivatives: bool = True):
    r"""All constraint functions of a list, side by side.

    Returns:
        ``(g, dg_dq, dg_du)``: ``(N, C)``, ``(N, C, n)``, ``(N, C, m)`` with ``C`` the total
        count (the derivatives None when not requested).
    """
    Q, U = as_batch(Q, U)
    N, n = Q.shape
    m = U.shape[1]
    gs, dqs, dus = [np.zeros((N, 0))], [np.zeros((N, 0, n))], [np.zeros((N, 0, m))]
    for con in constraints:
        gs.append(con.values(Q, U))
        if derivatives:
            dq, du = con.jacobians(Q, U)
            dqs.append(dq)
            dus.append(du)
    g = np.concatenate(gs, axis=1)
    if not derivatives:
        return g, None, None
    return g, np.concatenate(dqs, axis=1), np.concatenate(dus, axis=1)


def integrand(constraints, Q, U, pen: Penalty | None = None):
    r"""The augmented state's right-hand side and its exact gradients, over ``N`` points:

    .. math::  c = \sum_i \varphi(g_i), \qquad
               \frac{\partial c}{\partial q} = \sum_i \varphi'(g_i)\,
               \frac{\partial g_i}{\partial q}, \qquad
               \frac{\partial c}{\partial u} = \sum_i \varphi'(g_i)\,
               \frac{\partial g_i}{\partial u}.

    Args:
        pen: the :class:`Penalty` (default ``p = 2``).

    Returns:
        ``(c, dc_dq, dc_du)``: ``(N,)``, ``(N, n)``, ``(N, m)``.
    """
    pen = Penalty() if pen is None else pen
    g, dq, du = stack(constraints, Q, U)
    w = pen.derivative(g)
    return (
        pen.value(g).sum(axis=1),
        np.einsum("nc,nci->ni", w, dq),
        np.einsum("nc,nci->ni", w, du),
    )


class CheckResult(NamedTuple):
    """The dense constraint check (docs/constraints.md).

    Attributes:
        max_violation: largest :math:`\\max(g, 0)` over every point and every ``"limit"``
            constraint [m, rad, m/s or rad/s; 0 when every limit holds].
        min_clearance: least footprint-obstacle signed distance [m] over the points, None
            without obstacle constraints.
        max_obstacle_violation: largest :math:`\\max(g, 0)` of the obstacle constraints
            (clearance margin minus distance) [m]; 0 without obstacles.
    """

    max_violation: float
    min_clearance: float | None
    max_obstacle_violation: float = 0.0

    def satisfied(self, tol: float = 1e-6) -> bool:
        """Every limit and every clearance margin holds to ``tol``."""
        return self.max_violation <= tol and self.max_obstacle_violation <= tol


def check(constraints, Q, U) -> CheckResult:
    r"""Check constraints at the given points (pass a grid at least as fine as the RK4 grid,
    stage points included, as docs/constraints.md says).

    Returns:
        :class:`CheckResult` ``(max_violation, min_clearance, max_obstacle_violation)``.
    """
    Q, U = as_batch(Q, U)
    worst = {"limit": 0.0, "obstacle": 0.0}
    clear = None
    for con in constraints:
        if con.size:
            g = con.values(Q, U)
            top = float(np.max(g))
            if not math.isfinite(top):
                top = math.inf  # a NaN state is never "satisfied"
            worst[con.kind] = max(worst[con.kind], top)
        if con.kind == "obstacle":
            mc = con.min_clearance(Q)
            if mc is not None:
                clear = mc if clear is None else min(clear, mc)
    return CheckResult(worst["limit"], clear, worst["obstacle"])
