"""YAML runs and batches (docs/schema.md), validated strictly where they enter.

* :mod:`~nhplan.config.yaml_io` -- strict YAML reading (duplicate keys refused) and the scalar
  checks (numbers such as ``"pi/2"``), every refusal a :class:`~nhplan.exceptions.ConfigError`
  with the key path, what was expected, what was found and the file;
* :mod:`~nhplan.config.keys` -- the key table: every key of a run and a batch file, written
  once (type, check, meaning, where its value and default live);
* :mod:`~nhplan.config.schema` -- :func:`parse_run`, one function per section, choosing the
  task object (:mod:`nhplan.tasks`); the solver's options are built by the solver's own
  :class:`~nhplan.endogenous.options.PlanOptions` / ``ImmobilizeOptions``;
* :mod:`~nhplan.config.run_config` -- :class:`RunConfig` and its parts, and the resolved run;
* :mod:`~nhplan.config.load` -- :func:`load_run`: a run file read, parsed and checked against
  the system it names (:func:`load_system_for`, a small cache of loaded systems);
* :mod:`~nhplan.config.batch` -- batch files: ``base`` + ``common`` + ``sweep`` or ``cases``;
* :mod:`~nhplan.config.schema_doc` -- the page ``docs/schema.md``, from the key table.
"""

from __future__ import annotations

from .batch import BatchConfig, Case, case_name, load_batch, set_path
from .keys import BASIS_KINDS, SYSTEM_KINDS, TASK_KINDS
from .load import SystemCache, load_run, load_system_for
from .run_config import BasisConfig, OutputConfig, RobotConfig, RunConfig
from .schema import parse_run, resolve_urdf
from .yaml_io import parse_yaml_text, read_yaml

__all__ = [
    "BASIS_KINDS",
    "SYSTEM_KINDS",
    "TASK_KINDS",
    "BasisConfig",
    "BatchConfig",
    "Case",
    "OutputConfig",
    "RobotConfig",
    "RunConfig",
    "SystemCache",
    "case_name",
    "load_batch",
    "load_run",
    "load_system_for",
    "parse_run",
    "parse_yaml_text",
    "read_yaml",
    "resolve_urdf",
    "set_path",
]
