"""The key table: every key of a run file and of a batch file, written once.

Each :class:`Key` gives a key path, its type and meaning (as ``docs/schema.md`` shows them),
how a plain value is read (a :class:`~nhplan.config.yaml_io.Checker` method), where the
resolved value lives (its ``owner`` and ``field``) and so where its default is read from:
the solver's own :class:`~nhplan.endogenous.options.PlanOptions` /
:class:`~nhplan.endogenous.options.ImmobilizeOptions` for the solver's keys, the config
dataclasses (:mod:`nhplan.config.run_config`) for the others. From :data:`RUN_KEYS` come the
parser's known keys and did-you-mean (:mod:`nhplan.config.schema`), the resolved
``config.yaml`` (:meth:`~nhplan.config.run_config.RunConfig.to_dict`), the override paths and
numeric paths of a batch (:mod:`nhplan.config.batch`) and the page
(:mod:`nhplan.config.schema_doc`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..endogenous.inverses import INVERSES
from ..endogenous.options import CONSTRAINT_FORMS, DEFAULT_DURATION, MODES
from ..routes.search import PLANNERS as ROUTE_PLANNERS
from ..systems import KINDS as _SYSTEMS
from ..tasks import KINDS as _TASKS
from ..tasks import EndogenousImmobilization, HolonomicImmobilization, PlanTask
from .yaml_io import Checker

SYSTEM_KINDS = tuple(_SYSTEMS)
TASK_KINDS = tuple(_TASKS)
BASIS_KINDS = ("trigonometric",)

#: ``default=OWNER``: the page shows the default of the owner's field
OWNER = object()
_NONE = object()

#: types whose values are numbers (a batch override written ``"-pi/2"`` is read as one)
NUMERIC_TYPES = (
    "number",
    "number or `auto`",
    "integer",
    "integer or `auto`",
    "list of numbers",
    "mapping joint -> number",
)

_PLAN = (PlanTask,)
_IMMOBILIZE = (EndogenousImmobilization, HolonomicImmobilization)


@dataclass(frozen=True)
class Key:
    """One key path of a run (or batch) file.

    Attributes:
        path: the dotted key path, e.g. ``"task.goal"``.
        type: its type in words (``docs/schema.md``).
        doc: its meaning in words; ``{choices}`` stands for the list of :attr:`choices`.
        default: the page's default: text, :data:`OWNER` (the owner's field default) or
            ``""`` (required, or none).
        owner: where the resolved value lives: ``"run"``, ``"robot"``, ``"basis"``,
            ``"output"``, ``"task"``, ``"options"`` (the solver's options) or
            ``"constraints"``; ``""`` for a mapping of keys.
        field: the attribute there, when it is not the key's name
            (``task.constraints.margin``: ``constraint_margin``).
        check: the :class:`~nhplan.config.yaml_io.Checker` method that reads a plain value
            (``""``: the parser reads it its own way).
        minimum: the least integer (``check="integer"``).
        choices: the valid values (``check="choice"``, and ``{choices}`` in :attr:`doc`).
        nullable: ``null`` is a value (passed on as None).
        fill: the value the parser fills in when the file gives none (YAML only).
        omit_none: the resolved file leaves the key out when it is None (after the others).
        tasks: the task classes that take the key (``task.*``, ``world``); empty: all.
        space: a key of the endogenous space (none for a task in time).
        required: what is expected when the file has no value: the key is required (where
            its section is given, and for the task that takes it).
    """

    path: str
    type: str
    doc: str
    default: Any = ""
    owner: str = ""
    field: str = ""
    check: str = ""
    minimum: int | None = None
    choices: tuple = ()
    nullable: bool = False
    fill: Any = _NONE
    omit_none: bool = False
    tasks: tuple = ()
    space: bool = False
    required: str = ""

    @property
    def name(self) -> str:
        """The last part of the path (``"goal"``)."""
        return self.path.rpartition(".")[2]

    @property
    def section(self) -> str:
        """The path of the mapping holding the key (``"task"``; ``""`` at the top)."""
        return self.path.rpartition(".")[0]

    @property
    def attribute(self) -> str:
        """The owner's attribute holding the value."""
        return self.field or self.name

    @property
    def has_fill(self) -> bool:
        return self.fill is not _NONE

    def takes(self, task: type) -> bool:
        """Whether a task of class ``task`` takes the key."""
        return not self.tasks or task in self.tasks

    def read(self, c: Checker, value: Any) -> Any:
        """The value checked and converted by :attr:`check`, named by the key path."""
        if value is None and self.nullable:
            return None
        if self.check == "choice":
            return c.choice(value, self.path, self.choices)
        if self.check == "integer":
            return c.integer(value, self.path, self.minimum)
        return getattr(c, self.check)(value, self.path)


RUN_KEYS: tuple[Key, ...] = (
    Key("name", "string", "the run's name (output folder `out/<name>`)",
        default="the file's stem", check="out_name"),
    Key("robot", "mapping", "the robot: its URDF and the system kind",
        required="a robot mapping with urdf and system"),
    Key("robot.urdf", "path", "the URDF: relative to the YAML file, absolute, or `erd:<path>` "
        "inside example-robot-data's robots/ folder (e.g. "
        "`erd:tiago_description/robots/tiago_no_hand.urdf`)"),
    Key("robot.system", "choice", "{choices}", check="choice", choices=SYSTEM_KINDS),
    Key("robot.frame", "string", "manipulator, mobile_manipulator: the output frame",
        check="string"),
    Key("robot.joints", "list of strings", "mobile_manipulator: the arm joints that move"),
    Key("robot.fixed", "mapping joint -> number",
        "mobile_manipulator: values of the joints held still"),
    Key("robot.wheels", "list of two strings", "differential_drive, mobile_manipulator: the "
        "driven pair [left, right] when the URDF has several"),
    Key("robot.heading", "boolean", "mobile_manipulator: output also the base heading",
        check="boolean"),
    Key("robot.wheel_radius", "number",
        "kinds with wheels: the radius [m] > 0 of wheels drawn only as meshes"),
    Key("robot.package_dirs", "list of paths", "where `package://NAME/...` is looked up first "
        "(relative to the YAML file), then ROS_PACKAGE_PATH"),
    Key("robot.footprint", "`auto` or mapping",
        "plans with obstacles: the robot's footprint in the base frame; `auto`: the outline of "
        "every collision geometry that moves with the base (chassis, wheels, bumpers) on the "
        "ground, as convex pieces", default="auto"),
    Key("robot.footprint.polygon", "list of [x, y]", "a simple polygon [m] in the base frame, "
        "convex or not, either orientation (exactly one of polygon and discs)"),
    Key("robot.footprint.discs", "list of [x, y, r]", "covering discs [m] in the base frame"),
    Key("q0", "list of numbers", "the initial state, n numbers; a number may also be written "
        "`pi/2`, `-pi`, `2*pi/3`, `1e-4`", check="vector",
        required="a list of numbers (the initial state)"),
    Key("horizon", "number or `auto`",
        "T [s] > 0, the control horizon; not for a holonomic immobilization; plans: `auto`, "
        "the shortest horizon that keeps the speed, velocity and acceleration limits (the "
        "plan walked on a nominal horizon, then time rescaled; docs/trajectories.md)",
        check="positive", space=True, required="a number > 0 (the control horizon T [s])"),
    Key("basis", "mapping", "the control basis", space=True),
    Key("basis.kind", "choice", "{choices}", default=OWNER, owner="basis", check="choice",
        choices=BASIS_KINDS),
    Key("basis.harmonics", "integer", "H >= 0 harmonics per input: s = m (2H + 1) "
        "coefficients", default=OWNER, owner="basis", check="integer", minimum=0),
    Key("lambda0", "list of numbers",
        "the initial coefficients, s numbers; not for a holonomic immobilization",
        check="vector", space=True, required="a list of numbers (the initial coefficients)"),
    Key("steps", "integer or `auto`", "RK4 steps >= 1 on [0, T], kept as given (the result "
        "says whether they resolve the motion); `auto`: plans start on 200 steps (more for a "
        "seed's route) and go on on doubled grids, up to `max_steps`, until the integration "
        "error is within the tolerance (docs/trust.md); a run whose arrays would not fit in "
        "the machine's memory is refused before it starts", default="auto", owner="run",
        check="integer", minimum=1, space=True),
    Key("max_steps", "integer", "`steps: auto`: the most RK4 steps a plan's grid is refined "
        "to", default=OWNER, owner="run", check="integer", minimum=1, space=True),
    Key("task", "mapping", "what to do", required="a task mapping"),
    Key("task.kind", "choice", "{choices}", check="choice", choices=TASK_KINDS,
        required=f"one of {list(TASK_KINDS)}"),
    Key("task.inverse", "choice or list of choices",
        "{choices}, or a list of them (one motion each)", default="'dc'", choices=INVERSES),
    Key("task.goal", "list of numbers", "plan: the desired output, r numbers", owner="task",
        check="vector", tasks=_PLAN, required="a list of numbers (the desired output)"),
    # the solver's options (owner "options"): their defaults and ranges are the solver's
    Key("task.mode", "choice", "plan: {choices}", default=OWNER, owner="options",
        check="choice", choices=MODES, tasks=_PLAN),
    Key("task.gamma", "number", "plan: the step, in (0, 1] in fixed mode, > 0 in adaptive "
        "mode", default=OWNER, owner="options", check="number", tasks=_PLAN),
    Key("task.tolerance", "number", "plan: stop when the error is below it (> 0)",
        default=OWNER, owner="options", field="tol", check="number", tasks=_PLAN),
    Key("task.max_iterations", "integer", "plan: at most this many iterations (>= 1)",
        default=OWNER, owner="options", check="integer", minimum=1, tasks=_PLAN),  # API: 0
    Key("task.time_limit_s", "number",
        "plan (nhplan extension): wall-clock limit per plan [s], > 0", default=OWNER,
        owner="options", check="number", nullable=True, omit_none=True, tasks=_PLAN),
    Key("task.damping", "number", "plan (nhplan extension): damped step allowed near "
        "singularities, >= 0 (0: none)", default=OWNER, owner="options", check="number",
        tasks=_PLAN),
    # the timing of a plan (docs/trajectories.md)
    Key("task.rest", "boolean", "plan: the controls are zero at t = 0 and t = T (start and "
        "stop at rest), exactly: the basis functions that vanish there; `lambda0` and the "
        "result's `lambda` stay in the full basis", default=OWNER, owner="run",
        check="boolean", tasks=_PLAN),
    # a global route (docs/routes.md)
    Key("task.seed", "`auto`, `none` or mapping", "plan (differential_drive, car): with "
        "obstacles or a map, start the walk from a collision-free route of OMPL fitted into "
        "the coefficients (`auto`: RRTConnect, 5 s); `lambda0` is then optional (omitted: "
        "the basis gets the harmonics the route needs; given: the run's basis, and the walk "
        "starts from it when no route is found); without a world it changes nothing",
        default=OWNER, owner="run", tasks=_PLAN),  # read by nhplan.tasks.seeding.read_seed
    Key("task.seed.planner", "choice", "the OMPL planner: {choices}", default="'rrtconnect'",
        choices=tuple(ROUTE_PLANNERS)),
    Key("task.seed.time_limit_s", "number", "the planner's time limit [s] > 0 (an "
        "optimising planner, rrtstar, informedrrtstar or bitstar, uses all of it)",
        default="5"),
    Key("task.constraints", "mapping", "plan: constraints on the motion", tasks=_PLAN),
    Key("task.constraints.limits", "boolean", "the URDF's joint position limits",
        default=OWNER, owner="constraints", check="boolean"),
    Key("task.constraints.velocity_limits", "boolean", "the URDF's joint velocity limits",
        default=OWNER, owner="constraints", check="boolean"),
    Key("task.constraints.speed_limits", "mapping control -> number", "caps on the "
        "controls by name, each > 0 [the control's unit]: `v`, `omega` (differential drive); "
        "`v`, `steering_rate` (car); an arm joint's name (docs/trajectories.md)",
        default="none", owner="constraints", check="caps", nullable=True, omit_none=True),
    Key("task.constraints.acceleration_limits", "mapping control -> number", "caps on the "
        "controls' time derivatives by name, each > 0 [the control's unit per s]",
        default="none", owner="constraints", check="caps", nullable=True, omit_none=True),
    Key("task.constraints.clearance", "number", "least footprint-obstacle distance [m], >= 0",
        default="0", owner="constraints", check="number"),
    Key("task.constraints.margin", "number", "nhplan extension: the solver's "
        "constraint_margin (penalised: g + margin <= 0), >= 0", default=OWNER,
        owner="options", field="constraint_margin", check="number", tasks=_PLAN),
    Key("task.constraints.form", "choice",
        "nhplan extension: the solver's constraint_form, {choices}", default=OWNER,
        owner="options", field="constraint_form", check="string", choices=CONSTRAINT_FORMS,
        tasks=_PLAN),
    Key("task.constraints.windows", "integer or null", "nhplan extension: the solver's "
        "constraint_windows, >= 1 (null: one per RK4 step)", default=OWNER, owner="options",
        field="constraint_windows", check="integer", minimum=1, nullable=True, tasks=_PLAN),
    Key("task.f0", "list of numbers",
        "immobilize: the internal force, s numbers (n for a holonomic system)", owner="task",
        check="vector", tasks=_IMMOBILIZE, required="a list of numbers (the internal force)"),
    Key("task.theta_end", "number", "immobilize, non-holonomic (nhplan extension): end of "
        "the continuation, > 0", default=OWNER, owner="options", check="number",
        tasks=(EndogenousImmobilization,)),
    Key("task.duration", "number", "immobilize, holonomic (manipulator; nhplan extension): "
        "time span [s], > 0", owner="options", check="number", fill=DEFAULT_DURATION,
        tasks=(HolonomicImmobilization,)),
    Key("world", "mapping", "plans: obstacles in the base's plane", tasks=_PLAN),
    Key("world.obstacles", "list of mappings", "`{kind: disc, center: [x, y], radius: r >= "
        "0}`, `{kind: box, center: [x, y], size: [a, b] > 0, yaw: number}` (yaw default 0) "
        "or `{kind: polygon, vertices: [[x, y], ...]}` (a simple polygon of 3 or more "
        "vertices, convex or not, either orientation) [m, rad]"),
    Key("world.map", "path", "a ROS map_server map (its YAML: image, resolution, origin, "
        "occupied_thresh, free_thresh, negate; a PGM or PNG image), relative to the run file; "
        "its occupied cells are obstacles"),
    Key("output", "mapping", "which files to write"),
    Key("output.animation", "boolean", "write animation.html (nhplan extension)",
        default=OWNER, owner="output", check="boolean"),
    Key("output.plots", "boolean", "write the PNG plots (nhplan extension)", default=OWNER,
        owner="output", check="boolean"),
    # files a robot can play (docs/trajectories.md)
    Key("output.csv", "boolean", "plans: write trajectory.csv, the motion resampled at "
        "rate_hz (t, states, controls, every moving joint's position and velocity)",
        default=OWNER, owner="output", check="boolean"),
    Key("output.mcap", "boolean", "plans: write trajectory.mcap, ROS 2 messages (CDR) of the "
        "motion resampled at rate_hz: /nhplan/path, /nhplan/cmd_vel, /nhplan/joint_trajectory, "
        "/nhplan/joint_states", default=OWNER, owner="output", check="boolean"),
    Key("output.rate_hz", "number", "the sample rate [Hz] > 0 of trajectory.csv and "
        "trajectory.mcap (t = 0 to T inclusive)", default=OWNER, owner="output",
        check="positive"),
)  # fmt: skip

BATCH_KEYS: tuple[Key, ...] = (
    Key("name", "string", "the batch's name (output folder `out/<name>`)",
        default="the file's stem"),
    Key("base", "path or mapping", "the run every case starts from (a run file or a run)"),
    Key("common", "mapping key.path -> value",
        "overrides applied to every case (not part of its name)"),
    Key("sweep", "mapping key.path -> list of values",
        "a grid over one or more key paths (exactly one of sweep or cases)"),
    Key("cases", "list of mappings",
        "a list of partial overrides, nested or dotted (exactly one of sweep or cases)"),
)  # fmt: skip

BY_PATH: dict[str, Key] = {k.path: k for k in RUN_KEYS}

#: the sections whose keys a batch override names one by one (``task.goal``); the other
#: top-level keys (``world`` too) are overridden whole
OVERRIDE_SECTIONS = ("robot", "task", "basis", "output")


def names(section: str, keys: tuple[Key, ...] = RUN_KEYS) -> set[str]:
    """The names of the keys directly under ``section`` (``""``: the top level)."""
    return {k.name for k in keys if k.section == section}


def key_paths() -> set[str]:
    """Every key path the run schema accepts."""
    return set(BY_PATH)


def numeric_paths() -> frozenset[str]:
    """The key paths whose values are numbers (or lists / mappings of numbers)."""
    return frozenset(k.path for k in RUN_KEYS if k.type in NUMERIC_TYPES)


def override_paths() -> frozenset[str]:
    """The key paths a batch override may name (:data:`OVERRIDE_SECTIONS`)."""
    top = {p for p in BY_PATH if "." not in p and p not in OVERRIDE_SECTIONS}
    return frozenset(top | {p for p in BY_PATH if p.count(".") == 1
                            and p.partition(".")[0] in OVERRIDE_SECTIONS})  # fmt: skip


def task_keys(task: type) -> tuple[Key, ...]:
    """The keys directly under ``task`` that a task of class ``task`` takes, in order."""
    return tuple(k for k in RUN_KEYS if k.section == "task" and k.takes(task))


def option_keys(task: type) -> tuple[Key, ...]:
    """The solver's keys a task of class ``task`` takes (``task.constraints.margin`` too)."""
    return tuple(k for k in RUN_KEYS if k.owner == "options" and k.takes(task))


def option_key(field: str) -> Key | None:
    """The key of the solver's option ``field``, if any (``constraint_margin`` ->
    ``task.constraints.margin``)."""
    return next((k for k in RUN_KEYS if k.owner == "options" and k.attribute == field), None)
