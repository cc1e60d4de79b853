"""A plan's timing keys: ``task.rest`` (controls zero at both ends) and ``horizon: auto``.

``task.rest: true`` walks in the :class:`~nhplan.endogenous.RestBasis` of the run's basis:
``lambda0`` (written in the full basis, ``s = m (2H + 1)`` numbers) is projected onto it, and
the result's ``lambda`` is given back in the full basis, so ``u = P(t) lambda`` holds as
without the key.

``horizon: auto`` walks on a nominal horizon (:func:`~nhplan.endogenous.rescale.
nominal_horizon`) without the velocity-type constraints (speed, joint velocity and
acceleration limits), then rescales time to the least factor that keeps them
(:mod:`nhplan.endogenous.rescale`) and checks the rescaled rollout again with every
constraint (the dense check): a plan is reported only as rescaled and re-checked.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..exceptions import InputError

#: the value of ``horizon`` that asks for the shortest horizon keeping the limits
AUTO = "auto"


def is_auto(config) -> bool:
    """The run's ``horizon`` is ``auto``."""
    return isinstance(config.horizon, str) and config.horizon == AUTO


def _control_limits():
    """The speed and acceleration limit classes (imported when a run needs them)."""
    from ..constraints.controls import AccelerationLimits, SpeedLimits

    return SpeedLimits, AccelerationLimits


def _cap_rows(con, m: int):
    """``(A, b)`` of a per-control limit ``|u_i| <= cap_i`` (finite caps only), or None."""
    caps = np.asarray(con.caps_array(), dtype=float)
    keep = np.isfinite(caps)
    if not keep.any():
        return None
    return np.eye(m)[keep], caps[keep]


def split(constraints, m: int):
    """The run's constraints as ``(speed rows, acceleration rows, joint velocity limits,
    the others)``: rows ``(A, b)`` of ``|A u| <= b`` and ``|A u'| <= b``."""
    from ..constraints import VelocityLimits

    speed_cls, accel_cls = _control_limits()
    speed, accel, joint, other = [], [], [], []
    for c in constraints:
        if accel_cls is not None and isinstance(c, accel_cls):
            rows = _cap_rows(c, m)
            accel += [rows] if rows is not None else []
        elif speed_cls is not None and isinstance(c, speed_cls):
            rows = _cap_rows(c, m)
            speed += [rows] if rows is not None else []
        elif isinstance(c, VelocityLimits):
            joint += [c] if c.size else []
        else:
            other.append(c)
    return speed, accel, joint, other


def has_velocity_limits(constraints, m: int) -> bool:
    """Whether any speed, joint velocity or acceleration limit is among ``constraints``."""
    speed, accel, joint, _ = split(constraints, m)
    return bool(speed or accel or joint)


def _joint_ratio(joint, ev) -> float:
    """``max |V(q) u| / w`` of the joint velocity limits on the rollout's RK4 stages and last
    node (``g = +-V u - w``, so ``(g + w) / w`` is the ratio)."""
    n, m = ev.q.shape[1], ev.u.shape[1]
    Q = np.vstack([ev.Q_stage.reshape(-1, n), ev.q[-1:]])
    U = np.vstack([ev.U_stage.reshape(-1, m), ev.u[-1:]])
    ratio = 0.0
    for c in joint:
        w = np.repeat(np.asarray(c.limits, dtype=float), 2)
        g = np.asarray(c.values(Q, U), dtype=float)
        ratio = max(ratio, float(np.max((g + w) / w)))
    return ratio


def nominal(config, system, goal, constraints) -> float:
    """The horizon [s] the walk of ``horizon: auto`` starts on: twice the straight-line time
    to the goal at the least speed cap (joint velocity limits count as caps on the controls
    ``|V u| <= w`` where ``V`` is constant; :func:`~nhplan.endogenous.rescale.nominal_horizon`)."""
    from ..endogenous.rescale import nominal_horizon

    speed, accel, joint, _ = split(constraints, system.m)
    rows = list(speed)
    for c in joint:
        V = getattr(c, "_V", None)
        if V is not None:
            rows.append((np.asarray(V, dtype=float), np.asarray(c.limits, dtype=float)))
        else:
            rows.append((np.eye(system.m), np.full(system.m, float(np.min(c.limits)))))
    y0 = np.asarray(system.k(np.asarray(config.q0, dtype=float)), dtype=float)
    distance = float(np.linalg.norm(np.asarray(goal, dtype=float) - y0))
    return float(nominal_horizon(distance, rows, accel))


def dense_report(space, lam, cons):
    """The dense check of every constraint on the plan ``lam`` as it is, or None without
    constraints; a rollout that cannot be checked is reported violated."""
    from ..endogenous.results import ConstraintReport
    from ..endogenous.task import dense_check

    if not cons:
        return None
    try:
        return dense_check(cons, space.evaluate(lam, jacobian=False, constraints=cons))
    except InputError:
        return ConstraintReport(satisfied=False, max_limit_violation=float("inf"),
                                min_clearance=None)  # fmt: skip


def rescale(config, system, result, space, goal, constraints, tol: float):
    """The walked plan ``result`` (on ``space``) rescaled to the shortest horizon keeping the
    velocity-type limits among ``constraints``, checked again with all of them.

    The rescaled plan is converged when the walk was, its error is still below ``tol`` and
    the dense check of every constraint holds; otherwise the reason says which failed.
    """
    from ..endogenous import EndogenousSpace
    from ..endogenous.integration import verify
    from ..endogenous.rescale import rescaled_coefficients, time_scale
    from ..endogenous.task import dense_check, task_error
    from ..endogenous.trust import cannot_resolve, judged, unresolved_constraints
    from .base import walked_space

    space = walked_space(space, result)  # the grid the walk ended on (steps: auto)
    speed, accel, joint, _ = split(constraints, system.m)
    lam = result.lam
    cons = [c for c in constraints if c.size]
    c, why = 0.0, ""
    try:
        if speed or accel:
            c = time_scale(space.basis, space.horizon, space.steps, lam, system.m, speed, accel)
        if joint:
            ev0 = space.evaluate(lam, jacobian=False, constraints=joint)
            c = max(c, _joint_ratio(joint, ev0))
    except InputError as exc:  # controls that do not move or a non-finite rollout
        c, why = 0.0, str(exc)
    if not (np.isfinite(c) and c > 0.0):  # nothing to rescale: the walk's plan, not converged
        reason = f"not rescaled ({why or f'time scale {c}'}; the walk stopped: {result.reason})"
        return dataclasses.replace(result, converged=False, reason=reason,
                                   constraints=dense_report(space, lam, cons))  # fmt: skip
    # the walk's grid (its steps, refined or not) on the rescaled horizon
    new_space = EndogenousSpace(system, space.q0, c * space.horizon, space.basis,
                                steps=space.steps)  # fmt: skip
    new_lam = rescaled_coefficients(lam, c)
    ev = new_space.evaluate(new_lam, jacobian=False, constraints=cons or None)
    err = task_error(ev, goal)
    report = dense_check(cons, ev) if cons else None
    ok = bool(result.converged) and err < tol and (report is None or report.satisfied)
    reason = result.reason
    if result.converged and not ok:
        what = "constraints violated" if err < tol else f"error {err:.3g} above the tolerance"
        reason = f"{what} after rescaling to T = {new_space.horizon:.6g} s"
    # the rescaled motion's own verdict, with every constraint (docs/trust.md)
    verdict = verify(new_space, new_lam, goal, tol, err, cons, report, ev.y, ev.q)
    if ok and not verdict.trusted:
        ok = False
        reason = (cannot_resolve(verdict.estimate) if not verdict.error_ok
                  else unresolved_constraints(new_space.steps, verdict.why))  # fmt: skip
        reason = f"{reason} after rescaling to T = {new_space.horizon:.6g} s"
    out = dataclasses.replace(
        result, converged=ok, error=err, lam=new_lam, y=ev.y.copy(),
        trajectory=new_space.trajectory(ev), reason=reason, constraints=report,
    )  # fmt: skip
    return judged(out, verdict, new_space)


def full_coefficients(basis, result, m: int):
    """``result`` with ``lambda`` (and its history) in the full basis of a rest basis."""
    if not hasattr(basis, "expand"):
        return result
    hist = result.lam_history
    if hist is not None:
        hist = np.vstack([basis.expand(h, m) for h in hist]) if len(hist) else hist
    return dataclasses.replace(result, lam=basis.expand(result.lam, m), lam_history=hist,
                               basis=basis.base)  # fmt: skip
