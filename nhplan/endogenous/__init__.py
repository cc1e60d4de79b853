"""The method of the paper: endogenous configuration space, inverses, planning, immobilization.

Modules:

* :mod:`~nhplan.endogenous.basis` -- the control bases, ``u(t) = P(t) lambda``.
* :mod:`~nhplan.endogenous.endpoint` -- :class:`EndogenousSpace`: endpoint map, Jacobian,
  metric, one :class:`Evaluation` per pass over the grid.
* :mod:`~nhplan.endogenous.backend` -- how a space computes: its rollout and metric strategies
  (compiled kernels or the NumPy reference, chosen once when the space is built), the one
  ``Rollout`` result, and the space's compiled form ``CompiledSpace``.
* :mod:`~nhplan.endogenous.inverses` -- the right inverses (DC, pseudoinverse, damped).
* :mod:`~nhplan.endogenous.planner` -- :func:`plan_motion`, a thin check-and-dispatch over the
  ``Continuation`` object whose named steps are the run (begin, walk, escape, result).
* :mod:`~nhplan.endogenous.task` -- the task it steers (``K - y_d`` and the constraints'
  ``sigma``) and the constraint checks.
* :mod:`~nhplan.endogenous.fixed_compiled` -- the fixed iteration as one compiled loop.
* :mod:`~nhplan.endogenous.reasons` -- the words of every stop, for both loops.
* :mod:`~nhplan.endogenous.immobilization` -- :func:`immobilize` (endogenous and holonomic).
* :mod:`~nhplan.endogenous.options`, :mod:`~nhplan.endogenous.results` -- the frozen options
  and results.
"""

from .basis import Basis, RestBasis, TrigonometricBasis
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
    "RestBasis",
    "TrigonometricBasis",
    "immobilize",
    "immobilize_endogenous",
    "immobilize_holonomic",
    "plan_motion",
    "right_inverse",
]
