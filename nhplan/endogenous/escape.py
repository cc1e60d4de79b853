r"""Escaping a stall against an obstacle: a detour through a clear waypoint on each side.

The constrained walk (:func:`~nhplan.endogenous.planner.plan_motion`) is a local method on
``||(K - y_d, sigma)||``. It stalls when the task and the penalty pull against each other with
no descent direction left: the path squeezes through a gap narrower than the footprint
(two discs on either side of the straight line, their penalty gradients cancelling), or runs
into a blob of overlapping discs whose centre it crosses, or meets two staggered discs that
leave no passage between them. Measured on the 30 seeded Pioneer scenes of
``scripts/bench_constraints.py``, the three failures (scenes 8, 17, 19) all end at such a
point, with ``sigma`` at 0.19-0.47 and no progress left (README, "Constraints").

The escape changes the path's homotopy class instead of its penalty:

1. :func:`detour_targets` -- at the stalled iterate, take the state of the deepest obstacle
   violation (over every RK4 stage point), the node ``k`` nearest to it and the base pose
   ``(x_k, y_k, theta_k)`` there; move the base sideways, along
   :math:`\pm n = \pm(-\sin\theta_k, \cos\theta_k)` (normal to the direction of travel), to the
   nearest shift ``d`` at which the footprint, at the same heading, is clear of *every*
   obstacle by the tightened margin again (``g + 2 margin <= 0``). The search runs up to the
   sum of the obstacles' diameters plus the footprint's width and the margins, enough to pass
   any chain of convex obstacles the normal line crosses. One target per side, the shorter
   detour first.
2. :func:`via_point` -- a start on that side: from the stalled coefficients, Newton steps with
   the planner's inverse (DC with the metric ``R``, or the pseudoinverse) on the task extended
   by the waypoint, :math:`(K(\lambda), p(q(t_k))) = (y_d, w)`, ``p`` the base position
   ``q[0:2]``, whose Jacobian rows are the node sensitivities ``S_k[0:2]``; a backtracking line
   search on the extended error. No obstacle enters this solve: it only puts the path on the
   chosen side. The constrained walk then restarts from there.

Both are geometric and use only the obstacle constraints' own functions (discs or boxes, any
footprint): nothing depends on the scene, and a run that does not stall never reaches them.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from .inverses import right_inverse

#: RK4 stage times within a step, in steps (the stage point -> nearest node map)
_STAGE_T = np.array([0.0, 0.5, 0.5, 1.0])
#: samples of the sideways shift per side
_SHIFT_SAMPLES = 400
#: Newton steps of the waypoint solve
VIA_ITERATIONS = 20


class EvaluationCounter(Protocol):
    """What counts the evaluations of a run (the planner's
    :class:`~nhplan.endogenous.planner.Continuation`)."""

    def count(self) -> None:
        """Count one evaluation of the rollout and its derivatives."""


class Detour(NamedTuple):
    """A waypoint for the base: node ``node`` of the grid, world position ``target`` [m],
    ``shift`` [m] its sideways distance from the stalled path."""

    node: int
    target: np.ndarray
    shift: float


def _obstacle_values(cons, Q, U):
    """Largest obstacle constraint value per point, ``(N,)`` [m]."""
    return np.concatenate([c.values(Q, U) for c in cons], axis=1).max(axis=1)


def _extent(ob) -> float:
    """A diameter bound of an obstacle [m]."""
    return ob.diameter


def detour_targets(constraints, ev, margin: float) -> list[Detour]:
    """The waypoints of step 1 (module doc) at the evaluation ``ev`` (with ``Q_stage``),
    shorter detour first; empty when no obstacle constraint is violated by the tightened
    set (``g + margin > 0``) or no side has a clear pose.

    Args:
        constraints: the plan's constraints (only those of kind ``"obstacle"`` are used).
        ev: an :class:`~nhplan.endogenous.endpoint.Evaluation` with constraints.
        margin: the planner's ``constraint_margin`` [m].
    """
    obs = [c for c in constraints if c.kind == "obstacle" and c.size]
    if not obs or ev.Q_stage is None:
        return []
    n, m = ev.q.shape[1], ev.u.shape[1]
    Q = ev.Q_stage.reshape(-1, n)
    g = _obstacle_values(obs, Q, ev.U_stage.reshape(-1, m))
    j = int(np.argmax(g))
    if not g[j] + margin > 0.0:
        return []
    node = j // 4 + int(round(_STAGE_T[j % 4]))
    q = ev.q[node]
    normal = np.array([-np.sin(q[2]), np.cos(q[2])])
    width = max(float(c.width) for c in obs)
    reach = sum(_extent(ob) for c in obs for ob in c.obstacles)
    reach += 2.0 * width + max(c.clearance for c in obs) + 2.0 * margin
    shifts = reach * np.arange(1, _SHIFT_SAMPLES + 1) / _SHIFT_SAMPLES
    out = []
    for side in (1.0, -1.0):
        Qs = np.repeat(q[None, :], shifts.size, axis=0)
        Qs[:, :2] += side * shifts[:, None] * normal
        clear = np.flatnonzero(
            _obstacle_values(obs, Qs, np.zeros((shifts.size, m))) + 2.0 * margin <= 0.0
        )
        if clear.size:
            i = clear[0]
            out.append(Detour(node, Qs[i, :2].copy(), float(shifts[i])))
    out.sort(key=lambda d: d.shift)
    return out


def via_point(space, lam, goal, detour: Detour, inverse: str, tol: float, min_alpha: float,
              counter: EvaluationCounter | None = None):  # fmt: skip
    r"""Step 2 (module doc): coefficients near ``lam`` whose path ends at ``goal`` and passes
    the base through ``detour.target`` at node ``detour.node``.

    Args:
        space: the :class:`~nhplan.endogenous.endpoint.EndogenousSpace`.
        lam: start coefficients ``(s,)`` (the stalled iterate).
        goal: ``y_d`` ``(r,)``.
        detour: the :class:`Detour`.
        inverse: ``"dc"`` (metric ``R``) or ``"pinv"``.
        tol: stop when the extended error is below it.
        min_alpha: the line search gives up below this step fraction.
        counter: its :meth:`~EvaluationCounter.count` is called once per evaluation (the
            planner's run), or None.

    Returns:
        ``(lam, condition)``: the best coefficients found and the condition number of the
        extended dexterity matrix at ``lam`` (the escape step's entry of
        ``condition_history``); ``(None, nan)`` when the extended Jacobian is singular at the
        start or there are fewer coefficients than rows (``s < r + 2``).
    """
    k, target = detour.node, detour.target
    if space.s < space.r + 2:
        return None, float("nan")

    def residual(x):
        if counter is not None:
            counter.count()
        ev = space.evaluate(x, jacobian=True, metric=inverse == "dc", sensitivities=True)
        e = np.concatenate([ev.y - goal, ev.q[k, :2] - target])
        return ev, e, float(np.linalg.norm(e))

    ev, e, err = residual(lam)
    cond0 = float("nan")
    for it in range(VIA_ITERATIONS):
        if not np.isfinite(err) or err < tol:
            break
        inv = right_inverse(np.vstack([ev.J, ev.S[k][:2]]), inverse, ev.R)
        if inv.diagnostics.singular:
            break
        if it == 0:
            cond0 = float(inv.diagnostics.condition)
        direction = inv.apply(e)
        alpha = 1.0
        while alpha >= min_alpha:
            trial = residual(lam - alpha * direction)
            if np.isfinite(trial[2]) and trial[2] <= (1.0 - 1e-4 * alpha) * err:
                break
            alpha *= 0.5
        else:
            break
        lam = lam - alpha * direction
        ev, e, err = trial
    if not np.isfinite(cond0):
        return None, cond0
    return lam, cond0
