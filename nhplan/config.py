r"""YAML runs and batches: the schema of SPEC sec. 3, validated strictly where it enters.

A run file is read with :func:`yaml.safe_load`-equivalent parsing (a safe loader that also
refuses duplicate keys), then checked in two phases:

1. **schema** (:func:`parse_run`): every key known, every value of the right type, finite and
   in range; paths resolved relative to the YAML file;
2. **dimensions** (:func:`check_dimensions`): the system is loaded and the lengths of ``q0``
   (``n``), ``lambda0`` and ``f0`` (``s = m (2H + 1)``, or ``n`` for a holonomic
   immobilization), and ``goal`` (``r``) are checked against it.

Every refusal is a :class:`~nhplan.exceptions.ConfigError` carrying the key path
(``task.goal``), what was expected, what was found and the file.

Schema (keys marked * are nhplan extensions where SPEC is silent)::

    name: str                      # default: the file's stem
    robot:
      urdf: PATH                   # relative to the YAML file, absolute, or
                                   # "erd:<path>" inside example-robot-data's robots/ folder,
                                   # e.g. erd:tiago_description/robots/tiago_no_hand.urdf
      system: differential_drive | rolling_ball | manipulator | mobile_manipulator | car
      frame: str                   # manipulator, mobile_manipulator: output frame
      joints: [str, ...]           # mobile_manipulator: arm joints that move
      fixed: {joint: number}       # mobile_manipulator: values of joints held still
      wheels: [left, right]        # differential_drive, mobile_manipulator: the driven pair
                                   # when the URDF has several
      heading: bool                # mobile_manipulator: output also the base heading
    q0: [number] * n               # numbers may also be written "pi/2", "-pi", "2*pi/3", "1e-4"
    horizon: number > 0            # T [s]; not for a holonomic immobilization
    basis: {kind: trigonometric, harmonics: int >= 0}     # default harmonics 3
    lambda0: [number] * s          # not for a holonomic immobilization
    steps: int >= 1                # RK4 steps, default 200
    task:
      kind: plan | immobilize
      inverse: dc | pinv | [dc, pinv]                     # default dc
      # plan:
      goal: [number] * r
      mode: fixed | adaptive       # default fixed
      gamma: number                # (0, 1] in fixed mode, > 0 in adaptive; default 0.02
      tolerance: number > 0        # default 1e-4
      max_iterations: int >= 1     # default 5000
      time_limit_s*: number > 0    # wall-clock limit per plan, default none
      damping*: number >= 0        # damped step allowed near singularities, default 0 (none)
      # immobilize:
      f0: [number] * s             # (length n for a holonomic system)
      theta_end*: number > 0       # non-holonomic: end of the continuation, default 2.0
      duration*: number > 0        # holonomic (manipulator): time span [s], default 10.0
    output:
      animation*: bool             # write animation.html, default true
      plots*: bool                 # write the PNG plots, default true

A batch file::

    name: str                      # default: the file's stem
    base: PATH | {run mapping}     # the run every case starts from
    common: {key.path: value}      # overrides applied to every case (not part of its name)
    sweep: {key.path: [values]}    # a grid over one or more key paths, or
    cases: [{key.path: value, ...}, ...]   # a list of partial overrides (nested or dotted)
"""

from __future__ import annotations

import copy
import itertools
import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .exceptions import ConfigError, NhplanError

SYSTEM_KINDS = ("differential_drive", "rolling_ball", "manipulator", "mobile_manipulator", "car")
HOLONOMIC_KINDS = ("manipulator",)
TASK_KINDS = ("plan", "immobilize")
INVERSES = ("dc", "pinv")
MODES = ("fixed", "adaptive")
BASIS_KINDS = ("trigonometric",)

_ROBOT_KEYS = {"urdf", "system", "frame", "joints", "fixed", "wheels", "heading"}
_RUN_KEYS = {"name", "robot", "q0", "horizon", "basis", "lambda0", "steps", "task", "output"}
_BASIS_KEYS = {"kind", "harmonics"}
_OUTPUT_KEYS = {"animation", "plots"}
_TASK_COMMON = {"kind", "inverse"}
_TASK_PLAN = {"goal", "mode", "gamma", "tolerance", "max_iterations", "time_limit_s", "damping"}
_TASK_IMM = {"f0", "theta_end", "duration"}
_BATCH_KEYS = {"name", "base", "common", "sweep", "cases"}


# ---------------------------------------------------------------------------------------------
# YAML reading
# ---------------------------------------------------------------------------------------------
class _StrictLoader(yaml.SafeLoader):
    """A safe loader that refuses duplicate keys in a mapping."""


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False):
    loader.flatten_mapping(node)
    seen: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError as exc:
            raise yaml.constructor.ConstructorError(
                None, None, f"unhashable key {key!r}", key_node.start_mark
            ) from exc
        if key in seen:
            line = key_node.start_mark.line + 1
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (line {line})", key_node.start_mark
            )
        seen[key] = loader.construct_object(value_node, deep=deep)
    return seen


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file safely (no object construction, duplicate keys refused).

    Raises:
        ConfigError: the file is missing, unreadable, or not valid YAML.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("<file>", "an existing YAML file", str(path), source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError("<file>", "a readable UTF-8 file", str(exc), source=str(path)) from None
    return parse_yaml_text(text, source=str(path))


def parse_yaml_text(text: str, source: str = "<string>") -> Any:
    """Parse YAML text with the strict safe loader; errors become :class:`ConfigError`."""
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 -- a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError("<yaml>", "valid YAML", f"{problem}{where}", source=source) from None


# ---------------------------------------------------------------------------------------------
# Scalar checks
# ---------------------------------------------------------------------------------------------
_FLOAT_RE = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
_PI_RE = re.compile(r"^([-+]?)(?:(\d+\.?\d*|\.\d+)\s*\*\s*)?pi(?:\s*/\s*(\d+\.?\d*|\.\d+))?$")


class _Checker:
    """Value checks that raise :class:`ConfigError` with the key path and the file."""

    def __init__(self, source: str | None):
        self.source = source

    def fail(self, path: str, expected: str, found: object = None) -> ConfigError:
        return ConfigError(path, expected, found, source=self.source)

    def mapping(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            raise self.fail(path, "a mapping", value)
        for key in value:
            if not isinstance(key, str):
                raise self.fail(path, "string keys", key)
        return value

    def keys(self, value: dict, path: str, allowed: set[str], why: str = "") -> None:
        unknown = sorted(set(value) - allowed)
        if unknown:
            prefix = f"{path}." if path else ""
            raise self.fail(
                f"{prefix}{unknown[0]}",
                f"one of the keys {sorted(allowed)}{why}",
                f"unknown key {unknown[0]!r}",
            )

    def number(self, value: Any, path: str) -> float:
        if isinstance(value, bool):
            raise self.fail(path, "a number", value)
        if isinstance(value, int | float):
            x = float(value)
        elif isinstance(value, str):
            x = _parse_number_text(value.strip())
            if x is None:
                raise self.fail(path, "a number", value)
        else:
            raise self.fail(path, "a number", value)
        if not math.isfinite(x):
            raise self.fail(path, "a finite number", value)
        return x

    def integer(self, value: Any, path: str, minimum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise self.fail(path, "an integer", value)
        if minimum is not None and value < minimum:
            raise self.fail(path, f"an integer >= {minimum}", value)
        return int(value)

    def positive(self, value: Any, path: str) -> float:
        x = self.number(value, path)
        if x <= 0:
            raise self.fail(path, "a number > 0", value)
        return x

    def vector(self, value: Any, path: str) -> tuple[float, ...]:
        if not isinstance(value, list | tuple):
            raise self.fail(path, "a list of numbers", value)
        if len(value) == 0:
            raise self.fail(path, "a non-empty list of numbers", value)
        return tuple(self.number(v, f"{path}[{i}]") for i, v in enumerate(value))

    def string(self, value: Any, path: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(path, "a non-empty string", value)
        return value.strip()

    def choice(self, value: Any, path: str, choices: tuple[str, ...]) -> str:
        if not isinstance(value, str) or value not in choices:
            raise self.fail(path, f"one of {list(choices)}", value)
        return value

    def boolean(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(path, "true or false", value)
        return value


def _parse_number_text(text: str) -> float | None:
    """``"1e-4"`` (YAML 1.1 reads it as a string), ``"pi/2"``, ``"-2*pi/3"``; else None."""
    if _FLOAT_RE.match(text):
        return float(text)
    m = _PI_RE.match(text.replace(" ", ""))
    if m:
        sign = -1.0 if m.group(1) == "-" else 1.0
        factor = float(m.group(2)) if m.group(2) else 1.0
        divisor = float(m.group(3)) if m.group(3) else 1.0
        if divisor == 0:
            return None
        return sign * factor * math.pi / divisor
    return None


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
        return opts


@dataclass(frozen=True)
class BasisConfig:
    kind: str = "trigonometric"
    harmonics: int = 3


@dataclass(frozen=True)
class TaskConfig:
    kind: str
    inverse: tuple[str, ...] = ("dc",)
    goal: tuple[float, ...] | None = None
    mode: str = "fixed"
    gamma: float = 0.02
    tolerance: float = 1e-4
    max_iterations: int = 5000
    time_limit_s: float | None = None
    damping: float = 0.0
    f0: tuple[float, ...] | None = None
    theta_end: float = 2.0
    duration: float = 10.0


@dataclass(frozen=True)
class OutputConfig:
    animation: bool = True
    plots: bool = True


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
        return out


def resolve_urdf(spec: str, base_dir: Path, check: _Checker, path: str = "robot.urdf") -> str:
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
    c = _Checker(source)
    if base_dir is None:
        base_dir = Path(source).parent if source else Path.cwd()
    base_dir = Path(base_dir)
    if not isinstance(data, dict):
        raise c.fail("<root>", "a mapping of run keys", type(data).__name__)
    c.mapping(data, "<root>")
    c.keys(data, "", _RUN_KEYS)

    name = data.get("name", Path(source).stem if source else "run")
    name = c.string(name, "name") if "name" in data else str(name)

    if "robot" not in data:
        raise c.fail("robot", "a robot mapping with urdf and system", "nothing")
    robot_d = c.mapping(data["robot"], "robot")
    c.keys(robot_d, "robot", _ROBOT_KEYS)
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
    robot = RobotConfig(urdf, system, frame, joints, fixed, wheels, heading, urdf_spec=urdf_spec)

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
        c.keys(task_d, "task", _TASK_COMMON | _TASK_PLAN, " for task kind plan")
    else:
        allowed = _TASK_COMMON | {"f0"} | ({"duration"} if holonomic_imm else {"theta_end"})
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
        mode = c.choice(task_d.get("mode", "fixed"), "task.mode", MODES)
        tkw["mode"] = mode
        if "gamma" in task_d:
            gamma = c.number(task_d["gamma"], "task.gamma")
            if mode == "fixed" and not 0 < gamma <= 1:
                raise c.fail("task.gamma", "a number in (0, 1] in fixed mode", task_d["gamma"])
            if gamma <= 0:
                raise c.fail("task.gamma", "a number > 0", task_d["gamma"])
            tkw["gamma"] = gamma
        if "tolerance" in task_d:
            tkw["tolerance"] = c.positive(task_d["tolerance"], "task.tolerance")
        if "max_iterations" in task_d:
            tkw["max_iterations"] = c.integer(task_d["max_iterations"], "task.max_iterations", 1)
        if task_d.get("time_limit_s") is not None:
            tkw["time_limit_s"] = c.positive(task_d["time_limit_s"], "task.time_limit_s")
        if "damping" in task_d:
            d = c.number(task_d["damping"], "task.damping")
            if d < 0:
                raise c.fail("task.damping", "a number >= 0", task_d["damping"])
            tkw["damping"] = d
    else:
        if "f0" not in task_d:
            raise c.fail("task.f0", "a list of numbers (the internal force)", "nothing")
        tkw["f0"] = c.vector(task_d["f0"], "task.f0")
        if "theta_end" in task_d:
            tkw["theta_end"] = c.positive(task_d["theta_end"], "task.theta_end")
        if "duration" in task_d:
            tkw["duration"] = c.positive(task_d["duration"], "task.duration")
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
            c.keys(b, "basis", _BASIS_KEYS)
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
        c.keys(o, "output", _OUTPUT_KEYS)
        kw["output"] = OutputConfig(
            animation=c.boolean(o.get("animation", True), "output.animation"),
            plots=c.boolean(o.get("plots", True), "output.plots"),
        )
    return RunConfig(name=name, robot=robot, q0=q0, task=task, source=source, **kw)


# ---------------------------------------------------------------------------------------------
# Phase 2: lengths against the system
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
            raise ConfigError(exc.path, exc.expected, exc.found, source=config.source) from None
    return _SYSTEM_CACHE[key]


def coefficient_count(config: RunConfig, m: int) -> int:
    """``s = m (2H + 1)`` for the trigonometric basis (SPEC sec. 1)."""
    return m * (2 * config.basis.harmonics + 1)


def check_dimensions(config: RunConfig, system) -> None:
    """Phase 2: lengths of ``q0``, ``lambda0``, ``f0`` and ``goal`` against ``n, m, r, s``."""
    c = _Checker(config.source)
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
            names = ", ".join(getattr(system, "output_names", ()) or ())
            extra = f": {names}" if names else ""
            raise c.fail("task.goal", f"{r} numbers (r{extra})", len(config.task.goal))
    else:
        if len(config.task.f0 or ()) != s:
            raise c.fail("task.f0", f"{s} numbers (s = m (2H + 1))", len(config.task.f0))


def load_run(path: str | Path, check_system: bool = True) -> RunConfig:
    """Read, validate and (by default) check a run file against its system.

    Raises:
        ConfigError: bad YAML, schema or lengths; other :class:`NhplanError` subclasses from
            loading the robot.
    """
    data = read_yaml(path)
    config = parse_run(data, source=str(path), base_dir=Path(path).resolve().parent)
    if check_system:
        check_dimensions(config, load_system_for(config))
    return config


# ---------------------------------------------------------------------------------------------
# Batches
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One run of a batch: its index, stable folder name, overrides and merged run mapping."""

    index: int
    name: str
    overrides: dict
    data: dict


@dataclass(frozen=True)
class BatchConfig:
    name: str
    base: dict
    base_dir: str
    cases: tuple[Case, ...]
    source: str | None = None


def set_path(data: dict, key_path: str, value: Any) -> None:
    """Set ``data[a][b][c] = value`` for ``key_path = "a.b.c"`` (creating mappings)."""
    parts = key_path.split(".")
    node = data
    for part in parts[:-1]:
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[parts[-1]] = copy.deepcopy(value)


def _flatten(overrides: dict, prefix: str = "") -> dict:
    """Nested overrides -> dotted key paths (mappings under ``robot.fixed`` stay leaves)."""
    flat: dict[str, Any] = {}
    for key, value in overrides.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict) and path != "robot.fixed":
            flat.update(_flatten(value, path + "."))
        else:
            flat[path] = value
    return flat


_KNOWN_PATHS = (
    {k for k in _RUN_KEYS if k not in ("robot", "task", "basis", "output")}
    | {f"robot.{k}" for k in _ROBOT_KEYS}
    | {f"task.{k}" for k in _TASK_COMMON | _TASK_PLAN | _TASK_IMM}
    | {f"basis.{k}" for k in _BASIS_KEYS}
    | {f"output.{k}" for k in _OUTPUT_KEYS}
)


def _slug(value: Any) -> str:
    if isinstance(value, list | tuple):
        text = ",".join(_slug(v) for v in value)
    elif isinstance(value, float):
        text = f"{value:.6g}"
    else:
        text = str(value)
    return re.sub(r"[^A-Za-z0-9.,=+-]+", "_", text)


def case_name(index: int, overrides: dict) -> str:
    """A stable folder name from the case's index and overrides, e.g. ``0003_goal=1,0,-1.57``."""
    parts = [f"{k.split('.')[-1]}={_slug(v)}" for k, v in overrides.items()]
    tail = "_".join(parts)
    if len(tail) > 80:
        tail = tail[:80]
    return f"{index:04d}" + (f"_{tail}" if tail else "")


def load_batch(path: str | Path) -> BatchConfig:
    """Read a batch file: ``base`` plus ``sweep`` (a grid) or ``cases`` (a list of overrides).

    Each case's mapping is only checked against the schema when it runs (so that one bad case
    is recorded and the others go on); the key paths of ``sweep`` and ``cases`` are checked here.

    Raises:
        ConfigError: bad batch file, unknown key path, empty sweep, unreadable base.
    """
    path = Path(path)
    source = str(path)
    c = _Checker(source)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise c.fail("<root>", "a mapping with base and sweep or cases", type(data).__name__)
    c.mapping(data, "<root>")
    c.keys(data, "", _BATCH_KEYS)
    base_dir = path.resolve().parent
    if "base" not in data:
        raise c.fail("base", "a run file path or a run mapping", "nothing")
    base = data["base"]
    if isinstance(base, str):
        base_path = Path(base)
        base_path = base_path if base_path.is_absolute() else base_dir / base_path
        base_data = read_yaml(base_path)
        if not isinstance(base_data, dict):
            raise ConfigError("<root>", "a mapping of run keys", base_data, source=str(base_path))
        run_dir = base_path.resolve().parent
        base_data.setdefault("name", base_path.stem)
    elif isinstance(base, dict):
        base_data = copy.deepcopy(base)
        run_dir = base_dir
    else:
        raise c.fail("base", "a run file path or a run mapping", base)
    # Resolve the URDF now, so the cases carry an absolute path.
    robot = base_data.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("urdf"), str):
        robot["urdf"] = resolve_urdf(
            robot["urdf"].strip(), run_dir, _Checker(source), "base.robot.urdf"
        )

    if "common" in data:
        common = _flatten(c.mapping(data["common"], "common"))
        for key, value in common.items():
            if key not in _KNOWN_PATHS:
                raise c.fail(f"common.{key}", "a key path of the run schema", key)
            set_path(base_data, key, value)

    if ("sweep" in data) == ("cases" in data):
        raise c.fail(
            "sweep", "exactly one of 'sweep' or 'cases'", sorted(set(data) & {"sweep", "cases"})
        )
    override_list: list[dict] = []
    if "sweep" in data:
        sweep = c.mapping(data["sweep"], "sweep")
        if not sweep:
            raise c.fail("sweep", "at least one key path with a list of values", sweep)
        for key, values in sweep.items():
            if key not in _KNOWN_PATHS:
                raise c.fail(
                    f"sweep.{key}", f"a key path of the run schema ({sorted(_KNOWN_PATHS)})", key
                )
            if not isinstance(values, list) or not values:
                raise c.fail(f"sweep.{key}", "a non-empty list of values", values)
        keys = list(sweep)
        for combo in itertools.product(*(sweep[k] for k in keys)):
            override_list.append(dict(zip(keys, combo, strict=True)))
    else:
        cases = data["cases"]
        if not isinstance(cases, list) or not cases:
            raise c.fail("cases", "a non-empty list of override mappings", cases)
        for i, case in enumerate(cases):
            c.mapping(case, f"cases[{i}]")
            flat = _flatten(case)
            for key in flat:
                if key not in _KNOWN_PATHS:
                    raise c.fail(f"cases[{i}].{key}", "a key path of the run schema", key)
            override_list.append(flat)

    name = c.string(data["name"], "name") if "name" in data else path.stem
    built = []
    for i, overrides in enumerate(override_list):
        merged = copy.deepcopy(base_data)
        for key, value in overrides.items():
            set_path(merged, key, value)
        merged["name"] = f"{merged.get('name', name)}/{case_name(i, overrides)}"
        built.append(Case(i, case_name(i, overrides), overrides, merged))
    names = [b.name for b in built]
    if len(set(names)) != len(names):  # truncated slugs could collide; the index prefix prevents it
        raise NhplanError(f"{source}: case names are not unique")
    return BatchConfig(name, base_data, str(run_dir), tuple(built), source=source)
