"""Results of the solver: small immutable values with the fields a user reads.

These are the contract between the solver (``endogenous/``) and the faces (``cli``, ``batch``,
``viz``): the faces only read these fields.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """A sampled motion: ``t`` [s] (N+1,), ``q`` (N+1, n) states, ``u`` (N+1, m) controls."""

    t: np.ndarray
    q: np.ndarray
    u: np.ndarray


@dataclass(frozen=True)
class ConstraintReport:
    """The dense constraint check of a plan (docs/constraints.md), after the last iterate.

    Checked on every RK4 stage point of the grid plus the final node, to ``1e-6`` [m or rad].

    Attributes:
        satisfied: every limit and every clearance margin holds to the tolerance.
        max_limit_violation: largest ``max(g, 0)`` of the joint/steering/velocity limits
            [rad, m/s or rad/s]; 0 when every limit holds (or there are none).
        min_clearance: least footprint-obstacle signed distance [m]; None without obstacles.
        violated: when not satisfied, the names of the most violated constraint functions
            with their largest violation, worst first (``"+v <= 0.3 [m/s] by 0.012"``);
            empty otherwise.
    """

    satisfied: bool
    max_limit_violation: float
    min_clearance: float | None
    violated: tuple[str, ...] = ()


@dataclass(frozen=True)
class PlanResult:
    """Outcome of :func:`nhplan.plan_motion`.

    Attributes:
        converged: ``error < tol`` was reached (and, with constraints, every constraint
            holds on the dense grid).
        iterations: number of continuation steps taken.
        jacobian_evaluations: number of endpoint+Jacobian evaluations (the cost measure).
        error: final ``||K(lam) - goal||``.
        lam: final coefficients, shape ``(s,)``.
        y: final output ``K(lam)``, shape ``(r,)``.
        goal: the desired output ``y_d``.
        error_history: ``||e||`` after each iteration, starting with the initial error.
        trajectory: the motion ``q(t)``, ``u(t)`` under the final ``lam``.
        inverse, mode: what was used (``"dc"``/``"pinv"``, ``"fixed"``/``"adaptive"``).
        reason: why the run stopped, in words (``"converged"``, ``"max_iterations (5000)"``,
            ``"singular Jacobian (sigma_min = 1.2e-13)"``, ...).
        condition_history: condition number of the dexterity matrix ``D`` at each iteration.
        damping: damping used (0 when none), per iteration where recorded.
        lam_history: coefficients per iteration, shape ``(iterations+1, s)``, when recorded.
        constraints: None for a plan without constraints, else the
            :class:`ConstraintReport` of the final trajectory (``converged`` then also
            requires ``constraints.satisfied``).
        seed: the :class:`~nhplan.routes.Route` the walk started from (``task.seed``), or
            None.
        integration: the :class:`~nhplan.endogenous.integration.IntegrationEstimate` of the
            grid the result was computed on (``converged`` then also requires
            ``error + integration.error_estimate <= tol``; docs/trust.md).
        basis: the :class:`~nhplan.endogenous.basis.Basis` ``lam`` is written in.
    """

    converged: bool
    iterations: int
    jacobian_evaluations: int
    error: float
    lam: np.ndarray
    y: np.ndarray
    goal: np.ndarray
    error_history: np.ndarray
    trajectory: Trajectory
    inverse: str
    mode: str
    reason: str
    condition_history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    damping: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lam_history: np.ndarray | None = None
    constraints: ConstraintReport | None = None
    seed: object | None = None
    integration: object | None = None
    basis: object | None = None


@dataclass(frozen=True)
class ImmobilizationResult:
    """Outcome of :func:`nhplan.immobilize`.

    Attributes:
        theta: the continuation parameter samples (time ``t`` [s] for a holonomic system).
        y: output at each sample, shape ``(len(theta), r)``.
        max_drift: ``max ||y(theta) - y(0)||``.
        lam: for an endogenous space, coefficients per sample, ``(len(theta), s)``;
            for a holonomic system, joint positions per sample ``(len(theta), n)``.
        trajectories: for an endogenous space, the motion ``q(t)`` under ``lam(theta)`` at a
            few samples (first, last and some between); for a holonomic system, one trajectory
            ``q(t)`` with ``u = q'(t)``.
        inverse: ``"dc"`` or ``"pinv"``.
        completed: the integration reached ``theta_end`` (``duration``); False when it
            stopped early (a singular configuration, a failed step), in which case the
            arrays hold the samples computed up to there (at least ``theta = 0``).
        reason: ``"completed"``, or why it stopped (``"singular Jacobian (sigma_min = ...)
            at theta = 0.83"``).
    """

    theta: np.ndarray
    y: np.ndarray
    max_drift: float
    lam: np.ndarray
    trajectories: tuple[Trajectory, ...]
    inverse: str
    theta_of_trajectories: np.ndarray = field(default_factory=lambda: np.zeros(0))
    completed: bool = True
    reason: str = "completed"
    #: an endogenous space's: the integration estimate of the last motion's grid
    #: (:class:`~nhplan.endogenous.integration.IntegrationEstimate`; docs/trust.md), and the
    #: basis its ``lam`` is written in
    integration: object | None = None
    basis: object | None = None
