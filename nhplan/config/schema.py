r"""The run schema, ``docs/schema.md`` (the batch file's is in :mod:`nhplan.config.batch`).

A run file is read with :func:`yaml.safe_load`-equivalent parsing (a safe loader that also
refuses duplicate keys), then checked in two phases:

1. **schema** (:func:`parse_run`): every key known, every value of the right type, finite and
   in range; paths resolved relative to the YAML file;
   the ranges of the solver's options are checked by the solver's own
   :class:`~nhplan.endogenous.options.PlanOptions` / ``ImmobilizeOptions`` (where their
   defaults live), the error naming the key path;
2. **dimensions** (:func:`nhplan.run.check_dimensions`): the system is loaded and the
   lengths of ``q0`` (``n``), ``lambda0`` and ``f0`` (``s = m (2H + 1)``, or ``n`` for a holonomic
   immobilization), and ``goal`` (``r``) are checked against it.

Every refusal is a :class:`~nhplan.exceptions.ConfigError` carrying the key path
(``task.goal``), what was expected, what was found and the file.

Every key, its type, default and meaning is on the page ``docs/schema.md``, generated from
:mod:`nhplan.config.schema_doc` (which reads the key sets below and the solver's options), so
a key added here must be documented there (a test fails otherwise). The defaults and ranges of
``task``'s solver keys are the fields of :class:`~nhplan.endogenous.options.PlanOptions` and
``ImmobilizeOptions`` (``tolerance`` is the field ``tol``); the YAML-only defaults are
``duration`` (``DEFAULT_DURATION``) and ``max_iterations >= 1`` (the API also allows 0).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..endogenous.inverses import INVERSES
from ..endogenous.options import DEFAULT_DURATION, MODES, ImmobilizeOptions, PlanOptions
from ..exceptions import OptionError
from .yaml_io import Checker

SYSTEM_KINDS = ("differential_drive", "rolling_ball", "manipulator", "mobile_manipulator", "car")
HOLONOMIC_KINDS = ("manipulator",)
TASK_KINDS = ("plan", "immobilize")
BASIS_KINDS = ("trigonometric",)

ROBOT_KEYS = {"urdf", "system", "frame", "joints", "fixed", "wheels", "heading"}
ROBOT_KEYS |= {"wheel_radius", "package_dirs"}  # published URDFs (SPEC sec. 6)
ROBOT_KEYS |= {"footprint"}  # SPEC sec. 7
RUN_KEYS = {"name", "robot", "q0", "horizon", "basis", "lambda0", "steps", "task", "output"}
RUN_KEYS |= {"world"}  # SPEC sec. 7
BASIS_KEYS = {"kind", "harmonics"}
OUTPUT_KEYS = {"animation", "plots"}
TASK_COMMON = {"kind", "inverse"}
TASK_PLAN = {"goal", "mode", "gamma", "tolerance", "max_iterations", "time_limit_s", "damping"}
TASK_PLAN |= {"constraints"}  # SPEC sec. 7
TASK_IMM = {"f0", "theta_end", "duration"}
#: YAML key of ``task`` -> field of the solver's options, where the two differ (SPEC sec. 2, 3)
OPTION_FIELD = {"tolerance": "tol"}
OPTION_FIELD |= {"constraints.margin": "constraint_margin", "constraints.form": "constraint_form",
                 "constraints.windows": "constraint_windows"}  # fmt: skip
_YAML_KEY = {v: k for k, v in OPTION_FIELD.items()}


def solver_options(check: Checker, cls, values: dict, task: dict):
    """``cls(**values)`` (a :class:`PlanOptions` or :class:`ImmobilizeOptions`).

    The solver checks the ranges; its :class:`~nhplan.exceptions.OptionError` becomes a
    :class:`~nhplan.exceptions.ConfigError` naming the key path (``task.tolerance`` for the
    field ``tol``) and the value as written in the file.
    """
    try:
        return cls(**values)
    except OptionError as exc:
        key = _YAML_KEY.get(exc.name, exc.name)
        raise check.fail(f"task.{key}", exc.expected, task.get(key, exc.found)) from None


# ---------------------------------------------------------------------------------------------
# The run configuration
# ---------------------------------------------------------------------------------------------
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
class TaskConfig:
    """``task:`` -- the kind, the inverses, the goal or force and the solver's options.

    ``options`` is the solver's own :class:`~nhplan.endogenous.options.PlanOptions` or
    :class:`~nhplan.endogenous.options.ImmobilizeOptions` (for the first inverse; a run
    replaces ``inverse`` per inverse), where the defaults and ranges live.
    """

    kind: str
    options: PlanOptions | ImmobilizeOptions
    inverse: tuple[str, ...] = ("dc",)
    goal: tuple[float, ...] | None = None
    f0: tuple[float, ...] | None = None

    # the solver's options by their YAML names (``tolerance`` is the field ``tol``)
    @property
    def mode(self) -> str:
        return self.options.mode

    @property
    def gamma(self) -> float:
        return self.options.gamma

    @property
    def tolerance(self) -> float:
        return self.options.tol

    @property
    def max_iterations(self) -> int:
        return self.options.max_iterations

    @property
    def time_limit_s(self) -> float | None:
        return self.options.time_limit_s

    @property
    def damping(self) -> float:
        return self.options.damping

    @property
    def theta_end(self) -> float:
        return self.options.theta_end

    @property
    def duration(self) -> float | None:
        return self.options.duration


@dataclass(frozen=True)
class OutputConfig:
    animation: bool = True
    plots: bool = True


# ---------------------------------------------------------------------------------------------
# SPEC sec. 7: world.obstacles, task.constraints, robot.footprint
# ---------------------------------------------------------------------------------------------
OBSTACLE_KINDS = ("disc", "box")
OBSTACLE_KEYS = {"disc": {"kind", "center", "radius"}, "box": {"kind", "center", "size", "yaw"}}
WORLD_KEYS = {"obstacles"}
CONSTRAINT_KEYS = {"limits", "velocity_limits", "clearance", "margin", "form", "windows"}
FOOTPRINT_KEYS = {"discs"}


@dataclass(frozen=True)
class ObstacleConfig:
    """One entry of ``world.obstacles``: a disc (``radius``) or a box (``size``, ``yaw``)."""

    kind: str
    center: tuple[float, float]
    radius: float | None = None
    size: tuple[float, float] | None = None
    yaw: float = 0.0

    def build(self):
        """The constraint layer's :class:`~nhplan.constraints.Disc` or ``Box``."""
        from ..constraints import Box, Disc

        if self.kind == "disc":
            return Disc(self.center, self.radius)
        return Box(self.center, self.size, self.yaw)

    def to_dict(self) -> dict:
        out: dict[str, Any] = {"kind": self.kind, "center": list(self.center)}
        if self.kind == "disc":
            out["radius"] = self.radius
        else:
            out.update(size=list(self.size or ()), yaw=self.yaw)
        return out


@dataclass(frozen=True)
class ConstraintsConfig:
    """``task.constraints``: which URDF limits to enforce and the obstacle margin [m]."""

    limits: bool = True
    velocity_limits: bool = False
    clearance: float = 0.0


def _geometry(check: Checker, path: str, build):
    """``build()``, a :class:`~nhplan.exceptions.GeometryError` named under ``path``."""
    from ..exceptions import GeometryError

    try:
        return build()
    except GeometryError as exc:
        where = exc.what if exc.what.startswith("[") else f".{exc.what}"
        raise check.fail(f"{path}{where}", exc.expected, exc.found) from None


def _obstacle(check: Checker, value: Any, path: str) -> ObstacleConfig:
    d = check.mapping(value, path)
    if "kind" not in d:
        raise check.fail(f"{path}.kind", f"one of {list(OBSTACLE_KINDS)}", "nothing")
    kind = check.choice(d["kind"], f"{path}.kind", OBSTACLE_KINDS)
    check.keys(d, path, OBSTACLE_KEYS[kind], f" for kind {kind}")
    need = ("center", "radius") if kind == "disc" else ("center", "size")
    for key in need:
        if key not in d:
            raise check.fail(f"{path}.{key}", "a value", "nothing")
    center = check.vector(d["center"], f"{path}.center")
    if kind == "disc":
        ob = ObstacleConfig(kind, center, radius=check.number(d["radius"], f"{path}.radius"))
    else:
        size = check.vector(d["size"], f"{path}.size")
        yaw = check.number(d.get("yaw", 0.0), f"{path}.yaw")
        ob = ObstacleConfig(kind, center, size=size, yaw=yaw)
    _geometry(check, path, ob.build)  # ranges and lengths, as the Python API checks them
    return ob


def constraint_options(check: Checker, task: dict) -> dict:
    """The solver's options that ``task.constraints`` sets (``margin``, ``form``), by field."""
    t = task.get("constraints")
    if not isinstance(t, dict):
        return {}
    out: dict[str, Any] = {}
    if "margin" in t:
        out["constraint_margin"] = check.number(t["margin"], "task.constraints.margin")
    if "form" in t:
        out["constraint_form"] = check.string(t["form"], "task.constraints.form")
    if "windows" in t:
        w = t["windows"]
        out["constraint_windows"] = (
            None if w is None else check.integer(w, "task.constraints.windows", 1)
        )
    return out


def parse_world(check: Checker, data: dict, kind: str) -> dict:
    """``world``, ``task.constraints`` and ``robot.footprint`` of a run (SPEC sec. 7) as
    :class:`RunConfig` fields; an empty dict when the run has none of them."""
    out: dict[str, Any] = {}
    task_d = data.get("task") or {}
    robot_d = data.get("robot") or {}
    if kind != "plan" and "world" in data:  # (task.constraints: an unknown key there)
        raise check.fail("world", "no world for task kind immobilize (SPEC sec. 7: plans)",
                         "key 'world'")  # fmt: skip
    if "world" in data:
        w = check.mapping(data["world"], "world")
        check.keys(w, "world", WORLD_KEYS)
        obs = w.get("obstacles", [])
        if not isinstance(obs, list):
            raise check.fail("world.obstacles", "a list of obstacles (disc, box)", obs)
        out["obstacles"] = tuple(
            _obstacle(check, v, f"world.obstacles[{i}]") for i, v in enumerate(obs)
        )
    if "constraints" in task_d:
        t = check.mapping(task_d["constraints"], "task.constraints")
        check.keys(t, "task.constraints", CONSTRAINT_KEYS)
        p = "task.constraints"
        clearance = check.number(t.get("clearance", 0.0), f"{p}.clearance")
        if clearance < 0:
            raise check.fail(f"{p}.clearance", "a number >= 0 [m]", t["clearance"])
        out["constraints"] = ConstraintsConfig(
            limits=check.boolean(t.get("limits", True), f"{p}.limits"),
            velocity_limits=check.boolean(t.get("velocity_limits", False), f"{p}.velocity_limits"),
            clearance=clearance,
        )
    if "footprint" in robot_d:
        f = check.mapping(robot_d["footprint"], "robot.footprint")
        check.keys(f, "robot.footprint", FOOTPRINT_KEYS)
        if "discs" not in f:
            raise check.fail("robot.footprint.discs", "a list of discs [x, y, r] [m]", "nothing")
        discs = f["discs"]
        if not isinstance(discs, list) or not discs:
            raise check.fail("robot.footprint.discs", "a non-empty list of [x, y, r] [m]", discs)
        rows = []
        for i, disc in enumerate(discs):
            v = check.vector(disc, f"robot.footprint.discs[{i}]")
            if len(v) != 3:
                raise check.fail(f"robot.footprint.discs[{i}]", "three numbers [x, y, r] [m]", disc)
            if v[2] < 0:
                raise check.fail(f"robot.footprint.discs[{i}][2]", "a radius >= 0 [m]", disc[2])
            rows.append(v)
        out["footprint"] = tuple(rows)
    return out


def _world_to_dict(config: RunConfig, out: dict) -> None:
    """Add the SPEC sec. 7 keys a run has to its resolved mapping (nothing when it has none)."""
    if config.footprint is not None:
        out["robot"]["footprint"] = {"discs": [list(d) for d in config.footprint]}
    if config.constraints is not None:
        opts = config.task.options
        out["task"]["constraints"] = {
            **asdict(config.constraints),
            "margin": opts.constraint_margin,
            "form": opts.constraint_form,
            "windows": opts.constraint_windows,
        }
    if config.obstacles:
        out["world"] = {"obstacles": [ob.to_dict() for ob in config.obstacles]}


@dataclass(frozen=True)
class RunConfig:
    """A validated run (SPEC sec. 3). Sequences are tuples; paths are absolute."""

    name: str
    robot: RobotConfig
    q0: tuple[float, ...]
    task: TaskConfig
    horizon: float | None = None
    basis: BasisConfig = field(default_factory=BasisConfig)
    lambda0: tuple[float, ...] | None = None
    steps: int = 200
    output: OutputConfig = field(default_factory=OutputConfig)
    source: str | None = None
    # SPEC sec. 7: world.obstacles, task.constraints, robot.footprint (none: an unconstrained run)
    obstacles: tuple[ObstacleConfig, ...] = ()
    constraints: ConstraintsConfig | None = None
    footprint: tuple[tuple[float, float, float], ...] | None = None

    @property
    def constrained(self) -> bool:
        """The run has obstacles or ``task.constraints`` (SPEC sec. 7)."""
        return bool(self.obstacles) or self.constraints is not None

    @property
    def holonomic_immobilization(self) -> bool:
        """True for eq. (41): a manipulator immobilized in time, without an endogenous space."""
        return self.robot.system in HOLONOMIC_KINDS and self.task.kind == "immobilize"

    def to_dict(self) -> dict:
        """The resolved run as plain YAML-able data (defaults filled in, paths absolute)."""
        robot: dict[str, Any] = {"urdf": self.robot.urdf, "system": self.robot.system}
        robot.update(self.robot.options())
        task: dict[str, Any] = {"kind": self.task.kind, "inverse": list(self.task.inverse)}
        t = self.task
        if t.kind == "plan":
            task.update(
                goal=list(t.goal or ()),
                mode=t.mode,
                gamma=t.gamma,
                tolerance=t.tolerance,
                max_iterations=t.max_iterations,
                damping=t.damping,
            )
            if t.time_limit_s is not None:
                task["time_limit_s"] = t.time_limit_s
        else:
            task["f0"] = list(t.f0 or ())
            if self.holonomic_immobilization:
                task["duration"] = t.duration
            else:
                task["theta_end"] = t.theta_end
        out: dict[str, Any] = {"name": self.name, "robot": robot, "q0": list(self.q0)}
        if not self.holonomic_immobilization:
            out["horizon"] = self.horizon
            out["basis"] = asdict(self.basis)
            out["lambda0"] = list(self.lambda0 or ())
            out["steps"] = self.steps
        out["task"] = task
        out["output"] = asdict(self.output)
        _world_to_dict(self, out)
        return out


def resolve_urdf(spec: str, base_dir: Path, check: Checker, path: str = "robot.urdf") -> str:
    """Resolve ``robot.urdf``: absolute, relative to the YAML file, or ``erd:<path>``."""
    if spec.startswith("erd:"):
        rel = spec[4:].lstrip("/")
        try:
            from example_robot_data.robots_loader import getModelPath

            root = Path(getModelPath(rel))
        except Exception as exc:  # the loader raises IOError with its own message
            raise check.fail(
                path, "a file inside example-robot-data's robots folder", spec
            ) from exc
        resolved = (root / rel).resolve()
    else:
        p = Path(spec).expanduser()
        resolved = (p if p.is_absolute() else base_dir / p).resolve()
    if not resolved.is_file():
        raise check.fail(path, "an existing URDF file", str(resolved))
    return str(resolved)


def parse_run(
    data: Any, source: str | None = None, base_dir: str | Path | None = None
) -> RunConfig:
    """Check a run mapping against the schema (phase 1) and return a :class:`RunConfig`.

    Args:
        data: the mapping read from YAML.
        source: the file name, for messages.
        base_dir: where relative paths start (default: the directory of ``source`` or cwd).

    Raises:
        ConfigError: with the key path, what was expected and what was found.
    """
    c = Checker(source)
    if base_dir is None:
        base_dir = Path(source).parent if source else Path.cwd()
    base_dir = Path(base_dir)
    if not isinstance(data, dict):
        raise c.fail("<root>", "a mapping of run keys", type(data).__name__)
    c.mapping(data, "<root>")
    c.keys(data, "", RUN_KEYS)

    name = data.get("name", Path(source).stem if source else "run")
    name = c.string(name, "name") if "name" in data else str(name)

    if "robot" not in data:
        raise c.fail("robot", "a robot mapping with urdf and system", "nothing")
    robot_d = c.mapping(data["robot"], "robot")
    c.keys(robot_d, "robot", ROBOT_KEYS)
    for key in ("urdf", "system"):
        if key not in robot_d:
            raise c.fail(f"robot.{key}", "a value", "nothing")
    system = c.choice(robot_d["system"], "robot.system", SYSTEM_KINDS)
    urdf_spec = c.string(robot_d["urdf"], "robot.urdf")
    urdf = resolve_urdf(urdf_spec, base_dir, c)
    frame = c.string(robot_d["frame"], "robot.frame") if "frame" in robot_d else None
    joints = None
    if "joints" in robot_d:
        j = robot_d["joints"]
        if not isinstance(j, list) or not j:
            raise c.fail("robot.joints", "a non-empty list of joint names", j)
        joints = tuple(c.string(v, f"robot.joints[{i}]") for i, v in enumerate(j))
        if len(set(joints)) != len(joints):
            raise c.fail("robot.joints", "distinct joint names", list(joints))
    fixed = None
    if "fixed" in robot_d:
        f = c.mapping(robot_d["fixed"], "robot.fixed")
        fixed = tuple((k, c.number(v, f"robot.fixed.{k}")) for k, v in f.items())
    wheels = None
    if "wheels" in robot_d:
        w = robot_d["wheels"]
        if not isinstance(w, list) or len(w) != 2:
            raise c.fail("robot.wheels", "a list of two joint names [left, right]", w)
        wheels = tuple(c.string(v, f"robot.wheels[{i}]") for i, v in enumerate(w))
    heading = c.boolean(robot_d["heading"], "robot.heading") if "heading" in robot_d else None
    wheel_radius = package_dirs = None
    if "wheel_radius" in robot_d:
        wheel_radius = c.number(robot_d["wheel_radius"], "robot.wheel_radius")
        if not wheel_radius > 0:
            raise c.fail("robot.wheel_radius", "a radius > 0 [m]", robot_d["wheel_radius"])
    if "package_dirs" in robot_d:
        dirs = robot_d["package_dirs"]
        if not isinstance(dirs, list):
            raise c.fail("robot.package_dirs", "a list of directories", dirs)
        resolved_dirs = []
        for i, d in enumerate(dirs):
            p = Path(c.string(d, f"robot.package_dirs[{i}]")).expanduser()
            p = (p if p.is_absolute() else base_dir / p).resolve()
            if not p.is_dir():
                raise c.fail(f"robot.package_dirs[{i}]", "an existing directory", str(p))
            resolved_dirs.append(str(p))
        package_dirs = tuple(resolved_dirs)
    robot = RobotConfig(
        urdf, system, frame, joints, fixed, wheels, heading, urdf_spec=urdf_spec,
        wheel_radius=wheel_radius, package_dirs=package_dirs,
    )  # fmt: skip

    if "q0" not in data:
        raise c.fail("q0", "a list of numbers (the initial state)", "nothing")
    q0 = c.vector(data["q0"], "q0")

    if "task" not in data:
        raise c.fail("task", "a task mapping", "nothing")
    task_d = c.mapping(data["task"], "task")
    if "kind" not in task_d:
        raise c.fail("task.kind", f"one of {list(TASK_KINDS)}", "nothing")
    kind = c.choice(task_d["kind"], "task.kind", TASK_KINDS)
    holonomic_imm = system in HOLONOMIC_KINDS and kind == "immobilize"
    if kind == "plan":
        c.keys(task_d, "task", TASK_COMMON | TASK_PLAN, " for task kind plan")
    else:
        allowed = TASK_COMMON | {"f0"} | ({"duration"} if holonomic_imm else {"theta_end"})
        c.keys(task_d, "task", allowed, f" for task kind immobilize with system {system}")

    inv = task_d.get("inverse", "dc")
    if isinstance(inv, str):
        inverse = (c.choice(inv, "task.inverse", INVERSES),)
    elif isinstance(inv, list) and inv:
        inverse = tuple(c.choice(v, f"task.inverse[{i}]", INVERSES) for i, v in enumerate(inv))
        if len(set(inverse)) != len(inverse):
            raise c.fail("task.inverse", "distinct inverse names", inv)
    else:
        raise c.fail("task.inverse", f"one of {list(INVERSES)} or a list of them", inv)

    tkw: dict[str, Any] = {"kind": kind, "inverse": inverse}
    if kind == "plan":
        if "goal" not in task_d:
            raise c.fail("task.goal", "a list of numbers (the desired output)", "nothing")
        tkw["goal"] = c.vector(task_d["goal"], "task.goal")
        okw: dict[str, Any] = {"inverse": inverse[0]}
        okw["mode"] = c.choice(task_d.get("mode", "fixed"), "task.mode", MODES)
        if "gamma" in task_d:
            okw["gamma"] = c.number(task_d["gamma"], "task.gamma")
        if "tolerance" in task_d:
            okw["tol"] = c.number(task_d["tolerance"], "task.tolerance")
        if "max_iterations" in task_d:  # YAML asks for at least one step (the API allows 0)
            okw["max_iterations"] = c.integer(task_d["max_iterations"], "task.max_iterations", 1)
        if task_d.get("time_limit_s") is not None:
            okw["time_limit_s"] = c.number(task_d["time_limit_s"], "task.time_limit_s")
        if "damping" in task_d:
            okw["damping"] = c.number(task_d["damping"], "task.damping")
        okw.update(constraint_options(c, task_d))  # SPEC sec. 7
        tkw["options"] = solver_options(c, PlanOptions, okw, task_d)
    else:
        if "f0" not in task_d:
            raise c.fail("task.f0", "a list of numbers (the internal force)", "nothing")
        tkw["f0"] = c.vector(task_d["f0"], "task.f0")
        okw = {"inverse": inverse[0]}
        if holonomic_imm:
            okw["duration"] = DEFAULT_DURATION
        for key in ("theta_end", "duration"):
            if key in task_d:
                okw[key] = c.number(task_d[key], f"task.{key}")
        tkw["options"] = solver_options(c, ImmobilizeOptions, okw, task_d)
    task = TaskConfig(**tkw)

    kw: dict[str, Any] = {}
    space_keys = ("horizon", "basis", "lambda0", "steps")
    if holonomic_imm:
        for key in space_keys:
            if key in data:
                raise c.fail(
                    key,
                    "no endogenous-space key for a holonomic immobilization "
                    "(eq. 41 runs in time; use task.duration)",
                    f"key {key!r}",
                )
    else:
        if "horizon" not in data:
            raise c.fail("horizon", "a number > 0 (the control horizon T [s])", "nothing")
        kw["horizon"] = c.positive(data["horizon"], "horizon")
        if "basis" in data:
            b = c.mapping(data["basis"], "basis")
            c.keys(b, "basis", BASIS_KEYS)
            bkind = c.choice(b.get("kind", "trigonometric"), "basis.kind", BASIS_KINDS)
            harmonics = c.integer(b.get("harmonics", 3), "basis.harmonics", 0)
            kw["basis"] = BasisConfig(bkind, harmonics)
        if "lambda0" not in data:
            raise c.fail("lambda0", "a list of numbers (the initial coefficients)", "nothing")
        kw["lambda0"] = c.vector(data["lambda0"], "lambda0")
        if "steps" in data:
            kw["steps"] = c.integer(data["steps"], "steps", 1)

    if "output" in data:
        o = c.mapping(data["output"], "output")
        c.keys(o, "output", OUTPUT_KEYS)
        kw["output"] = OutputConfig(
            animation=c.boolean(o.get("animation", True), "output.animation"),
            plots=c.boolean(o.get("plots", True), "output.plots"),
        )
    kw.update(parse_world(c, data, kind))
    return RunConfig(name=name, robot=robot, q0=q0, task=task, source=source, **kw)
