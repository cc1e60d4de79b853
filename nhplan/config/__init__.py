"""YAML runs and batches (SPEC sec. 3), validated strictly where they enter.

* :mod:`~nhplan.config.yaml_io` -- strict YAML reading (duplicate keys refused) and the scalar
  checks (numbers such as ``"pi/2"``), every refusal a :class:`~nhplan.exceptions.ConfigError`
  with the key path, what was expected, what was found and the file;
* :mod:`~nhplan.config.schema` -- the run schema (its docstring lists every key) and
  :class:`RunConfig`; the solver's options are built by the solver's own
  :class:`~nhplan.endogenous.options.PlanOptions` / ``ImmobilizeOptions``;
* :mod:`~nhplan.config.batch` -- batch files: ``base`` + ``common`` + ``sweep`` or ``cases``.

Loading the system a run names and checking the lengths against it happen where a run is
assembled, in :mod:`nhplan.run` (:func:`~nhplan.run.load_run`, also importable from here).
"""

from __future__ import annotations

from .batch import BatchConfig, Case, case_name, load_batch, set_path
from .schema import (
    BASIS_KINDS,
    HOLONOMIC_KINDS,
    SYSTEM_KINDS,
    TASK_KINDS,
    BasisConfig,
    OutputConfig,
    RobotConfig,
    RunConfig,
    TaskConfig,
    parse_run,
    resolve_urdf,
)
from .yaml_io import parse_yaml_text, read_yaml

__all__ = [
    "BASIS_KINDS",
    "HOLONOMIC_KINDS",
    "SYSTEM_KINDS",
    "TASK_KINDS",
    "BasisConfig",
    "BatchConfig",
    "Case",
    "OutputConfig",
    "RobotConfig",
    "RunConfig",
    "TaskConfig",
    "case_name",
    "load_batch",
    "load_run",
    "parse_run",
    "parse_yaml_text",
    "read_yaml",
    "resolve_urdf",
    "set_path",
]


def load_run(path, check_system: bool = True) -> RunConfig:
    """:func:`nhplan.run.load_run` (read, validate and check a run file against its system)."""
    from ..run import load_run as _load_run

    return _load_run(path, check_system=check_system)
