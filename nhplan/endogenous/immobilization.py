r"""Immobilization: motion under an internal force that must not move the output.

Non-holonomic (paper eq. (46), in the continuation parameter :math:`\theta`): with the force
:math:`\Gamma` of eq. (42) the coefficients obey, for a right inverse :math:`J^\#`,

.. math::
    \mathscr R \lambda'' + (I - J^T J^{\#T})(\mathscr R' \lambda' - f_0)
    + J^T \mathscr D^{-1} J' \lambda' = 0, \qquad \lambda(0) = \lambda_0,\ \lambda'(0) = 0,

where :math:`' = d/d\theta`, :math:`\mathscr D = J \mathscr R^{-1} J^T` is the DC dexterity,
:math:`\mathscr R' = d\mathscr R/d\theta` and :math:`J' = dJ/d\theta` are directional
derivatives along :math:`\lambda'`. Then
:math:`y'' = J\lambda'' + J'\lambda'
= -J \mathscr R^{-1}(I - J^T J^{\#T})(\mathscr R'\lambda' - f_0)`,
which vanishes for the DC inverse (eq. (35)) and not for the pseudoinverse: the DC output
stays at :math:`y_0`.

Holonomic (eq. (41), in time ``t``) with the inertia matrix ``M`` in place of ``R``:
:math:`M\ddot q + (I - J^T J^{\#T})(\dot M \dot q - f_0) + J^T D^{-1} \dot J \dot q = 0`,
:math:`D = J M^{-1} J^T`, using ``M, M_dot, J, Jdot_qdot`` of the system (exact, no finite
differences).

Directional derivatives (non-holonomic): central differences of the exact discrete ``J``
and of ``R`` along the unit direction :math:`d = \lambda'/\|\lambda'\|`,
:math:`J'\approx \|\lambda'\|\,(J(\lambda + \delta d) - J(\lambda - \delta d)) / (2\delta)`.
The truncation error is :math:`O(\delta^2)` and the rounding error
:math:`O(\epsilon\,\|J\| / \delta)` with :math:`\epsilon \approx 10^{-15}` (the rollout's own
rounding); their balance is :math:`\delta \approx \epsilon^{1/3} \approx 10^{-5}`. We use
``fd_step = 1e-5`` (times ``max(1, ||lambda||)``; the measured error is in
``docs/solver-notes.md``). This works for any ``F(q)`` (the
ball's metric changes with ``lambda``), since ``R`` is recomputed at the shifted points.

Entry points: :func:`immobilize_endogenous` (eq. (46)), :func:`immobilize_holonomic`
(eq. (41)) and :func:`immobilize`, which picks one by its first argument; the
options are :class:`~nhplan.endogenous.options.ImmobilizeOptions`.

Integration: scipy's DOP853 (``rtol = 1e-10``, ``atol = 1e-12`` by default), stepped as
``solve_ivp`` does and sampled from its dense output. When the configuration turns singular
on the way (a failed factorization or ``cond(D) > cond_limit`` in the right-hand side) or a
step fails, the integration stops there and the result keeps the samples computed so far,
with ``completed = False`` and the ``reason`` (never a NaN).
"""

from __future__ import annotations

import numpy as np

from ..exceptions import InputError
from .endpoint import EndogenousSpace
from .inverses import RightInverse
from .options import ImmobilizeOptions, with_overrides
from .results import ImmobilizationResult, Trajectory


class _Singular(Exception):
    pass


def _integrate(rhs, t_end, z0, t_eval, rtol, atol, var):
    """DOP853 from 0 to ``t_end``, sampled at ``t_eval`` (``t_eval[0] = 0``).

    Returns:
        ``(ts, zs, reason)``: the samples reached (at least the first) and ``""`` when the
        integration completed, else why and where it stopped.
    """
    from scipy.integrate import DOP853  # here: importing scipy.integrate costs a plan ~0.3 s

    ts, zs = [float(t_eval[0])], [np.array(z0, dtype=float)]
    try:
        solver = DOP853(rhs, 0.0, z0, t_end, rtol=rtol, atol=atol)
    except _Singular as exc:
        return np.asarray(ts), np.asarray(zs), f"{exc} at {var} = 0"
    k = 1
    while solver.status == "running":
        try:
            message = solver.step()
        except _Singular as exc:
            return np.asarray(ts), np.asarray(zs), f"{exc} at {var} = {solver.t:.4g}"
        if solver.status == "failed":
            where = f"{var} = {solver.t:.4g}"
            return np.asarray(ts), np.asarray(zs), f"integration failed at {where}: {message}"
        dense = solver.dense_output()
        while k < len(t_eval) and t_eval[k] <= solver.t:
            z = dense(t_eval[k])
            if not np.all(np.isfinite(z)):
                return (
                    np.asarray(ts),
                    np.asarray(zs),
                    f"non-finite state at {var} = {t_eval[k]:.4g}",
                )
            ts.append(float(t_eval[k]))
            zs.append(z)
            k += 1
    return np.asarray(ts), np.asarray(zs), ""


def _check_f0(f0, length, what):
    try:
        f0 = np.asarray(f0, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"immobilize: f0: expected {length} numbers ({what}), found {f0!r}"
        ) from exc
    if f0.shape != (length,) or not np.all(np.isfinite(f0)):
        raise InputError(
            f"immobilize: f0: expected {length} finite numbers ({what}), found shape {f0.shape}"
        )
    return f0


def _acceleration(W, J, inverse, Wdot_v, Jdot_v, f0, cond_limit):
    r"""``W^-1 [ -(I - J^T J#^T)(Wdot_v - f0) - J^T D^-1 Jdot_v ]`` with ``D = J W^-1 J^T``."""
    dc = RightInverse(J, W, cond_limit=cond_limit)
    if dc.diagnostics.singular or not dc.usable:
        raise _Singular(dc.diagnostics.reason or "singular Jacobian")
    inv = dc if inverse == "dc" else RightInverse(J, None, cond_limit=cond_limit)
    if not inv.usable:
        raise _Singular(inv.diagnostics.reason or "singular Jacobian")
    x = Wdot_v - f0
    proj = x - J.T @ inv.transpose_apply(x)
    rhs = -(proj + J.T @ dc.solve_D(Jdot_v))
    return dc.solve_weight(rhs)


def directional_derivatives(space: EndogenousSpace, lam, v, fd_step: float = 1e-5):
    r"""``(J', R')``: derivatives of ``J`` and ``R`` at ``lam`` along ``v`` (central differences).

    Returns zeros when ``v = 0``. See the module docstring for the step.
    """
    lam = np.asarray(lam, dtype=float)
    v = np.asarray(v, dtype=float)
    nv = float(np.linalg.norm(v))
    if nv == 0.0:
        return np.zeros((space.r, space.s)), np.zeros((space.s, space.s))
    d = v / nv
    delta = fd_step * max(1.0, float(np.linalg.norm(lam)))
    ep = space.evaluate(lam + delta * d, jacobian=True, metric=True)
    em = space.evaluate(lam - delta * d, jacobian=True, metric=True)
    scale = nv / (2.0 * delta)
    return scale * (ep.J - em.J), scale * (ep.R - em.R)


def immobilize(space_or_system, start, f0, *, options=None, **kwargs) -> ImmobilizationResult:
    r"""Solve the immobilization problem: eq. (46) in an endogenous space, eq. (41) for a
    holonomic system.

    ``immobilize(space, lam0, f0, ...)`` is :func:`immobilize_endogenous`,
    ``immobilize(arm, q0, f0, duration=..., ...)`` is :func:`immobilize_holonomic`; the
    keyword arguments are the fields of :class:`~nhplan.endogenous.options.ImmobilizeOptions`.

    Raises:
        InputError: ``space_or_system`` is neither an :class:`EndogenousSpace` nor a
            holonomic system, or an argument is invalid.
    """
    if isinstance(space_or_system, EndogenousSpace):
        return immobilize_endogenous(space_or_system, start, f0, options=options, **kwargs)
    if not getattr(space_or_system, "holonomic", False):
        raise InputError(
            "immobilize: space_or_system: expected an EndogenousSpace or a holonomic system, "
            f"found {type(space_or_system).__name__} (non-holonomic: wrap it in an "
            "EndogenousSpace)"
        )
    return immobilize_holonomic(space_or_system, start, f0, options=options, **kwargs)


def immobilize_endogenous(
    space: EndogenousSpace, lam0, f0, *, options: ImmobilizeOptions | None = None, **kwargs
) -> ImmobilizationResult:
    r"""Immobilization in the endogenous space, eq. (46), over ``theta in [0, theta_end]``.

    Args:
        space: the endogenous configuration space.
        lam0: initial coefficients ``(s,)`` (with ``lambda'(0) = 0``).
        f0: the internal force, ``(s,)``.
        options: an :class:`~nhplan.endogenous.options.ImmobilizeOptions`; its fields may
            also be given (or replaced) as keyword arguments: ``inverse`` (``"dc"`` or
            ``"pinv"``), ``theta_end``, ``samples`` (equally spaced samples of the result),
            ``rtol``/``atol`` (DOP853), ``fd_step`` (relative central-difference step of
            ``J'`` and ``R'``), ``n_trajectories`` (motions ``q(t)`` kept), ``cond_limit``
            (``cond(D)`` above which a configuration counts as singular).

    Returns:
        An :class:`~nhplan.endogenous.results.ImmobilizationResult`.

    Raises:
        InputError: invalid arguments. A configuration that turns singular on the way is
            not an error: the result then has ``completed = False``, the ``reason`` and the
            samples computed up to there.
    """
    o = with_overrides(ImmobilizeOptions, "immobilize", options, kwargs)
    inverse, theta_end, samples = o.inverse, o.theta_end, o.samples
    rtol, atol, fd_step, cond_limit = o.rtol, o.atol, o.fd_step, o.cond_limit
    n_traj = o.n_trajectories
    lam0 = space.check_lam(lam0, "lam0")
    s = space.s
    f0 = _check_f0(f0, s, "one per coefficient")

    def rhs(_theta, z):
        lam, v = z[:s], z[s:]
        ev = space.evaluate(lam, jacobian=True, metric=True)
        if not ev.finite:
            raise _Singular("non-finite rollout")
        Jp, Rp = directional_derivatives(space, lam, v, fd_step)
        acc = _acceleration(ev.R, ev.J, inverse, Rp @ v, Jp @ v, f0, cond_limit)
        return np.concatenate([v, acc])

    theta = np.linspace(0.0, theta_end, samples)
    z0 = np.concatenate([lam0, np.zeros(s)])
    theta, zs, stop = _integrate(rhs, theta_end, z0, theta, rtol, atol, "theta")
    lams = zs[:, :s].copy()
    ys = np.array([space.endpoint(lam) for lam in lams])
    drift = float(np.max(np.linalg.norm(ys - ys[0], axis=1)))
    n_done = len(theta)
    idx = np.unique(np.linspace(0, n_done - 1, max(2, int(n_traj))).round().astype(int))
    trajs = tuple(space.rollout(lams[i]) for i in idx)
    return ImmobilizationResult(
        theta=theta,
        y=ys,
        max_drift=drift,
        lam=lams,
        trajectories=trajs,
        inverse=inverse,
        theta_of_trajectories=theta[idx],
        completed=not stop,
        reason=f"stopped: {stop}" if stop else "completed",
    )


def immobilize_holonomic(
    system, q0, f0, *, options: ImmobilizeOptions | None = None, **kwargs
) -> ImmobilizationResult:
    r"""Immobilization of a holonomic system (``holonomic = True``), eq. (41), in time.

    Args:
        system: a holonomic system (``M, M_dot, J, Jdot_qdot, k``).
        q0: initial joint positions ``(n,)`` (with zero initial velocity).
        f0: the internal force, ``(n,)``.
        options: an :class:`~nhplan.endogenous.options.ImmobilizeOptions` (or its fields as
            keyword arguments, see :func:`immobilize_endogenous`); ``duration`` [s] is
            required here, ``theta_end``, ``fd_step`` and ``n_trajectories`` are unused.

    Returns:
        An :class:`~nhplan.endogenous.results.ImmobilizationResult` whose ``theta`` is the
        time and whose ``lam`` holds the joint positions.

    Raises:
        InputError: invalid arguments (see :func:`immobilize_endogenous`).
    """
    o = with_overrides(ImmobilizeOptions, "immobilize", options, kwargs)
    if o.duration is None:
        raise InputError("immobilize: duration: expected a time > 0 [s] for a holonomic system")
    inverse, duration, samples = o.inverse, o.duration, o.samples
    rtol, atol, cond_limit = o.rtol, o.atol, o.cond_limit
    n = int(system.n)
    try:
        q0 = np.asarray(q0, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"immobilize: q0: expected {n} numbers, found {q0!r}") from exc
    if q0.shape != (n,) or not np.all(np.isfinite(q0)):
        raise InputError(f"immobilize: q0: expected {n} finite numbers, found shape {q0.shape}")
    f0 = _check_f0(f0, n, "one per joint")

    def rhs(_t, z):
        q, qd = z[:n], z[n:]
        M = np.asarray(system.M(q), dtype=float)
        J = np.asarray(system.J(q), dtype=float)
        Md = np.asarray(system.M_dot(q, qd), dtype=float)
        Mdv = Md @ qd if Md.ndim == 2 else Md
        Jdv = np.asarray(system.Jdot_qdot(q, qd), dtype=float)
        return np.concatenate([qd, _acceleration(M, J, inverse, Mdv, Jdv, f0, cond_limit)])

    t = np.linspace(0.0, duration, samples)
    z0 = np.concatenate([q0, np.zeros(n)])
    t, zs, stop = _integrate(rhs, duration, z0, t, rtol, atol, "t")
    qs, qds = zs[:, :n].copy(), zs[:, n:].copy()
    ys = np.array([np.asarray(system.k(q), dtype=float) for q in qs])
    drift = float(np.max(np.linalg.norm(ys - ys[0], axis=1)))
    return ImmobilizationResult(
        theta=t,
        y=ys,
        max_drift=drift,
        lam=qs,
        trajectories=(Trajectory(t=t, q=qs, u=qds),),
        inverse=inverse,
        theta_of_trajectories=np.array([0.0]),
        completed=not stop,
        reason=f"stopped: {stop}" if stop else "completed",
    )
