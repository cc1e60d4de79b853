r"""The constraint layer's common base: a driftless control system with output,

.. math::  \dot q = G(q) u, \qquad y = k(q),

whose kinetic energy comes from a Pinocchio model of the whole multibody.

A concrete system (one kind per file in this package) says how its state ``q`` and
control ``u`` map to Pinocchio's configuration and velocity:

* :meth:`pin_configuration` ``q -> q_pin`` (Pinocchio's ``nq`` vector),
* :meth:`pin_velocity_map` ``q -> V(q)`` of shape ``(nv, m)`` with ``v_pin = V(q) u``.

From these the base computes, once for all kinds, the non-holonomic inertia matrix of
eq. (10), :math:`F(q) = G^T M G` -- here in the form :math:`F(q) = V(q)^T M(q_{pin}) V(q)`,
which is the same thing written in Pinocchio's velocity coordinates, so that the kinetic
energy of the multibody moving with :math:`\dot q = G(q) u` is :math:`\tfrac12 u^T F(q) u`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..robot import Robot


class System(ABC):
    r"""A kinematic control system ``q' = G(q) u``, ``y = k(q)`` over a Pinocchio robot.

    Attributes:
        robot: the :class:`~nhplan.robot.Robot` (Pinocchio model, read-only) it was built from.
        kind: the system kind, as in SPEC (``"differential_drive"``, ``"rolling_ball"``, ...).
        n, m, r: state, control and output dimensions.
        state_names, control_names, output_names: labels with units, for plots and files.
        holonomic: True when ``G = I`` (manipulators); such systems also provide
            ``M``, ``M_dot`` and ``Jdot_qdot`` for the holonomic immobilization of eq. (41).
    """

    kind: str = ""
    holonomic: bool = False
    state_names: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()

    def __init__(self, robot: Robot):
        self.robot = robot

    # -- dimensions -------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return len(self.state_names)

    @property
    def m(self) -> int:
        return len(self.control_names)

    @property
    def r(self) -> int:
        return len(self.output_names)

    # -- kinematics: what every kind defines ------------------------------------------------
    @abstractmethod
    def G(self, q: np.ndarray) -> np.ndarray:
        """Control matrix ``G(q)``, shape ``(n, m)``; its columns span ``ker A(q)``."""

    @abstractmethod
    def dGu_dq(self, q: np.ndarray, u: np.ndarray) -> np.ndarray:
        r"""Exact :math:`\partial (G(q) u) / \partial q`, shape ``(n, n)`` (``A(t)`` of eq. (6))."""

    @abstractmethod
    def k(self, q: np.ndarray) -> np.ndarray:
        """Output function ``y = k(q)``, shape ``(r,)``."""

    @abstractmethod
    def C(self, q: np.ndarray) -> np.ndarray:
        r"""Output Jacobian :math:`\partial k / \partial q`, ``(r, n)``: ``C(t)`` of eq. (6)."""

    @abstractmethod
    def constraint_matrix(self, q: np.ndarray) -> np.ndarray:
        """Pfaffian constraints ``A(q)`` of eq. (1), shape ``(l, n)``, with ``A(q) G(q) = 0``."""

    # -- the map into Pinocchio -------------------------------------------------------------
    @abstractmethod
    def pin_configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration ``q_pin`` (length ``robot.model.nq``) of state ``q``."""

    @abstractmethod
    def pin_velocity_map(self, q: np.ndarray) -> np.ndarray:
        """``V(q)``, shape ``(robot.model.nv, m)``: Pinocchio velocity ``v_pin = V(q) u``."""

    # -- shared -----------------------------------------------------------------------------
    def f(self, q: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Velocity ``q' = G(q) u``."""
        return self.G(q) @ u

    def F(self, q: np.ndarray) -> np.ndarray:
        r"""Non-holonomic inertia matrix, eq. (10): :math:`F(q) = V^T M(q_{pin}) V`, ``(m, m)``."""
        V = self.pin_velocity_map(q)
        M = self.robot.mass_matrix(self.pin_configuration(q))
        F = V.T @ M @ V
        return 0.5 * (F + F.T)

    def numba_kernel(self):
        """``(kind_id, params)`` of :func:`nhplan.systems.kernels.kinematics` for the compiled
        rollout, or None when the kind has none (the solver then uses its NumPy path)."""
        return None

    def numba_metric_kernel(self):
        """``(kind_id, params)`` of :func:`nhplan.systems.kernels.inertia` computing ``F(q)``
        compiled, or None (the solver then uses ``F_batch``)."""
        return None

    def state_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` position limits of the states from the URDF; ``+-inf`` where the
        file sets none or the state is not a joint (the planner does not enforce them)."""
        return np.full(self.n, -np.inf), np.full(self.n, np.inf)

    def limit_violations(self, Q: np.ndarray, tol: float = 1e-9) -> list[str]:
        """Plain-language notes on where the states ``Q`` ``(N, n)`` leave the URDF's limits."""
        lo, hi = self.state_limits()
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        out = []
        for i, name in enumerate(self.state_names):
            qmin, qmax = float(np.min(Q[:, i])), float(np.max(Q[:, i]))
            if qmin < lo[i] - tol or qmax > hi[i] + tol:
                out.append(
                    f"{name} spans [{qmin:.4g}, {qmax:.4g}], outside the URDF limits "
                    f"[{lo[i]:.4g}, {hi[i]:.4g}]"
                )
        return out

    def kinetic_energy(self, q: np.ndarray, u: np.ndarray) -> float:
        """Kinetic energy ``1/2 u^T F(q) u`` [J]."""
        return 0.5 * float(u @ self.F(q) @ u)

    def describe(self) -> dict:
        """What the constraint layer derived, as plain data (for ``nhplan inspect``)."""
        return {
            "kind": self.kind,
            "n": self.n,
            "m": self.m,
            "r": self.r,
            "states": list(self.state_names),
            "controls": list(self.control_names),
            "outputs": list(self.output_names),
            "urdf": str(self.robot.path),
        }
