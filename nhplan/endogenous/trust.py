r"""A plan is reported converged only when its grid tells the truth (docs/trust.md).

:func:`trusted` takes the walk's result and :func:`~nhplan.endogenous.integration.verify`\ s
it. A result converged on its grid but not trusted goes on:

* where the grid resolves the motion (``E <= tol / 2``) and only ``error + E`` is above the
  tolerance, the walk goes on on the same grid to ``tol - 1.5 E`` (at most
  :data:`TIGHTENINGS` times);
* otherwise, with ``max_steps`` (``steps: auto``), the walk goes on from its ``lambda`` on the
  doubled grid, as long as it has at most ``max_steps`` steps and fits in memory; each grid
  has a budget of ``max_iterations`` of its own (``time_limit_s`` bounds them all);
* else the result is kept, not converged, and its reason says why ("the RK4 grid cannot
  resolve this motion (error estimate E at N steps)").

Every result leaves with its :class:`~nhplan.endogenous.integration.IntegrationEstimate`.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from .integration import finer_space, verify

#: at most this many walks on the same grid to a tightened tolerance
TIGHTENINGS = 3


def cannot_resolve(est) -> str:
    """The reason of a plan whose grid cannot resolve its motion."""
    return (f"the RK4 grid cannot resolve this motion (error estimate {est.error_estimate:.3g} "
            f"at {est.steps} steps)")  # fmt: skip


def unresolved_constraints(steps: int, why: str) -> str:
    """The reason of a plan whose constraints hold on its grid only."""
    return f"constraints hold on the {steps}-step RK4 grid only ({why})"


def judged(result, verdict, space):
    """``result`` with the verdict's integration estimate and basis, and its constraint
    report not satisfied where the constraints hold on its grid only."""
    report = result.constraints
    if report is not None and report.satisfied and not verdict.constraints_ok:
        report = dataclasses.replace(report, satisfied=False,
                                     violated=(f"on a finer grid: {verdict.why}",))  # fmt: skip
    return dataclasses.replace(result, integration=verdict.estimate, basis=space.basis,
                               constraints=report)  # fmt: skip


def merge(first, then):
    """One result for a walk continued: ``then`` after ``first`` (histories joined, counts
    summed, the motion and the numbers of ``then``)."""

    def join(a, b, skip):
        if a is None or b is None:
            return None if a is None and b is None else (a if b is None else b)
        a, b = np.asarray(a), np.asarray(b)
        b = b[skip:]
        if not len(a):
            return b
        if not len(b):
            return a
        return np.concatenate([a, b])

    return dataclasses.replace(
        then,
        iterations=first.iterations + then.iterations,
        jacobian_evaluations=first.jacobian_evaluations + then.jacobian_evaluations,
        error_history=join(first.error_history, then.error_history, 1),
        condition_history=join(first.condition_history, then.condition_history, 0),
        damping=join(first.damping, then.damping, 0),
        lam_history=join(first.lam_history, then.lam_history, 1),
        seed=first.seed if then.seed is None else then.seed,
    )


def _fits(space) -> bool:
    """The doubled grid of ``space`` fits in the machine's memory."""
    from ..memory import machine_bytes, run_bytes

    robot = getattr(space.system, "robot", None)
    nq = int(robot.model.nq) if robot is not None else None
    have = machine_bytes()
    need = run_bytes(space.n, space.m, space.s, 2 * space.steps, nq, 1)
    return have is None or need <= have


def trusted(result, space, goal, opts, constraints, solve, start: float):
    """``result`` (the walk on ``space``) with its integration estimate and the verdict.

    Args:
        opts: the walk's :class:`~nhplan.endogenous.options.PlanOptions` (``max_steps``:
            refine up to that many steps; None: keep the grid).
        constraints: the walk's constraints (or None).
        solve: ``solve(space, lam, opts, iterations_done)`` continues the walk from ``lam``
            on ``space``, returning a :class:`~nhplan.endogenous.results.PlanResult`.
        start: :func:`time.perf_counter` when the plan began (the ``time_limit_s`` clock).
    """
    tol = float(opts.tol)
    tightened = 0
    done = 0  # the iterations of the grids before this one
    while True:
        verdict = verify(space, result.lam, goal, tol, float(result.error), constraints,
                         result.constraints, y=result.y, q=result.trajectory.q)  # fmt: skip
        est = verdict.estimate
        result = judged(result, verdict, space)
        if not result.converged or verdict.trusted:
            return result
        limit = opts.time_limit_s
        if limit is not None:
            limit = limit - (time.perf_counter() - start)
        timed_out = limit is not None and limit <= 0.0
        left = opts.max_iterations - (result.iterations - done)  # on this grid
        E = est.error_estimate
        walk = None
        if (not timed_out and left > 0 and verdict.constraints_ok and E <= 0.5 * tol
                and tightened < TIGHTENINGS):  # fmt: skip
            tightened += 1  # the grid resolves the motion: walk on to a tighter tolerance
            walk = (space, dataclasses.replace(opts, tol=tol - 1.5 * E, max_iterations=left))
        elif (not timed_out and opts.max_steps is not None
              and 2 * space.steps <= opts.max_steps and _fits(space)):  # fmt: skip
            tightened, done = 0, result.iterations  # the doubled grid, a budget of its own
            walk = (finer_space(space, 2), dataclasses.replace(opts, tol=tol))
        if walk is None:
            if not verdict.error_ok:
                reason = cannot_resolve(est)
            else:
                reason = unresolved_constraints(space.steps, verdict.why)
            return dataclasses.replace(result, converged=False, reason=reason)
        space, walk_opts = walk
        walk_opts = dataclasses.replace(walk_opts, time_limit_s=limit)
        result = merge(result, solve(space, result.lam, walk_opts, result.iterations))
