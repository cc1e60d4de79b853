"""A run file read, validated and checked against the system it names.

:func:`load_run` reads the YAML (:mod:`.yaml_io`), checks it against the schema
(:func:`~nhplan.config.schema.parse_run`), loads the system (:func:`load_system_for`, from a
small cache) and lets the task check the lengths and the start against it.

:class:`SystemCache` keeps the few systems loaded last (least recently used out first), so a
run loaded and then executed, and the cases of a batch worker that share a robot, load it
once; the process keeps at most :data:`SYSTEM_CACHE_SIZE` of them.
"""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path

from ..exceptions import ConfigError
from .run_config import RunConfig
from .schema import parse_run
from .yaml_io import read_yaml

#: how many loaded systems :data:`SYSTEMS` keeps
SYSTEM_CACHE_SIZE = 4


class SystemCache:
    """The systems loaded last, by URDF, kind and options (least recently used out first).

    Args:
        size: how many systems to keep (>= 1).
    """

    def __init__(self, size: int = SYSTEM_CACHE_SIZE):
        if size < 1:
            raise ValueError(f"SystemCache: size: expected an integer >= 1, found {size!r}")
        self.size = size
        self._systems: OrderedDict[tuple, object] = OrderedDict()

    def __len__(self) -> int:
        return len(self._systems)

    def clear(self) -> None:
        self._systems.clear()

    def get(self, config: RunConfig):
        """The system ``config.robot`` names, loaded when it is not kept.

        Errors of the constraint layer (missing joints, bad URDF, unknown options) pass
        through as the :class:`~nhplan.exceptions.NhplanError` subclasses the systems raise;
        a :class:`~nhplan.exceptions.ConfigError` on a robot key names the run file.
        """
        opts = config.robot.options()
        key = (config.robot.urdf, config.robot.system, repr(sorted(opts.items())))
        if key in self._systems:
            self._systems.move_to_end(key)
            return self._systems[key]
        from ..systems import load_system

        try:
            system = load_system(config.robot.urdf, kind=config.robot.system, **opts)
        except ConfigError as exc:
            # a robot key of the run (robot.frame, robot.wheels, ...): name the run file
            if config.source is None or exc.source == config.source:
                raise
            raise ConfigError(
                exc.path, exc.expected, exc.found, source=config.source, hint=exc.hint
            ) from None
        self._systems[key] = system
        while len(self._systems) > self.size:
            self._systems.popitem(last=False)
        return system


#: the cache :func:`load_system_for` uses
SYSTEMS = SystemCache()


def load_system_for(config: RunConfig):
    """The system a run names, from :data:`SYSTEMS` (loaded when it is not kept there)."""
    return SYSTEMS.get(config)


def check_against(config: RunConfig, system) -> tuple[list, tuple[str, ...]]:
    """Phase 2: the task checks the lengths against ``system``, builds the run's constraint
    objects (in the frame the run is computed in, :mod:`nhplan.tasks.frame`) and checks the
    start against them; returns them and the constraint layer's warning lines (not yet
    shown).

    Raises:
        ConfigError: naming the key path.
    """
    from ..tasks.frame import LocalFrame

    config.task.check(config, system)
    work = LocalFrame.of(config, system).to_local(config)  # as the run computes it
    return config.task.constraints(work, system)


def load_run(path: str | Path, check_system: bool = True) -> RunConfig:
    """Read, validate and (by default) check a run file against its system.

    Raises:
        ConfigError: bad YAML, schema or lengths; other :class:`NhplanError` subclasses from
            loading the robot.
    """
    data = read_yaml(path)
    config = parse_run(data, source=str(path), base_dir=Path(path).resolve().parent)
    if check_system:
        check_against(config, load_system_for(config))
    return config
