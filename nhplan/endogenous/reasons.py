"""The words of every stop of :func:`~nhplan.endogenous.plan_motion` (``PlanResult.reason``).

Written once here for both loops: the Python walk (:mod:`nhplan.endogenous.planner`) and the
compiled fixed loop (:mod:`nhplan.endogenous.fixed_compiled`) say the same stop in the same
words. A singular stop's words (``sigma_min``, ``cond(D)``) are those of
:class:`~nhplan.endogenous.inverses.InverseDiagnostics`, :data:`SINGULAR` when it has none.
"""

from __future__ import annotations

from .options import PlanOptions

#: the reason of a converged run
CONVERGED = "converged"
#: a singular stop whose inverse gave no words of its own
SINGULAR = "singular Jacobian"


def max_iterations(opts: PlanOptions) -> str:
    """The iteration budget ``max_iterations`` is spent."""
    return f"max_iterations ({opts.max_iterations})"


def time_limit(opts: PlanOptions) -> str:
    """The wall-clock budget ``time_limit_s`` [s] is spent."""
    return f"time limit ({opts.time_limit_s:g} s)"


def diverged(opts: PlanOptions, err: float, err0: float) -> str:
    """``||e|| = err`` rose above ``divergence_factor`` times the initial error ``err0``."""
    return f"diverged (||e|| = {err:.3g} > {opts.divergence_factor:g} x initial {err0:.3g})"


def nonfinite_step(opts: PlanOptions) -> str:
    """A fixed step's rollout is not finite."""
    return (
        f"diverged (non-finite rollout after a step of gamma = {opts.gamma:g}; a smaller "
        "gamma or mode: adaptive may help)"
    )


def trust_region_collapsed(radius: float, alpha: float, norm_d: float) -> str:
    """Adaptive mode: the trust radius is below ``min_alpha`` of the Newton step."""
    return (
        f"trust region collapsed (radius {radius:.3g} = {alpha:.3g} x the Newton step {norm_d:.3g})"
    )


def line_search_failed(rejections: dict[str, int]) -> str:
    """Adaptive mode: every trial step was rejected; ``rejections`` counts them by cause."""
    tried = ", ".join(f"{k} x{v}" for k, v in sorted(rejections.items()))
    return f"line search failed (every trial step rejected: {tried})"


def stalled(err: float, decrease: float, steps: int) -> str:
    """A constrained walk's ``||(e, sigma)|| = err`` went down by less than ``decrease``
    (relative) in ``steps`` steps."""
    return (
        f"stalled (||(e, sigma)|| = {err:.3g}, down by less than {decrease:.0%} in {steps} steps)"
    )


def after_escapes(reason: str, tried: int) -> str:
    """The stop ``reason`` of the best walk after ``tried`` detour restarts."""
    return f"{reason} (after {tried} detour restarts)"


def constraints_violated(reason: str, names=()) -> str:
    """The task error is below ``tol`` but a constraint does not hold (the walk stopped for
    ``reason``); ``names``: the violated constraint functions, worst first, when known."""
    which = f": {', '.join(names)}" if names else ""
    return f"constraints violated ({reason}){which}"


def at_limits(reason: str, names) -> str:
    """The walk stopped for ``reason`` short of the goal, every constraint held, with the
    limits ``names`` at their bound."""
    return f"{reason}; at their limits: {', '.join(names)}" if names else reason
