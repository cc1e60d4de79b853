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

Stops (``converged=False`` with a ``reason``, worded by :mod:`nhplan.endogenous.reasons`) on:
``max_iterations``, ``time_limit_s``, divergence (``||e||`` above ``divergence_factor`` times
the initial error, or a non-finite evaluation -- the last finite iterate is returned), a
singular Jacobian or metric (detected by the Cholesky factorizations or
``cond(D) > cond_limit``) unless ``damping > 0``, in which case the damped
(singularity-robust) step is taken and its damping recorded, and, in adaptive mode, a failed
line search (the reason counts the rejected trials by cause) or a collapsed trust region.
With obstacle constraints, a walk that stalls (no progress on ``||(K - y_d, sigma)||``)
restarts from detours around the obstacle (:meth:`Continuation.escape`,
:mod:`nhplan.endogenous.escape`). Progress is reported only through
``callback(iteration, error)``.

The shape of the code: :func:`plan_motion` checks its arguments and either runs the compiled
fixed loop (:mod:`nhplan.endogenous.fixed_compiled`, when it :func:`covers
<nhplan.endogenous.fixed_compiled.covers>` the run) or builds a :class:`Continuation` -- the
run as an object holding the space, goal, options, constraints, clock and evaluation counter
-- and calls its named steps: :meth:`~Continuation.begin`, :meth:`~Continuation.walk` (each
step: the budget, :func:`_direction`, the mode's step, :meth:`~Continuation._advance`),
:meth:`~Continuation.escape` and :meth:`~Continuation.result`. A walk's state and history is
a :class:`_Walk`. The task, ``K - y_d`` extended by the constraints' ``sigma``, and its
checks are :mod:`nhplan.endogenous.task`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..exceptions import InputError, RolloutError
from . import reasons
from .endpoint import EndogenousSpace, Evaluation
from .escape import detour_targets, via_point
from .fixed_compiled import covers, plan_fixed_compiled
from .inverses import right_inverse
from .options import MODES, PlanOptions, with_overrides
from .results import PlanResult
from .task import (
    binding_limits,
    check_constraints,
    check_start,
    dense_check,
    prioritarian,
    residual,
    task_error,
    task_jacobian,
)
from .trust import trusted

__all__ = ["MODES", "Continuation", "PlanOptions", "plan_motion"]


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
            side, at most ``constraint_escapes`` restarts; :meth:`Continuation.escape`); the
            result is then the chain of walks that led to it (one step per escape).
        fixed_compiled: ``mode="fixed"`` runs as one compiled loop
            (:mod:`~nhplan.endogenous.fixed_compiled`) when the space has the compiled forms
            (:func:`~nhplan.endogenous.fixed_compiled.covers`), there is no damping and no
            constraint; False: always the Python loop (the reference).

    Returns:
        A :class:`~nhplan.endogenous.results.PlanResult` with its grid's
        :class:`~nhplan.endogenous.integration.IntegrationEstimate` (``integration``): the
        walk's result is converged only when ``error + integration.error_estimate <= tol``
        and, with constraints, they hold on a finer grid too (docs/trust.md). A walk converged
        on its grid but not trusted goes on on the same grid to a tighter tolerance where the
        grid resolves the motion, or, with ``max_steps``, on doubled grids up to that many
        steps (``trajectory`` is then on the last grid); else it is returned not converged,
        its ``reason`` saying so.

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
    start = time.perf_counter()
    lam = space.check_lam(lam0, "lam0")
    goal = _check_goal(space, goal)
    opts = with_overrides(PlanOptions, "plan_motion", options, kwargs)
    cons = check_constraints(constraints)

    def solve(sp, lam, o, done=0):
        """The walk from ``lam`` on ``sp`` (its iterations counted on from ``done``)."""
        report = callback
        if callback is not None and done:

            def report(iteration, error):
                callback(done + iteration, error)

        if cons:
            check_start(cons, sp)
        elif fixed_compiled and covers(sp, o):
            # the whole iteration compiled (mode="fixed", no damping, the space's compiled form)
            return plan_fixed_compiled(sp, lam, goal, o, report, record_lam)
        return Continuation(sp, goal, o, cons, report, record_lam).solve(lam)

    # the walk, then the verdict with its grid's integration error (docs/trust.md)
    return trusted(solve(space, lam, opts), space, goal, opts, cons, solve, start)


def _check_goal(space: EndogenousSpace, goal) -> np.ndarray:
    """``goal`` as ``r`` finite floats, else :class:`InputError`."""
    try:
        goal = np.asarray(goal, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"plan_motion: goal: expected {space.r} numbers, found {goal!r}") from exc
    if goal.shape != (space.r,) or not np.all(np.isfinite(goal)):
        raise InputError(
            f"plan_motion: goal: expected {space.r} finite numbers, found {goal.tolist()}"
        )
    return goal


#: a constrained walk whose ||(e, sigma)|| went down by less than STALL_DECREASE (relative)
#: over the last STALL_STEPS steps while sigma > 0 has stalled (then the detour escape)
STALL_STEPS = 10
STALL_DECREASE = 0.01


@dataclass
class _Walk:
    """One continuation walk's state and history (a restart copies its parent's history)."""

    lam: np.ndarray
    ev: Evaluation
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
    #: ``||(e, sigma)||`` of this walk's steps while the stall test watches it, else None
    merits: list | None = None

    def branch(self, lam, ev, err, task_err, cond) -> _Walk:
        """A walk from ``lam`` continuing this one's history by one step (the escape); the
        condition of a step this walk tried last and did not take is dropped."""
        k = self.iterations
        return _Walk(
            lam, ev, err, k + 1, [*self.errors, task_err], [*self.conds[:k], cond],
            [*self.damps[:k], 0.0], None if self.lams is None else [*self.lams, lam.copy()],
        )  # fmt: skip


class Continuation:
    r"""One run of the continuation method: the problem, its budget and its counters.

    :func:`plan_motion` checks the arguments, builds one and calls :meth:`solve`, which is
    its named steps: :meth:`begin` (the start point), :meth:`walk` (continuation steps until
    a stop), :meth:`escape` (detour restarts after a stalled constrained walk) and
    :meth:`result` (the :class:`~nhplan.endogenous.results.PlanResult`). Each walk step is
    :meth:`_budget_spent`, :func:`_direction`, :meth:`_step` and :meth:`_advance`.

    Args:
        space: the endogenous configuration space.
        goal: desired output ``y_d`` ``(r,)`` (checked).
        opts: the :class:`~nhplan.endogenous.options.PlanOptions`.
        constraints: the non-empty constraint list, or None.
        callback: ``callback(iteration, error)`` after each step, or None.
        record_lam: keep ``lam`` of every iterate.

    Attributes:
        start: :func:`time.perf_counter` when the run began [s] (the ``time_limit_s`` clock).
        evaluations: evaluations of the rollout and its derivatives so far (the result's
            ``jacobian_evaluations``; the detour solves count theirs by :meth:`count`).
        err0: ``||(e, sigma)||`` at the start point (the divergence test's reference).
    """

    def __init__(self, space, goal, opts: PlanOptions, constraints=None, callback=None,
                 record_lam: bool = False):  # fmt: skip
        self.space, self.goal, self.opts = space, goal, opts
        self.constraints, self.callback, self.record_lam = constraints, callback, record_lam
        self.start = time.perf_counter()
        self.evaluations = 0
        self.err0 = float("nan")
        # with obstacles and escapes: a walk making no progress stops early (STALL_*)
        self.watch_stall = opts.constraint_escapes > 0 and any(
            c.kind == "obstacle" for c in constraints or ()
        )

    # -- the pieces every step uses ---------------------------------------------------------
    def count(self) -> None:
        """Count one evaluation made elsewhere (the detour solve of
        :func:`~nhplan.endogenous.escape.via_point`)."""
        self.evaluations += 1

    def evaluate(self, lam) -> Evaluation:
        """The evaluation at ``lam`` the walk needs (Jacobian, metric for DC, constraints),
        counted."""
        self.evaluations += 1
        opts, space = self.opts, self.space
        if self.constraints:
            return space.evaluate(
                lam,
                jacobian=True,
                metric=opts.inverse == "dc",
                constraints=self.constraints,
                margin=opts.constraint_margin,
                windows=min(opts.constraint_windows or space.steps, space.steps),
            )
        return space.evaluate(lam, jacobian=True, metric=opts.inverse == "dc")

    def done(self, ev: Evaluation, err: float) -> bool:
        """Converged: the task error below ``tol`` and, with constraints, the dense check."""
        if not self.constraints:
            return err < self.opts.tol
        return (
            task_error(ev, self.goal) < self.opts.tol
            and dense_check(self.constraints, ev).satisfied
        )

    def out_of_time(self) -> bool:
        """The run has a ``time_limit_s`` and has spent it."""
        limit = self.opts.time_limit_s
        return limit is not None and time.perf_counter() - self.start > limit

    def _history_error(self, ev: Evaluation, err: float) -> float:
        """The error recorded per iterate: the task error (without ``sigma``)."""
        return task_error(ev, self.goal) if self.constraints else err

    # -- the named steps --------------------------------------------------------------------
    def solve(self, lam0) -> PlanResult:
        """The whole run from the checked coefficients ``lam0``."""
        run = self.begin(lam0)
        self.walk(run)
        if self.watch_stall and not run.converged:
            run = self.escape(run)
        return self.result(run)

    def begin(self, lam0) -> _Walk:
        """The walk at the start point (evaluated; :class:`RolloutError` when not finite)."""
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is refused just below
            ev = self.evaluate(lam0)
            finite = ev.finite
            err = float(np.linalg.norm(residual(ev, self.goal))) if finite else np.inf
        if not np.isfinite(err):  # also an output so far out that its distance overflows
            raise RolloutError("plan_motion", "lam0")
        self.err0 = err
        lams = [lam0.copy()] if self.record_lam else None
        run = _Walk(lam0, ev, err, 0, [self._history_error(ev, err)], [], [], lams)
        run.converged = self.done(ev, err)
        return run

    def walk(self, w: _Walk) -> None:
        """Continuation steps from ``w``'s iterate until it converges or stops (in place)."""
        opts = self.opts
        w.merits = [w.err] if self.watch_stall else None
        # adaptive mode: trust radius on ||dlam|| (see the module docstring)
        radius = opts.trust_radius * max(1.0, float(np.linalg.norm(w.lam)))
        inv = None  # the inverse at the current point, when a trial already built it
        reason = ""
        while not w.converged:
            reason = self._budget_spent(w)
            if reason:
                break
            direction, cond, used_damping, reason = _direction(w.ev, self.goal, inv, opts)
            if reason:
                break
            w.conds.append(cond)
            w.damps.append(used_damping)
            lam, ev, err, inv, radius, reason = self._step(w, direction, radius)
            if reason:
                break
            reason = self._advance(w, lam, ev, err)
            if reason:
                break
        w.reason = reason

    def _budget_spent(self, w: _Walk) -> str:
        """The stop reason when the iteration or time budget is spent, else ``""``."""
        if w.iterations >= self.opts.max_iterations:
            return reasons.max_iterations(self.opts)
        if self.out_of_time():
            return reasons.time_limit(self.opts)
        return ""

    def _step(self, w: _Walk, direction, radius):
        """The next iterate along ``direction`` by the mode's step: ``(lam, evaluation,
        error, inverse there or None, radius, stop reason)``."""
        if self.opts.mode == "fixed":
            lam, ev, err, reason = _fixed_step(
                self.evaluate, w.lam, direction, self.goal, self.opts
            )
            return lam, ev, err, None, radius, reason
        return _adaptive_step(self.evaluate, w.lam, w.err, direction, self.goal, radius, self.opts)

    def _advance(self, w: _Walk, lam, ev: Evaluation, err: float) -> str:
        """Move ``w`` to the accepted iterate, record it, and test it: converged (sets
        ``w.converged``), diverged or stalled give the stop reason, else ``""``."""
        opts = self.opts
        w.lam, w.ev, w.err = lam, ev, err
        w.iterations += 1
        w.errors.append(self._history_error(ev, err))
        if w.lams is not None:
            w.lams.append(lam.copy())
        if self.callback is not None:
            self.callback(w.iterations, w.errors[-1])
        if self.done(ev, err):
            w.converged = True
            return ""
        if err > opts.divergence_factor * max(self.err0, opts.tol):
            return reasons.diverged(opts, err, self.err0)
        if w.merits is not None:
            w.merits.append(err)
            if _stalled(w.merits, ev):
                # stop only where a detour exists; else walk on without the test
                w.detours = detour_targets(self.constraints, ev, opts.constraint_margin)
                if w.detours:
                    return reasons.stalled(err, STALL_DECREASE, STALL_STEPS)
                w.merits, w.detours = None, None
        return ""

    def escape(self, run: _Walk) -> _Walk:
        r"""Detour restarts after a stalled constrained walk (:mod:`nhplan.endogenous.escape`):
        for each waypoint beside the deepest obstacle violation (both sides, the shorter
        detour first; then those of each failed restart, breadth first), at most
        ``constraint_escapes`` of them: solve the task extended by the waypoint from the
        stalled coefficients, and walk again from there. Returns the first walk that
        converges, else the one with the least ``||(e, sigma)||`` (the stalled one when no
        restart is better).

        The returned walk's history is its own chain: the walks it continues, one step per
        escape (the jump to the detour start, its condition that of the extended dexterity
        matrix), then its own steps; restarts that led elsewhere count only in
        ``jacobian_evaluations``.
        """
        opts = self.opts
        best = run
        pending = [(run, d) for d in self._detours(run)]
        tried = 0
        while pending and tried < opts.constraint_escapes:
            if self.out_of_time():
                break
            parent, detour = pending.pop(0)
            if parent.iterations >= opts.max_iterations:
                continue
            tried += 1
            child = self._restart(parent, detour)
            if child is None:
                continue
            self.walk(child)
            if child.converged:
                return child
            if child.err < best.err:
                best = child
            pending += [(child, d) for d in self._detours(child)]
        if tried:
            best.reason = reasons.after_escapes(best.reason, tried)
        return best

    def _detours(self, w: _Walk) -> list:
        """The detour waypoints at ``w``'s iterate (those of its stall test, when it ran)."""
        if w.detours is not None:
            return w.detours
        return detour_targets(self.constraints, w.ev, self.opts.constraint_margin)

    def _restart(self, parent: _Walk, detour) -> _Walk | None:
        """The walk from the start on ``detour``'s side (:func:`via_point`), one step after
        ``parent``; None when the waypoint solve or its evaluation fails."""
        opts, goal = self.opts, self.goal
        lam, cond = via_point(
            self.space, parent.lam, goal, detour, opts.inverse, opts.tol, opts.min_alpha, self
        )
        if lam is None:
            return None
        ev = self.evaluate(lam)
        if not ev.finite:
            return None
        err = float(np.linalg.norm(residual(ev, goal)))
        child = parent.branch(lam, ev, err, task_error(ev, goal), cond)
        if self.callback is not None:
            self.callback(child.iterations, child.errors[-1])
        child.converged = self.done(ev, err)
        return child

    def result(self, run: _Walk) -> PlanResult:
        """The :class:`~nhplan.endogenous.results.PlanResult` of the walk ``run``; with
        constraints, the dense check's report."""
        opts, goal, ev = self.opts, self.goal, run.ev
        err, reason, report = run.err, run.reason, None
        if self.constraints:
            report = dense_check(self.constraints, ev)
            err = task_error(ev, goal)
            if not run.converged and not report.satisfied and err < opts.tol:
                reason = reasons.constraints_violated(reason, report.violated)
            elif not run.converged and report.satisfied:
                bound = binding_limits(self.constraints, ev, opts.constraint_margin)
                reason = reasons.at_limits(reason, bound)
        if run.converged:
            reason = reasons.CONVERGED
        return PlanResult(
            converged=bool(run.converged),
            iterations=run.iterations,
            jacobian_evaluations=self.evaluations,
            error=err,
            lam=run.lam.copy(),
            y=ev.y.copy(),
            goal=goal.copy(),
            error_history=np.asarray(run.errors),
            trajectory=self.space.trajectory(ev),
            inverse=opts.inverse,
            mode=opts.mode,
            reason=reason,
            condition_history=np.asarray(run.conds),
            damping=np.asarray(run.damps),
            lam_history=np.asarray(run.lams) if run.lams is not None else None,
            constraints=report,
        )


def _stalled(merits, ev) -> bool:
    """No progress: ``sigma > 0`` and ``||(e, sigma)||`` down by less than
    :data:`STALL_DECREASE` over the last :data:`STALL_STEPS` steps."""
    if len(merits) <= STALL_STEPS or ev.z is None or not ev.z.any():
        return False
    return merits[-1] > (1.0 - STALL_DECREASE) * merits[-1 - STALL_STEPS]


def _direction(ev, goal, inv, opts: PlanOptions):
    """``(J^# e, condition, damping used, stop reason)`` at the current point.

    ``inv`` is the inverse there when a trial step already built it (else None). A singular
    point is damped when ``opts.damping > 0``; otherwise (or when even the damped inverse is
    not usable) the reason is returned and the walk stops.
    """
    e = residual(ev, goal)
    J = task_jacobian(ev, opts)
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
            return None, 0.0, 0.0, diag.reason or reasons.SINGULAR
    if J is ev.J and e.shape[0] > J.shape[0]:
        # prioritarian: the task step, then sigma in the null space of J
        direction = inv.apply(e[: J.shape[0]])
        direction = direction + prioritarian(ev, goal, inv, direction, opts)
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
        return None, None, None, reasons.nonfinite_step(opts)
    return new_lam, new_ev, float(np.linalg.norm(residual(new_ev, goal))), ""


def _adaptive_step(evaluate, lam, err, direction, goal, radius, opts: PlanOptions):
    """A Newton step in the trust region with backtracking (see the module docstring).

    Returns:
        ``(lam, evaluation, error, inverse at the new point, new radius, stop reason)``;
        the reason is ``""`` when a step was accepted.
    """
    norm_d = float(np.linalg.norm(direction))
    alpha = 1.0 if norm_d <= radius else radius / norm_d
    if not alpha >= opts.min_alpha:
        return None, None, None, None, radius, reasons.trust_region_collapsed(radius, alpha, norm_d)
    rejections: dict[str, int] = {}
    while alpha >= opts.min_alpha:
        new_lam = lam - alpha * direction
        new_ev = evaluate(new_lam)
        why = ""
        if not new_ev.finite:
            why = "non-finite rollout"
        else:
            new_err = float(np.linalg.norm(residual(new_ev, goal)))
            if not new_err <= (1.0 - 1e-4 * alpha) * err:
                why = "no decrease of ||e||"
            else:
                trial_inv = right_inverse(
                    task_jacobian(new_ev, opts), opts.inverse, new_ev.R, cond_limit=opts.cond_limit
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
    return None, None, None, None, radius, reasons.line_search_failed(rejections)
