r"""The constraint layer's contract: a driftless control system with output,

.. math::  \dot q = G(q) u, \qquad y = k(q),

whose kinetic energy comes from a Pinocchio model of the whole multibody.

:class:`ControlSystem` is what the solver (:mod:`nhplan.endogenous`) needs of any system
(``n, m, r, holonomic, G, dGu_dq, k, C, F``), so that a plain object (the closed-form
references of the tests) can be planned on. :class:`System` is the base of the URDF kinds
(one kind per file in this package); it adds default hooks that the solver and the faces ask
instead of testing the kind's name:

* the compiled forms, :meth:`System.numba_kernel` / :meth:`System.numba_metric_kernel`
  (from :meth:`System.kinematics_kernel` / :meth:`System.metric_kernel`; None: NumPy path),
* :meth:`System.F_batch` (``F`` at many states), :meth:`System.state_limits`,
* for drawing: :meth:`System.planar_path`, :meth:`System.output_path`,
  :meth:`System.display_frame`, :attr:`System.rolling_markers`,
  :meth:`System.state_markers` (values worth a line in a state plot, e.g. the ball's north pole).

A concrete kind says how its state ``q`` and control ``u`` map to Pinocchio's configuration
and velocity:

* :meth:`System.pin_configuration` ``q -> q_pin`` (Pinocchio's ``nq`` vector),
* :meth:`System.pin_velocity_map` ``q -> V(q)`` of shape ``(nv, m)`` with ``v_pin = V(q) u``.

From these the base computes, once for all kinds, the non-holonomic inertia matrix of
eq. (10), :math:`F(q) = G^T M G` -- here in the form :math:`F(q) = V(q)^T M(q_{pin}) V(q)`,
which is the same thing written in Pinocchio's velocity coordinates, so that the kinetic
energy of the multibody moving with :math:`\dot q = G(q) u` is :math:`\tfrac12 u^T F(q) u`.
When Pinocchio's mass matrix is the same at every configuration the system can reach
(:meth:`System.detect_constant_M`, at load), ``M`` is cached and ``F`` is ``V^T M V`` with it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Protocol, runtime_checkable

import numpy as np

from ..exceptions import ConfigError
from ..robot import Robot
from . import kernels

#: states sampled (seeded, uniform in [-1, 1]) for the "is M constant" test of a system
_CONSTANT_M_SAMPLES, _CONSTANT_M_SEED = 8, 2024


@runtime_checkable
class ControlSystem(Protocol):
    """What :class:`~nhplan.endogenous.EndogenousSpace` needs of a system."""

    n: int
    m: int
    r: int
    holonomic: bool  # G = I; then also M, M_dot, J, Jdot_qdot (eq. (41))

    def G(self, q: np.ndarray) -> np.ndarray: ...

    def dGu_dq(self, q: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    def k(self, q: np.ndarray) -> np.ndarray: ...

    def C(self, q: np.ndarray) -> np.ndarray: ...

    def F(self, q: np.ndarray) -> np.ndarray: ...


def check_options(kind: str, options: dict, valid: tuple[str, ...], source: str) -> None:
    """Refuse unknown options (YAML ``robot:`` keys) of a system kind."""
    for key in options:
        if key not in valid:
            listed = ", ".join(valid) if valid else "none"
            raise ConfigError(
                f"robot.{key}",
                f"an option of system {kind!r} (valid: {listed})",
                key,
                source=source,
            )


def matrix_list(a: np.ndarray) -> list:
    """JSON-safe nested lists of floats."""
    return np.asarray(a, dtype=float).tolist()


class System(ABC):
    r"""A kinematic control system ``q' = G(q) u``, ``y = k(q)`` over a Pinocchio robot.

    Attributes:
        robot: the :class:`~nhplan.robot.Robot` (Pinocchio model, read-only) it was built from.
        kind: the system kind (``"differential_drive"``, ``"rolling_ball"``, ...; docs/schema.md).
        options: the YAML ``robot:`` keys the kind accepts.
        n, m, r: state, control and output dimensions.
        state_names, control_names, output_names: labels with units, for plots and files.
        holonomic: True when ``G = I`` (manipulators); such systems also provide
            ``M``, ``M_dot`` and ``Jdot_qdot`` for the holonomic immobilization of eq. (41).
        rolling_markers: draw markers on the body's sphere that roll with it (the ball).
    """

    kind: str = ""
    options: tuple[str, ...] = ()
    holonomic: bool = False
    rolling_markers: bool = False
    state_names: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    _M_const: np.ndarray | None = None
    _V: np.ndarray | None = None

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

    def pin_velocity_map(self, q: np.ndarray) -> np.ndarray:
        """``V(q)``, shape ``(robot.model.nv, m)``: Pinocchio velocity ``v_pin = V(q) u``.

        By default the constant map given to :meth:`set_constant_velocity_map`; kinds whose
        ``V`` depends on ``q`` override this."""
        if self._V is None:
            raise NotImplementedError(f"{type(self).__name__}: no velocity map V(q)")
        return np.array(self._V)

    def pin_velocity_map_batch(self, Q: np.ndarray) -> np.ndarray:
        """``V(q)`` at each row of ``Q``: ``(N, nv, m)`` (loop; kinds may vectorise)."""
        if self._V is not None:
            return np.broadcast_to(self._V, (np.shape(Q)[0], *self._V.shape))
        return np.array([self.pin_velocity_map(q) for q in Q])

    def set_constant_velocity_map(self, V: np.ndarray) -> None:
        """Declare ``V(q) = V`` for every ``q`` (read-only from here on)."""
        V = np.asarray(V, dtype=float)
        V.setflags(write=False)
        self._V = V

    # -- the inertia F = V^T M V of eq. (10) ------------------------------------------------
    def detect_constant_M(self) -> None:
        """Cache Pinocchio's ``M`` when it is the same at ``q = 0`` and at 8 seeded random
        states (:meth:`nhplan.robot.Robot.constant_mass_matrix`); kinds call it at load."""
        rng = np.random.default_rng(_CONSTANT_M_SEED)
        states = [np.zeros(self.n), *rng.uniform(-1.0, 1.0, size=(_CONSTANT_M_SAMPLES, self.n))]
        self._M_const = self.robot.constant_mass_matrix([self.pin_configuration(q) for q in states])

    @property
    def mass_matrix_is_constant(self) -> bool:
        """Whether ``M(q_pin(q))`` was found independent of ``q`` (then cached)."""
        return self._M_const is not None

    def F(self, q: np.ndarray) -> np.ndarray:
        r"""Non-holonomic inertia matrix, eq. (10): :math:`F(q) = V^T M(q_{pin}) V`, ``(m, m)``."""
        V = self.pin_velocity_map(q)
        if self._M_const is None:
            M = self.robot.mass_matrix(self.pin_configuration(q))
        else:
            M = self._M_const
        F = V.T @ M @ V
        return 0.5 * (F + F.T)

    def F_batch(self, Q: np.ndarray) -> np.ndarray:
        r"""``F(q)`` of eq. (10) at each row of ``Q`` ``(N, n)``: ``(N, m, m)``."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        if self._M_const is not None:
            V = self.pin_velocity_map_batch(Q)
            F = np.swapaxes(V, 1, 2) @ (self._M_const @ V)
        else:
            F = np.empty((Q.shape[0], self.m, self.m))
            for i, q in enumerate(Q):
                V = self.pin_velocity_map(q)
                F[i] = V.T @ self.robot.mass_matrix(self.pin_configuration(q)) @ V
        return 0.5 * (F + np.swapaxes(F, 1, 2))

    def kinetic_energy(self, q: np.ndarray, u: np.ndarray) -> float:
        """Kinetic energy ``1/2 u^T F(q) u`` [J]."""
        return 0.5 * float(u @ self.F(q) @ u)

    # -- compiled forms (nhplan.systems.kernels) --------------------------------------------
    def kinematics_kernel(self) -> tuple[int, np.ndarray] | None:
        """``(kernel id, params)`` of :func:`nhplan.systems.kernels.kinematics` computing this
        kind's ``G`` and ``dGu_dq``, or None (no compiled form)."""
        return None

    def metric_kernel(self) -> tuple[int, np.ndarray] | None:
        """``(kernel id, params)`` of :func:`nhplan.systems.kernels.inertia` computing ``F``,
        or None; asked only when ``M`` is constant."""
        return None

    def numba_kernel(self) -> tuple[int, np.ndarray] | None:
        """:meth:`kinematics_kernel` when numba is importable, else None (NumPy rollout)."""
        return self.kinematics_kernel() if kernels.AVAILABLE else None

    def numba_metric_kernel(self) -> tuple[int, np.ndarray] | None:
        """:meth:`metric_kernel` when numba is importable and ``M`` constant, else None (the
        solver then uses :meth:`F_batch`)."""
        if not kernels.AVAILABLE or self._M_const is None:
            return None
        return self.metric_kernel()

    def output_selection(self) -> np.ndarray | None:
        """State indices ``i`` with ``k(q) = q[i]`` when the output is a selection of the state
        (then ``C`` selects the same rows; the compiled fixed loop needs it), else None."""
        return None

    def tree_metric_kernel(self):
        """A :class:`~nhplan.systems.inertia_tree.TreeMetric` computing ``F`` when ``M``
        changes with ``q`` (car, mobile manipulator), or None; see :meth:`numba_tree_metric`."""
        return None

    def numba_tree_metric(self):
        """:meth:`tree_metric_kernel` when numba is importable and the compiled ``F`` agrees
        with :meth:`F` at seeded states (checked once); else None (the solver then uses
        :meth:`numba_metric_kernel` or :meth:`F_batch`)."""
        if not kernels.AVAILABLE:
            return None
        if not hasattr(self, "_tree_metric"):
            tm = self.tree_metric_kernel()
            self._tree_metric = tm if tm is not None and tm.agrees_with(self) else None
        return self._tree_metric

    # -- limits -----------------------------------------------------------------------------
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

    # -- drawing (nhplan.viz asks these) ----------------------------------------------------
    def state_markers(self) -> dict[int, list[tuple[float, str]]]:
        """Values worth a line in a state's plot, ``{state index: [(value, label), ...]}``
        (e.g. the ball's north pole ``q4 = 0``); none by default."""
        return {}

    def planar_path(self, Q: np.ndarray) -> np.ndarray:
        """``(N, 2)``: the path drawn in the plane along states ``Q`` -- the base ``(x, y)``."""
        return np.atleast_2d(np.asarray(Q, dtype=float))[:, :2]

    def output_path(self, Q: np.ndarray) -> np.ndarray | None:
        """``(N, 2)``: a second path to draw (an output frame apart from the base), or None."""
        return None

    def output_xy(self, Q: np.ndarray) -> np.ndarray:
        """``(N, 2)``: the first two outputs ``k(q)[:2]`` along states ``Q``."""
        return np.array([np.asarray(self.k(q), dtype=float)[:2] for q in np.atleast_2d(Q)])

    def display_frame(self) -> tuple[str, int]:
        """What the animation follows: ``("joint", 1)`` for a mobile root, else
        ``("frame", id)`` (by default Pinocchio's last frame)."""
        model = self.robot.model
        if self.robot.root != "fixed" and model.njoints > 1:
            return "joint", 1
        return "frame", model.nframes - 1

    # -- report -----------------------------------------------------------------------------
    def describe(self, q0: np.ndarray | None = None) -> dict:
        """What the constraint layer derived, as plain data (for ``nhplan inspect``); kinds
        add their geometry, then :meth:`describe_at` ``q0`` (default zeros)."""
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

    def describe_at(self, q0: np.ndarray, output: bool = False) -> dict:
        """The tail of :meth:`describe`: whether ``M`` is constant, ``q0``, (``y0 = k(q0)``
        when ``output``), ``G(q0)`` and ``F(q0)``."""
        out = {"mass_matrix_constant": self.mass_matrix_is_constant, "q0": matrix_list(q0)}
        if output:
            out["y0"] = matrix_list(self.k(q0))
        out.update(G=matrix_list(self.G(q0)), F=matrix_list(self.F(q0)))
        return out

    def _q0(self, q0) -> np.ndarray:
        return np.zeros(self.n) if q0 is None else np.asarray(q0, dtype=float)
