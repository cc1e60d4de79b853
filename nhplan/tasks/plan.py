"""A plan: walk the endogenous space from ``lambda0`` until the output reaches ``task.goal``.

The solver is :func:`~nhplan.endogenous.plan_motion` with the run's constraint objects
(docs/constraints.md); ``result.json`` holds ``converged``, ``iterations``,
``jacobian_evaluations``, ``error``, ``goal``, ``y_final``, ``lambda`` and, for a constrained
run, the ``constraints`` block.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..endogenous.options import PlanOptions
from .base import (
    Progress,
    Task,
    as_list,
    build_space,
    check_coefficients,
    check_memory,
    coefficient_count,
    fail,
    finite,
    grid_fields,
    number_text,
)
from .seeding import check_seed, seed_run, wants_seed
from .timing import (
    dense_report,
    full_coefficients,
    has_velocity_limits,
    is_auto,
    nominal,
    rescale,
    split,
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


#: the kinds with a wheeled base (``result.json``: ``path_length_m``, ``cusps``)
WHEELED = ("differential_drive", "car", "mobile_manipulator")


def path_fields(config, result) -> dict:
    """``seed`` (a seeded run), ``path_length_m`` and ``cusps`` (a wheeled base) of a plan."""
    from ..routes import path_length, speed_cusps

    out = {}
    seed = getattr(result, "seed", None)
    if seed is not None:
        out["seed"] = seed.block()
    if config.robot.system in WHEELED:
        traj = result.trajectory
        out["path_length_m"] = finite(path_length(traj.q))
        out["cusps"] = speed_cusps(traj.t, np.asarray(traj.u, dtype=float)[:, 0])
    return out


def seed_line(inverse: str, rec: dict) -> str:
    """The seed's route and the plan's path, in words."""
    sd = rec["seed"]
    if not sd["found"]:
        return f"[{inverse}] seed: {sd['planner']} found no route in {sd['time_s']:.2f} s"
    plan = ""
    if rec.get("path_length_m") is not None:
        plan = f"; plan {rec['path_length_m']:.4g} m, {rec['cusps']} cusps"
    return (f"[{inverse}] seed: {sd['planner']} route {sd['path_length_m']:.4g} m, "
            f"{sd['cusps']} cusps in {sd['time_s']:.2f} s{plan}")  # fmt: skip


@dataclass(frozen=True)
class PlanTask(Task):
    """``task.kind: plan`` -- reach ``goal`` (``r`` numbers) from ``lambda0``."""

    kind = "plan"
    options_class = PlanOptions

    goal: tuple[float, ...] = ()

    def check_lengths(self, config, system) -> None:
        check_seed(config, system)
        s = (check_coefficients(config, system) if config.lambda0 is not None
             else coefficient_count(config, system.m))  # fmt: skip
        r = system.r
        if len(self.goal or ()) != r:
            names = ", ".join(system.output_names)
            extra = f": {names}" if names else ""
            raise fail(config, "task.goal", f"{r} numbers (r{extra})", len(self.goal))
        if getattr(config, "rest", False) and config.basis.harmonics < 1:
            raise fail(
                config,
                "task.rest",
                "basis.harmonics >= 1 with task.rest: true (with "
                "H = 0 the only controls at rest at both ends are zero)",
                "harmonics: 0",
            )
        check_memory(config, system, s)

    def constraints(self, config, system) -> tuple[list, tuple[str, ...]]:
        """The run's constraint objects (its start checked against them) and the layer's
        warning lines, not yet shown; ``horizon: auto`` is refused without a velocity-type
        limit among them."""
        out, lines = build_constraints(config, system)
        if is_auto(config) and not has_velocity_limits(out, system.m):
            raise fail(config, "horizon", "auto needs a speed, velocity or acceleration limit",
                       "auto")  # fmt: skip
        check_start(config, system, out)
        return out, lines

    def space(self, config, system):
        """The endogenous space; None for ``horizon: auto`` and a seeded run (:meth:`solve`
        builds it on the nominal horizon or the route's)."""
        if is_auto(config) or wants_seed(config):
            return None
        return super().space(config, system)

    def solve(self, config, system, inverse: str, space, constraints: list,
              progress: Progress | None = None):  # fmt: skip
        from ..endogenous import plan_motion

        callback = None
        if progress is not None:

            def callback(iteration, error, _inv=inverse):
                progress(_inv, iteration, error)

        options = self.options_for(inverse)
        if config.steps_auto:  # the grid refined where it cannot resolve the motion
            options = dataclasses.replace(options, max_steps=config.max_steps)
        goal = np.asarray(self.goal, dtype=float)
        auto = is_auto(config)
        route = None
        if wants_seed(config):  # a route of OMPL gives lambda0 (and the basis it needs)
            config, route, space = seed_run(config, system, goal, constraints,
                                            None if auto else float(config.horizon))  # fmt: skip
            if config.lambda0 is None:  # no route and nothing to walk from
                return self._unseeded(config, system, goal, route, options, constraints)
            if space is None and not auto:  # no route: the run's own space
                space = build_space(config, system)
        lam0 = np.asarray(config.lambda0, dtype=float)
        walk_constraints = constraints
        if auto:  # walk without the velocity-type limits, which the rescaling keeps
            if route is None or not route.found:
                horizon = nominal(config, system, goal, constraints)
                space = build_space(config, system, horizon=horizon)
            walk_constraints = split(constraints, system.m)[3]
        if hasattr(space.basis, "reduce"):  # task.rest: lambda0 projected onto the rest basis
            lam0 = space.basis.reduce(lam0, system.m)
        extra = {"constraints": walk_constraints} if walk_constraints else {}
        result = plan_motion(space, lam0, goal, options=options, callback=callback,
                             **extra)  # fmt: skip
        if auto:
            result = rescale(config, system, result, space, goal, constraints, options.tol)
        if route is not None:
            result = dataclasses.replace(result, seed=route)
        return full_coefficients(space.basis, result, system.m)

    def _unseeded(self, config, system, goal, route, options, constraints):
        """The run when no route was found and the file has no ``lambda0``: the motion at
        rest, not converged (exit 1), its reason saying why."""
        from ..endogenous import plan_motion

        horizon = nominal(config, system, goal, constraints) if is_auto(config) else None
        space = build_space(config, system, horizon=horizon)
        lam = np.zeros(space.s)
        result = plan_motion(space, lam, goal, options=options, max_iterations=0)
        reason = (f"no route: {route.planner} found none in the seed's time, and the run has "
                  "no lambda0 to walk from")  # fmt: skip
        return dataclasses.replace(result, converged=False, reason=reason, seed=route,
                                   constraints=dense_report(space, lam, constraints))  # fmt: skip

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
        fields.update(grid_fields(config, result))
        if is_auto(config):  # the horizon the rescaled plan uses
            fields["horizon"] = float(result.trajectory.t[-1])
        block = constraints_record(result)
        if block is None and config.constrained:  # every constraint asked for was empty (no
            # limits in the URDF): the solver planned without any, and none can be violated
            block = {"satisfied": True, "max_limit_violation": 0.0, "min_clearance": None}
        if block is not None:
            fields["constraints"] = block
        fields.update(path_fields(config, result))
        return fields

    def reason(self, result) -> str:
        return str(result.reason)

    def trajectory(self, result):
        return result.trajectory

    def extra_traces(self, system, result) -> tuple:
        """The seed's route on the floor (drawn thin beside the plan on the page)."""
        seed = getattr(result, "seed", None)
        if seed is None or not seed.found:
            return ()
        route = np.zeros((len(seed.poses), 3))
        route[:, :2] = seed.poses[:, :2]
        route[:, 2] = 0.001
        return (route,)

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
        grid = rec.get("integration")
        if grid is not None:  # the grid the motion is on and its own error (docs/trust.md)
            estimate = number_text(grid["error_estimate"], ".2g")
            lines.append(f"[{inverse}] grid: {grid['steps']} RK4 steps, integration error "
                         f"{estimate}")  # fmt: skip
        if "horizon" in rec:  # horizon: auto
            lines.append(f"[{inverse}] horizon auto: T = {rec['horizon']:.4g} s")
        if "constraints" in rec:
            lines.append(constraints_line(inverse, rec["constraints"]))
        if "seed" in rec:
            lines.append(seed_line(inverse, rec))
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
