"""The method of the paper: endogenous configuration space, inverses, planning, immobilization."""

from .basis import Basis, TrigonometricBasis
from .endpoint import EndogenousSpace, Evaluation
from .immobilization import immobilize, immobilize_endogenous, immobilize_holonomic
from .inverses import RightInverse, right_inverse
from .options import ImmobilizeOptions, PlanOptions
from .planner import plan_motion
from .results import ConstraintReport, ImmobilizationResult, PlanResult, Trajectory

__all__ = [
    "Basis",
    "ConstraintReport",
    "EndogenousSpace",
    "Evaluation",
    "ImmobilizationResult",
    "ImmobilizeOptions",
    "PlanOptions",
    "PlanResult",
    "RightInverse",
    "Trajectory",
    "TrigonometricBasis",
    "immobilize",
    "immobilize_endogenous",
    "immobilize_holonomic",
    "plan_motion",
    "right_inverse",
]
