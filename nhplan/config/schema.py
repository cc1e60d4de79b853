r"""The run schema (docs/schema.md): a run mapping checked key by key into a :class:`RunConfig`.

A run file is read with :func:`yaml.safe_load`-equivalent parsing (a safe loader that also
refuses duplicate keys), then checked in two phases:

1. **schema** (:func:`parse_run`, one function per section: robot, task, space, output,
   world): every key known (the key table, :mod:`nhplan.config.keys`), every value of the
   right type, finite and in range; paths resolved relative to the YAML file; the ranges of
   the solver's options are checked by the solver's own
   :class:`~nhplan.endogenous.options.PlanOptions` / ``ImmobilizeOptions`` (where their
   defaults live), the error naming the key path. The task object (:mod:`nhplan.tasks`) is
   chosen here, once;
2. **dimensions** (:func:`nhplan.config.load_run`, by the task's ``check``): the system is
   loaded and the lengths of ``q0`` (``n``), ``lambda0`` and ``f0`` (``s = m (2H + 1)``, or
   ``n`` for a holonomic immobilization), and ``goal`` (``r``) are checked against it.

Every refusal is a :class:`~nhplan.exceptions.ConfigError` carrying the key path
(``task.goal``), what was expected, what was found and the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..endogenous.inverses import INVERSES
from ..exceptions import GeometryError, OptionError
from ..tasks import KINDS as TASKS
from ..tasks import Task, task_class
from .keys import BY_PATH, Key, names, option_key, option_keys, task_keys
from .run_config import (
    BasisConfig,
    ConstraintsConfig,
    FootprintConfig,
    ObstacleConfig,
    OutputConfig,
    RobotConfig,
    RunConfig,
)
from .yaml_io import Checker, did_you_mean

#: the keys of an entry of ``world.obstacles``, by its kind (``docs/schema.md``)
OBSTACLE_KEYS = {
    "disc": {"kind", "center", "radius"},
    "box": {"kind", "center", "size", "yaw"},
    "polygon": {"kind", "vertices"},
}


def _read(c: Checker, mapping: dict, path: str, default: Any = None) -> Any:
    """The value of the table's key ``path`` in ``mapping`` (its section), read by its check;
    ``default`` when the mapping has none."""
    key = BY_PATH[path]
    return key.read(c, mapping[key.name]) if key.name in mapping else default


def _required(c: Checker, mapping: dict, path: str) -> Any:
    """The value of ``path``; missing, refused with the table's :attr:`~Key.required`."""
    key = BY_PATH[path]
    if key.name not in mapping:
        raise c.fail(path, key.required, "nothing")
    return _read(c, mapping, path)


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


# ---------------------------------------------------------------------------------------------
# robot
# ---------------------------------------------------------------------------------------------
def _names(c: Checker, value: Any, path: str, expected: str, count: int | None = None):
    if not isinstance(value, list) or (not value if count is None else len(value) != count):
        raise c.fail(path, expected, value)
    return tuple(c.string(v, f"{path}[{i}]") for i, v in enumerate(value))


def _package_dirs(c: Checker, dirs: Any, base_dir: Path) -> tuple[str, ...]:
    if not isinstance(dirs, list):
        raise c.fail("robot.package_dirs", "a list of directories", dirs)
    resolved = []
    for i, d in enumerate(dirs):
        p = Path(c.string(d, f"robot.package_dirs[{i}]")).expanduser()
        p = (p if p.is_absolute() else base_dir / p).resolve()
        if not p.is_dir():
            raise c.fail(f"robot.package_dirs[{i}]", "an existing directory", str(p))
        resolved.append(str(p))
    return tuple(resolved)


def parse_robot(c: Checker, data: dict, base_dir: Path) -> RobotConfig:
    """``robot:`` -- the URDF resolved, the system kind and its options."""
    if "robot" not in data:
        raise c.fail("robot", BY_PATH["robot"].required, "nothing")
    d = c.mapping(data["robot"], "robot")
    c.keys(d, "robot", names("robot"))
    for key in ("urdf", "system"):
        if key not in d:
            raise c.fail(f"robot.{key}", "a value", "nothing")
    system = _read(c, d, "robot.system")
    urdf_spec = c.string(d["urdf"], "robot.urdf")
    urdf = resolve_urdf(urdf_spec, base_dir, c)
    kw: dict[str, Any] = {"urdf_spec": urdf_spec}
    kw["frame"] = _read(c, d, "robot.frame")
    if "joints" in d:
        joints = _names(c, d["joints"], "robot.joints", "a non-empty list of joint names")
        if len(set(joints)) != len(joints):
            raise c.fail("robot.joints", "distinct joint names", list(joints))
        kw["joints"] = joints
    if "fixed" in d:
        f = c.mapping(d["fixed"], "robot.fixed")
        kw["fixed"] = tuple((k, c.number(v, f"robot.fixed.{k}")) for k, v in f.items())
    if "wheels" in d:
        pair = "a list of two joint names [left, right]"
        kw["wheels"] = _names(c, d["wheels"], "robot.wheels", pair, count=2)
    kw["heading"] = _read(c, d, "robot.heading")
    if "wheel_radius" in d:
        kw["wheel_radius"] = c.number(d["wheel_radius"], "robot.wheel_radius")
        if not kw["wheel_radius"] > 0:
            raise c.fail("robot.wheel_radius", "a radius > 0 [m]", d["wheel_radius"])
    if "package_dirs" in d:
        kw["package_dirs"] = _package_dirs(c, d["package_dirs"], base_dir)
    return RobotConfig(urdf, system, **kw)


# ---------------------------------------------------------------------------------------------
# task
# ---------------------------------------------------------------------------------------------
def _inverses(c: Checker, task: dict) -> tuple[str, ...]:
    inv = task.get("inverse", "dc")
    if isinstance(inv, str):
        return (c.choice(inv, "task.inverse", INVERSES),)
    if isinstance(inv, list) and inv:
        inverse = tuple(c.choice(v, f"task.inverse[{i}]", INVERSES) for i, v in enumerate(inv))
        if len(set(inverse)) != len(inverse):
            raise c.fail("task.inverse", "distinct inverse names", inv)
        return inverse
    raise c.fail("task.inverse", f"one of {list(INVERSES)} or a list of them", inv)


def _lookup(mapping: dict, rel: str) -> tuple[bool, Any]:
    """``(True, value)`` of the dotted path ``rel`` inside ``mapping``, ``(False, None)``
    when a part is missing or not a mapping."""
    node: Any = mapping
    for part in rel.split("."):
        if not isinstance(node, dict) or part not in node:
            return False, None
        node = node[part]
    return True, node


def solver_options(c: Checker, cls: type[Task], inverse: str, task: dict):
    """The solver's options of a task class (:attr:`~nhplan.tasks.Task.options_class`)
    from the file's ``task`` mapping: each solver key of the table the task takes, read by
    its check; the YAML-only defaults filled in.

    The solver checks the ranges; its :class:`~nhplan.exceptions.OptionError` becomes a
    :class:`~nhplan.exceptions.ConfigError` naming the key path (``task.constraints.margin`` for
    the field ``constraint_margin``) and the value as written in the file.
    """
    values: dict[str, Any] = {"inverse": inverse}
    for key in option_keys(cls):
        if key.has_fill:
            values[key.attribute] = key.fill
        found, value = _lookup(task, key.path.partition(".")[2])
        if found:
            values[key.attribute] = key.read(c, value)
    try:
        return cls.options_class(**values)
    except OptionError as exc:
        key = option_key(exc.name)
        rel = key.path.partition(".")[2] if key is not None else exc.name
        raise c.fail(f"task.{rel}", exc.expected, task.get(rel, exc.found)) from None


def parse_task(c: Checker, data: dict, system: str) -> Task:
    """``task:`` -- its kind (the task class, for the system), inverses, input and options."""
    if "task" not in data:
        raise c.fail("task", BY_PATH["task"].required, "nothing")
    d = c.mapping(data["task"], "task")
    kind = _required(c, d, "task.kind")
    cls = task_class(kind, system)
    allowed = {k.name for k in task_keys(cls)}
    endogenous, in_time = TASKS[kind]
    why = f" for task kind {kind}" + ("" if endogenous is in_time else f" with system {system}")
    c.keys(d, "task", allowed, why)
    inverse = _inverses(c, d)
    inputs = {}
    for key in task_keys(cls):
        if key.owner == "task":  # the task's own input (a plan's goal, a force)
            inputs[key.name] = _required(c, d, key.path)
    options = solver_options(c, cls, inverse[0], d)
    return cls(options, inverse, **inputs)


# ---------------------------------------------------------------------------------------------
# the endogenous space, output
# ---------------------------------------------------------------------------------------------
def parse_space(c: Checker, data: dict, task: Task) -> dict:
    """``horizon``, ``basis``, ``lambda0``, ``steps`` as :class:`RunConfig` fields (none for a
    task in time, which refuses them)."""
    if not task.in_space:
        for key in (k for k in BY_PATH.values() if k.space):
            if key.path in data:
                raise c.fail(
                    key.path,
                    "no endogenous-space key for a holonomic immobilization "
                    "(eq. 41 runs in time; use task.duration)",
                    f"key {key.path!r}",
                )
        return {}
    kw: dict[str, Any] = {}
    plan = BY_PATH["task.rest"].takes(type(task))
    if data.get("horizon") == "auto" and plan:
        kw["horizon"] = "auto"  # the shortest horizon keeping the velocity-type limits
    else:
        kw["horizon"] = _required(c, data, "horizon")
    task_d = data.get("task")
    if plan and isinstance(task_d, dict) and "rest" in task_d:
        kw["rest"] = _read(c, task_d, "task.rest", False)
    if plan and isinstance(task_d, dict) and "seed" in task_d:
        from ..tasks.seeding import read_seed

        kw["seed"] = read_seed(c, task_d["seed"], "task.seed")
    if "basis" in data:
        b = c.mapping(data["basis"], "basis")
        c.keys(b, "basis", names("basis"))
        kw["basis"] = BasisConfig(
            _read(c, b, "basis.kind", BasisConfig.kind),
            _read(c, b, "basis.harmonics", BasisConfig.harmonics),
        )
    if kw.get("seed", "none") != "none" and "lambda0" not in data:
        kw["lambda0"] = None  # the route gives it (checked against the world later)
    else:
        kw["lambda0"] = _required(c, data, "lambda0")
    steps = data.get("steps", "auto")
    if steps == "auto":  # refined as the motion needs (docs/trust.md)
        kw["steps_auto"] = True
    elif isinstance(steps, str):
        raise c.fail("steps", "an integer >= 1 or auto", steps, did_you_mean(steps, ("auto",)))
    else:
        kw["steps"] = _read(c, data, "steps")
        kw["steps_auto"] = False
    if "max_steps" in data:
        if not kw["steps_auto"]:
            raise c.fail("max_steps", "no max_steps beside a number of steps (it bounds "
                         "steps: auto's refinement; named steps are kept)",
                         data["max_steps"])  # fmt: skip
        kw["max_steps"] = _read(c, data, "max_steps")
    return kw


def parse_output(c: Checker, data: dict) -> dict:
    """``output:`` as the :class:`RunConfig` field (none when the file has no output)."""
    if "output" not in data:
        return {}
    o = c.mapping(data["output"], "output")
    c.keys(o, "output", names("output"))
    return {
        "output": OutputConfig(
            animation=_read(c, o, "output.animation", OutputConfig.animation),
            plots=_read(c, o, "output.plots", OutputConfig.plots),
            csv=_read(c, o, "output.csv", OutputConfig.csv),
            mcap=_read(c, o, "output.mcap", OutputConfig.mcap),
            rate_hz=_read(c, o, "output.rate_hz", OutputConfig.rate_hz),
        )
    }


# ---------------------------------------------------------------------------------------------
# world.obstacles, task.constraints, robot.footprint (docs/constraints.md)
# ---------------------------------------------------------------------------------------------
def _geometry(check: Checker, path: str, build):
    """``build()``, a :class:`~nhplan.exceptions.GeometryError` named under ``path``."""
    try:
        return build()
    except GeometryError as exc:
        where = exc.what if not exc.what or exc.what.startswith("[") else f".{exc.what}"
        raise check.fail(f"{path}{where}", exc.expected, exc.found) from None


def _obstacle(check: Checker, value: Any, path: str) -> ObstacleConfig:
    d = check.mapping(value, path)
    kinds = tuple(OBSTACLE_KEYS)
    if "kind" not in d:
        raise check.fail(f"{path}.kind", f"one of {list(kinds)}", "nothing")
    kind = check.choice(d["kind"], f"{path}.kind", kinds)
    check.keys(d, path, OBSTACLE_KEYS[kind], f" for kind {kind}")
    need = {"disc": ("center", "radius"), "box": ("center", "size"), "polygon": ("vertices",)}
    for key in need[kind]:
        if key not in d:
            raise check.fail(f"{path}.{key}", "a value", "nothing")
    if kind == "polygon":
        vertices = _points(check, d["vertices"], f"{path}.vertices", 2, "[x, y] [m]")
        mean = tuple(sum(v[i] for v in vertices) / len(vertices) for i in range(2))
        ob = ObstacleConfig(kind, mean, vertices=vertices)
        _geometry(check, path, ob.build)
        return ob
    center = check.vector(d["center"], f"{path}.center")
    if kind == "disc":
        ob = ObstacleConfig(kind, center, radius=check.number(d["radius"], f"{path}.radius"))
    else:
        size = check.vector(d["size"], f"{path}.size")
        yaw = check.number(d.get("yaw", 0.0), f"{path}.yaw")
        ob = ObstacleConfig(kind, center, size=size, yaw=yaw)
    _geometry(check, path, ob.build)  # ranges and lengths, as the Python API checks them
    return ob


def _points(c: Checker, value: Any, path: str, size: int, what: str) -> tuple:
    """A non-empty list of points of ``size`` numbers each, named under ``path``."""
    if not isinstance(value, list) or not value:
        raise c.fail(path, f"a non-empty list of {what}", value)
    rows = []
    for i, point in enumerate(value):
        v = c.vector(point, f"{path}[{i}]")
        if len(v) != size:
            raise c.fail(f"{path}[{i}]", f"{size} numbers {what}", point)
        rows.append(v)
    return tuple(rows)


def _obstacles(c: Checker, data: dict) -> tuple[ObstacleConfig, ...]:
    w = c.mapping(data["world"], "world")
    c.keys(w, "world", names("world"))
    obs = w.get("obstacles", [])
    if not isinstance(obs, list):
        raise c.fail("world.obstacles", "a list of obstacles (disc, box, polygon)", obs)
    return tuple(_obstacle(c, v, f"world.obstacles[{i}]") for i, v in enumerate(obs))


def _map(c: Checker, data: dict, base_dir: Path) -> str | None:
    """``world.map``: the map file's absolute path, the map read once to check it."""
    w = data["world"]
    if "map" not in w:
        return None
    spec = c.string(w["map"], "world.map")
    path = Path(spec).expanduser()
    path = (path if path.is_absolute() else base_dir / path).resolve()
    from ..geometry.occupancy import load_map

    try:
        load_map(path)
    except GeometryError as exc:
        where = f"{path.name}: {exc.what}: " if exc.what else f"{path.name}: "
        raise c.fail("world.map", where + exc.expected, exc.found) from None
    return str(path)


def _constraints(c: Checker, value: Any) -> ConstraintsConfig:
    p = "task.constraints"
    t = c.mapping(value, p)
    c.keys(t, p, names(p))
    clearance = _read(c, t, f"{p}.clearance", ConstraintsConfig.clearance)
    if clearance < 0:
        raise c.fail(f"{p}.clearance", "a number >= 0 [m]", t["clearance"])
    return ConstraintsConfig(
        limits=_read(c, t, f"{p}.limits", ConstraintsConfig.limits),
        velocity_limits=_read(c, t, f"{p}.velocity_limits", ConstraintsConfig.velocity_limits),
        clearance=clearance,
        speed_limits=_read(c, t, f"{p}.speed_limits"),
        acceleration_limits=_read(c, t, f"{p}.acceleration_limits"),
    )


def _footprint(c: Checker, value: Any) -> FootprintConfig:
    p = "robot.footprint"
    if value == "auto":
        return FootprintConfig("auto")
    if not isinstance(value, dict):
        raise c.fail(p, "auto, {polygon: [[x, y], ...]} or {discs: [[x, y, r], ...]}", value)
    c.keys(value, p, names(p))
    if len(value) != 1:
        raise c.fail(p, "exactly one of polygon and discs", sorted(value) or "nothing")
    if "polygon" in value:
        vertices = _points(c, value["polygon"], f"{p}.polygon", 2, "[x, y] [m]")
        from ..geometry import check_polygon

        _geometry(c, f"{p}.polygon", lambda: check_polygon(vertices, what=""))
        return FootprintConfig("polygon", polygon=vertices)
    discs = _points(c, value["discs"], f"{p}.discs", 3, "[x, y, r] [m]")
    for i, v in enumerate(discs):
        if v[2] < 0:
            raise c.fail(f"{p}.discs[{i}][2]", "a radius >= 0 [m]", value["discs"][i][2])
    return FootprintConfig("discs", discs=discs)


def parse_world(c: Checker, data: dict, task: Task, base_dir: Path) -> dict:
    """``world``, ``task.constraints`` and ``robot.footprint`` of a run as :class:`RunConfig`
    fields; an empty dict when the run has none of them."""
    out: dict[str, Any] = {}
    task_d = data.get("task") or {}
    robot_d = data.get("robot") or {}
    if "world" in data and not BY_PATH["world"].takes(type(task)):  # (task.constraints: an
        # unknown key of the task there)
        raise c.fail("world", "no world for task kind immobilize (worlds are for plans)",
                     "key 'world'")  # fmt: skip
    if "world" in data:
        out["obstacles"] = _obstacles(c, data)
        out["map"] = _map(c, data, base_dir)
    if "constraints" in task_d:
        out["constraints"] = _constraints(c, task_d["constraints"])
    if "footprint" in robot_d:
        out["footprint"] = _footprint(c, robot_d["footprint"])
    return out


# ---------------------------------------------------------------------------------------------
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
    c.keys(data, "", names(""))
    name = data.get("name", Path(source).stem if source else "run")
    name = _read(c, data, "name") if "name" in data else str(name)
    robot = parse_robot(c, data, base_dir)
    q0 = _required(c, data, "q0")
    task = parse_task(c, data, robot.system)
    kw = parse_space(c, data, task)
    kw.update(parse_output(c, data))
    kw.update(parse_world(c, data, task, base_dir))
    return RunConfig(name=name, robot=robot, q0=q0, task=task, source=source, **kw)


__all__ = ["Key", "parse_run", "resolve_urdf"]
