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
  linear ``K``) inside a trust region, with a backtracking line search on ``||e||``:
  :math:`\lambda \leftarrow \lambda - \alpha J^\# e`, ``alpha`` starting at
  ``min(1, Delta / ||J^# e||)`` and halved until the trial point is *acceptable*: its rollout,
  Jacobian and metric are finite, :math:`\|e_{new}\| \le (1 - 10^{-4}\alpha)\|e\|`
  (Armijo), and its Jacobian and metric are not singular (the factorizations of
  :mod:`~nhplan.endogenous.inverses` succeed and ``cond(D) <= cond_limit``; with
  ``damping > 0`` a singular trial point is accepted, the next step is damped). The trust
  radius ``Delta`` on ``||dlam||`` starts at ``trust_radius * max(1, ||lam0||)`` (relative to
  the size of the coefficients), doubles after a step that reached it and gave at least half
  the decrease the linear model predicts (``||e_new|| = (1 - alpha) ||e||``), and becomes the
  accepted step's length after a backtrack. Why the trust region: on the car
  (``configs/car_parallel_park.yaml``) the first DC Newton step is 146 times ``||lam0||``
  and drives the steering angle through ``pi/2`` (21 rad at ``alpha = 1``); before the car
  returned NaN outside ``|delta| < pi/2`` such trial points were accepted and the walk
  stalled at ``cond(D) = 1.9e12``. Now a trial outside the domain is rejected as non-finite,
  and the region saves the trials that would be: 200 steps, DC converges in 82 iterations and
  100 evaluations with it (error 7e-7, ``|delta| <= 1.566``), 107 and 125 without; the
  paper's ball case takes 12 (DC) and 7 (pinv) evaluations.
  It was chosen over an error-controlled integration of the theta-ODE by measurement on
  the paper's ball case (200 steps, both inverses): ``solve_ivp`` over ``theta in [0, 10.5]``
  (the error decays like :math:`e^{-\theta}` and 1e-4 needs :math:`\theta \approx 10.5`) used
  122-128 right-hand sides with RK45 (rtol 1e-3), 182-194 with DOP853 (rtol 1e-3) and 74-83
  with RK23 (rtol 1e-2, and the pinv run then missed the tolerance), each an endpoint +
  Jacobian + metric; the Newton walk converges (quadratically near the goal) in 7-12
  evaluations.
  Every trial point of the line search is a full evaluation (so the accepted one's
  Jacobian, metric and factorised inverse are reused) and is counted in
  ``jacobian_evaluations``.

Stops (``converged=False`` with a ``reason``) on: ``max_iterations``, ``time_limit_s``,
divergence (``||e||`` above ``divergence_factor`` times the initial error, or a non-finite
evaluation -- the last finite iterate is returned), a singular Jacobian or metric
(detected by the Cholesky factorizations or ``cond(D) > cond_limit``) unless ``damping > 0``,
in which case the damped (singularity-robust) step is taken and its damping recorded, and,
in adaptive mode, a failed line search (the reason counts the rejected trials by cause) or a
collapsed trust region. Progress is reported only through
``callback(iteration, error)``.
"""

from __future__ import annotations

import time

import numpy as np

from ..exceptions import InputError
from .endpoint import EndogenousSpace, check_positive
from .inverses import DEFAULT_COND_LIMIT, INVERSES, right_inverse
from .results import PlanResult

MODES = ("fixed", "adaptive")


def _positive(name, value, allow_none=False):
    return check_positive("plan_motion", name, value, allow_none)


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
    trust_radius: float = 1.0,
    min_alpha: float = 1e-6,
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
        trust_radius: adaptive mode: initial trust radius on ``||dlam||`` relative to
            ``max(1, ||lam0||)``.
        min_alpha: adaptive mode: the line search gives up below this fraction of the
            Newton step.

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
    trust_radius = _positive("trust_radius", trust_radius)
    min_alpha = _positive("min_alpha", min_alpha)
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
    # adaptive mode: trust radius on ||dlam|| (see the module docstring)
    radius = trust_radius * max(1.0, float(np.linalg.norm(lam)))
    inv = None  # the inverse at the current point, when a trial already built it
    rejections: dict[str, int] = {}

    while not converged:
        if iterations >= max_iterations:
            reason = f"max_iterations ({max_iterations})"
            break
        if time_limit_s is not None and time.perf_counter() - start > time_limit_s:
            reason = f"time limit ({time_limit_s:g} s)"
            break
        e = ev.y - goal
        if inv is None:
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
        inv = None

        if mode == "fixed":
            new_lam = lam - gamma * direction
            new_ev = evaluate(new_lam)
            if not new_ev.finite:
                reason = "diverged (non-finite rollout)"
                break
            new_err = float(np.linalg.norm(new_ev.y - goal))
        else:
            norm_d = float(np.linalg.norm(direction))
            alpha = 1.0 if norm_d <= radius else radius / norm_d
            accepted = False
            if not alpha >= min_alpha:
                reason = (
                    f"trust region collapsed (radius {radius:.3g} = {alpha:.3g} x the "
                    f"Newton step {norm_d:.3g})"
                )
                break
            while alpha >= min_alpha:
                new_lam = lam - alpha * direction
                new_ev = evaluate(new_lam)
                why = ""
                if not new_ev.finite:
                    why = "non-finite rollout"
                else:
                    new_err = float(np.linalg.norm(new_ev.y - goal))
                    if not new_err <= (1.0 - 1e-4 * alpha) * err:
                        why = "no decrease of ||e||"
                    else:
                        trial_inv = right_inverse(
                            new_ev.J, inverse, new_ev.R, cond_limit=cond_limit
                        )
                        if trial_inv.diagnostics.singular and damping == 0.0:
                            why = "singular Jacobian or metric"
                        else:
                            inv = trial_inv
                            accepted = True
                            break
                rejections[why] = rejections.get(why, 0) + 1
                alpha *= 0.5
            if not accepted:
                tried = ", ".join(f"{k} x{v}" for k, v in sorted(rejections.items()))
                reason = f"line search failed (every trial step rejected: {tried})"
                break
            step = alpha * norm_d
            if rejections:  # backtracked: the radius becomes the step that was accepted
                radius = step
            elif step >= 0.99 * radius and err - new_err >= 0.5 * alpha * err:
                # the step reached the radius and gave at least half the decrease the linear
                # model predicts (||e_new|| = (1 - alpha) ||e||): widen the region
                radius = 2.0 * radius
            rejections.clear()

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
