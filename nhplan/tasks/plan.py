"""A plan: walk the endogenous space from ``lambda0`` until the output reaches ``task.goal``.

The solver is :func:`~nhplan.endogenous.plan_motion` with the run's constraint objects
(docs/constraints.md); ``result.json`` holds ``converged``, ``iterations``,
``jacobian_evaluations``, ``error``, ``goal``, ``y_final``, ``lambda`` and, for a constrained
run, the ``constraints`` block.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..endogenous.options import PlanOptions
from .base import (
    Progress,
    Task,
    as_list,
    check_coefficients,
    check_memory,
    fail,
    finite,
    number_text,
)
from .world import build_constraints, check_start


def constraints_record(result) -> dict | None:
    """The ``constraints`` block of ``result.json``, None for a run without constraints."""
    cons = getattr(result, "constraints", None)
    if cons is None:
        return None
    clearance = cons.min_clearance
    block = {
        "satisfied": bool(cons.satisfied),
        "max_limit_violation": finite(cons.max_limit_violation),
        "min_clearance": None if clearance is None else finite(clearance),
    }
    if not cons.satisfied and getattr(cons, "violated", ()):
        block["violated"] = list(cons.violated)  # which constraint functions, worst first
    return block


def constraints_line(inverse: str, block: dict) -> str:
    """The least clearance and the largest limit violation of one inverse, in words."""
    state = "hold" if block["satisfied"] else "VIOLATED"
    clear = block["min_clearance"]
    clear_txt = "no obstacles" if clear is None else f"least clearance {clear:.4g} m"
    viol_txt = number_text(block["max_limit_violation"], ".3g")
    which = f"; violated: {', '.join(block['violated'])}" if block.get("violated") else ""
    return (
        f"[{inverse}] constraints {state}: {clear_txt}, largest limit violation {viol_txt}{which}"
    )


@dataclass(frozen=True)
class PlanTask(Task):
    """``task.kind: plan`` -- reach ``goal`` (``r`` numbers) from ``lambda0``."""

    kind = "plan"
    options_class = PlanOptions

    goal: tuple[float, ...] = ()

    def check_lengths(self, config, system) -> None:
        s = check_coefficients(config, system)
        r = system.r
        if len(self.goal or ()) != r:
            names = ", ".join(system.output_names)
            extra = f": {names}" if names else ""
            raise fail(config, "task.goal", f"{r} numbers (r{extra})", len(self.goal))
        check_memory(config, system, s)

    def constraints(self, config, system) -> tuple[list, tuple[str, ...]]:
        """The run's constraint objects (its start checked against them) and the layer's
        warning lines, not yet shown."""
        out, lines = build_constraints(config, system)
        check_start(config, system, out)
        return out, lines

    def solve(self, config, system, inverse: str, space, constraints: list,
              progress: Progress | None = None):  # fmt: skip
        from ..endogenous import plan_motion

        lam0 = np.asarray(config.lambda0, dtype=float)
        callback = None
        if progress is not None:

            def callback(iteration, error, _inv=inverse):
                progress(_inv, iteration, error)

        options = self.options_for(inverse)
        extra = {"constraints": constraints} if constraints else {}
        return plan_motion(space, lam0, np.asarray(self.goal, dtype=float), options=options,
                           callback=callback, **extra)  # fmt: skip

    def record_fields(self, config, result) -> dict:
        fields = {
            "converged": bool(result.converged),
            "iterations": int(result.iterations),
            "jacobian_evaluations": int(result.jacobian_evaluations),
            "error": finite(result.error),
            "goal": as_list(result.goal),
            "y_final": as_list(result.y),
            "lambda": as_list(result.lam),
        }
        block = constraints_record(result)
        if block is None and config.constrained:  # every constraint asked for was empty (no
            # limits in the URDF): the solver planned without any, and none can be violated
            block = {"satisfied": True, "max_limit_violation": 0.0, "min_clearance": None}
        if block is not None:
            fields["constraints"] = block
        return fields

    def reason(self, result) -> str:
        return str(result.reason)

    def trajectory(self, result):
        return result.trajectory

    def write_plots(self, folder, system, result, constraints=(), world=None) -> None:
        from ..viz import plots

        extra = {"constraints": constraints} if constraints else {}
        extra.update(world or {})
        tolerance = self.options.tol
        plots.write_plan_plots(folder, system, result, tolerance=tolerance, **extra)

    def comparison(self, system, results, title: str, constraints=(), world=None):
        from ..viz import plots

        extra = {"constraints": constraints} if constraints else {}
        extra.update(world or {})
        return plots.compare_plans(system, results, title=title, **extra)

    @classmethod
    def succeeded(cls, record: dict, completed: bool) -> bool:
        return bool(record["converged"])

    @classmethod
    def result_lines(cls, inverse: str, record: dict, completed: bool, reason: str) -> list[str]:
        rec = record
        state = "converged" if rec["converged"] else f"NOT converged ({reason})"
        error = number_text(rec["error"], ".3e")
        lines = [
            f"[{inverse}] {state}: error {error} after {rec['iterations']} "
            f"iterations, {rec['jacobian_evaluations']} Jacobians, {rec['wall_time_s']:.2f} s"
        ]
        if "constraints" in rec:
            lines.append(constraints_line(inverse, rec["constraints"]))
        return lines

    @classmethod
    def legend(cls, record: dict, completed: bool) -> str:
        rec = record
        state = "converged" if rec["converged"] else "not converged"
        error = number_text(rec["error"], ".3g")
        return f"final error {error}, {state} after {rec['iterations']} iterations"

    @classmethod
    def summary_fields(cls, record: dict, completed: bool, reason: str) -> dict:
        rec = record
        return {
            "status": "converged" if rec["converged"] else "not_converged",
            "converged": rec["converged"],
            "iterations": rec["iterations"],
            "error": rec["error"],
            "wall_time_s": rec["wall_time_s"],
            "message": reason,
        }
