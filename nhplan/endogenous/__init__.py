"""The method of the paper: endogenous configuration space, inverses, planning, immobilization."""

from .basis import Basis, TrigonometricBasis
from .endpoint import EndogenousSpace, Evaluation
from .immobilization import immobilize
from .inverses import RightInverse, right_inverse
from .planner import plan_motion
from .results import ImmobilizationResult, PlanResult, Trajectory

__all__ = [
    "Basis",
    "EndogenousSpace",
    "Evaluation",
    "ImmobilizationResult",
    "PlanResult",
    "RightInverse",
    "Trajectory",
    "TrigonometricBasis",
    "immobilize",
    "plan_motion",
    "right_inverse",
]
