"""Batch files: a base run expanded into cases by ``sweep`` (a grid) or ``cases`` (a list).

A batch file::

    name: str                      # default: the file's stem
    base: PATH | {run mapping}     # the run every case starts from
    common: {key.path: value}      # overrides applied to every case (not part of its name)
    sweep: {key.path: [values]}    # a grid over one or more key paths, or
    cases: [{key.path: value, ...}, ...]   # a list of partial overrides (nested or dotted)

Each case gets a stable folder name from its index and overrides (:func:`case_name`).
"""

from __future__ import annotations

import copy
import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..exceptions import NhplanError
from .keys import BATCH_KEYS as _BATCH_TABLE
from .keys import numeric_paths, override_paths
from .schema import resolve_urdf
from .yaml_io import Checker, did_you_mean, parse_number_text, read_yaml

#: the keys of a batch file (the key table's)
BATCH_KEYS = {k.path for k in _BATCH_TABLE}

#: the most cases a batch file may expand to (docs/batches.md); a larger one is refused
#: before its cases are built
MAX_CASES = 100_000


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


_KNOWN_PATHS = override_paths()


def _check_key_path(c: Checker, where: str, key: str) -> None:
    """Refuse an override whose key path is not the run schema's, suggesting the nearest."""
    if key not in _KNOWN_PATHS:
        raise c.fail(
            where, "a key path of the run schema (see docs/schema.md)", key,
            did_you_mean(key, _KNOWN_PATHS),
        )  # fmt: skip


def _numbers(value: Any) -> Any:
    """Numbers written as text (``"-pi/2"``, ``"1e-4"``) as floats, through lists and
    mappings; any other value as it is (the schema refuses it when the case runs)."""
    if isinstance(value, str):
        x = parse_number_text(value.strip())
        return value if x is None else x
    if isinstance(value, list):
        return [_numbers(v) for v in value]
    if isinstance(value, dict):
        return {k: _numbers(v) for k, v in value.items()}
    return value


def parse_overrides(overrides: dict) -> dict:
    """A case's overrides with the values of numeric key paths (:func:`numeric_paths`) read
    once as numbers, so the case's run and its row in ``summary.csv`` hold ``-1.5707963...``
    where the batch file wrote ``-pi/2``. The same float the schema would read: results do
    not change."""
    numeric = numeric_paths()
    return {k: (_numbers(v) if k in numeric else v) for k, v in overrides.items()}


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


def _grid(c: Checker, sweep: dict) -> list[dict]:
    """The overrides of a sweep's grid, refused before they are built when they would be more
    than :data:`MAX_CASES`."""
    keys = list(sweep)
    count = math.prod(len(sweep[k]) for k in keys)
    if count > MAX_CASES:
        lengths = " x ".join(str(len(sweep[k])) for k in keys)
        raise c.fail(
            "sweep", f"at most {MAX_CASES} cases", count,
            f" (the grid of {len(keys)} key paths is {lengths}; split the batch)",
        )  # fmt: skip
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*sweep.values())]


def load_batch(path: str | Path) -> BatchConfig:
    """Read a batch file: ``base`` plus ``sweep`` (a grid) or ``cases`` (a list of overrides).

    Each case's mapping is only checked against the schema when it runs (so that one bad case
    is recorded and the others go on); the key paths of ``sweep`` and ``cases`` are checked here.

    Raises:
        ConfigError: bad batch file, unknown key path, empty sweep, unreadable base.
    """
    path = Path(path)
    source = str(path)
    c = Checker(source)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise c.fail("<root>", "a mapping with base and sweep or cases", type(data).__name__)
    c.mapping(data, "<root>")
    c.keys(data, "", BATCH_KEYS)
    base_dir = path.resolve().parent
    if "base" not in data:
        raise c.fail("base", "a run file path or a run mapping", "nothing")
    base = data["base"]
    if isinstance(base, str):
        base_path = Path(base)
        base_path = base_path if base_path.is_absolute() else base_dir / base_path
        base_data = read_yaml(base_path)
        if not isinstance(base_data, dict):  # e.g. base: /etc/passwd -- not quoted back
            what = "text" if isinstance(base_data, str) else type(base_data).__name__
            raise c.fail("base", "a run file (a YAML mapping of run keys)", f"{base_path} ({what})")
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
            robot["urdf"].strip(), run_dir, Checker(source), "base.robot.urdf"
        )

    if "common" in data:
        common = _flatten(c.mapping(data["common"], "common"))
        for key in common:
            _check_key_path(c, f"common.{key}", key)
        for key, value in parse_overrides(common).items():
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
            _check_key_path(c, f"sweep.{key}", key)
            if not isinstance(values, list) or not values:
                raise c.fail(f"sweep.{key}", "a non-empty list of values", values)
        override_list = _grid(c, sweep)
    else:
        cases = data["cases"]
        if not isinstance(cases, list) or not cases:
            raise c.fail("cases", "a non-empty list of override mappings", cases)
        if len(cases) > MAX_CASES:
            raise c.fail("cases", f"at most {MAX_CASES} cases", len(cases), "; split the batch")
        for i, case in enumerate(cases):
            c.mapping(case, f"cases[{i}]")
            flat = _flatten(case)
            for key in flat:
                _check_key_path(c, f"cases[{i}].{key}", key)
            override_list.append(flat)

    name = c.out_name(data["name"], "name") if "name" in data else path.stem
    built = []
    for i, written in enumerate(override_list):
        overrides = parse_overrides(written)  # the folder's name keeps the text as written
        merged = copy.deepcopy(base_data)
        for key, value in overrides.items():
            set_path(merged, key, value)
        merged["name"] = f"{merged.get('name', name)}/{case_name(i, written)}"
        built.append(Case(i, case_name(i, written), overrides, merged))
    names = [b.name for b in built]
    if len(set(names)) != len(names):  # truncated slugs could collide; the index prefix prevents it
        raise NhplanError(f"{source}: case names are not unique")
    return BatchConfig(name, base_data, str(run_dir), tuple(built), source=source)
