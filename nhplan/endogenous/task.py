"""The task the continuation steers: ``K - y_d``, extended by the constraints' ``sigma``.

With constraints (docs/constraints.md) the task error is :func:`residual`, ``K - y_d``
followed by ``sigma_j = sqrt(2 z_j)`` of the windows where the augmented state ``z_j > 0``
(the active set); :func:`task_jacobian` is ``J``, or ``(J; dsigma/dlam)`` for the egalitarian
form, and :func:`prioritarian` the null-space correction of the prioritarian one. A run
converges when :func:`task_error` (without ``sigma``) is below ``tol`` and :func:`dense_check`
holds to :data:`CHECK_TOL` on every RK4 stage point and the final node.
:func:`check_constraints` and :func:`check_start` are the input checks of
:func:`~nhplan.endogenous.plan_motion`. Used by :mod:`nhplan.endogenous.planner`.
"""

from __future__ import annotations

import numpy as np

from ..constraints.base import Constraint, check
from ..constraints.certify import certified_clearance
from ..constraints.clearance import Clearance
from ..constraints.obstacles import Obstacles
from ..exceptions import InputError
from .options import PlanOptions
from .results import ConstraintReport

#: tolerance of the dense constraint check [m or rad] (docs/constraints.md)
CHECK_TOL = 1e-6


def check_constraints(constraints):
    """The constraint list (None when empty), each a :class:`~nhplan.constraints.Constraint`."""
    if constraints is None:
        return None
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


def check_start(cons, space) -> None:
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


def node_derivatives(ev) -> np.ndarray:
    """The state derivatives on the grid nodes in units of one step, ``h f_k`` ``(N + 1, n)``:
    RK4's first stage ``q_k + h f_k / 2`` gives ``h f_k = 2 (Q_stage[k, 1] - q_k)``; the last
    node takes the last step's third-stage slope ``Q_stage[N - 1, 3] - q_{N - 1}``."""
    q, Qs = ev.q, ev.Q_stage
    return np.vstack([2.0 * (Qs[:, 1] - q[:-1]), Qs[-1:, 3] - q[-2:-1]])


def _dense_points(ev):
    """The states, controls and (with a rate constraint) control rates the dense check
    takes: every RK4 stage point and the final node."""
    n, m = ev.q.shape[1], ev.u.shape[1]
    Q = np.vstack([ev.Q_stage.reshape(-1, n), ev.q[-1:]])
    U = np.vstack([ev.U_stage.reshape(-1, m), ev.u[-1:]])
    Ud = None
    if ev.Ud_stage is not None:  # u'(T) is the last stage's (t_N), already a stage point
        Ud = np.vstack([ev.Ud_stage.reshape(-1, m), ev.Ud_stage[-1:, 3]])
    return Q, U, Ud


def violated_names(cons, Q, U, Ud=None, tol: float = CHECK_TOL, most: int = 3):
    """The names of the constraint functions above ``tol`` on the points, with their largest
    violation, worst first (at most ``most``): ``("+v <= 0.3 [m/s] by 0.0123", ...)``; a
    function within ``tol < 0`` of its bound without violating it, by its name alone."""
    found = []
    for c in cons:
        if not c.size:
            continue
        g = np.asarray(c.values(Q, Ud if c.rate else U), dtype=float).max(axis=0)
        g = np.where(np.isfinite(g), g, np.inf)
        found += [(float(gi), name) for gi, name in zip(g, c.names, strict=True) if gi > tol]
    found.sort(key=lambda x: -x[0])
    return tuple(f"{name} by {gi:.3g}" if gi > 0 else name for gi, name in found[:most])


def binding_limits(cons, ev, margin: float) -> tuple[str, ...]:
    """The limits (kind ``"limit"``) that reach their tightened bound somewhere on the dense
    points (``g > -1.5 margin``, at least ``-CHECK_TOL``): what holds a walk that stopped
    short of the goal with every constraint kept."""
    limits = [c for c in cons if c.kind == "limit"]
    if not limits:
        return ()
    return violated_names(limits, *_dense_points(ev), tol=-max(1.5 * margin, CHECK_TOL))


def dense_check(cons, ev) -> ConstraintReport:
    """The dense check on every RK4 stage point and the final node, and for the obstacles the
    clearance certified over the interpolated motion between the nodes (docs/constraints.md):
    ``min_clearance`` is the lesser of the two, and ``satisfied`` also needs the certified one
    within ``CHECK_TOL`` of each constraint's clearance. Constraints on the controls' rates
    (``rate``) are checked on ``u'`` at the same points."""
    Q, U, Ud = _dense_points(ev)
    plain = [c for c in cons if not c.rate]
    res = check(plain, Q, U)
    worst = float(res.max_violation)
    ok = bool(res.satisfied(CHECK_TOL))
    if len(plain) < len(cons):
        rated = check([c for c in cons if c.rate], Q, Ud)
        worst = max(worst, float(rated.max_violation))
        ok = ok and bool(rated.satisfied(CHECK_TOL))
    least = res.min_clearance
    worlds = [c for c in cons if isinstance(c, (Clearance, Obstacles)) and c.obstacles]
    if worlds:
        t, dq = np.arange(len(ev.q), dtype=float), node_derivatives(ev)
        for c in worlds:
            cert = certified_clearance(c, t, ev.q, dq)
            least = cert if least is None else min(least, cert)
            ok = ok and cert >= c.clearance - CHECK_TOL
    return ConstraintReport(
        satisfied=ok,
        max_limit_violation=worst,
        min_clearance=None if least is None else float(least),
        violated=() if ok else violated_names(cons, Q, U, Ud),
    )


def active_sigma(ev):
    """``(sigma, dsigma/dlam)`` of the active windows (``z_j > 0``) of an evaluation with
    constraints: ``sigma_j = sqrt(2 z_j)``, ``(a,)`` and ``(a, s)``."""
    act = ev.z > 0.0
    sigma = np.sqrt(2.0 * ev.z[act])
    ds = None if ev.dz is None else ev.dz[act] / sigma[:, None]
    return sigma, ds


def task_error(ev, goal) -> float:
    """``||K - y_d||`` (without ``sigma``)."""
    return float(np.linalg.norm(ev.y - goal))


def residual(ev, goal):
    """The task error: ``K - y_d``, extended by ``sigma`` while it is positive (active set)."""
    e = ev.y - goal
    if ev.z is None or not ev.z.any():
        return e
    return np.concatenate([e, active_sigma(ev)[0]])


def task_jacobian(ev, opts: PlanOptions):
    """The Jacobian the inverse is built from: ``J``, or ``(J; dsigma)`` for the egalitarian
    form while ``sigma > 0``."""
    if ev.z is None or not ev.z.any() or opts.constraint_form == "prioritarian":
        return ev.J
    return np.vstack([ev.J, active_sigma(ev)[1]])


def prioritarian(ev, goal, inv, direction, opts: PlanOptions):
    r"""``J^#R e + N_R (j_sigma N_R)^#R (sigma - j_sigma J^#R e)``: the task step with the
    ``R``-least-norm null-space motion that corrects ``sigma`` to first order (second)."""
    if ev.z is None or not ev.z.any():
        return direction
    sigma, js = active_sigma(ev)
    X = inv.solve_weight(ev.J.T)  # R^-1 J^T
    jn = js - (js @ X) @ inv.solve_D(ev.J)  # j_sigma N_R, (a, s)
    Rinv_jn = inv.solve_weight(jn.T)  # (s, a)
    M = jn @ Rinv_jn
    # least-squares (minimum-norm) solve: rows of j_sigma N_R may be dependent
    y = np.linalg.lstsq(M, sigma - js @ direction, rcond=1e-10)[0]
    x = Rinv_jn @ y
    return x - X @ inv.solve_D(ev.J @ x)  # N_R x
