r"""The run and batch schemas in words, and ``docs/schema.md`` generated from them.

:data:`RUN_KEYS_DOC` describes every key path of a run: its type, its default and what it
means. The key paths themselves are the schema's (:func:`key_paths`, from the key sets of
:mod:`nhplan.config.schema`), and the defaults of ``task``'s solver keys are read from the
solver's :class:`~nhplan.endogenous.options.PlanOptions` / ``ImmobilizeOptions``, so the page
cannot drift from the code: :func:`schema_markdown` refuses to write a page when a key of the
schema is undocumented or a documented key is not in the schema, and a test compares the
committed ``docs/schema.md`` with :func:`schema_markdown` (regenerate it with
``python scripts/gen_schema_docs.py``).

:func:`numeric_paths` (the keys whose values are numbers) is what a batch uses to read
``"-pi/2"`` in its overrides as the number it stands for.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

from ..endogenous.inverses import INVERSES
from ..endogenous.options import DEFAULT_DURATION, MODES, ImmobilizeOptions, PlanOptions
from .schema import (
    BASIS_KEYS,
    BASIS_KINDS,
    CONSTRAINT_KEYS,
    FOOTPRINT_KEYS,
    OPTION_FIELD,
    OUTPUT_KEYS,
    ROBOT_KEYS,
    RUN_KEYS,
    SYSTEM_KINDS,
    TASK_COMMON,
    TASK_IMM,
    TASK_KINDS,
    TASK_PLAN,
    WORLD_KEYS,
    BasisConfig,
    OutputConfig,
    RunConfig,
)

#: types whose values are numbers (a batch override written ``"-pi/2"`` is read as one)
NUMERIC_TYPES = ("number", "integer", "list of numbers", "mapping joint -> number")


class KeyDoc(NamedTuple):
    """One key path of the schema: its type, default (``""``: required or none) and meaning."""

    path: str
    type: str
    default: str
    doc: str


def _option_default(cls, key: str) -> str:
    name = OPTION_FIELD.get(key, key)
    default = {f.name: f.default for f in dataclasses.fields(cls)}[name]
    return "none" if default is None else repr(default)


def _field_default(cls, name: str) -> str:
    return repr({f.name: f.default for f in dataclasses.fields(cls)}[name])


def _choices(values) -> str:
    return "one of " + ", ".join(f"`{v}`" for v in values)


def run_keys_doc() -> tuple[KeyDoc, ...]:
    """Every key path of a run file, in the order of the page."""
    plan, imm = PlanOptions, ImmobilizeOptions
    return (
        KeyDoc("name", "string", "the file's stem", "the run's name (output folder `out/<name>`)"),
        KeyDoc("robot", "mapping", "", "the robot: its URDF and the system kind"),
        KeyDoc(
            "robot.urdf",
            "path",
            "",
            "the URDF: relative to the YAML file, absolute, or `erd:<path>` inside "
            "example-robot-data's robots/ folder (e.g. "
            "`erd:tiago_description/robots/tiago_no_hand.urdf`)",
        ),
        KeyDoc("robot.system", "choice", "", _choices(SYSTEM_KINDS)),
        KeyDoc("robot.frame", "string", "", "manipulator, mobile_manipulator: the output frame"),
        KeyDoc(
            "robot.joints", "list of strings", "", "mobile_manipulator: the arm joints that move"
        ),
        KeyDoc(
            "robot.fixed",
            "mapping joint -> number",
            "",
            "mobile_manipulator: values of the joints held still",
        ),
        KeyDoc(
            "robot.wheels",
            "list of two strings",
            "",
            "differential_drive, mobile_manipulator: the driven pair [left, right] when the "
            "URDF has several",
        ),
        KeyDoc("robot.heading", "boolean", "", "mobile_manipulator: output also the base heading"),
        KeyDoc(
            "robot.wheel_radius",
            "number",
            "",
            "kinds with wheels: the radius [m] > 0 of wheels drawn only as meshes",
        ),
        KeyDoc(
            "robot.package_dirs",
            "list of paths",
            "",
            "where `package://NAME/...` is looked up first (relative to the YAML file), then "
            "ROS_PACKAGE_PATH",
        ),
        KeyDoc(
            "robot.footprint",
            "mapping",
            "from the base's collision geometry",
            "plans with obstacles: the robot's footprint in the base frame",
        ),
        KeyDoc(
            "robot.footprint.discs",
            "list of [x, y, r]",
            "",
            "covering discs [m] in the base frame",
        ),
        KeyDoc(
            "q0",
            "list of numbers",
            "",
            "the initial state, n numbers; a number may also be written `pi/2`, `-pi`, "
            "`2*pi/3`, `1e-4`",
        ),
        KeyDoc(
            "horizon",
            "number",
            "",
            "T [s] > 0, the control horizon; not for a holonomic immobilization",
        ),
        KeyDoc("basis", "mapping", "", "the control basis"),
        KeyDoc("basis.kind", "choice", repr(BasisConfig.kind), _choices(BASIS_KINDS)),
        KeyDoc(
            "basis.harmonics",
            "integer",
            _field_default(BasisConfig, "harmonics"),
            "H >= 0 harmonics per input: s = m (2H + 1) coefficients",
        ),
        KeyDoc(
            "lambda0",
            "list of numbers",
            "",
            "the initial coefficients, s numbers; not for a holonomic immobilization",
        ),
        KeyDoc(
            "steps",
            "integer",
            _field_default(RunConfig, "steps"),
            "RK4 steps >= 1 on [0, T]; a run whose arrays would not fit in the machine's "
            "memory is refused before it starts",
        ),
        KeyDoc("task", "mapping", "", "what to do"),
        KeyDoc("task.kind", "choice", "", _choices(TASK_KINDS)),
        KeyDoc(
            "task.inverse",
            "choice or list of choices",
            "'dc'",
            f"{_choices(INVERSES)}, or a list of them (one motion each)",
        ),
        KeyDoc("task.goal", "list of numbers", "", "plan: the desired output, r numbers"),
        KeyDoc("task.mode", "choice", _option_default(plan, "mode"), f"plan: {_choices(MODES)}"),
        KeyDoc(
            "task.gamma",
            "number",
            _option_default(plan, "gamma"),
            "plan: the step, in (0, 1] in fixed mode, > 0 in adaptive mode",
        ),
        KeyDoc(
            "task.tolerance",
            "number",
            _option_default(plan, "tolerance"),
            "plan: stop when the error is below it (> 0)",
        ),
        KeyDoc(
            "task.max_iterations",
            "integer",
            _option_default(plan, "max_iterations"),
            "plan: at most this many iterations (>= 1)",
        ),
        KeyDoc(
            "task.time_limit_s",
            "number",
            _option_default(plan, "time_limit_s"),
            "plan (nhplan extension): wall-clock limit per plan [s], > 0",
        ),
        KeyDoc(
            "task.damping",
            "number",
            _option_default(plan, "damping"),
            "plan (nhplan extension): damped step allowed near singularities, >= 0 (0: none)",
        ),
        KeyDoc("task.constraints", "mapping", "", "plan: constraints on the motion (SPEC sec. 7)"),
        KeyDoc(
            "task.constraints.limits",
            "boolean",
            "true",
            "the URDF's joint position limits",
        ),
        KeyDoc(
            "task.constraints.velocity_limits",
            "boolean",
            "false",
            "the URDF's joint velocity limits",
        ),
        KeyDoc(
            "task.constraints.clearance",
            "number",
            "0",
            "least footprint-obstacle distance [m], >= 0",
        ),
        KeyDoc(
            "task.constraints.margin",
            "number",
            _field_default(PlanOptions, "constraint_margin"),
            "nhplan extension: the solver's constraint_margin (penalised: g + margin <= 0), >= 0",
        ),
        KeyDoc(
            "task.constraints.form",
            "choice",
            _field_default(PlanOptions, "constraint_form"),
            "nhplan extension: the solver's constraint_form, one of `egalitarian`, `prioritarian`",
        ),
        KeyDoc(
            "task.constraints.windows",
            "integer or null",
            _field_default(PlanOptions, "constraint_windows"),
            "nhplan extension: the solver's constraint_windows, >= 1 (null: one per RK4 step)",
        ),
        KeyDoc(
            "task.f0",
            "list of numbers",
            "",
            "immobilize: the internal force, s numbers (n for a holonomic system)",
        ),
        KeyDoc(
            "task.theta_end",
            "number",
            _option_default(imm, "theta_end"),
            "immobilize, non-holonomic (nhplan extension): end of the continuation, > 0",
        ),
        KeyDoc(
            "task.duration",
            "number",
            repr(DEFAULT_DURATION),
            "immobilize, holonomic (manipulator; nhplan extension): time span [s], > 0",
        ),
        KeyDoc("world", "mapping", "", "plans (SPEC sec. 7): obstacles in the base's plane"),
        KeyDoc(
            "world.obstacles",
            "list of mappings",
            "",
            "`{kind: disc, center: [x, y], radius: r >= 0}` or `{kind: box, center: [x, y], "
            "size: [a, b] > 0, yaw: number}` (yaw default 0) [m, rad]",
        ),
        KeyDoc("output", "mapping", "", "which files to write"),
        KeyDoc(
            "output.animation",
            "boolean",
            repr(OutputConfig.animation).lower(),
            "write animation.html (nhplan extension)",
        ),
        KeyDoc(
            "output.plots",
            "boolean",
            repr(OutputConfig.plots).lower(),
            "write the PNG plots (nhplan extension)",
        ),
    )


def key_paths() -> set[str]:
    """Every key path the run schema accepts (from the key sets of :mod:`.schema`)."""
    sections = {"robot": ROBOT_KEYS, "basis": BASIS_KEYS, "output": OUTPUT_KEYS}
    sections["task"] = TASK_COMMON | TASK_PLAN | TASK_IMM
    sections["task.constraints"] = CONSTRAINT_KEYS
    sections["world"] = WORLD_KEYS
    sections["robot.footprint"] = FOOTPRINT_KEYS
    paths = set(RUN_KEYS)
    for section, keys in sections.items():
        paths |= {f"{section}.{k}" for k in keys}
    return paths


def numeric_paths() -> frozenset[str]:
    """The key paths whose values are numbers (or lists / mappings of numbers)."""
    return frozenset(k.path for k in run_keys_doc() if k.type in NUMERIC_TYPES)


BATCH_KEYS_DOC = (
    KeyDoc("name", "string", "the file's stem", "the batch's name (output folder `out/<name>`)"),
    KeyDoc("base", "path or mapping", "", "the run every case starts from (a run file or a run)"),
    KeyDoc(
        "common",
        "mapping key.path -> value",
        "",
        "overrides applied to every case (not part of its name)",
    ),
    KeyDoc(
        "sweep",
        "mapping key.path -> list of values",
        "",
        "a grid over one or more key paths (exactly one of sweep or cases)",
    ),
    KeyDoc(
        "cases",
        "list of mappings",
        "",
        "a list of partial overrides, nested or dotted (exactly one of sweep or cases)",
    ),
)

_HEAD = """\
# nhplan's YAML schema

<!-- GENERATED by scripts/gen_schema_docs.py from nhplan/config/schema_doc.py: do not edit;
     tests/test_schema_docs.py fails when this page and the code differ. -->

`nhplan run FILE` reads a **run file**; `nhplan batch FILE` reads a **batch file** that expands
one run into many cases. Both are read with a safe YAML loader that refuses duplicate keys;
every key is checked where it enters, and a mistake is one line on stderr naming the key path,
what was expected and what was found (exit 2), with the nearest valid key when a key is
misspelt (`did you mean 'tolerance'?`).

Keys marked *nhplan extension* are additions where the method's contract is silent. A number
may be written as YAML reads it or as text: `pi/2`, `-pi`, `2*pi/3`, `1e-4`.
"""

_RUN = """
## Run file

The lengths are checked against the system the run loads: `q0` has n numbers, `lambda0` and
an endogenous immobilization's `task.f0` have s = m (2H + 1), `task.goal` has r
(`nhplan inspect URDF --system KIND` shows n, m and r). A manipulator's immobilization
(holonomic, eq. (41) of the paper) runs in time: it takes `task.duration` and no `horizon`,
`basis`, `lambda0` or `steps`.

| key | type | default | meaning |
|---|---|---|---|
"""

_BATCH = """
## Batch file

An override names a key path of the run file, dotted (`task.goal`) or nested; its numbers
are read as numbers (`-pi/2` is recorded in `summary.csv` as -1.5707963267948966). Each case
runs in its own folder named from its index and overrides, e.g. `0003_goal=0.5,0.5,-pi_2`.

| key | type | default | meaning |
|---|---|---|---|
"""


def _row(k: KeyDoc) -> str:
    default = f"`{k.default}`" if k.default and " " not in k.default else k.default
    return f"| `{k.path}` | {k.type} | {default} | {k.doc} |\n"


def schema_markdown() -> str:
    """The text of ``docs/schema.md``.

    Raises:
        RuntimeError: a key of the schema is undocumented, or a documented key is unknown
            (a programming error: document the key in :func:`run_keys_doc`).
    """
    from .batch import BATCH_KEYS

    docs = run_keys_doc()
    documented = {k.path for k in docs}
    missing, extra = key_paths() - documented, documented - key_paths()
    batch_documented = {k.path for k in BATCH_KEYS_DOC}
    missing |= {f"<batch>.{k}" for k in BATCH_KEYS - batch_documented}
    extra |= {f"<batch>.{k}" for k in batch_documented - BATCH_KEYS}
    if missing or extra:
        raise RuntimeError(
            f"schema_doc: undocumented keys {sorted(missing)}, unknown keys {sorted(extra)}"
        )
    out = _HEAD + _RUN + "".join(_row(k) for k in docs)
    out += _BATCH + "".join(_row(k) for k in BATCH_KEYS_DOC)
    return out
