r"""Immobilization: move while the output stays where it is, under the internal force ``f0``.

Two tasks share ``task.kind: immobilize`` and the record (``theta``, ``y``, ``max_drift``):

* :class:`EndogenousImmobilization` -- a non-holonomic system, in the endogenous space over
  ``theta in [0, theta_end]`` (eq. (46)); ``f0`` has ``s`` numbers;
* :class:`HolonomicImmobilization` -- a holonomic system (a manipulator), in time over
  ``[0, duration]`` (eq. (41)), without ``horizon``, ``basis``, ``lambda0`` or ``steps``;
  ``f0`` has ``n`` numbers.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..endogenous.options import ImmobilizeOptions
from .base import (
    Progress,
    Task,
    as_list,
    check_coefficients,
    check_memory,
    fail,
    finite,
    grid_fields,
    number_text,
)


def floor_path(system, q) -> np.ndarray:
    """An (N, 3) path for the page: the system's :meth:`~nhplan.systems.System.planar_path`
    (the base on the floor, or a manipulator's output) just above the floor."""
    p = system.planar_path(q)
    z = np.full((len(p), 1), 0.002)
    return np.hstack([p, z])


@dataclass(frozen=True)
class Immobilization(Task):
    """What both immobilizations share: the force ``f0``, the record, the plots."""

    kind = "immobilize"
    options_class = ImmobilizeOptions
    #: what the record's ``theta`` runs over, as the result line names it
    over = "theta"

    f0: tuple[float, ...] = ()

    def record_fields(self, config, result) -> dict:
        return {
            "theta": as_list(result.theta),
            "y": as_list(result.y),
            "max_drift": finite(result.max_drift),
        }

    def trajectory(self, result):
        return result.trajectories[-1]

    def extra_traces(self, system, result) -> tuple:
        """The motions kept before the last, on the floor."""
        trajectories = getattr(result, "trajectories", ())
        if len(trajectories) > 1:
            return tuple(floor_path(system, tr.q) for tr in trajectories[:-1])
        return ()

    def write_plots(self, folder, system, result, constraints=(), world=None) -> None:
        from ..viz import plots

        plots.write_immobilization_plots(folder, system, result)

    def comparison(self, system, results, title: str, constraints=(), world=None):
        from ..viz import plots

        return plots.compare_immobilizations(system, results, title=title)

    @classmethod
    def succeeded(cls, record: dict, completed: bool) -> bool:
        return bool(completed)

    @classmethod
    def result_lines(cls, inverse: str, record: dict, completed: bool, reason: str) -> list[str]:
        rec = record
        state = "" if completed else f" -- NOT completed ({reason})"
        return [
            f"[{inverse}] max drift {number_text(rec['max_drift'], '.3e')} over {cls.over} in "
            f"[0, {rec['theta'][-1]:.4g}], {rec['wall_time_s']:.2f} s{state}"
        ]

    @classmethod
    def legend(cls, record: dict, completed: bool) -> str:
        drift = number_text(record["max_drift"], ".3g")
        return f"max drift {drift}" + ("" if completed else " (stopped)")

    @classmethod
    def summary_fields(cls, record: dict, completed: bool, reason: str) -> dict:
        return {
            "status": "done" if completed else "incomplete",
            "max_drift": record["max_drift"],
            "wall_time_s": record["wall_time_s"],
            "message": "" if completed else reason,
        }


@dataclass(frozen=True)
class EndogenousImmobilization(Immobilization):
    """``task.kind: immobilize`` of a non-holonomic system, over ``theta`` (eq. (46))."""

    def check_lengths(self, config, system) -> None:
        s = check_coefficients(config, system)
        if len(self.f0 or ()) != s:
            raise fail(config, "task.f0", f"{s} numbers (s = m (2H + 1))", len(self.f0))
        check_memory(config, system, s)

    def solve(self, config, system, inverse: str, space, constraints: list,
              progress: Progress | None = None):  # fmt: skip
        from ..endogenous import immobilize_endogenous

        lam0 = np.asarray(config.lambda0, dtype=float)
        options = self.options_for(inverse)
        from ..endogenous.integration import estimate

        result = immobilize_endogenous(space, lam0, np.asarray(self.f0, dtype=float),
                                       options=options)  # fmt: skip
        # the grid's integration error on the last motion (its verdict is the record's own)
        est = estimate(space, np.atleast_2d(result.lam)[-1])[0]
        return dataclasses.replace(result, integration=est, basis=space.basis)

    def record_fields(self, config, result) -> dict:
        return {**super().record_fields(config, result), **grid_fields(config, result)}


@dataclass(frozen=True)
class HolonomicImmobilization(Immobilization):
    """``task.kind: immobilize`` of a holonomic system (a manipulator), in time (eq. (41))."""

    in_space = False
    over = "t [s]"  # the record's theta is the time

    def check_lengths(self, config, system) -> None:
        n = system.n
        if len(self.f0 or ()) != n:
            raise fail(config, "task.f0", f"{n} numbers (n of the manipulator)", len(self.f0))

    def space(self, config, system):
        return None

    def solve(self, config, system, inverse: str, space, constraints: list,
              progress: Progress | None = None):  # fmt: skip
        from ..endogenous import immobilize_holonomic

        options = self.options_for(inverse)
        return immobilize_holonomic(
            system, np.asarray(config.q0), np.asarray(self.f0), options=options
        )
