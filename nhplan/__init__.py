"""nhplan: motion planning for non-holonomic robots with the dynamically consistent
Jacobian inverse in the endogenous configuration space (see README and the paper).

Data flows one way: the faces (:mod:`nhplan.cli`, :mod:`nhplan.batch`, :mod:`nhplan.config`,
:mod:`nhplan.tasks`, :mod:`nhplan.run`) over the method (:mod:`nhplan.endogenous`,
:mod:`nhplan.constraints`) over the constraint layer (:mod:`nhplan.systems`) over the robot
(:mod:`nhplan.robot`); :mod:`nhplan.viz` reads results and never drives them (README, Layout).

Public names are imported lazily so that ``import nhplan`` and the command line start fast.
"""

from __future__ import annotations

import importlib

from .exceptions import (
    ConfigError,
    ConstraintError,
    FrameNotFound,
    InputError,
    MeshWarning,
    ModelError,
    NhplanError,
    NhplanWarning,
    OptionError,
    RolloutError,
    UnexpandedXacro,
)

__version__ = "0.1.0"

_LAZY = {
    "load_system": "nhplan.systems",
    "Robot": "nhplan.robot",
    "load_robot": "nhplan.robot",
    "EndogenousSpace": "nhplan.endogenous",
    "TrigonometricBasis": "nhplan.endogenous",
    "plan_motion": "nhplan.endogenous",
    "immobilize": "nhplan.endogenous",
    "immobilize_endogenous": "nhplan.endogenous",
    "immobilize_holonomic": "nhplan.endogenous",
    "PlanOptions": "nhplan.endogenous",
    "ImmobilizeOptions": "nhplan.endogenous",
    "PlanResult": "nhplan.endogenous",
    "ImmobilizationResult": "nhplan.endogenous",
    "Trajectory": "nhplan.endogenous",
    "ConstraintReport": "nhplan.endogenous",
    "JointLimits": "nhplan.constraints",
    "VelocityLimits": "nhplan.constraints",
    "Obstacles": "nhplan.constraints",
    "Disc": "nhplan.constraints",
    "Box": "nhplan.constraints",
    "Polygon": "nhplan.constraints",
    "Clearance": "nhplan.constraints",
    "Footprint": "nhplan.constraints",
}

__all__ = [
    "ConfigError",
    "ConstraintError",
    "FrameNotFound",
    "InputError",
    "ModelError",
    "NhplanError",
    "OptionError",
    "RolloutError",
    "UnexpandedXacro",
    "MeshWarning",
    "NhplanWarning",
    "__version__",
    *_LAZY,
]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'nhplan' has no attribute {name!r}")
