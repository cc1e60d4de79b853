"""The compiled entry points nhplan calls from Python, the argument types of their calls, and
their compilation ahead of use: :func:`precompile` (``pip install`` runs it for all, through
``nhplan/_build_kernels.py``) and :func:`warm_up` (``nhplan run`` starts it in a thread)."""

from __future__ import annotations

from .body_tree import map_F_at, map_metric, tree_F_at, tree_metric
from .compiler import AVAILABLE
from .constant_inertia import metric
from .fixed_loop import fixed_plan
from .rk4 import rollout
from .sat import pose_clear

#: the entry points by name (:func:`entry_signatures` gives their argument types)
ENTRY_POINTS = {
    "rollout": rollout,
    "metric": metric,
    "map_F_at": map_F_at,
    "map_metric": map_metric,
    "tree_F_at": tree_F_at,
    "tree_metric": tree_metric,
    "fixed_plan": fixed_plan,
    "pose_clear": pose_clear,
}


def warm_up() -> None:
    """Compile (or load from the disk cache) the specialisations every run calls: the endpoint
    map's rollout and metric (the first signature of each in :func:`entry_signatures`). The
    kind is a run-time argument, so this covers every kind. ``nhplan run`` starts it in a
    background thread while it loads the robot
    (:func:`nhplan.warm_up.warm_up_in_background`)."""
    precompile(("rollout", "metric"), first_only=True)


def entry_signatures() -> dict:
    """The compiled entry points nhplan calls from Python, each with the argument types of its
    calls (float64 C arrays; the inertia maps' ``V``/``M`` read-only), for :func:`precompile`.
    A call with other types still works: numba compiles that specialisation on first use. The
    test suite checks that every specialisation its runs create is in this list."""
    from numba import types as t

    f8, i8, b1 = t.float64, t.int64, t.boolean
    A1, A2, A3, A4 = (t.Array(f8, nd, "C") for nd in (1, 2, 3, 4))
    R2 = t.Array(f8, 2, "C", readonly=True)
    I1 = t.Array(i8, 1, "C")
    none = t.Omitted(None)
    grid = (i8, A1, A1, f8, A2, A2, A2, A2, b1, A2, A3)
    tree = (I1, A3, A2, I1, A2, I1, I1, I1, A3)
    return {
        "rollout": [grid + (none, none), grid + (A3, A4)],
        "metric": [(i8, A1, A2, A1, A2, i8)],
        "map_F_at": [(i8, A1, A2, i8, R2, A1)],
        "map_metric": [(i8, A1, A2, i8, R2, A2, A1, A2, i8)],
        "tree_F_at": [(i8, A1, R2) + tree + (A1,)],
        "tree_metric": [(i8, A1, R2) + tree + (A2, A1, A2, i8)],
        # kind..m, lam, goal, gamma, tol, it_start..max_iterations, err0..cond_limit,
        # errs, conds, lam_hist, info, restart
        "fixed_plan": [
            (i8, A1, i8, A1, b1, I1, A1, f8, A2, A2, A1, i8)
            + (A1, A1, f8, f8, i8, i8, i8, f8, f8, f8, A1, A1, A2, A1, b1)
        ],
        # x, y, theta, footprint (vertices, offsets, discs), obstacles (vertices, offsets,
        # bounding circles, discs), reach, pad
        "pose_clear": [(f8, f8, f8, A2, I1, A2, A2, I1, A2, A2, f8, f8)],
    }


def precompile(names=None, first_only: bool = False) -> int:
    """Compile every entry point (or those in ``names``) for the signatures of
    :func:`entry_signatures` (``first_only``: the first of each) into the disk cache, or load
    them from it; returns how many specialisations that was. ``pip install`` runs it for all
    when it builds nhplan (``nhplan/_build_kernels.py``), so that the first run after an
    install finds them compiled."""
    if not AVAILABLE:  # pragma: no cover
        return 0
    count = 0
    for name, sigs in entry_signatures().items():
        if names is not None and name not in names:
            continue
        for sig in sigs[:1] if first_only else sigs:
            ENTRY_POINTS[name].compile(sig)
            count += 1
    return count
