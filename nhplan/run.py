r"""Execute one validated run and write its files (README, "YAML runs").

``DIR/INV/result.json``, ``DIR/INV/trajectory.npz`` (``t``, ``q``, ``u``), ``DIR/INV/*.png``,
``DIR/animation.html`` and ``DIR/config.yaml`` (the resolved run); with ``output.csv`` /
``output.mcap``, ``DIR/INV/trajectory.csv`` / ``DIR/INV/trajectory.mcap`` (docs/trajectories.md).
Every file is written atomically, and ``DIR/INCOMPLETE`` stands from before the first file
until after the last, so a run killed or failing mid-way leaves its folder marked. Numbers in
JSON are always finite (a non-finite value would be written as ``null``, and never occurs for a
solver result).

The run is read and checked by :func:`nhplan.config.load_run`; what differs between a plan and
an immobilization (checks, solver, record, plots) is the run's task object
(:mod:`nhplan.tasks`), so :func:`execute_run` is a few steps: check against the system, solve
each inverse (:func:`solve`), write its files (:func:`write_outcome`), then the run's own
(:func:`write_run_files`).

Used by ``nhplan run`` and by every case of ``nhplan batch``.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .atomic import mark_complete, mark_incomplete, write_json, write_npz, write_text
from .config.load import check_against, load_run, load_system_for
from .config.run_config import RunConfig
from .exceptions import ConfigError, InputError, RolloutError
from .tasks import build_space
from .tasks.base import Progress, result_basis
from .tasks.frame import LocalFrame

__all__ = [
    "Outcome",
    "Progress",
    "build_space",
    "execute_run",
    "load_run",
    "load_system_for",
    "solve",
    "write_animation",
    "write_outcome",
    "write_robot_files",
    "write_run_files",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Outcome:
    """What one inverse of a run produced: the solver's result and the record written."""

    inverse: str
    result: object  # PlanResult | ImmobilizationResult
    record: dict  # the content of result.json
    reason: str  # why it stopped: "converged", "max_iterations (5000)", "completed", ...
    #: where the motion leaves the URDF's joint limits (not enforced by the method), in words
    warnings: tuple[str, ...] = ()
    #: the run's constraint objects (docs/constraints.md), empty for an unconstrained run
    constraints: tuple = ()
    #: the frame the result was computed in (:mod:`nhplan.tasks.frame`); the record and the
    #: written states are in the world frame
    frame: LocalFrame = LocalFrame()

    @property
    def converged(self) -> bool | None:
        return self.record.get("converged")

    @property
    def completed(self) -> bool:
        """An immobilization reached its end (a plan: always True)."""
        return bool(getattr(self.result, "completed", True))


def solve(
    config: RunConfig,
    system,
    inverse: str,
    progress: Progress | None = None,
    space=None,
    constraints: list | None = None,
):
    """Run the solver for one inverse; returns ``(result, wall_time_s)``.

    Args:
        space: the run's endogenous space (default: built from the config).
        constraints: the run's constraint objects (default: none).

    Raises:
        ConfigError: ``lambda0`` whose rollout from ``q0`` is not finite (e.g. the car's
            steering leaves ``|delta| < pi/2``), naming the run file.
        InputError: any other refusal of the solver, prefixed with the run file.
    """
    task = config.task
    try:
        start = time.perf_counter()
        space = space if space is not None else task.space(config, system)
        result = task.solve(config, system, inverse, space, constraints or [], progress)
        return result, time.perf_counter() - start
    except RolloutError as exc:
        if exc.argument == "lam0":
            raise _rollout_error(config) from None
        raise _with_source(config, exc) from None
    except InputError as exc:
        raise _with_source(config, exc) from None


def _rollout_error(config: RunConfig) -> ConfigError:
    """The refusal of a start whose rollout is not finite: ``q0`` when its own squared norm
    overflows (no coefficients can help then), else ``lambda0``."""
    q0 = np.asarray(config.q0, dtype=float)
    with np.errstate(over="ignore"):
        q0_too_large = not np.isfinite(np.square(q0).sum())
    if q0_too_large:
        k = int(np.argmax(np.abs(q0)))
        return ConfigError(
            "q0",
            f"a state whose rollout stays finite ({config.robot.system})",
            f"q0[{k}] = {q0[k]:.3g}: the rollout from it is not finite",
            source=config.source,
        )
    return ConfigError(
        "lambda0",
        f"coefficients whose rollout from q0 stays finite ({config.robot.system})",
        "a non-finite rollout",
        source=config.source,
    )


def _with_source(config: RunConfig, exc: InputError) -> InputError:
    """The solver's refusal prefixed with the run file (once)."""
    if config.source and not str(exc).startswith(config.source):
        return InputError(f"{config.source}: {exc}")
    return exc


def _outcome(config: RunConfig, system, inverse: str, result, wall: float, constraints,
             frame: LocalFrame | None = None):  # fmt: skip
    """The :class:`Outcome` of one solved inverse (``config`` in the frame ``frame``)."""
    task = config.task
    frame = frame if frame is not None else LocalFrame()
    record = frame.record_to_world(task.record(config, result, wall))
    q = np.asarray(task.trajectory(result).q, dtype=float)
    warnings = tuple(system.limit_violations(q))
    return Outcome(inverse, result, record, task.reason(result), warnings, tuple(constraints),
                   frame)  # fmt: skip


def execute_run(
    config: RunConfig,
    out_dir: str | Path,
    progress: Progress | None = None,
    system=None,
    on_outcome: Callable[[Outcome], None] | None = None,
    notify: Callable[[str], None] | None = None,
) -> list[Outcome]:
    """Solve every inverse of ``config`` and write its files under ``out_dir``.

    Args:
        config: a validated run (:func:`nhplan.config.load_run` / ``parse_run``).
        out_dir: the output folder (created).
        progress: optional ``progress(inverse, iteration, error)`` for plans.
        system: the loaded system (default: loaded from the config, from a small cache).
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
    frame = LocalFrame.of(config, system)
    work = frame.to_local(config)  # the run in the frame it is computed in
    constraints, notes = check_against(config, system)  # before anything is written
    for line in notes:
        (notify or log.warning)(line)
    out.mkdir(parents=True, exist_ok=True)
    space = work.task.space(work, system)
    outcomes: list[Outcome] = []
    failed: list = []  # (where, exception) of the files that could not be written
    for inverse in config.task.inverse:
        result, wall = solve(work, system, inverse, progress, space=space,
                             constraints=constraints)  # fmt: skip
        outcomes.append(_outcome(work, system, inverse, result, wall, constraints, frame))
        if on_outcome is not None:
            on_outcome(outcomes[-1])
        if len(outcomes) == 1:  # before the first file: a run stopped mid-way is marked
            mark_incomplete(out, f"the run {config.name!r}")
        failed += _kept_going(f"{inverse}/", write_outcome, out / inverse, work, system,
                              outcomes[-1])  # fmt: skip
    failed += _kept_going("", write_run_files, out, config, system, outcomes, drawn=work)
    if failed:  # every other file is written; the folder stays marked INCOMPLETE
        first = failed[0][1]
        lines = "; ".join(f"{where}: {type(exc).__name__}: {exc}" for where, exc in failed)
        raise OutputError(f"the run {config.name!r} is solved but some of its files could not "
                          f"be written ({lines})") from first  # fmt: skip
    mark_complete(out)
    return outcomes


class OutputError(RuntimeError):
    """Some of a solved run's files could not be written (the others were; an internal
    error, exit 3)."""


def _kept_going(where: str, write, *args, **kwargs) -> list:
    """``write(*args, **kwargs)``; ``[(where, exception)]`` for the writer as a whole (the
    files written so far kept), or ``[(where + name, exception)]`` for each output of its
    :class:`_Failures`. An :class:`OSError` (a full disk, a folder that cannot be written) is
    raised."""
    try:
        write(*args, **kwargs)
    except _Failures as exc:
        return [(where + name, e) for name, e in exc.failures]
    except (OSError, KeyboardInterrupt):
        raise
    except Exception as exc:
        return [(where or "the run's files", exc)]
    return []


class _Failures(Exception):
    """The outputs of one folder that failed, as ``(name, exception)`` pairs."""

    def __init__(self, failures):
        super().__init__("; ".join(f"{n}: {e}" for n, e in failures))
        self.failures = failures


def write_outcome(folder: Path, config: RunConfig, system, outcome: Outcome) -> None:
    """``result.json``, ``trajectory.npz`` and the plots of one inverse."""
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / "result.json", outcome.record)
    traj = config.task.trajectory(outcome.result)
    write_npz(
        folder / "trajectory.npz",
        t=np.asarray(traj.t, dtype=float),
        q=outcome.frame.states_to_world(traj.q),
        u=np.asarray(traj.u, dtype=float),
    )
    failures = []  # one output failing keeps the others
    if config.output.csv or config.output.mcap:
        failures += _kept_going("trajectory.csv/.mcap", write_robot_files, folder, config,
                                system, outcome)  # fmt: skip
    if config.output.plots:
        world = world_drawing(config)
        failures += _kept_going("plots", config.task.write_plots, folder, system,
                                outcome.result, outcome.constraints, world)  # fmt: skip
    if failures:
        raise _Failures(failures)


def write_robot_files(folder: Path, config: RunConfig, system, outcome: Outcome) -> list[str]:
    """``trajectory.csv`` and ``trajectory.mcap`` (``output.csv``, ``output.mcap``): the motion
    resampled at ``output.rate_hz`` (docs/trajectories.md), for a task in the endogenous space
    (a plan; an immobilization's last motion); none for a holonomic immobilization, whose
    motion has no coefficients. Returns the names written."""
    if not config.task.in_space:
        return []
    from .endogenous import TrigonometricBasis
    from .export import resample, write_csv, write_mcap

    lam = np.asarray(outcome.result.lam, dtype=float)
    lam = lam[-1] if lam.ndim == 2 else lam  # an immobilization: its last coefficients
    # the result's coefficients are in the full trigonometric basis (task.rest too) of the
    # harmonics it was computed with (a seed's route may have chosen them) and its grid ends
    # at the horizon used (horizon: auto too)
    basis = result_basis(outcome.result)
    if basis is None:
        basis = TrigonometricBasis(harmonics=config.basis.harmonics)
    traj = config.task.trajectory(outcome.result)
    horizon = float(np.asarray(traj.t, dtype=float)[-1])
    samples = resample(system, basis, horizon, lam, traj, config.output.rate_hz,
                       outcome.frame)  # fmt: skip
    written = []
    if config.output.csv:
        write_csv(folder / "trajectory.csv", samples)
        written.append("trajectory.csv")
    if config.output.mcap:
        write_mcap(folder / "trajectory.mcap", samples)
        written.append("trajectory.mcap")
    return written


def world_drawing(config: RunConfig) -> dict:
    """What the plots and the page draw of the world besides its obstacles, as their keyword
    arguments: ``world_map`` (the run's ``world.map``, loaded, in the plan's frame) and
    ``frame_offset`` (where the plan's frame lies in the world's, when it is shifted); empty
    for a run with neither."""
    out: dict = {}
    offset = getattr(config, "frame_offset", None)
    path = getattr(config, "map", None)
    if path is not None:
        from .geometry.occupancy import load_map

        world_map = load_map(path)
        out["world_map"] = world_map.shifted(offset) if offset is not None else world_map
    if offset is not None and np.any(np.asarray(offset, dtype=float) != 0.0):
        out["frame_offset"] = tuple(float(v) for v in offset)
    return out


def write_run_files(out: Path, config: RunConfig, system, outcomes: list[Outcome],
                    drawn: RunConfig | None = None) -> None:  # fmt: skip
    """``config.yaml`` (of ``config``), the side-by-side comparison and ``animation.html`` of a
    run (in the frame of ``drawn``, the run as computed; default ``config``)."""
    write_text(out / "config.yaml", yaml.safe_dump(resolved(config, outcomes).to_dict(),
                                                   sort_keys=False))  # fmt: skip
    config = drawn if drawn is not None else config
    results = [o.result for o in outcomes]
    failures = []  # one output failing keeps the others

    def comparison():
        from .viz import plots

        fig = config.task.comparison(system, results, config.name, outcomes[0].constraints,
                                     world_drawing(config))  # fmt: skip
        plots.save(fig, out / "comparison.png")

    if config.output.plots and len(results) > 1:
        failures += _kept_going("comparison.png", comparison)
    if config.output.animation:
        failures += _kept_going("animation.html", write_animation, out / "animation.html",
                                config, system, outcomes)  # fmt: skip
    if failures:
        raise _Failures(failures)


def resolved(config: RunConfig, outcomes: list[Outcome]) -> RunConfig:
    """The run as it was run: with no ``lambda0`` in the file, a seed's route chose the
    harmonics (the same for every inverse: the one route), and ``config.yaml`` records them
    (run again, the seed chooses them again)."""
    if config.lambda0 is not None or not config.task.in_space:
        return config
    used = {getattr(result_basis(o.result), "harmonics", None) for o in outcomes}
    if len(used) != 1 or None in used:
        return config
    return dataclasses.replace(
        config, basis=dataclasses.replace(config.basis, harmonics=used.pop())
    )


def write_animation(path: Path, config: RunConfig, system, outcomes: list[Outcome]) -> dict:
    """The Meshcat page of a run: one motion per inverse (the second translucent)."""
    from .viz.meshcat_export import motions_from_trajectories
    from .viz.meshcat_export import write_animation as _write
    from .viz.names import LABELS

    task = config.task
    trajectories = {o.inverse: task.trajectory(o.result) for o in outcomes}
    motions = [
        dataclasses.replace(
            motion,
            extra_traces=task.extra_traces(system, o.result),
            name=LABELS.get(o.inverse, o.inverse),
            summary=task.legend(o.record, o.completed),
        )
        for motion, o in zip(motions_from_trajectories(system, trajectories), outcomes,
                             strict=True)
    ]  # fmt: skip
    title = f"{config.name} ({config.robot.system}, {task.kind})"
    obstacles = [ob.build() for ob in config.obstacles]  # drawn flat on the floor
    extra = {"obstacles": obstacles} if obstacles else {}
    if "world_map" in (world := world_drawing(config)):
        extra["world_map"] = world["world_map"]
    goal = getattr(outcomes[0].result, "goal", None) if outcomes else None  # a plan's
    return _write(path, system, motions, title=title, goal=goal, **extra)
