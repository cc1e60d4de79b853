r"""The fitted coefficients pulled onto the route: a few Gauss-Newton steps of tracking.

Controls fitted open loop (:mod:`nhplan.routes.fit`) drift from the route as they are
integrated: over a 50 m route a small error of heading puts the base metres off, often inside
an obstacle the route went around. :func:`track` corrects them with the system's own
sensitivities ``S_k = dq(t_k)/dlambda`` on every RK4 node (one evaluation each step):
Levenberg-Marquardt on

.. math::  \sum_k \| W (q(t_k; \lambda) - q_r(t_k)) \|^2 + w_T \| W (q(T) - q_r(T)) \|^2,

``q_r`` the timed route, ``W`` weighting position [m] and heading (1 rad as 1 m). The route's
end is the goal, so the walk starts near it and in the route's homotopy class. Linear least
squares are solved by ``lstsq`` on the stacked damped system (never a normal-equation inverse).
"""

from __future__ import annotations

import numpy as np

#: Levenberg-Marquardt steps at most, and the initial damping (relative to ``||J||^2``)
STEPS, DAMPING = 8, 1e-3
#: the end's weight beside each node's
END_WEIGHT = 10.0


def _residual(ev, target, end, end_w):
    """Node poses minus the route's at the same times, then the weighted miss of its end."""
    q = ev.q
    r = (q[:, :3] - target).ravel()
    return np.concatenate([r, end_w * (q[-1, :3] - end)])


def _jacobian(ev, end_w):
    S = ev.S[:, :3, :]
    return np.vstack([S.reshape(-1, S.shape[-1]), end_w * S[-1]])


def track(space, lam, route_t, route_poses, steps: int = STEPS):
    """``lam`` (the space's basis) moved so that the rollout follows the timed route
    ``(route_t, route_poses)``; returns ``(lam, rms)`` (``rms`` the node residual [m]).
    A step that does not lower the cost is refused (the damping grows instead)."""
    from ..exceptions import InputError

    route_t = np.asarray(route_t, dtype=float)
    route_poses = np.asarray(route_poses, dtype=float)
    # the route at the nodes, once; and its end (the goal)
    target = np.column_stack([np.interp(space.t, route_t, route_poses[:, i]) for i in range(3)])
    end = route_poses[-1]
    w = np.sqrt(END_WEIGHT)

    def cost_at(x):
        try:
            ev = space.evaluate(x, jacobian=False, sensitivities=True)
        except InputError:
            return None, np.inf, None
        r = _residual(ev, target, end, w)
        c = float(r @ r)
        return ev, (c if np.isfinite(c) else np.inf), r

    lam = np.asarray(lam, dtype=float)
    ev, cost, r = cost_at(lam)
    if ev is None or not np.isfinite(cost):
        return lam, float("inf")
    mu = None
    for _ in range(steps):
        J = _jacobian(ev, w)
        if mu is None:
            mu = DAMPING * float(np.sum(J * J)) / J.shape[1]
        for _ in range(6):
            A = np.vstack([J, np.sqrt(mu) * np.eye(J.shape[1])])
            b = np.concatenate([-r, np.zeros(J.shape[1])])
            step = np.linalg.lstsq(A, b, rcond=None)[0]
            ev_new, cost_new, r_new = cost_at(lam + step)
            if cost_new < cost:
                lam, ev, cost, r = lam + step, ev_new, cost_new, r_new
                mu *= 0.3
                break
            mu *= 10.0
        else:
            break
    n = len(space.t)
    return lam, float(np.sqrt(np.sum(r[: 3 * n] ** 2) / n))
