r"""The paper's fixed iteration (``mode="fixed"``) as one compiled loop.

:func:`nhplan.systems.kernels.fixed_plan` runs
:math:`\lambda \leftarrow \lambda - \gamma J^\#(\lambda)(K(\lambda) - y_d)` with the rollout, the
metric, the right inverse (Cholesky of ``R`` and of ``D = J R^{-1} J^T``, ``cond(D)`` from its
eigenvalues) and the update in numba, so that an iteration costs one compiled evaluation.
At a singular stop the words of the reason (``sigma_min``, ``cond(D)``) come from the
reference :func:`~nhplan.endogenous.inverses.right_inverse` at the stopping point; every
other stop is worded by :mod:`nhplan.endogenous.reasons`, as the Python loop words it. It
takes the same steps and stops as the Python loop of :func:`nhplan.endogenous.plan_motion`,
which stays the reference (``tests/test_fixed_compiled.py`` checks the iterates, the stop
reasons and the histories against it) and the path of everything this one does not cover.

:func:`covers` says when :func:`~nhplan.endogenous.plan_motion` takes it: ``mode="fixed"``
without damping on a space with a compiled form (:attr:`EndogenousSpace.compiled
<nhplan.endogenous.endpoint.EndogenousSpace.compiled>`: a compiled rollout) whose output is a
selection of the state (:meth:`~nhplan.systems.System.output_selection`) and, for the DC
inverse, whose metric is the compiled constant-``M`` kernel
(:meth:`~nhplan.systems.System.numba_metric_kernel`): the ball, the differential drive (and
the car with the pseudoinverse). :func:`plan_fixed_compiled` then runs it. With a
``callback`` or a ``time_limit_s`` the loop runs in chunks of :data:`CHUNK` iterations, the
callback is called for each iteration of a chunk after it, and the time limit is checked after
the start point and between chunks (not between the iterations of a chunk).
"""

from __future__ import annotations

import time

import numpy as np

from ..exceptions import InputError, RolloutError
from ..systems import kernels
from . import reasons
from .backend import CompiledSpace
from .endpoint import EndogenousSpace
from .inverses import right_inverse
from .options import PlanOptions
from .results import PlanResult

#: iterations per compiled call when a callback or a time limit needs the loop back
CHUNK = 50
SINGULAR = (kernels.FIXED_SINGULAR_METRIC, kernels.FIXED_SINGULAR_COND, kernels.FIXED_SINGULAR_CHOL)


def covers(space: EndogenousSpace, opts: PlanOptions) -> bool:
    """True when the compiled loop runs ``opts`` on ``space`` (module docstring)."""
    c = space.compiled
    if opts.mode != "fixed" or opts.damping != 0.0 or c is None or c.selection is None:
        return False
    return opts.inverse == "pinv" or (opts.inverse == "dc" and c.metric is not None)


def _kernel_arguments(c: CompiledSpace, inverse: str) -> tuple:
    """The leading arguments of :func:`nhplan.systems.kernels.fixed_plan`: the kinematics and
    metric kernels, the DC flag, the output selection and the grid."""
    if inverse == "dc":
        mkind, mprm = c.metric.kind, c.metric.prm
    else:
        mkind, mprm = 0, np.zeros(0)
    g = c.grid
    return (c.kind, c.prm, mkind, mprm, inverse == "dc", c.selection,
            c.q0, float(g.h), g.p_nodes, g.p_mid, g.weights, c.m)  # fmt: skip


def plan_fixed_compiled(
    space: EndogenousSpace, lam, goal, opts: PlanOptions, callback=None, record_lam=False
) -> PlanResult:
    """:func:`~nhplan.endogenous.plan_motion` with ``mode="fixed"``, compiled, on a run the
    loop :func:`covers`.

    Raises:
        InputError: when it does not cover the run.
        RolloutError: when the rollout from ``lam`` is not finite.
    """
    if not covers(space, opts):
        raise InputError("plan_fixed_compiled: the compiled loop does not cover this run")
    args = _kernel_arguments(space.compiled, opts.inverse)
    start = time.perf_counter()
    s, nmax = space.s, int(opts.max_iterations)
    lam = np.array(lam, dtype=float)
    goal = np.ascontiguousarray(goal, dtype=float)
    errs = np.zeros(nmax + 1)
    conds = np.zeros(max(nmax, 1))
    lam_hist = np.zeros((nmax + 1, s) if record_lam else (1, s))
    info = np.zeros(3)
    chunked = callback is not None or opts.time_limit_s is not None
    it, n_eval, reported = 0, 0, 0
    reason = ""
    first = True
    while True:
        # chunked: the first call only evaluates the start (the time limit is then checked
        # before the first step, as the Python loop does)
        stop = (0 if first else min(nmax, it + CHUNK)) if chunked else nmax
        restart, first = not first, False
        status, new_it, evals = kernels.fixed_plan(
            *args, lam, goal, float(opts.gamma), float(opts.tol), it, stop, nmax,
            float(errs[0]), float(opts.divergence_factor), float(opts.cond_limit), errs, conds,
            lam_hist, info, restart,
        )  # fmt: skip
        it, n_eval = int(new_it), n_eval + int(evals)
        if status == kernels.FIXED_NONFINITE_START or not np.isfinite(errs[0]):
            raise RolloutError("plan_motion", "lam0")
        if callback is not None:
            for i in range(reported + 1, it + 1):
                callback(i, float(errs[i]))
            reported = it
        if status != kernels.FIXED_CHUNK:
            break
        if opts.time_limit_s is not None and time.perf_counter() - start > opts.time_limit_s:
            reason = reasons.time_limit(opts)
            break
    smin, cond, err = (float(x) for x in info)
    singular = status in SINGULAR
    ev = space.evaluate(lam, jacobian=singular, metric=singular and opts.inverse == "dc")
    if singular and not reason:
        # the words (sigma_min, cond(D) of a singular D are rounding noise) from the reference
        inv = right_inverse(ev.J, opts.inverse, ev.R, cond_limit=opts.cond_limit)
        reason = inv.diagnostics.reason or reasons.SINGULAR
    reason = reason or _reason(status, opts, err, float(errs[0]))
    n_conds = it + 1 if status == kernels.FIXED_NONFINITE else it
    converged = status == kernels.FIXED_CONVERGED
    return PlanResult(
        converged=bool(converged),
        iterations=it,
        jacobian_evaluations=n_eval,
        error=float(errs[it]),
        lam=lam.copy(),
        y=ev.y.copy(),
        goal=goal.copy(),
        error_history=errs[: it + 1].copy(),
        trajectory=space.trajectory(ev),
        inverse=opts.inverse,
        mode=opts.mode,
        reason=reason,
        condition_history=conds[:n_conds].copy(),
        damping=np.zeros(n_conds),
        lam_history=lam_hist[: it + 1].copy() if record_lam else None,
    )


def _reason(status, opts: PlanOptions, err, err0) -> str:
    """The words of a stop that is not singular."""
    if status == kernels.FIXED_CONVERGED:
        return reasons.CONVERGED
    if status == kernels.FIXED_MAX_ITER:
        return reasons.max_iterations(opts)
    if status == kernels.FIXED_NONFINITE:
        return reasons.nonfinite_step(opts)
    return reasons.diverged(opts, err, err0)
