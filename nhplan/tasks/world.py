"""The constraint objects of a run (the ones the Python API takes) and its start, checked.

``world.obstacles``, ``task.constraints`` and ``robot.footprint`` of a plan become the
:mod:`nhplan.constraints` objects of ``plan_motion(..., constraints=...)``; a start that
already breaks a position constraint is refused before anything is written
(docs/constraints.md).
"""

from __future__ import annotations

import warnings

import numpy as np

from .base import fail


def _caught_lines(caught) -> tuple[str, ...]:
    """The constraint layer's warnings as lines; any other warning passed on."""
    from ..constraints import ConstraintWarning

    lines = []
    for w in caught:
        if issubclass(w.category, ConstraintWarning):
            lines.append(" ".join(str(w.message).split()))
        else:  # not ours: pass it on
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return tuple(lines)


def _obstacles(config, system):
    """The run's :class:`~nhplan.constraints.Obstacles` (it has obstacles)."""
    from ..constraints import Obstacles, footprint_from_system
    from ..exceptions import GeometryError

    if system.robot.root == "fixed":
        raise fail(config, "world.obstacles", "a system with a mobile base (the footprint "
                   "moves with q[0:3])", config.robot.system)  # fmt: skip
    if config.footprint is not None:
        footprint = np.asarray(config.footprint, dtype=float)
    else:
        try:
            footprint = footprint_from_system(system)
        except GeometryError as exc:
            raise fail(config, "robot.footprint", exc.expected, exc.found) from None
    opts = config.constraints
    clearance = opts.clearance if opts is not None else 0.0
    obstacles = [ob.build() for ob in config.obstacles]
    return Obstacles(obstacles, footprint, clearance=clearance)


def build_constraints(config, system) -> tuple[list, tuple[str, ...]]:
    """The run's :mod:`nhplan.constraints` objects for ``plan_motion(..., constraints=...)``
    (none for a run without ``world`` and ``task.constraints``) and the warning lines of the
    layer (limits asked of a URDF that sets none), not yet shown.

    Raises:
        ConfigError: obstacles for a fixed-base system, or no footprint for them.
    """
    if not config.constrained:
        return [], ()
    from ..constraints import ConstraintWarning, JointLimits, VelocityLimits

    opts = config.constraints
    out: list = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConstraintWarning)
        if opts is not None and opts.limits:
            out.append(JointLimits(system))
        if opts is not None and opts.velocity_limits:
            out.append(VelocityLimits(system))
    lines = _caught_lines(caught)
    if config.obstacles:
        out.append(_obstacles(config, system))
    return out, lines


def check_start(config, system, constraints: list, tol: float = 1e-9) -> None:
    """Refuse a start that already breaks a position constraint: the footprint at ``q0``
    within the clearance of an obstacle, or ``q0`` outside its joint limits.

    Raises:
        ConfigError: ``q0``, naming the obstacle (``world.obstacles[i]``) or the joint.
    """
    from ..constraints import JointLimits, Obstacles

    q0 = np.asarray(config.q0, dtype=float)[None, :]
    u0 = np.zeros((1, system.m))
    for con in constraints:
        if isinstance(con, Obstacles):
            d = con.distances(q0)[0][0].min(axis=1)  # per obstacle, least over the discs
            j = int(np.argmin(d))
            if d[j] < con.clearance - tol:
                ob = config.obstacles[j]
                raise fail(
                    config,
                    "q0",
                    f"a start whose footprint keeps the clearance {con.clearance:g} m from "
                    f"world.obstacles[{j}] ({ob.kind} at {list(ob.center)})",
                    f"distance {d[j]:.4g} m",
                )
        elif isinstance(con, JointLimits) and con.size:
            g = con.values(q0, u0)[0]
            i = int(np.argmax(g))
            if g[i] > tol:
                raise fail(
                    config,
                    "q0",
                    "a start inside the URDF's joint limits (or task.constraints.limits: false)",
                    f"{con.names[i]} violated by {g[i]:.4g}",
                )
