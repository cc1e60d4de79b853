r"""The paper's fixed iteration (``mode="fixed"``) as one compiled loop.

:func:`nhplan.systems.kernels.fixed_plan` runs
:math:`\lambda \leftarrow \lambda - \gamma J^\#(\lambda)(K(\lambda) - y_d)` with the rollout, the
metric, the right inverse (Cholesky of ``R`` and of ``D = J R^{-1} J^T``, ``cond(D)`` from its
eigenvalues) and the update in numba, so that an iteration costs one compiled evaluation.
At a singular stop the words of the reason (``sigma_min``, ``cond(D)``) come from the
reference :func:`~nhplan.endogenous.inverses.right_inverse` at the stopping point. It
takes the same steps and stops as the Python loop of :func:`nhplan.endogenous.plan_motion`,
which stays the reference (``tests/test_fixed_compiled.py`` checks the iterates, the stop
reasons and the histories against it) and the path of everything this one does not cover.

Used by :func:`~nhplan.endogenous.plan_motion` for ``mode="fixed"`` without damping when the
space's system has a compiled rollout, an output that is a selection of the state
(:meth:`~nhplan.systems.System.output_selection`) and, for the DC inverse, a compiled
constant-``M`` metric (:meth:`~nhplan.systems.System.numba_metric_kernel`): the ball, the
differential drive (and the car with the pseudoinverse). With a ``callback`` or a
``time_limit_s`` the loop runs in chunks of :data:`CHUNK` iterations, the callback is called
for each iteration of a chunk after it, and the time limit is checked after the start point
and between chunks (not between the iterations of a chunk).
"""

from __future__ import annotations

import time

import numpy as np

from ..exceptions import RolloutError
from ..systems import kernels
from ..systems.base import System
from .endpoint import EndogenousSpace
from .inverses import right_inverse
from .options import PlanOptions
from .results import PlanResult

#: iterations per compiled call when a callback or a time limit needs the loop back
CHUNK = 50
SINGULAR = (kernels.FIXED_SINGULAR_METRIC, kernels.FIXED_SINGULAR_COND, kernels.FIXED_SINGULAR_CHOL)


def compiled_spec(space: EndogenousSpace, inverse: str) -> tuple | None:
    """The compiled forms the loop needs, or None when the space lacks one."""
    system = space.system
    if not space.compiled or not isinstance(system, System):
        return None
    sel = system.output_selection()
    if sel is None:
        return None
    kind, prm = space._rollout_arg
    if inverse == "dc":
        if space._metric_spec is None:
            return None
        mkind, mprm = space._metric_spec
    elif inverse == "pinv":
        mkind, mprm = 0, np.zeros(0)
    else:
        return None
    return (
        int(kind),
        np.asarray(prm, dtype=float),
        int(mkind),
        np.asarray(mprm, dtype=float),
        inverse == "dc",
        np.asarray(sel, dtype=np.int64),
    )


def plan_fixed_compiled(
    space: EndogenousSpace, lam, goal, opts: PlanOptions, callback=None, record_lam=False
) -> PlanResult | None:
    """:func:`~nhplan.endogenous.plan_motion` with ``mode="fixed"``, compiled; None when the
    space has no compiled form for it (the caller then runs the Python loop)."""
    if opts.mode != "fixed" or opts.damping != 0.0:
        return None
    spec = compiled_spec(space, opts.inverse)
    if spec is None:
        return None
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
            *spec, space.q0, float(space.h), space._p_nodes, space._p_mid, space.weights,
            space.m, lam, goal, float(opts.gamma), float(opts.tol), it, stop, nmax,
            float(errs[0]), float(opts.divergence_factor), float(opts.cond_limit), errs, conds,
            lam_hist, info, restart,
        )  # fmt: skip
        it, n_eval = int(new_it), n_eval + int(evals)
        if status == kernels.FIXED_NONFINITE_START:
            raise RolloutError("plan_motion", "lam0")
        if callback is not None:
            for i in range(reported + 1, it + 1):
                callback(i, float(errs[i]))
            reported = it
        if status != kernels.FIXED_CHUNK:
            break
        if opts.time_limit_s is not None and time.perf_counter() - start > opts.time_limit_s:
            reason = f"time limit ({opts.time_limit_s:g} s)"
            break
    smin, cond, err = (float(x) for x in info)
    singular = status in SINGULAR
    ev = space.evaluate(lam, jacobian=singular, metric=singular and opts.inverse == "dc")
    if singular and not reason:
        # the words (sigma_min, cond(D) of a singular D are rounding noise) from the reference
        inv = right_inverse(ev.J, opts.inverse, ev.R, cond_limit=opts.cond_limit)
        reason = inv.diagnostics.reason or "singular Jacobian"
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


def nonfinite_step_reason(opts: PlanOptions) -> str:
    """The stop reason of a fixed step whose rollout is not finite (both loops say it so)."""
    return (
        f"diverged (non-finite rollout after a step of gamma = {opts.gamma:g}; a smaller "
        "gamma or mode: adaptive may help)"
    )


def _reason(status, opts: PlanOptions, err, err0) -> str:
    """The Python loop's words for a stop that is not singular (planner.plan_motion)."""
    if status == kernels.FIXED_CONVERGED:
        return "converged"
    if status == kernels.FIXED_MAX_ITER:
        return f"max_iterations ({opts.max_iterations})"
    if status == kernels.FIXED_NONFINITE:
        return nonfinite_step_reason(opts)
    return f"diverged (||e|| = {err:.3g} > {opts.divergence_factor:g} x initial {err0:.3g})"
