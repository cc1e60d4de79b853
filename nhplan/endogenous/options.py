"""The solver's options: one frozen dataclass per task, checked once when it is built.

:class:`PlanOptions` (for :func:`~nhplan.endogenous.planner.plan_motion`) and
:class:`ImmobilizeOptions` (for :func:`~nhplan.endogenous.immobilization.immobilize`) hold
every default and every range. The Python API builds them from keyword arguments and the YAML
schema (:mod:`nhplan.config.schema`) builds them from ``task:``, so each default and each
range is written here only. A value out of range raises
:class:`~nhplan.exceptions.OptionError` (an :class:`~nhplan.exceptions.InputError`) with the
field's name, the range in words and the value found.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import InputError, OptionError
from .inverses import DEFAULT_COND_LIMIT, INVERSES

MODES = ("fixed", "adaptive")
#: how the constraint row enters the step (docs/constraints.md sec. 3)
CONSTRAINT_FORMS = ("egalitarian", "prioritarian")
#: YAML ``task.duration`` of a holonomic immobilization when the file gives none [s]
DEFAULT_DURATION = 10.0


def _choice(owner, name, value, choices):
    if not isinstance(value, str) or value not in choices:
        raise OptionError(owner, name, f"one of {list(choices)}", value)
    return value


def _number(owner, name, value, expected):
    """``float(value)`` when it is a finite number, else :class:`OptionError`."""
    if isinstance(value, bool):
        raise OptionError(owner, name, expected, value)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise OptionError(owner, name, expected, value) from None
    if not math.isfinite(x):
        raise OptionError(owner, name, f"a finite {expected.removeprefix('a ')}", value)
    return x


def _positive(owner, name, value, allow_none=False):
    if value is None and allow_none:
        return None
    x = _number(owner, name, value, "a number > 0")
    if x <= 0.0:
        raise OptionError(owner, name, "a number > 0", value)
    return x


def _integer(owner, name, value, minimum):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise OptionError(owner, name, f"an integer >= {minimum}", value)
    return int(value)


def _set(obj, name, value):
    object.__setattr__(obj, name, value)


def with_overrides(cls, owner: str, options, overrides: dict):
    """``options`` (default ``cls()``) with the keyword arguments ``overrides`` replacing fields.

    Raises:
        TypeError: a keyword that is not a field of ``cls`` (as Python does for a function).
        InputError: ``options`` is not a ``cls``.
    """
    unknown = sorted(set(overrides) - {f.name for f in dataclasses.fields(cls)})
    if unknown:
        raise TypeError(f"{owner}() got an unexpected keyword argument {unknown[0]!r}")
    if options is None:
        return cls(**overrides)
    if not isinstance(options, cls):
        raise InputError(
            f"{owner}: options: expected a {cls.__name__}, found {type(options).__name__}"
        )
    return dataclasses.replace(options, **overrides) if overrides else options


@dataclass(frozen=True)
class PlanOptions:
    """Options of :func:`~nhplan.endogenous.planner.plan_motion` (see its docstring).

    YAML keys (``task.*``) are the field names, except ``tol`` which YAML spells
    ``tolerance`` (docs/schema.md).
    """

    inverse: str = "dc"
    mode: str = "fixed"
    #: continuation step; ``(0, 1]`` in fixed mode, ``> 0`` in adaptive mode (unused there)
    gamma: float = 0.02
    #: stop when ``||K(lam) - goal|| < tol``
    tol: float = 1e-4
    max_iterations: int = 5000
    time_limit_s: float | None = None
    damping: float = 0.0
    divergence_factor: float = 1e3
    cond_limit: float = DEFAULT_COND_LIMIT
    trust_radius: float = 1.0
    min_alpha: float = 1e-6
    #: constraints: the penalised set is ``g + constraint_margin <= 0`` [units of g], while
    #: convergence is judged on the true ``g <= 1e-6`` (hysteresis of the active set)
    constraint_margin: float = 0.02
    #: constraints: ``"prioritarian"`` (sigma corrected in the null space of the task, the
    #: least-squares way when its rows are dependent) or ``"egalitarian"`` (sigma appended
    #: to the task); README "Constraints" has the measurements behind the default
    constraint_form: str = "prioritarian"
    #: constraints: number of time windows, one augmented state (one row of sigma) each;
    #: None: one per RK4 step (fewer when the grid has fewer steps)
    constraint_windows: int | None = 10
    #: constraints: at most this many detour restarts after a walk stalls against an obstacle
    #: (a waypoint beside it on each side, :mod:`nhplan.endogenous.escape`); 0: none, and no
    #: stall test either (the walk runs to its other stops, as before)
    constraint_escapes: int = 4
    #: a walk converged on its grid whose integration-error estimate is too large goes on
    #: on doubled grids up to this many RK4 steps (docs/trust.md); None: the space's grid only
    max_steps: int | None = None

    def __post_init__(self):
        own = "plan_motion"
        if self.max_steps is not None:
            _set(self, "max_steps", _integer(own, "max_steps", self.max_steps, 1))
        _choice(own, "constraint_form", self.constraint_form, CONSTRAINT_FORMS)
        margin = _number(own, "constraint_margin", self.constraint_margin, "a number >= 0")
        if margin < 0.0:
            raise OptionError(own, "constraint_margin", "a number >= 0", self.constraint_margin)
        _set(self, "constraint_margin", margin)
        if self.constraint_windows is not None:
            windows = _integer(own, "constraint_windows", self.constraint_windows, 1)
            _set(self, "constraint_windows", windows)
        _set(
            self,
            "constraint_escapes",
            _integer(own, "constraint_escapes", self.constraint_escapes, 0),
        )
        _choice(own, "inverse", self.inverse, INVERSES)
        _choice(own, "mode", self.mode, MODES)
        if self.mode == "fixed":
            gamma = _number(own, "gamma", self.gamma, "a number in (0, 1] in fixed mode")
            if not 0.0 < gamma <= 1.0:
                raise OptionError(own, "gamma", "a number in (0, 1] in fixed mode", self.gamma)
        else:
            gamma = _positive(own, "gamma", self.gamma)
        _set(self, "gamma", gamma)
        _set(self, "tol", _positive(own, "tol", self.tol))
        _set(self, "max_iterations", _integer(own, "max_iterations", self.max_iterations, 0))
        _set(self, "time_limit_s", _positive(own, "time_limit_s", self.time_limit_s, True))
        damping = _number(own, "damping", self.damping or 0.0, "a number >= 0")
        if damping < 0.0:
            raise OptionError(own, "damping", "a number >= 0", self.damping)
        _set(self, "damping", damping)
        for name in ("trust_radius", "min_alpha"):
            _set(self, name, _positive(own, name, getattr(self, name)))


@dataclass(frozen=True)
class ImmobilizeOptions:
    """Options of :func:`~nhplan.endogenous.immobilization.immobilize` (see its docstring).

    ``theta_end`` is used in the endogenous space (eq. (46)), ``duration`` by a holonomic
    system (eq. (41), required there); the other fields by both.
    """

    inverse: str = "dc"
    theta_end: float = 2.0
    duration: float | None = None
    samples: int = 101
    rtol: float = 1e-10
    atol: float = 1e-12
    fd_step: float = 1e-5
    n_trajectories: int = 5
    cond_limit: float = 1e12

    def __post_init__(self):
        own = "immobilize"
        _choice(own, "inverse", self.inverse, INVERSES)
        _set(self, "samples", _integer(own, "samples", self.samples, 2))
        _set(self, "theta_end", _positive(own, "theta_end", self.theta_end))
        _set(self, "duration", _positive(own, "duration", self.duration, True))
