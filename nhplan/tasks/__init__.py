"""The tasks of a run, as objects that check, solve, record and draw themselves.

* :class:`PlanTask` (``task.kind: plan``) -- reach a goal output (:mod:`.plan`);
* :class:`EndogenousImmobilization` and :class:`HolonomicImmobilization`
  (``task.kind: immobilize``, for a non-holonomic and a holonomic system) -- keep the output
  still under an internal force (:mod:`.immobilize`).

The run file's parser (:func:`nhplan.config.parse_run`) chooses the class once, with
:func:`task_class`; :mod:`nhplan.run` then only calls its methods (:class:`.base.Task`). Code
that has only a record read back from ``result.json`` gets the class with :func:`for_record`,
e.g. ``for_record(rec).summary_fields(rec, completed, reason)``.
"""

from __future__ import annotations

from .base import Task, build_space, coefficient_count
from .immobilize import EndogenousImmobilization, HolonomicImmobilization, Immobilization
from .plan import PlanTask
from .world import build_constraints, check_start

#: ``task.kind`` -> (its task for a non-holonomic system, for a holonomic one)
KINDS: dict[str, tuple[type[Task], type[Task]]] = {
    "plan": (PlanTask, PlanTask),
    "immobilize": (EndogenousImmobilization, HolonomicImmobilization),
}

__all__ = [
    "KINDS",
    "EndogenousImmobilization",
    "HolonomicImmobilization",
    "Immobilization",
    "PlanTask",
    "Task",
    "build_constraints",
    "build_space",
    "check_start",
    "coefficient_count",
    "for_record",
    "task_class",
]


def holonomic(system: str) -> bool:
    """Whether the system kind is holonomic (:attr:`nhplan.systems.System.holonomic`)."""
    from ..systems import system_class

    return bool(system_class(system).holonomic)


def task_class(kind: str, system: str) -> type[Task]:
    """The task class of ``task.kind`` for the system kind ``system`` (both already valid)."""
    endogenous, in_time = KINDS[kind]
    if endogenous is in_time:
        return endogenous
    return in_time if holonomic(system) else endogenous


def for_record(record: dict) -> type[Task]:
    """The task class of a ``result.json`` record (its ``task`` and ``system`` fields).

    Raises:
        KeyError: the record's ``task`` is none of :data:`KINDS`.
    """
    return task_class(record["task"], record["system"])
