r"""Every compiled (numba) function of nhplan, one concept per module:

=========================  ===================================================================
:mod:`.compiler`           numba (:data:`AVAILABLE`), the disk cache (:data:`CACHE_DIR`), ``jit``
:mod:`.kinds`              the kinds' kinematics ``f, A = dGu/dq, G``, named by kind ids
:mod:`.constant_inertia`   ``F(q)`` for a constant Pinocchio ``M``, and the metric :func:`metric`
:mod:`.rows`               row copies between the kernels' arrays
:mod:`.rk4`                the fused RK4 rollout with exact sensitivities, :func:`rollout`
:mod:`.ackermann`          the car's Ackermann angles (plain Python, also compiled)
:mod:`.maps`               a kind's joint values and ``V(q)``; :func:`car_map_params` packs the
                           car's
:mod:`.body_tree`          ``F(q)`` and the metric over a reduced body tree, or ``V^T M V``
:mod:`.linalg`             Cholesky, its solve, a small symmetric matrix's eigenvalue range
:mod:`.fixed_loop`         the paper's fixed iteration, whole, :func:`fixed_plan`
:mod:`.signatures`         the entry points' argument types, :func:`precompile`, :func:`warm_up`
=========================  ===================================================================

Each kernel is the compiled twin of a NumPy form that stays the reference (the kinds' ``G``,
``dGu_dq``, ``F``; :func:`nhplan.endogenous.endpoint._rollout`): the test suite checks them
against each other. The names below are the package's interface (``kernels.rollout``, ...).

numba's on-disk cache (``cache=True``, in the per-user folder :data:`CACHE_DIR` of
:mod:`nhplan.compile_cache`) is keyed on the contents of every file of this package, since a
kernel inlines kernels of other files (numba itself would notice only a change in the
function's own bytecode). Without numba importable, :data:`AVAILABLE` is False and the solver
uses its NumPy path (see README for why numba).
"""

from __future__ import annotations

from .body_tree import (
    accumulate_metric,
    map_F_at,
    map_metric,
    mirror_metric,
    tree_F,
    tree_F_at,
    tree_metric,
    tree_scratch,
    vmv,
)
from .compiler import AVAILABLE, CACHE_DIR, CACHE_DIR_SOURCE, SOURCES
from .constant_inertia import BALL_F, CONST_F, INERTIA, ball_F, const_F, inertia, metric
from .fixed_loop import (
    FIXED_CHUNK,
    FIXED_CONVERGED,
    FIXED_DIVERGED,
    FIXED_MAX_ITER,
    FIXED_NONFINITE,
    FIXED_NONFINITE_START,
    FIXED_SINGULAR_CHOL,
    FIXED_SINGULAR_COND,
    FIXED_SINGULAR_METRIC,
    fixed_evaluate,
    fixed_plan,
)
from .kinds import (
    BALL,
    CAR,
    IDENTITY,
    KINEMATICS,
    UNICYCLE_CHAIN,
    ball,
    base_rows,
    car,
    identity,
    kinematics,
    unicycle_chain,
)
from .linalg import cho_solve, cholesky, sym_eig_range
from .maps import MAP_CAR, MAP_CHAIN, CarWheel, car_map_params, compiled_ackermann, tree_map
from .rk4 import rollout
from .sat import pose_clear
from .signatures import ENTRY_POINTS, entry_signatures, precompile, warm_up

__all__ = [
    "AVAILABLE",
    "BALL",
    "BALL_F",
    "CACHE_DIR",
    "CACHE_DIR_SOURCE",
    "CAR",
    "CONST_F",
    "ENTRY_POINTS",
    "FIXED_CHUNK",
    "FIXED_CONVERGED",
    "FIXED_DIVERGED",
    "FIXED_MAX_ITER",
    "FIXED_NONFINITE",
    "FIXED_NONFINITE_START",
    "FIXED_SINGULAR_CHOL",
    "FIXED_SINGULAR_COND",
    "FIXED_SINGULAR_METRIC",
    "IDENTITY",
    "INERTIA",
    "KINEMATICS",
    "MAP_CAR",
    "MAP_CHAIN",
    "SOURCES",
    "UNICYCLE_CHAIN",
    "CarWheel",
    "accumulate_metric",
    "ball",
    "ball_F",
    "base_rows",
    "car",
    "car_map_params",
    "cho_solve",
    "cholesky",
    "compiled_ackermann",
    "const_F",
    "entry_signatures",
    "fixed_evaluate",
    "fixed_plan",
    "identity",
    "inertia",
    "kinematics",
    "map_F_at",
    "map_metric",
    "metric",
    "mirror_metric",
    "pose_clear",
    "precompile",
    "rollout",
    "sym_eig_range",
    "tree_F",
    "tree_F_at",
    "tree_map",
    "tree_metric",
    "tree_scratch",
    "unicycle_chain",
    "vmv",
    "warm_up",
]
