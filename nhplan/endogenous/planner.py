r"""Motion planning in the endogenous configuration space by the continuation method.

The paper's Jacobian inverse kinematics (eq. (23), parametrised after eq. (43)): along a
curve :math:`\lambda_\theta` the error :math:`e = K(\lambda) - y_d` obeys
:math:`de/d\theta = -\gamma e`, i.e.

.. math:: \frac{d\lambda}{d\theta} = -\gamma\, J^{\#}(\lambda)\,(K(\lambda) - y_d),

with :math:`J^\#` the dynamically consistent inverse (``"dc"``, eq. (31)) or the
Moore-Penrose pseudoinverse (``"pinv"``, eq. (24)).

Two modes (the measurements behind the adaptive mode's design are in ``docs/solver-notes.md``):

* ``mode="fixed"`` (:func:`_fixed_step`) -- the paper's iteration, the Euler discretisation
  of this ODE with unit step and constant ``gamma``: :math:`\lambda \leftarrow \lambda - \gamma
  J^\# e`. The error contracts by about ``(1 - gamma)`` per step.
* ``mode="adaptive"`` (:func:`_adaptive_step`) -- the same direction field, but the step
  length is chosen per iteration: a Newton step (``gamma = 1``) inside a trust region on
  ``||dlam||``, with a backtracking line search on ``||e||``:
  :math:`\lambda \leftarrow \lambda - \alpha J^\# e`, ``alpha`` starting at
  ``min(1, Delta / ||J^# e||)`` and halved until the trial point is *acceptable*: its rollout,
  Jacobian and metric are finite, :math:`\|e_{new}\| \le (1 - 10^{-4}\alpha)\|e\|`
  (Armijo), and its Jacobian and metric are not singular (with ``damping > 0`` a singular
  trial point is accepted, the next step is damped). The trust radius ``Delta`` starts at
  ``trust_radius * max(1, ||lam0||)``, doubles after a step that reached it and gave at least
  half the decrease the linear model predicts, and becomes the accepted step's length after a
  backtrack. Every trial point is a full evaluation (the accepted one's Jacobian, metric and
  factorised inverse are reused) and is counted in ``jacobian_evaluations``.

The options (defaults and ranges) are :class:`~nhplan.endogenous.options.PlanOptions`.

Stops (``converged=False`` with a ``reason``) on: ``max_iterations``, ``time_limit_s``,
divergence (``||e||`` above ``divergence_factor`` times the initial error, or a non-finite
evaluation -- the last finite iterate is returned), a singular Jacobian or metric
(detected by the Cholesky factorizations or ``cond(D) > cond_limit``) unless ``damping > 0``,
in which case the damped (singularity-robust) step is taken and its damping recorded, and,
in adaptive mode, a failed line search (the reason counts the rejected trials by cause) or a
collapsed trust region. With obstacle constraints, a walk that stalls (no progress on
``||(K - y_d, sigma)||``) restarts from detours around the obstacle (:func:`_escape`,
:mod:`nhplan.constraints.escape`). Progress is reported only through
``callback(iteration, error)``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..constraints.escape import detour_targets, via_point
from ..exceptions import InputError, RolloutError
from .endpoint import EndogenousSpace
from .fixed_compiled import nonfinite_step_reason, plan_fixed_compiled
from .inverses import right_inverse
from .options import MODES, PlanOptions, with_overrides
from .results import ConstraintReport, PlanResult

__all__ = ["MODES", "PlanOptions", "plan_motion"]


def plan_motion(
    space: EndogenousSpace,
    lam0,
    goal,
    *,
    options: PlanOptions | None = None,
    callback=None,
    record_lam: bool = False,
    constraints=None,
    fixed_compiled: bool = True,
    **kwargs,
) -> PlanResult:
    r"""Steer ``K(lam)`` to ``goal`` by the continuation method (eq. (23)).

    Args:
        space: the endogenous configuration space.
        lam0: initial coefficients ``(s,)``.
        goal: desired output ``y_d``, ``(r,)``.
        options: a :class:`~nhplan.endogenous.options.PlanOptions`; or give its fields as
            keyword arguments (``inverse="dc"``, ``gamma=0.02``, ``tol=1e-4``,
            ``mode="fixed"``, ``max_iterations``, ``damping``, ``time_limit_s``,
            ``divergence_factor``, ``cond_limit``, ``trust_radius``, ``min_alpha``), which
            replace the fields of ``options`` (default ``PlanOptions()``):

            * ``inverse``: ``"dc"`` (eq. (31)) or ``"pinv"`` (eq. (24));
            * ``gamma``: step ``0 < gamma <= 1`` of the fixed mode (unused by the adaptive one);
            * ``tol``: stop when ``||K(lam) - goal|| < tol``;
            * ``mode``: ``"fixed"`` or ``"adaptive"`` (see the module docstring);
            * ``max_iterations``: at most this many continuation steps;
            * ``damping``: ``mu >= 0``; when ``> 0`` a singular step is taken with
              ``D + mu^2 I`` (and a singular metric ``R`` replaced by ``R + mu^2 I``) instead
              of stopping; the condition recorded for such a step is that of ``D + mu^2 I``;
            * ``time_limit_s``: wall-clock limit [s] of the run, or None;
            * ``divergence_factor``: stop when ``||e||`` exceeds this times the initial error;
            * ``cond_limit``: ``cond(D)`` above which a configuration counts as singular;
            * ``trust_radius``: adaptive mode: initial trust radius on ``||dlam||`` relative
              to ``max(1, ||lam0||)``;
            * ``min_alpha``: adaptive mode: the line search gives up below this fraction of
              the Newton step.
            * ``constraint_margin``, ``constraint_form``, ``constraint_windows``,
              ``constraint_escapes``: with constraints, see below.
        callback: ``callback(iteration, error)`` after each step.
        record_lam: keep ``lam`` of every iterate in ``lam_history``.
        constraints: a list of :class:`~nhplan.constraints.Constraint`
            (:class:`~nhplan.constraints.JointLimits`, ``VelocityLimits``, ``Obstacles``), or
            None. With constraints the task is extended by ``sigma = sqrt(2 z(T))``, ``z`` the
            augmented state of the constraints tightened by ``constraint_margin`` (README,
            "Constraints"; docs/constraints.md): the row is appended while ``sigma > 0``
            (``constraint_form="egalitarian"``) or corrected in the null space of ``J``
            (``"prioritarian"``), the line search / trust region works on
            ``||(K - y_d, sigma)||``, and the run converges when ``||K - y_d|| < tol`` and
            every (untightened) constraint holds to 1e-6 on every RK4 stage point and the
            final node. ``result.constraints`` is then a
            :class:`~nhplan.endogenous.results.ConstraintReport`. With obstacles and
            ``constraint_escapes > 0`` a walk whose ``||(K - y_d, sigma)||`` goes down by
            less than 1 % in 10 steps while ``sigma > 0``, or that stops unconverged, restarts
            from a path through a clear waypoint beside the deepest obstacle violation (each
            side, at most ``constraint_escapes`` restarts; :func:`_escape`); the result is
            then the chain of walks that led to it (one step per escape).
        fixed_compiled: ``mode="fixed"`` runs as one compiled loop
            (:mod:`~nhplan.endogenous.fixed_compiled`) when the space has the compiled forms,
            there is no damping and no constraint; False: always the Python loop (the
            reference).

    Returns:
        A :class:`~nhplan.endogenous.results.PlanResult`.

    Raises:
        InputError: on invalid arguments (lengths, non-finite values, names);
            :class:`~nhplan.exceptions.OptionError` for an option out of range and
            :class:`~nhplan.exceptions.RolloutError` when the rollout from ``lam0`` is not
            finite (both are InputErrors).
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
    opts = with_overrides(PlanOptions, "plan_motion", options, kwargs)
    cons = _check_constraints(constraints)
    if cons:
        _check_start(cons, space)
    elif opts.mode == "fixed" and fixed_compiled:
        # the whole iteration compiled when the space has the forms (else None: the loop below)
        fast = plan_fixed_compiled(space, lam, goal, opts, callback, record_lam)
        if fast is not None:
            return fast

    start = time.perf_counter()
    n_eval = 0

    def evaluate(x):
        nonlocal n_eval
        n_eval += 1
        if cons:
            return space.evaluate(
                x,
                jacobian=True,
                metric=opts.inverse == "dc",
                constraints=cons,
                margin=opts.constraint_margin,
                windows=min(opts.constraint_windows or space.steps, space.steps),
            )
        return space.evaluate(x, jacobian=True, metric=opts.inverse == "dc")

    def done(ev, err):
        # the task error below tolerance and, with constraints, the dense check
        if not cons:
            return err < opts.tol
        return _task_error(ev, goal) < opts.tol and _check(cons, ev).satisfied

    ev = evaluate(lam)
    if not ev.finite:
        raise RolloutError("plan_motion", "lam0")
    err = err0 = float(np.linalg.norm(_residual(ev, goal)))
    run = _Walk(lam, ev, err, 0, [_task_error(ev, goal) if cons else err], [], [],
                [lam.copy()] if record_lam else None)  # fmt: skip
    run.converged = done(ev, err)
    # with obstacles and escapes: a walk making no progress stops early (module constants)
    watch_stall = opts.constraint_escapes > 0 and any(c.kind == "obstacle" for c in cons or ())

    def walk(w: _Walk) -> None:
        """Continuation steps from ``w``'s iterate until it converges or stops (in place)."""
        lam, ev, err, iterations = w.lam, w.ev, w.err, w.iterations
        errors, conds, damps, lams = w.errors, w.conds, w.damps, w.lams
        reason = ""
        converged = w.converged
        merits = [err] if watch_stall else None
        # adaptive mode: trust radius on ||dlam|| (see the module docstring)
        radius = opts.trust_radius * max(1.0, float(np.linalg.norm(lam)))
        inv = None  # the inverse at the current point, when a trial already built it

        while not converged:
            if iterations >= opts.max_iterations:
                reason = f"max_iterations ({opts.max_iterations})"
                break
            if opts.time_limit_s is not None and time.perf_counter() - start > opts.time_limit_s:
                reason = f"time limit ({opts.time_limit_s:g} s)"
                break
            direction, cond, used_damping, reason = _direction(ev, goal, inv, opts)
            if reason:
                break
            conds.append(cond)
            damps.append(used_damping)
            if opts.mode == "fixed":
                new_lam, new_ev, new_err, reason = _fixed_step(evaluate, lam, direction, goal, opts)
                inv = None
            else:
                new_lam, new_ev, new_err, inv, radius, reason = _adaptive_step(
                    evaluate, lam, err, direction, goal, radius, opts
                )
            if reason:
                break

            lam, ev, err = new_lam, new_ev, new_err
            iterations += 1
            errors.append(_task_error(ev, goal) if cons else err)
            if lams is not None:
                lams.append(lam.copy())
            if callback is not None:
                callback(iterations, errors[-1])
            if done(ev, err):
                converged = True
                break
            if err > opts.divergence_factor * max(err0, opts.tol):
                reason = (
                    f"diverged (||e|| = {err:.3g} > {opts.divergence_factor:g} x initial "
                    f"{err0:.3g})"
                )
                break
            if merits is not None:
                merits.append(err)
                if _stalled(merits, ev):
                    # stop only where a detour exists; else walk on without the test
                    w.detours = detour_targets(cons, ev, opts.constraint_margin)
                    if w.detours:
                        reason = (
                            f"stalled (||(e, sigma)|| = {err:.3g}, down by less than "
                            f"{STALL_DECREASE:.0%} in {STALL_STEPS} steps)"
                        )
                        break
                    merits, w.detours = None, None
        w.lam, w.ev, w.err, w.iterations = lam, ev, err, iterations
        w.reason, w.converged = reason, converged

    walk(run)
    if watch_stall and not run.converged:

        def count():
            nonlocal n_eval
            n_eval += 1

        run = _escape(run, walk, done, evaluate, count, space, cons, goal, opts, callback, start)
    lam, ev, err, iterations = run.lam, run.ev, run.err, run.iterations
    errors, conds, damps, lams = run.errors, run.conds, run.damps, run.lams
    reason, converged = run.reason, run.converged

    report = None
    if cons:
        report = _check(cons, ev)
        err = _task_error(ev, goal)
        if not converged and not report.satisfied and err < opts.tol:
            reason = f"constraints violated ({reason})"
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
        inverse=opts.inverse,
        mode=opts.mode,
        reason=reason,
        condition_history=np.asarray(conds),
        damping=np.asarray(damps),
        lam_history=np.asarray(lams) if lams is not None else None,
        constraints=report,
    )


# -- constraints (issue 12; README "Constraints", docs/constraints.md) -------------------------
#: tolerance of the dense constraint check [m or rad] (SPEC sec. 7)
CHECK_TOL = 1e-6
#: a constrained walk whose ||(e, sigma)|| went down by less than STALL_DECREASE (relative)
#: over the last STALL_STEPS steps while sigma > 0 has stalled (then the detour escape)
STALL_STEPS = 10
STALL_DECREASE = 0.01


@dataclass
class _Walk:
    """One continuation walk's state and history (a restart copies its parent's history)."""

    lam: np.ndarray
    ev: object
    err: float
    iterations: int
    errors: list
    conds: list
    damps: list
    lams: list | None
    reason: str = ""
    converged: bool = False
    #: the detour waypoints at the iterate, when the stall test computed them
    detours: list | None = None

    def branch(self, lam, ev, err, task_err, cond) -> _Walk:
        """A walk from ``lam`` continuing this one's history by one step (the escape); the
        condition of a step this walk tried last and did not take is dropped."""
        k = self.iterations
        return _Walk(
            lam, ev, err, k + 1, [*self.errors, task_err], [*self.conds[:k], cond],
            [*self.damps[:k], 0.0], None if self.lams is None else [*self.lams, lam.copy()],
        )  # fmt: skip


def _stalled(merits, ev) -> bool:
    """No progress: ``sigma > 0`` and ``||(e, sigma)||`` down by less than
    :data:`STALL_DECREASE` over the last :data:`STALL_STEPS` steps."""
    if len(merits) <= STALL_STEPS or ev.z is None or not ev.z.any():
        return False
    return merits[-1] > (1.0 - STALL_DECREASE) * merits[-1 - STALL_STEPS]


def _escape(run, walk, done, evaluate, count, space, cons, goal, opts, callback, start):
    r"""Detour restarts after a stalled constrained walk (:mod:`nhplan.constraints.escape`):
    for each waypoint beside the deepest obstacle violation (both sides, the shorter detour
    first; then those of each failed restart, breadth first), at most
    ``opts.constraint_escapes`` of them: solve the task extended by the waypoint from the
    stalled coefficients, and walk again from there. Returns the first walk that converges,
    else the one with the least ``||(e, sigma)||`` (the stalled one when no restart is better).

    The returned walk's history is its own chain: the walks it continues, one step per escape
    (the jump to the detour start, its condition that of the extended dexterity matrix), then
    its own steps; restarts that led elsewhere count only in ``jacobian_evaluations``.
    """
    margin = opts.constraint_margin

    def targets(w):
        return w.detours if w.detours is not None else detour_targets(cons, w.ev, margin)

    best = run
    pending = [(run, d) for d in targets(run)]
    tried = 0
    while pending and tried < opts.constraint_escapes:
        if opts.time_limit_s is not None and time.perf_counter() - start > opts.time_limit_s:
            break
        parent, detour = pending.pop(0)
        if parent.iterations >= opts.max_iterations:
            continue
        tried += 1
        lam, cond = via_point(
            space, parent.lam, goal, detour, opts.inverse, opts.tol, opts.min_alpha, count
        )
        if lam is None:
            continue
        ev = evaluate(lam)
        if not ev.finite:
            continue
        err = float(np.linalg.norm(_residual(ev, goal)))
        child = parent.branch(lam, ev, err, _task_error(ev, goal), cond)
        if callback is not None:
            callback(child.iterations, child.errors[-1])
        child.converged = done(ev, err)
        walk(child)
        if child.converged:
            return child
        if child.err < best.err:
            best = child
        pending += [(child, d) for d in targets(child)]
    if tried:
        best.reason = f"{best.reason} (after {tried} detour restarts)"
    return best


def _check_constraints(constraints):
    """The constraint list (None when empty), each a :class:`~nhplan.constraints.Constraint`."""
    if constraints is None:
        return None
    from ..constraints.base import Constraint

    if isinstance(constraints, Constraint):
        constraints = [constraints]
    try:
        cons = list(constraints)
    except TypeError as exc:
        raise InputError(
            f"plan_motion: constraints: expected a list of constraints, found {constraints!r}"
        ) from exc
    for i, c in enumerate(cons):
        if not isinstance(c, Constraint):
            raise InputError(
                f"plan_motion: constraints[{i}]: expected a Constraint (JointLimits, "
                f"VelocityLimits, Obstacles), found {type(c).__name__}"
            )
    cons = [c for c in cons if c.size]
    return cons or None


def _check_start(cons, space) -> None:
    """A start outside a constraint no control can change (``g(q0, u = 0) > 0``: a joint
    limit, an obstacle) is refused: :class:`InputError` naming the constraints."""
    Q0 = space.q0[None, :]
    U0 = np.zeros((1, space.m))
    bad = []
    for c in cons:
        g = np.asarray(c.values(Q0, U0), dtype=float)[0]
        bad += [f"{name} (by {gi:.3g})" for name, gi in zip(c.names, g, strict=True)
                if not gi <= CHECK_TOL]  # fmt: skip
    if bad:
        raise InputError(
            f"plan_motion: q0: expected a start inside every constraint, found it outside "
            f"{', '.join(bad)}"
        )


def _check(cons, ev) -> ConstraintReport:
    """The dense check on every RK4 stage point and the final node (SPEC sec. 7)."""
    from ..constraints.base import check

    n, m = ev.q.shape[1], ev.u.shape[1]
    Q = np.vstack([ev.Q_stage.reshape(-1, n), ev.q[-1:]])
    U = np.vstack([ev.U_stage.reshape(-1, m), ev.u[-1:]])
    res = check(cons, Q, U)
    return ConstraintReport(
        satisfied=bool(res.satisfied(CHECK_TOL)),
        max_limit_violation=float(res.max_violation),
        min_clearance=None if res.min_clearance is None else float(res.min_clearance),
    )


def _sigma(ev):
    """``(sigma, dsigma/dlam)`` of the active windows (``z_j > 0``) of an evaluation with
    constraints: ``sigma_j = sqrt(2 z_j)``, ``(a,)`` and ``(a, s)``."""
    act = ev.z > 0.0
    sigma = np.sqrt(2.0 * ev.z[act])
    ds = None if ev.dz is None else ev.dz[act] / sigma[:, None]
    return sigma, ds


def _task_error(ev, goal) -> float:
    return float(np.linalg.norm(ev.y - goal))


def _residual(ev, goal):
    """The task error: ``K - y_d``, extended by ``sigma`` while it is positive (active set)."""
    e = ev.y - goal
    if ev.z is None or not ev.z.any():
        return e
    return np.concatenate([e, _sigma(ev)[0]])


def _task_jacobian(ev, opts: PlanOptions):
    """The Jacobian the inverse is built from: ``J``, or ``(J; dsigma)`` for the egalitarian
    form while ``sigma > 0``."""
    if ev.z is None or not ev.z.any() or opts.constraint_form == "prioritarian":
        return ev.J
    return np.vstack([ev.J, _sigma(ev)[1]])


def _prioritarian(ev, goal, inv, direction, opts: PlanOptions):
    r"""``J^#R e + N_R (j_sigma N_R)^#R (sigma - j_sigma J^#R e)``: the task step with the
    ``R``-least-norm null-space motion that corrects ``sigma`` to first order (second)."""
    if ev.z is None or not ev.z.any():
        return direction
    sigma, js = _sigma(ev)
    X = inv.solve_weight(ev.J.T)  # R^-1 J^T
    jn = js - (js @ X) @ inv.solve_D(ev.J)  # j_sigma N_R, (a, s)
    Rinv_jn = inv.solve_weight(jn.T)  # (s, a)
    M = jn @ Rinv_jn
    # least-squares (minimum-norm) solve: rows of j_sigma N_R may be dependent
    y = np.linalg.lstsq(M, sigma - js @ direction, rcond=1e-10)[0]
    x = Rinv_jn @ y
    return x - X @ inv.solve_D(ev.J @ x)  # N_R x


def _direction(ev, goal, inv, opts: PlanOptions):
    """``(J^# e, condition, damping used, stop reason)`` at the current point.

    ``inv`` is the inverse there when a trial step already built it (else None). A singular
    point is damped when ``opts.damping > 0``; otherwise (or when even the damped inverse is
    not usable) the reason is returned and the walk stops.
    """
    e = _residual(ev, goal)
    J = _task_jacobian(ev, opts)
    if inv is None:
        inv = right_inverse(J, opts.inverse, ev.R, cond_limit=opts.cond_limit)
    diag = inv.diagnostics
    used_damping = 0.0
    if diag.singular:
        if opts.damping > 0.0:
            inv = right_inverse(
                J, opts.inverse, ev.R, damping=opts.damping, cond_limit=opts.cond_limit
            )
            used_damping = opts.damping
        if not inv.usable:
            return None, 0.0, 0.0, diag.reason or "singular Jacobian"
    if J is ev.J and e.shape[0] > J.shape[0]:
        # prioritarian: the task step, then sigma in the null space of J
        direction = inv.apply(e[: J.shape[0]])
        direction = direction + _prioritarian(ev, goal, inv, direction, opts)
    else:
        direction = inv.apply(e)
    if used_damping:
        # condition of the matrix actually factorised, D + mu^2 I (finite)
        lam_d = np.clip(np.linalg.eigvalsh(inv.diagnostics.D), 0.0, None) + used_damping**2
        return direction, float(lam_d.max() / lam_d.min()), used_damping, ""
    return direction, diag.condition, used_damping, ""


def _fixed_step(evaluate, lam, direction, goal, opts: PlanOptions):
    """The paper's step ``lam - gamma J^# e``: ``(lam, evaluation, error, stop reason)``."""
    new_lam = lam - opts.gamma * direction
    new_ev = evaluate(new_lam)
    if not new_ev.finite:
        return None, None, None, nonfinite_step_reason(opts)
    return new_lam, new_ev, float(np.linalg.norm(_residual(new_ev, goal))), ""


def _adaptive_step(evaluate, lam, err, direction, goal, radius, opts: PlanOptions):
    """A Newton step in the trust region with backtracking (see the module docstring).

    Returns:
        ``(lam, evaluation, error, inverse at the new point, new radius, stop reason)``;
        the reason is ``""`` when a step was accepted.
    """
    norm_d = float(np.linalg.norm(direction))
    alpha = 1.0 if norm_d <= radius else radius / norm_d
    if not alpha >= opts.min_alpha:
        reason = (
            f"trust region collapsed (radius {radius:.3g} = {alpha:.3g} x the "
            f"Newton step {norm_d:.3g})"
        )
        return None, None, None, None, radius, reason
    rejections: dict[str, int] = {}
    while alpha >= opts.min_alpha:
        new_lam = lam - alpha * direction
        new_ev = evaluate(new_lam)
        why = ""
        if not new_ev.finite:
            why = "non-finite rollout"
        else:
            new_err = float(np.linalg.norm(_residual(new_ev, goal)))
            if not new_err <= (1.0 - 1e-4 * alpha) * err:
                why = "no decrease of ||e||"
            else:
                trial_inv = right_inverse(
                    _task_jacobian(new_ev, opts), opts.inverse, new_ev.R, cond_limit=opts.cond_limit
                )
                if not (trial_inv.diagnostics.singular and opts.damping == 0.0):
                    step = alpha * norm_d
                    if rejections:  # backtracked: the radius becomes the accepted step
                        radius = step
                    elif step >= 0.99 * radius and err - new_err >= 0.5 * alpha * err:
                        # the step reached the radius and gave at least half the decrease the
                        # linear model predicts (||e_new|| = (1 - alpha) ||e||): widen it
                        radius = 2.0 * radius
                    return new_lam, new_ev, new_err, trial_inv, radius, ""
                why = "singular Jacobian or metric"
        rejections[why] = rejections.get(why, 0) + 1
        alpha *= 0.5
    tried = ", ".join(f"{k} x{v}" for k, v in sorted(rejections.items()))
    reason = f"line search failed (every trial step rejected: {tried})"
    return None, None, None, None, radius, reason
