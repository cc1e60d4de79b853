r"""Constraints of a plan: joint, steering and velocity limits and planar obstacles, as
inequalities :math:`g(q, u) \le 0` with exact derivatives, and the integrand
:math:`c = \sum_i \varphi(g_i)` of the augmented state :math:`\dot z = c(q, u)`
(Janiak & Tchoń 2011; see :mod:`.base` and docs/constraints.md). One kind per module.
"""

from __future__ import annotations

from .augment import RK4_WEIGHTS, augmented_state, violation_norm
from .base import (
    CheckResult,
    Constraint,
    ConstraintWarning,
    Penalty,
    check,
    integrand,
    penalty,
    stack,
)
from .certify import certified_clearance
from .clearance import Clearance, Footprint
from .controls import AccelerationLimits, SpeedLimits
from .footprint import footprint_polygons
from .limits import JointLimits, VelocityLimits
from .obstacles import (
    Box,
    Disc,
    Obstacles,
    Polygon,
    cover_rectangle,
    footprint_from_robot,
    footprint_from_system,
)

__all__ = [
    "RK4_WEIGHTS",
    "AccelerationLimits",
    "Box",
    "CheckResult",
    "Clearance",
    "Constraint",
    "ConstraintWarning",
    "Disc",
    "Footprint",
    "JointLimits",
    "Obstacles",
    "Penalty",
    "Polygon",
    "SpeedLimits",
    "VelocityLimits",
    "augmented_state",
    "certified_clearance",
    "check",
    "cover_rectangle",
    "footprint_from_robot",
    "footprint_from_system",
    "footprint_polygons",
    "integrand",
    "penalty",
    "stack",
    "violation_norm",
]
