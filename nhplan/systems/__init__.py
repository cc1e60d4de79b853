"""The constraint layer: a URDF becomes a driftless control system ``q' = G(q) u, y = k(q)``
with the inertia ``F(q) = G^T M G`` of eq. (10) from Pinocchio. One kind per module
(``differential_drive``, ``rolling_ball``, ``manipulator``, ``mobile_manipulator``, ``car``)
over the contract of :mod:`.base`; the pieces read from a URDF are in :mod:`.wheels` (wheel
detection, axle, radius, track) and :mod:`.joints` (joint facts, ``joints``/``fixed``
options, limits, labels); :mod:`.kernels` holds every compiled (numba) function.

Use :func:`load_system`; the options are the YAML ``robot:`` keys (docs/schema.md).
"""

from __future__ import annotations

import importlib
import os

from ..exceptions import ConfigError
from ..robot import load_robot
from .base import ControlSystem, System, check_options

#: options of every kind, for the URDF itself (docs/robots.md)
ROBOT_OPTIONS = ("package_dirs",)

#: kind -> (module, class, Pinocchio root joint)
KINDS = {
    "differential_drive": ("differential_drive", "DifferentialDrive", "planar"),
    "rolling_ball": ("rolling_ball", "RollingBall", "free_flyer"),
    "manipulator": ("manipulator", "Manipulator", "fixed"),
    "mobile_manipulator": ("mobile_manipulator", "MobileManipulator", "planar"),
    "car": ("car", "Car", "planar"),
}

__all__ = ["KINDS", "ControlSystem", "System", "load_system", "system_class"]


def system_class(kind: str) -> type[System]:
    """The class implementing ``kind``.

    Raises:
        ConfigError: unknown kind (the message lists the valid ones).
    """
    if kind not in KINDS:
        raise ConfigError("robot.system", f"one of {', '.join(KINDS)}", kind)
    module, cls, _ = KINDS[kind]
    return getattr(importlib.import_module(f"{__name__}.{module}"), cls)


def load_system(path: str | os.PathLike, kind: str, **options) -> System:
    """Load a URDF as a control system of the given kind.

    Args:
        path: URDF file, or ``erd:SUBPATH`` for a file of example-robot-data
            (e.g. ``erd:tiago_description/robots/tiago_no_hand.urdf``).
        kind: ``"differential_drive"``, ``"rolling_ball"``, ``"manipulator"``,
            ``"mobile_manipulator"`` or ``"car"``.
        **options: the kind's options (YAML ``robot:`` keys): ``frame``, ``joints``, ``fixed``,
            ``wheels`` (a ``[left, right]`` pair when the URDF has several), ``heading``,
            ``wheel_radius`` (kinds with wheels: the radius [m] of mesh-only wheels), and for
            every kind ``package_dirs`` (where ``package://`` is looked up first).

    Raises:
        ConfigError: unknown kind or option, or a bad option value.
        ModelError: missing or malformed URDF; ``ConstraintError`` (a subclass) when the
            constraint layer cannot derive the system (e.g. no wheel pair).
    """
    cls = system_class(kind)
    check_options(kind, options, cls.options + ROBOT_OPTIONS, str(path))
    package_dirs = options.pop("package_dirs", None)
    robot = load_robot(path, root=KINDS[kind][2], package_dirs=package_dirs)
    return cls(robot, **options)
