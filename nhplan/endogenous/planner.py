r"""Motion planning in the endogenous configuration space by the continuation method.

The paper's Jacobian inverse kinematics (eq. (23), parametrised after eq. (43)): along a
curve :math:`\lambda_\theta` the error :math:`e = K(\lambda) - y_d` obeys
:math:`de/d\theta = -\gamma e`, i.e.

.. math:: \frac{d\lambda}{d\theta} = -\gamma\, J^{\#}(\lambda)\,(K(\lambda) - y_d),

with :math:`J^\#` the dynamically consistent inverse (``"dc"``, eq. (31)) or the
Moore-Penrose pseudoinverse (``"pinv"``, eq. (24)).

Two modes:

* ``mode="fixed"`` -- the paper's iteration, the Euler discretisation of this ODE with unit
  step and constant ``gamma``: :math:`\lambda \leftarrow \lambda - \gamma J^\# e`. The error
  contracts by about ``(1 - gamma)`` per step (``gamma = 0.02``: ~500 steps per 1e-4).
* ``mode="adaptive"`` -- the same direction field, but the step length is chosen per
  iteration: a Newton step (``gamma = 1``, the largest Euler step of the ODE, exact for a
  linear ``K``) with a backtracking (Armijo) line search on ``||e||``:
  :math:`\lambda \leftarrow \lambda - \alpha J^\# e`, ``alpha`` halved from
  ``min(1, 2 alpha_prev)`` until :math:`\|e_{new}\| \le (1 - 10^{-4}\alpha)\|e\|`.
  It was chosen over an error-controlled integration of the theta-ODE by measurement on
  the paper's ball case (200 steps, both inverses): ``solve_ivp`` over ``theta in [0, 10.5]``
  (the error decays like :math:`e^{-\theta}` and 1e-4 needs :math:`\theta \approx 10.5`) used
  122-128 right-hand sides with RK45 (rtol 1e-3), 182-194 with DOP853 (rtol 1e-3) and 74-83
  with RK23 (rtol 1e-2, and the pinv run then missed the tolerance), each an endpoint +
  Jacobian + metric; the Newton walk with line search converges (quadratically near the
  goal) in 10-12 evaluations.
  Every trial point of the line search is a full evaluation (so the accepted one's
  Jacobian is reused) and is counted in ``jacobian_evaluations``.

Stops (``converged=False`` with a ``reason``) on: ``max_iterations``, ``time_limit_s``,
divergence (``||e||`` above ``divergence_factor`` times the initial error, or a non-finite
evaluation -- the last finite iterate is returned), a singular Jacobian or metric
(detected by the Cholesky factorizations or ``cond(D) > cond_limit``) unless ``damping > 0``,
in which case the damped (singularity-robust) step is taken and its damping recorded, and,
in adaptive mode, a failed line search. Progress is reported only through
``callback(iteration, error)``.
"""

from __future__ import annotations

import time

import numpy as np

from ..exceptions import InputError
from .endpoint import EndogenousSpace
from .inverses import DEFAULT_COND_LIMIT, INVERSES, right_inverse
from .results import PlanResult

MODES = ("fixed", "adaptive")


def _positive(name, value, allow_none=False):
    if value is None and allow_none:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"plan_motion: {name}: expected a number > 0, found {value!r}") from exc
    if not np.isfinite(v) or v <= 0.0:
        raise InputError(f"plan_motion: {name}: expected a finite number > 0, found {value!r}")
    return v


def plan_motion(
    space: EndogenousSpace,
    lam0,
    goal,
    inverse: str = "dc",
    gamma: float = 0.02,
    tol: float = 1e-4,
    mode: str = "fixed",
    max_iterations: int = 5000,
    damping: float = 0.0,
    time_limit_s: float | None = None,
    callback=None,
    record_lam: bool = False,
    divergence_factor: float = 1e3,
    cond_limit: float = DEFAULT_COND_LIMIT,
) -> PlanResult:
    r"""Steer ``K(lam)`` to ``goal`` by the continuation method (eq. (23)).

    Args:
        space: the endogenous configuration space.
        lam0: initial coefficients ``(s,)``.
        goal: desired output ``y_d``, ``(r,)``.
        inverse: ``"dc"`` (eq. (31)) or ``"pinv"`` (eq. (24)).
        gamma: step ``0 < gamma <= 1`` of the fixed mode (ignored by the adaptive mode).
        tol: stop when ``||K(lam) - goal|| < tol``.
        mode: ``"fixed"`` or ``"adaptive"`` (see the module docstring).
        max_iterations: at most this many continuation steps.
        damping: ``mu >= 0``; when ``> 0`` a singular step is taken with ``D + mu^2 I``
            (and a singular metric ``R`` replaced by ``R + mu^2 I``) instead of stopping; the
            condition recorded for such a step is that of ``D + mu^2 I``.
        time_limit_s: wall-clock limit [s] of the run, or None.
        callback: ``callback(iteration, error)`` after each step.
        record_lam: keep ``lam`` of every iterate in ``lam_history``.
        divergence_factor: stop when ``||e||`` exceeds this times the initial error.
        cond_limit: ``cond(D)`` above which a configuration counts as singular.

    Returns:
        A :class:`~nhplan.endogenous.results.PlanResult`.

    Raises:
        InputError: on invalid arguments (lengths, non-finite values, ranges, names).
    """
    if not isinstance(space, EndogenousSpace):
        raise InputError(
            f"plan_motion: space: expected an EndogenousSpace, found {type(space).__name__}"
        )
    lam = space.check_lam(lam0, "lam0")
    try:
        goal = np.asarray(goal, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"plan_motion: goal: expected {space.r} numbers, found {goal!r}") from exc
    if goal.shape != (space.r,) or not np.all(np.isfinite(goal)):
        raise InputError(
            f"plan_motion: goal: expected {space.r} finite numbers, found {goal.tolist()}"
        )
    if inverse not in INVERSES:
        raise InputError(
            f"plan_motion: inverse: expected one of {list(INVERSES)}, found {inverse!r}"
        )
    if mode not in MODES:
        raise InputError(f"plan_motion: mode: expected one of {list(MODES)}, found {mode!r}")
    gamma = _positive("gamma", gamma)
    if mode == "fixed" and gamma > 1.0:
        raise InputError(f"plan_motion: gamma: expected 0 < gamma <= 1, found {gamma!r}")
    tol = _positive("tol", tol)
    time_limit_s = _positive("time_limit_s", time_limit_s, allow_none=True)
    if (
        isinstance(max_iterations, bool)
        or not isinstance(max_iterations, (int, np.integer))
        or max_iterations < 0
    ):
        raise InputError(
            f"plan_motion: max_iterations: expected an integer >= 0, found {max_iterations!r}"
        )
    try:
        damping = float(damping or 0.0)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"plan_motion: damping: expected a number >= 0, found {damping!r}"
        ) from exc
    if not np.isfinite(damping) or damping < 0.0:
        raise InputError(f"plan_motion: damping: expected a finite number >= 0, found {damping!r}")

    need_R = inverse == "dc"
    start = time.perf_counter()
    n_eval = 0

    def evaluate(x):
        nonlocal n_eval
        n_eval += 1
        return space.evaluate(x, jacobian=True, metric=need_R)

    ev = evaluate(lam)
    if not ev.finite:
        raise InputError("plan_motion: lam0: the rollout from lam0 is not finite")
    err = float(np.linalg.norm(ev.y - goal))
    err0 = err
    errors = [err]
    conds: list[float] = []
    damps: list[float] = []
    lams = [lam.copy()] if record_lam else None
    reason = ""
    converged = err < tol
    iterations = 0
    alpha = 1.0

    while not converged:
        if iterations >= max_iterations:
            reason = f"max_iterations ({max_iterations})"
            break
        if time_limit_s is not None and time.perf_counter() - start > time_limit_s:
            reason = f"time limit ({time_limit_s:g} s)"
            break
        e = ev.y - goal
        inv = right_inverse(ev.J, inverse, ev.R, cond_limit=cond_limit)
        diag = inv.diagnostics
        used_damping = 0.0
        if diag.singular:
            if damping > 0.0:
                inv = right_inverse(ev.J, inverse, ev.R, damping=damping, cond_limit=cond_limit)
                used_damping = damping
            if not inv.usable:
                reason = diag.reason or "singular Jacobian"
                break
        direction = inv.apply(e)
        if used_damping:
            # condition of the matrix actually factorised, D + mu^2 I (finite)
            lam_d = np.clip(np.linalg.eigvalsh(inv.diagnostics.D), 0.0, None) + used_damping**2
            conds.append(float(lam_d.max() / lam_d.min()))
        else:
            conds.append(diag.condition)
        damps.append(used_damping)

        if mode == "fixed":
            new_lam = lam - gamma * direction
            new_ev = evaluate(new_lam)
            if not new_ev.finite:
                reason = "diverged (non-finite rollout)"
                break
            new_err = float(np.linalg.norm(new_ev.y - goal))
        else:
            alpha = min(1.0, 2.0 * alpha)
            accepted = False
            while alpha >= 1e-6:
                new_lam = lam - alpha * direction
                new_ev = evaluate(new_lam)
                if new_ev.finite:
                    new_err = float(np.linalg.norm(new_ev.y - goal))
                    if new_err <= (1.0 - 1e-4 * alpha) * err:
                        accepted = True
                        break
                alpha *= 0.5
            if not accepted:
                reason = "line search failed (no decrease of ||e|| along the step)"
                break

        lam, ev, err = new_lam, new_ev, new_err
        iterations += 1
        errors.append(err)
        if lams is not None:
            lams.append(lam.copy())
        if callback is not None:
            callback(iterations, err)
        if err < tol:
            converged = True
            break
        if err > divergence_factor * max(err0, tol):
            reason = f"diverged (||e|| = {err:.3g} > {divergence_factor:g} x initial {err0:.3g})"
            break

    if converged:
        reason = "converged"
    return PlanResult(
        converged=bool(converged),
        iterations=iterations,
        jacobian_evaluations=n_eval,
        error=err,
        lam=lam.copy(),
        y=ev.y.copy(),
        goal=goal.copy(),
        error_history=np.asarray(errors),
        trajectory=space.trajectory(ev),
        inverse=inverse,
        mode=mode,
        reason=reason,
        condition_history=np.asarray(conds),
        damping=np.asarray(damps),
        lam_history=np.asarray(lams) if lams is not None else None,
    )
