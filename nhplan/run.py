r"""Execute one validated run and write its files exactly as SPEC sec. 4.

``DIR/INV/result.json``, ``DIR/INV/trajectory.npz`` (``t``, ``q``, ``u``), ``DIR/INV/*.png``,
``DIR/animation.html`` and ``DIR/config.yaml`` (the resolved run). Every file is written
atomically; numbers in JSON are always finite (a non-finite value would be written as
``null``, and never occurs for a solver result).

Before that, a run is assembled here: :func:`load_run` reads and checks the YAML
(:mod:`nhplan.config`), loads the system it names (:func:`load_system_for`, cached per
process) and checks the lengths against it (:func:`check_dimensions`).

Used by ``nhplan run`` and by every case of ``nhplan batch``.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .atomic import write_json, write_npz, write_text
from .config.schema import RunConfig
from .config.yaml_io import Checker
from .endogenous.results import PlanResult
from .exceptions import ConfigError, InputError, RolloutError

log = logging.getLogger(__name__)

#: ``progress(inverse, iteration, error)`` -- called by plans every iteration.
Progress = Callable[[str, int, float], None]


@dataclass(frozen=True)
class Outcome:
    """What one inverse of a run produced: the solver's result and the record written."""

    inverse: str
    result: object  # PlanResult | ImmobilizationResult
    record: dict  # the content of result.json
    reason: str  # why it stopped: "converged", "max_iterations (5000)", "completed", ...
    #: where the motion leaves the URDF's joint limits (not enforced by the method), in words
    warnings: tuple[str, ...] = ()
    #: the run's constraint objects (SPEC sec. 7), empty for an unconstrained run
    constraints: tuple = ()

    @property
    def converged(self) -> bool | None:
        return self.record.get("converged")

    @property
    def completed(self) -> bool:
        """An immobilization reached its end (a plan: always True)."""
        return bool(getattr(self.result, "completed", True))


# ---------------------------------------------------------------------------------------------
# Assembling a run: the system (cached per process) and the lengths checked against it
# ---------------------------------------------------------------------------------------------
_SYSTEM_CACHE: dict[tuple, Any] = {}


def load_system_for(config: RunConfig):
    """Load (and cache per process) the system a run names.

    Errors of the constraint layer (missing joints, bad URDF, unknown options) pass through as
    the :class:`~nhplan.exceptions.NhplanError` subclasses the systems raise.
    """
    opts = config.robot.options()
    key = (config.robot.urdf, config.robot.system, repr(sorted(opts.items())))
    if key not in _SYSTEM_CACHE:
        from .systems import load_system

        try:
            _SYSTEM_CACHE[key] = load_system(config.robot.urdf, kind=config.robot.system, **opts)
        except ConfigError as exc:
            # a robot key of the run (robot.frame, robot.wheels, ...): name the run file
            if config.source is None or exc.source == config.source:
                raise
            raise ConfigError(
                exc.path, exc.expected, exc.found, source=config.source, hint=exc.hint
            ) from None
    return _SYSTEM_CACHE[key]


def coefficient_count(config: RunConfig, m: int) -> int:
    """``s = m (2H + 1)`` for the trigonometric basis (SPEC sec. 1)."""
    return m * (2 * config.basis.harmonics + 1)


def check_dimensions(config: RunConfig, system) -> None:
    """Phase 2: lengths of ``q0``, ``lambda0``, ``f0`` and ``goal`` against ``n, m, r, s``."""
    c = Checker(config.source)
    n, m, r = system.n, system.m, system.r
    if len(config.q0) != n:
        raise c.fail("q0", f"{n} numbers (n of {config.robot.system})", f"{len(config.q0)}")
    if config.holonomic_immobilization:
        if len(config.task.f0 or ()) != n:
            raise c.fail("task.f0", f"{n} numbers (n of the manipulator)", len(config.task.f0))
        return
    s = coefficient_count(config, m)
    h = config.basis.harmonics
    if len(config.lambda0 or ()) != s:
        raise c.fail(
            "lambda0", f"{s} numbers (s = m (2H + 1) = {m} x {2 * h + 1})", len(config.lambda0)
        )
    if config.task.kind == "plan":
        if len(config.task.goal or ()) != r:
            names = ", ".join(system.output_names)
            extra = f": {names}" if names else ""
            raise c.fail("task.goal", f"{r} numbers (r{extra})", len(config.task.goal))
    else:
        if len(config.task.f0 or ()) != s:
            raise c.fail("task.f0", f"{s} numbers (s = m (2H + 1))", len(config.task.f0))
    _check_memory(config, system, s)


def _check_memory(config: RunConfig, system, s: int) -> None:
    """Refuse, naming ``steps``, a run too large for the machine (:mod:`nhplan.memory`)."""
    from .memory import check_run_memory

    robot = getattr(system, "robot", None)
    nq = int(robot.model.nq) if robot is not None else None
    inverses = len(config.task.inverse)
    check_run_memory(system.n, system.m, s, config.steps, nq, inverses, source=config.source)


def load_run(path: str | Path, check_system: bool = True) -> RunConfig:
    """Read, validate and (by default) check a run file against its system.

    Raises:
        ConfigError: bad YAML, schema or lengths; other :class:`NhplanError` subclasses from
            loading the robot.
    """
    from .config import parse_run, read_yaml

    data = read_yaml(path)
    config = parse_run(data, source=str(path), base_dir=Path(path).resolve().parent)
    if check_system:
        system = load_system_for(config)
        check_dimensions(config, system)
        check_start(config, system, build_constraints(config, system)[0])
    return config


# ---------------------------------------------------------------------------------------------
# SPEC sec. 7: the constraint objects of a run (the ones the Python API takes) and its start
# ---------------------------------------------------------------------------------------------
def build_constraints(config: RunConfig, system) -> tuple[list, tuple[str, ...]]:
    """The run's :mod:`nhplan.constraints` objects for ``plan_motion(..., constraints=...)``
    (none for a run without ``world`` and ``task.constraints``) and the warning lines of the
    layer (limits asked of a URDF that sets none), not yet shown.

    Raises:
        ConfigError: obstacles for a fixed-base system, or no footprint for them.
    """
    if not config.constrained:
        return [], ()
    import warnings

    from .constraints import (
        ConstraintWarning,
        JointLimits,
        Obstacles,
        VelocityLimits,
        footprint_from_system,
    )
    from .exceptions import GeometryError

    c = Checker(config.source)
    opts = config.constraints
    out: list = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConstraintWarning)
        if opts is not None and opts.limits:
            out.append(JointLimits(system))
        if opts is not None and opts.velocity_limits:
            out.append(VelocityLimits(system))
    lines = []
    for w in caught:
        if issubclass(w.category, ConstraintWarning):
            lines.append(" ".join(str(w.message).split()))
        else:  # not ours: pass it on
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if config.obstacles:
        if system.robot.root == "fixed":
            raise c.fail("world.obstacles", "a system with a mobile base (the footprint moves "
                         "with q[0:3])", config.robot.system)  # fmt: skip
        if config.footprint is not None:
            footprint = np.asarray(config.footprint, dtype=float)
        else:
            try:
                footprint = footprint_from_system(system)
            except GeometryError as exc:
                raise c.fail("robot.footprint", exc.expected, exc.found) from None
        clearance = opts.clearance if opts is not None else 0.0
        obstacles = [ob.build() for ob in config.obstacles]
        out.append(Obstacles(obstacles, footprint, clearance=clearance))
    return out, tuple(lines)


def check_start(config: RunConfig, system, constraints: list, tol: float = 1e-9) -> None:
    """Refuse a start that already breaks a position constraint: the footprint at ``q0``
    within the clearance of an obstacle, or ``q0`` outside its joint limits.

    Raises:
        ConfigError: ``q0``, naming the obstacle (``world.obstacles[i]``) or the joint.
    """
    from .constraints import JointLimits, Obstacles

    c = Checker(config.source)
    q0 = np.asarray(config.q0, dtype=float)[None, :]
    u0 = np.zeros((1, system.m))
    for con in constraints:
        if isinstance(con, Obstacles):
            d = con.distances(q0)[0][0].min(axis=1)  # per obstacle, least over the discs
            j = int(np.argmin(d))
            if d[j] < con.clearance - tol:
                ob = config.obstacles[j]
                raise c.fail(
                    "q0",
                    f"a start whose footprint keeps the clearance {con.clearance:g} m from "
                    f"world.obstacles[{j}] ({ob.kind} at {list(ob.center)})",
                    f"distance {d[j]:.4g} m",
                )
        elif isinstance(con, JointLimits) and con.size:
            g = con.values(q0, u0)[0]
            i = int(np.argmax(g))
            if g[i] > tol:
                raise c.fail(
                    "q0",
                    "a start inside the URDF's joint limits (or task.constraints.limits: false)",
                    f"{con.names[i]} violated by {g[i]:.4g}",
                )


def constraints_record(result) -> dict | None:
    """The ``constraints`` block of ``result.json`` (SPEC sec. 7), None for a run without."""
    cons = getattr(result, "constraints", None)
    if cons is None:
        return None
    clearance = cons.min_clearance
    return {
        "satisfied": bool(cons.satisfied),
        "max_limit_violation": _finite(cons.max_limit_violation),
        "min_clearance": None if clearance is None else _finite(clearance),
    }


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _list(a) -> list:
    """A numpy array as nested lists of finite floats (non-finite -> None)."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        return _finite(arr)
    return [_list(v) for v in arr] if arr.ndim > 1 else [_finite(v) for v in arr]


def _record(config: RunConfig, result, task: str, fields: dict, wall_time_s: float) -> dict:
    """``result.json``: the run's name, system, inverse and task, ``fields``, the wall time."""
    head = {"name": config.name, "system": config.robot.system, "inverse": result.inverse}
    return {**head, "task": task, **fields, "wall_time_s": float(wall_time_s)}


def plan_record(config: RunConfig, result, wall_time_s: float) -> dict:
    """``result.json`` of a plan, keys exactly as SPEC sec. 4."""
    fields = {
        "converged": bool(result.converged),
        "iterations": int(result.iterations),
        "jacobian_evaluations": int(result.jacobian_evaluations),
        "error": _finite(result.error),
        "goal": _list(result.goal),
        "y_final": _list(result.y),
        "lambda": _list(result.lam),
    }
    block = constraints_record(result)
    if block is None and config.constrained:  # every constraint asked for was empty (no limits
        # in the URDF): the solver planned without any, and none can be violated
        block = {"satisfied": True, "max_limit_violation": 0.0, "min_clearance": None}
    if block is not None:
        fields["constraints"] = block
    return _record(config, result, "plan", fields, wall_time_s)


def immobilization_record(config: RunConfig, result, wall_time_s: float) -> dict:
    """``result.json`` of an immobilization, keys exactly as SPEC sec. 4."""
    fields = {
        "theta": _list(result.theta),
        "y": _list(result.y),
        "max_drift": _finite(result.max_drift),
    }
    return _record(config, result, "immobilize", fields, wall_time_s)


def main_trajectory(result):
    """The motion a result is drawn and saved with: a plan's, or the last kept motion."""
    if isinstance(result, PlanResult):
        return result.trajectory
    return result.trajectories[-1]


def build_space(config: RunConfig, system):
    """The endogenous space of a (non-holonomic-immobilization) run."""
    from .endogenous import EndogenousSpace, TrigonometricBasis

    return EndogenousSpace(
        system,
        np.asarray(config.q0, dtype=float),
        horizon=config.horizon,
        basis=TrigonometricBasis(harmonics=config.basis.harmonics),
        steps=config.steps,
    )


def solve(
    config: RunConfig,
    system,
    inverse: str,
    progress: Progress | None = None,
    space=None,
    constraints: list | None = None,
):
    """Run the solver for one inverse; returns ``(result, wall_time_s)``.

    Raises:
        ConfigError: ``lambda0`` whose rollout from ``q0`` is not finite (e.g. the car's
            steering leaves ``|delta| < pi/2``), naming the run file.
        InputError: any other refusal of the solver, prefixed with the run file.
    """
    try:
        return _solve(config, system, inverse, progress, space, constraints)
    except RolloutError as exc:
        if exc.argument == "lam0":
            raise ConfigError(
                "lambda0",
                f"coefficients whose rollout from q0 stays finite ({config.robot.system})",
                "a non-finite rollout",
                source=config.source,
            ) from None
        raise _with_source(config, exc) from None
    except InputError as exc:
        raise _with_source(config, exc) from None


def _with_source(config: RunConfig, exc: InputError) -> InputError:
    """The solver's refusal prefixed with the run file (once)."""
    if config.source and not str(exc).startswith(config.source):
        return InputError(f"{config.source}: {exc}")
    return exc


def _solve(config: RunConfig, system, inverse: str, progress: Progress | None, space,
           constraints=None):  # fmt: skip
    from .endogenous import immobilize_endogenous, immobilize_holonomic, plan_motion

    t = config.task
    start = time.perf_counter()
    if config.holonomic_immobilization:
        options = dataclasses.replace(t.options, inverse=inverse)
        result = immobilize_holonomic(
            system, np.asarray(config.q0), np.asarray(t.f0), options=options
        )
    else:
        space = space if space is not None else build_space(config, system)
        lam0 = np.asarray(config.lambda0, dtype=float)
        if t.kind == "plan":
            callback = None
            if progress is not None:

                def callback(iteration, error, _inv=inverse):
                    progress(_inv, iteration, error)

            options = dataclasses.replace(t.options, inverse=inverse)
            extra = {"constraints": constraints} if constraints else {}  # SPEC sec. 7
            result = plan_motion(space, lam0, np.asarray(t.goal, dtype=float), options=options,
                                 callback=callback, **extra)  # fmt: skip
        else:
            options = dataclasses.replace(t.options, inverse=inverse)
            result = immobilize_endogenous(
                space, lam0, np.asarray(t.f0, dtype=float), options=options
            )
    return result, time.perf_counter() - start


def execute_run(
    config: RunConfig,
    out_dir: str | Path,
    progress: Progress | None = None,
    system=None,
    on_outcome: Callable[[Outcome], None] | None = None,
    notify: Callable[[str], None] | None = None,
) -> list[Outcome]:
    """Solve every inverse of ``config`` and write the files of SPEC sec. 4 under ``out_dir``.

    Args:
        config: a validated run (:func:`load_run` / :func:`nhplan.config.parse_run`).
        out_dir: the output folder (created).
        progress: optional ``progress(inverse, iteration, error)`` for plans.
        system: the loaded system (default: loaded from the config, cached per process).
        on_outcome: optional ``on_outcome(outcome)``, called as soon as an inverse is solved,
            before its files and plots are written (the command line prints its result line).
        notify: where the constraint layer's warning lines go (limits asked of a URDF that
            sets none), once per run; default the module's logger.

    Returns:
        One :class:`Outcome` per inverse, in the order of ``task.inverse``.

    Raises:
        NhplanError: bad input found while loading the system or by the solver.
    """
    out = Path(out_dir)
    if system is None:
        system = load_system_for(config)
    check_dimensions(config, system)
    constraints, notes = build_constraints(config, system)
    check_start(config, system, constraints)  # before anything is written
    for line in notes:
        (notify or log.warning)(line)
    out.mkdir(parents=True, exist_ok=True)
    space = None if config.holonomic_immobilization else build_space(config, system)
    outcomes: list[Outcome] = []
    for inverse in config.task.inverse:
        result, wall = solve(config, system, inverse, progress, space=space,
                             constraints=constraints)  # fmt: skip
        if config.task.kind == "plan":
            record = plan_record(config, result, wall)
            reason = str(result.reason)
        else:
            record = immobilization_record(config, result, wall)
            reason = str(getattr(result, "reason", "completed"))
        q = np.asarray(main_trajectory(result).q, dtype=float)
        warnings = tuple(system.limit_violations(q))
        outcomes.append(Outcome(inverse, result, record, reason, warnings, tuple(constraints)))
        if on_outcome is not None:
            on_outcome(outcomes[-1])
        write_outcome(out / inverse, config, system, outcomes[-1])
    write_run_files(out, config, system, outcomes)
    return outcomes


def write_outcome(folder: Path, config: RunConfig, system, outcome: Outcome) -> None:
    """``result.json``, ``trajectory.npz`` and the plots of one inverse."""
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / "result.json", outcome.record)
    traj = main_trajectory(outcome.result)
    write_npz(
        folder / "trajectory.npz",
        t=np.asarray(traj.t, dtype=float),
        q=np.asarray(traj.q, dtype=float),
        u=np.asarray(traj.u, dtype=float),
    )
    if config.output.plots:
        from .viz import plots

        if config.task.kind == "plan":
            extra = {"constraints": outcome.constraints} if outcome.constraints else {}
            tolerance = config.task.tolerance
            plots.write_plan_plots(folder, system, outcome.result, tolerance=tolerance, **extra)
        else:
            plots.write_immobilization_plots(folder, system, outcome.result)


def write_run_files(out: Path, config: RunConfig, system, outcomes: list[Outcome]) -> None:
    """``config.yaml``, the side-by-side comparison and ``animation.html`` of a run."""
    write_text(out / "config.yaml", yaml.safe_dump(config.to_dict(), sort_keys=False))
    results = [o.result for o in outcomes]
    if config.output.plots and len(results) > 1:
        from .viz import plots

        extra = {"constraints": outcomes[0].constraints} if outcomes[0].constraints else {}
        fig = plots.compare(system, results, config.task.kind, title=config.name, **extra)
        plots.save(fig, out / "comparison.png")
    if config.output.animation:
        write_animation(out / "animation.html", config, system, outcomes)


def write_animation(path: Path, config: RunConfig, system, outcomes: list[Outcome]) -> dict:
    """The Meshcat page of a run: one motion per inverse (the second translucent)."""
    from .viz.meshcat_export import Motion
    from .viz.meshcat_export import write_animation as _write

    motions = []
    for o in outcomes:
        traj = main_trajectory(o.result)
        qp = np.array([system.pin_configuration(q) for q in np.asarray(traj.q, dtype=float)])
        extra: tuple = ()
        trajectories = getattr(o.result, "trajectories", ())
        if config.task.kind == "immobilize" and len(trajectories) > 1:
            extra = tuple(_floor_path(system, tr.q) for tr in trajectories[:-1])
        t = np.asarray(traj.t, dtype=float)
        motions.append(Motion(o.inverse, t, qp, extra, *_legend_text(o)))
    title = f"{config.name} ({config.robot.system}, {config.task.kind})"
    obstacles = [ob.build() for ob in config.obstacles]  # SPEC sec. 7: flat on the floor
    extra = {"obstacles": obstacles} if obstacles else {}
    return _write(path, system, motions, title=title, **extra)


def _legend_text(outcome: Outcome) -> tuple[str, str]:
    """``(name, summary)`` of an inverse for the page's legend, e.g. ``("J#DC (dynamically
    consistent)", "final error 9.94e-05, converged")``."""
    from .viz.names import LABELS

    rec = outcome.record
    if rec["task"] == "plan":
        state = "converged" if rec["converged"] else "not converged"
        summary = f"final error {rec['error']:.3g}, {state} after {rec['iterations']} iterations"
    else:
        summary = f"max drift {rec['max_drift']:.3g}" + ("" if outcome.completed else " (stopped)")
    return LABELS.get(outcome.inverse, outcome.inverse), summary


def _floor_path(system, q) -> np.ndarray:
    """An (N, 3) path for the page: the system's :meth:`~nhplan.systems.System.planar_path`
    (the base on the floor, or a manipulator's output) just above the floor."""
    p = system.planar_path(q)
    z = np.full((len(p), 1), 0.002)
    return np.hstack([p, z])
