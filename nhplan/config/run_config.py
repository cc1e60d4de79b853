"""A validated run: frozen dataclasses, sequences as tuples, paths absolute.

:class:`RunConfig` is what :func:`nhplan.config.parse_run` returns; its ``task`` is the task
object (:mod:`nhplan.tasks`) chosen where the file was parsed. :meth:`RunConfig.to_dict` is
the resolved run (``config.yaml``: every default filled in), its keys read from the key table
(:mod:`nhplan.config.keys`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass, field
from typing import Any

from ..tasks import Task
from .keys import RUN_KEYS


@dataclass(frozen=True)
class RobotConfig:
    """``robot:`` -- the URDF (absolute path) and the system kind with its options."""

    urdf: str
    system: str
    frame: str | None = None
    joints: tuple[str, ...] | None = None
    fixed: tuple[tuple[str, float], ...] | None = None
    wheels: tuple[str, str] | None = None
    heading: bool | None = None
    urdf_spec: str = ""  # as written in the file (e.g. "erd:..."), for the resolved config
    wheel_radius: float | None = None
    package_dirs: tuple[str, ...] | None = None  # absolute

    def options(self) -> dict:
        """Keyword options for :func:`nhplan.load_system` (the YAML robot keys)."""
        opts: dict[str, Any] = {}
        if self.frame is not None:
            opts["frame"] = self.frame
        if self.joints is not None:
            opts["joints"] = list(self.joints)
        if self.fixed is not None:
            opts["fixed"] = dict(self.fixed)
        if self.wheels is not None:
            opts["wheels"] = list(self.wheels)
        if self.heading is not None:
            opts["heading"] = self.heading
        if self.wheel_radius is not None:
            opts["wheel_radius"] = self.wheel_radius
        if self.package_dirs is not None:
            opts["package_dirs"] = list(self.package_dirs)
        return opts


@dataclass(frozen=True)
class BasisConfig:
    kind: str = "trigonometric"
    harmonics: int = 3


@dataclass(frozen=True)
class OutputConfig:
    animation: bool = True
    plots: bool = True
    # files a robot can play: trajectory.csv, trajectory.mcap, sampled at rate_hz [Hz]
    csv: bool = False
    mcap: bool = False
    rate_hz: float = 50.0


@dataclass(frozen=True)
class ObstacleConfig:
    """One entry of ``world.obstacles``: a disc (``radius``), a box (``size``, ``yaw``) or a
    polygon (``vertices``, as written; ``center`` is then their mean, for messages)."""

    kind: str
    center: tuple[float, float]
    radius: float | None = None
    size: tuple[float, float] | None = None
    yaw: float = 0.0
    vertices: tuple[tuple[float, float], ...] | None = None

    def build(self):
        """The constraint layer's :class:`~nhplan.constraints.Disc`, ``Box`` or ``Polygon``."""
        from ..constraints import Box, Disc, Polygon

        if self.kind == "disc":
            return Disc(self.center, self.radius)
        if self.kind == "polygon":
            return Polygon(self.vertices)
        return Box(self.center, self.size, self.yaw)

    def shifted(self, offset) -> ObstacleConfig:
        """The same obstacle in a frame whose origin is at ``offset`` (x, y) [m]."""
        ox, oy = float(offset[0]), float(offset[1])
        verts = None
        if self.vertices is not None:
            verts = tuple((x - ox, y - oy) for x, y in self.vertices)
        cx, cy = self.center
        return dataclasses.replace(self, center=(cx - ox, cy - oy), vertices=verts)

    def to_dict(self) -> dict:
        if self.kind == "polygon":
            return {"kind": self.kind, "vertices": [list(v) for v in self.vertices or ()]}
        out: dict[str, Any] = {"kind": self.kind, "center": list(self.center)}
        if self.kind == "disc":
            out["radius"] = self.radius
        else:
            out.update(size=list(self.size or ()), yaw=self.yaw)
        return out


@dataclass(frozen=True)
class FootprintConfig:
    """``robot.footprint``: ``auto`` (from the URDF), a ``polygon`` ``[[x, y], ...]`` or
    ``discs`` ``[[x, y, r], ...]``, in the base frame [m]."""

    kind: str = "auto"
    polygon: tuple[tuple[float, float], ...] | None = None
    discs: tuple[tuple[float, float, float], ...] | None = None

    def to_dict(self) -> Any:
        if self.kind == "polygon":
            return {"polygon": [list(v) for v in self.polygon or ()]}
        if self.kind == "discs":
            return {"discs": [list(d) for d in self.discs or ()]}
        return "auto"


@dataclass(frozen=True)
class ConstraintsConfig:
    """``task.constraints``: which URDF limits to enforce and the obstacle margin [m]."""

    limits: bool = True
    velocity_limits: bool = False
    clearance: float = 0.0
    #: ``speed_limits`` / ``acceleration_limits``: (control name, cap) pairs, None: none
    speed_limits: tuple[tuple[str, float], ...] | None = None
    acceleration_limits: tuple[tuple[str, float], ...] | None = None


@dataclass(frozen=True)
class RunConfig:
    """A validated run (docs/schema.md). Sequences are tuples; paths are absolute."""

    name: str
    robot: RobotConfig
    q0: tuple[float, ...]
    task: Task
    #: T [s], or ``"auto"`` (plans: the shortest horizon keeping the velocity-type limits)
    horizon: float | str | None = None
    basis: BasisConfig = field(default_factory=BasisConfig)
    lambda0: tuple[float, ...] | None = None
    #: the RK4 steps (with ``steps_auto``: the first grid of a plan)
    steps: int = 200
    #: ``steps: auto`` (or no ``steps`` in the file): a plan's grid is refined up to
    #: ``max_steps`` until it resolves the motion (docs/trust.md)
    steps_auto: bool = True
    max_steps: int = 3200
    output: OutputConfig = field(default_factory=OutputConfig)
    source: str | None = None
    # world.obstacles, task.constraints, robot.footprint (none: an unconstrained run)
    obstacles: tuple[ObstacleConfig, ...] = ()
    constraints: ConstraintsConfig | None = None
    footprint: FootprintConfig | None = None
    #: ``task.rest``: the controls are zero at both ends (plans)
    rest: bool = False
    #: ``task.seed``: ``"none"``, ``"auto"`` or ``(("planner", name), ("time_limit_s", t))``
    seed: str | tuple = "none"
    #: ``world.map``: the map_server YAML (absolute path), None without a map
    map: str | None = None
    #: the origin (x, y) [m] of the frame the run's numbers are in, within the world frame
    #: (:mod:`nhplan.tasks.frame`; not a key of the file)
    frame_offset: tuple[float, float] = (0.0, 0.0)

    @property
    def constrained(self) -> bool:
        """The run has obstacles (or a map) or ``task.constraints`` (docs/constraints.md)."""
        return bool(self.obstacles) or self.map is not None or self.constraints is not None

    @property
    def has_world(self) -> bool:
        """The run has obstacles or a map."""
        return bool(self.obstacles) or self.map is not None

    @property
    def holonomic_immobilization(self) -> bool:
        """True for eq. (41): a manipulator immobilized in time, without an endogenous space."""
        return not self.task.in_space

    def to_dict(self) -> dict:
        """The resolved run as plain YAML-able data (defaults filled in, paths absolute)."""
        robot: dict[str, Any] = {"urdf": self.robot.urdf, "system": self.robot.system}
        robot.update(self.robot.options())
        out: dict[str, Any] = {"name": self.name, "robot": robot, "q0": list(self.q0)}
        if self.task.in_space:
            out["horizon"] = self.horizon
            out["basis"] = asdict(self.basis)
            if self.lambda0 is not None:  # none: a seed's route gives it
                out["lambda0"] = list(self.lambda0)
            out["steps"] = "auto" if self.steps_auto else self.steps
            if self.steps_auto:
                out["max_steps"] = self.max_steps
        task = {"kind": self.task.kind, "inverse": list(self.task.inverse)}
        out["task"] = {**task, **section_values(self, "task")}
        out["output"] = asdict(self.output)
        if self.footprint is not None:
            out["robot"]["footprint"] = self.footprint.to_dict()
        if self.constraints is not None:
            out["task"]["constraints"] = section_values(self, "task.constraints")
        if self.has_world:
            out["world"] = {"obstacles": [ob.to_dict() for ob in self.obstacles]}
            if self.map is not None:
                out["world"]["map"] = self.map
        return out


def _plain(value: Any) -> Any:
    if (
        isinstance(value, tuple)
        and value
        and all(isinstance(v, tuple) and len(v) == 2 and isinstance(v[0], str) for v in value)
    ):  # (name, number) pairs: a mapping in the file (speed_limits)
        return dict(value)
    return list(value) if isinstance(value, tuple) else value


def section_values(config: RunConfig, section: str) -> dict:
    """The resolved values of the table's keys under ``section`` that the run's task takes,
    in the table's order; a key left out when None (``omit_none``) comes after the others."""
    holders = {
        "run": config,
        "basis": config.basis,
        "output": config.output,
        "task": config.task,
        "options": config.task.options,
        "constraints": config.constraints,
    }
    first: dict[str, Any] = {}
    last: dict[str, Any] = {}
    for k in RUN_KEYS:
        if k.section != section or k.owner not in holders or not k.takes(type(config.task)):
            continue
        value = _plain(getattr(holders[k.owner], k.attribute))
        if not k.omit_none:
            first[k.name] = value
        elif value is not None:
            last[k.name] = value
    return {**first, **last}
