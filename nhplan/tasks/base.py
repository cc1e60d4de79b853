"""What every task of a run shares: its inputs, the checks against the system, the record.

A task is a frozen value made where the run file is parsed (:func:`nhplan.config.parse_run`):
the solver's options (:class:`~nhplan.endogenous.options.PlanOptions` or
:class:`~nhplan.endogenous.options.ImmobilizeOptions`, for the first inverse), the inverses and
its own input (a plan's goal, an immobilization's force). It checks the run's lengths against
the loaded system, builds what its solver needs, solves one inverse, records the result
(``result.json``) and draws it. Code that has only a record read back from ``result.json``
gets the task's class from :func:`nhplan.tasks.for_record`; the class methods taking a record
(:meth:`Task.succeeded`, :meth:`Task.result_lines`, :meth:`Task.legend`,
:meth:`Task.summary_fields`) need no instance.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..exceptions import ConfigError

#: ``progress(inverse, iteration, error)`` -- called by plans every iteration.
Progress = Callable[[str, int, float], None]


def fail(config, path: str, expected: str, found: object = None) -> ConfigError:
    """The :class:`~nhplan.exceptions.ConfigError` of a run, naming its file."""
    return ConfigError(path, expected, found, source=config.source)


def finite(x) -> float | None:
    """``float(x)``, or None when it is not finite (JSON holds finite numbers only)."""
    x = float(x)
    return x if math.isfinite(x) else None


def number_text(x: float | None, spec: str) -> str:
    """A recorded number in ``spec`` format, "not finite" for one recorded as None."""
    return "not finite" if x is None else format(x, spec)


def as_list(a) -> list:
    """A numpy array as nested lists of finite floats (non-finite -> None)."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        return finite(arr)
    return [as_list(v) for v in arr] if arr.ndim > 1 else [finite(v) for v in arr]


def coefficient_count(config, m: int) -> int:
    """``s = m (2H + 1)`` for the trigonometric basis (docs/schema.md, ``basis.harmonics``)."""
    return m * (2 * config.basis.harmonics + 1)


def run_basis(config):
    """The run's one-input basis: trigonometric, restricted to the functions that vanish at
    both ends (:class:`~nhplan.endogenous.RestBasis`) with ``task.rest: true``."""
    from ..endogenous import RestBasis, TrigonometricBasis

    base = TrigonometricBasis(harmonics=config.basis.harmonics)
    return RestBasis(base) if getattr(config, "rest", False) else base


def build_space(config, system, horizon: float | None = None):
    """The endogenous space a run's ``q0``, ``horizon`` (or the one given), ``basis`` and
    ``steps`` give."""
    from ..endogenous import EndogenousSpace

    return EndogenousSpace(
        system,
        np.asarray(config.q0, dtype=float),
        horizon=config.horizon if horizon is None else horizon,
        basis=run_basis(config),
        steps=config.steps,
    )


def walked_space(space, result):
    """The space ``result`` was computed on: ``space``, or its refined grid when the walk went
    on on finer ones (``steps: auto``, docs/trust.md)."""
    est = getattr(result, "integration", None)
    if est is None or int(est.steps) == int(space.steps):
        return space
    from ..endogenous.integration import finer_space

    return finer_space(space, int(est.steps) // int(space.steps))


def result_basis(result):
    """The one-input basis ``result.lam`` is written in (the full trigonometric one of a rest
    basis), or None for a result that does not say."""
    basis = getattr(result, "basis", None)
    return getattr(basis, "base", basis)


def grid_fields(config, result) -> dict:
    """``steps``, ``basis`` and ``integration`` of ``result.json``: the grid and the basis the
    result's ``lambda`` was computed on and the grid's integration error (docs/trust.md);
    none for a result without an estimate."""
    est = getattr(result, "integration", None)
    if est is None:
        return {}
    harmonics = getattr(result_basis(result), "harmonics", config.basis.harmonics)
    return {
        "steps": int(est.steps),
        "basis": {"kind": config.basis.kind, "harmonics": int(harmonics),
                  "rest": bool(getattr(config, "rest", False))},
        "integration": est.block(),
    }  # fmt: skip


def check_memory(config, system, s: int) -> None:
    """Refuse, naming ``steps``, a run too large for the machine (:mod:`nhplan.memory`)."""
    from ..memory import check_run_memory

    robot = getattr(system, "robot", None)
    nq = int(robot.model.nq) if robot is not None else None
    inverses = len(config.task.inverse)
    check_run_memory(system.n, system.m, s, config.steps, nq, inverses, source=config.source)


def check_coefficients(config, system) -> int:
    """Check ``lambda0`` has ``s = m (2H + 1)`` numbers; returns ``s``."""
    m = system.m
    s = coefficient_count(config, m)
    h = config.basis.harmonics
    if len(config.lambda0 or ()) != s:
        raise fail(
            config, "lambda0", f"{s} numbers (s = m (2H + 1) = {m} x {2 * h + 1})",
            len(config.lambda0),
        )  # fmt: skip
    return s


@dataclass(frozen=True)
class Task:
    """A run's task: the solver's options, the inverses (one motion each) and its input.

    Subclasses set :attr:`kind` (the ``task`` field of ``result.json``), :attr:`options_class`
    and :attr:`in_space` (the task walks in the endogenous space: the run has ``horizon``,
    ``basis``, ``lambda0`` and ``steps``).

    Attributes:
        options: the solver's options for the first inverse (a run replaces ``inverse``).
        inverse: the inverses, one motion each, e.g. ``("dc", "pinv")``.
    """

    kind: ClassVar[str]
    options_class: ClassVar[type]
    in_space: ClassVar[bool] = True

    options: Any
    inverse: tuple[str, ...] = ("dc",)

    def options_for(self, inverse: str):
        """The solver's options for one inverse."""
        return dataclasses.replace(self.options, inverse=inverse)

    # -- before solving ---------------------------------------------------------------------
    def check(self, config, system) -> None:
        """Check the lengths of the run's vectors against the system (``n, m, r``).

        Raises:
            ConfigError: naming the key path, what was expected and what was found.
        """
        n = system.n
        if len(config.q0) != n:
            raise fail(config, "q0", f"{n} numbers (n of {config.robot.system})",
                       f"{len(config.q0)}")  # fmt: skip
        self.check_lengths(config, system)

    def check_lengths(self, config, system) -> None:
        """The task's own lengths (after ``q0``'s)."""
        raise NotImplementedError

    def constraints(self, config, system) -> tuple[list, tuple[str, ...]]:
        """The run's constraint objects and the layer's warning lines (none here)."""
        return [], ()

    def space(self, config, system):
        """The endogenous space the task walks in, or None (a task in time)."""
        return build_space(config, system)

    # -- solving and recording --------------------------------------------------------------
    def solve(self, config, system, inverse: str, space, constraints: list,
              progress: Progress | None = None):  # fmt: skip
        """Run the solver for one inverse; returns its result."""
        raise NotImplementedError

    def record_fields(self, config, result) -> dict:
        """The task's own fields of ``result.json``."""
        raise NotImplementedError

    def record(self, config, result, wall_time_s: float) -> dict:
        """``result.json``: name, system, inverse, task, the task's fields, the wall time."""
        head = {"name": config.name, "system": config.robot.system, "inverse": result.inverse}
        fields = self.record_fields(config, result)
        return {**head, "task": self.kind, **fields, "wall_time_s": float(wall_time_s)}

    def reason(self, result) -> str:
        """Why the solver stopped, in words (``"converged"``, ``"completed"``, ...)."""
        return str(getattr(result, "reason", "completed"))

    def trajectory(self, result):
        """The motion a result is drawn and saved with."""
        raise NotImplementedError

    def extra_traces(self, system, result) -> tuple:
        """More paths the page draws thin beside the motion (none here)."""
        return ()

    def write_plots(self, folder, system, result, constraints=(), world=None) -> None:
        """The PNG plots of one inverse (``world``: what is drawn of the world besides the
        obstacles, keyword arguments of the plots: ``world_map``, ``frame_offset``)."""
        raise NotImplementedError

    def comparison(self, system, results, title: str, constraints=(), world=None):
        """The side-by-side figure of the inverses (``comparison.png``; ``world`` as in
        :meth:`write_plots`)."""
        raise NotImplementedError

    # -- from a record (result.json) alone ---------------------------------------------------
    @classmethod
    def succeeded(cls, record: dict, completed: bool) -> bool:
        """Whether the inverse did what was asked (else ``nhplan run`` exits 1)."""
        raise NotImplementedError

    @classmethod
    def result_lines(cls, inverse: str, record: dict, completed: bool, reason: str) -> list[str]:
        """The lines ``nhplan run`` prints when an inverse is solved."""
        raise NotImplementedError

    @classmethod
    def legend(cls, record: dict, completed: bool) -> str:
        """How the inverse ended, for the page's legend."""
        raise NotImplementedError

    @classmethod
    def summary_fields(cls, record: dict, completed: bool, reason: str) -> dict:
        """The columns of the inverse's row in a batch's ``summary.csv``."""
        raise NotImplementedError
