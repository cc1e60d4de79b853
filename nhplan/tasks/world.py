"""The constraint objects of a run (the ones the Python API takes) and its start, checked.

``world.obstacles``, ``task.constraints`` and ``robot.footprint`` of a plan become the
:mod:`nhplan.constraints` objects of ``plan_motion(..., constraints=...)``; a start that
already breaks a position constraint is refused before anything is written
(docs/constraints.md).
"""

from __future__ import annotations

import warnings

import numpy as np

from ..exceptions import ConfigError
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


def world_obstacles(config) -> list:
    """The run's obstacles as constraint-layer objects: ``world.obstacles`` in order, then the
    occupied cells of ``world.map`` merged into boxes."""
    obstacles = [ob.build() for ob in config.obstacles]
    if config.map is not None:
        from ..constraints import Box
        from ..geometry.occupancy import load_map

        grid = load_map(config.map).shifted(config.frame_offset)
        for center, size, yaw in grid.rectangles():
            obstacles.append(Box(center, size, yaw))
    return obstacles


def obstacle_name(config, j: int) -> str:
    """``world.obstacles[j]`` (with its kind and place), or the map's cells for ``j`` past the
    list."""
    if j < len(config.obstacles):
        ob = config.obstacles[j].shifted([-v for v in config.frame_offset])  # as written
        return f"world.obstacles[{j}] ({ob.kind} at {list(ob.center)})"
    return "world.map (its occupied cells)"


def _footprint(config, system):
    """The footprint of ``robot.footprint``: discs ``(k, 3)`` or a
    :class:`~nhplan.constraints.Footprint`, and the lines that say how ``auto`` found it."""
    from ..constraints import Footprint, footprint_polygons
    from ..exceptions import GeometryError
    from ..geometry import check_polygon, convex_pieces

    fc = config.footprint
    if fc is not None and fc.kind == "discs":
        return np.asarray(fc.discs, dtype=float), ()
    if fc is not None and fc.kind == "polygon":
        return Footprint(convex_pieces(check_polygon(fc.polygon))), ()
    try:
        pieces, notes = footprint_polygons(system)
    except GeometryError as exc:
        raise fail(config, "robot.footprint", exc.expected, exc.found) from None
    return Footprint(pieces), tuple(notes)


def _obstacles(config, system):
    """The run's obstacle constraint (it has a world) and the footprint's lines:
    :class:`~nhplan.constraints.Obstacles` for a footprint of discs,
    :class:`~nhplan.constraints.Clearance` for a polygon (``auto`` too)."""
    from ..constraints import Clearance, Obstacles

    if system.robot.root == "fixed":
        raise fail(config, "world.obstacles", "a system with a mobile base (the footprint "
                   "moves with q[0:3])", config.robot.system)  # fmt: skip
    footprint, notes = _footprint(config, system)
    opts = config.constraints
    clearance = opts.clearance if opts is not None else 0.0
    obstacles = world_obstacles(config)
    if isinstance(footprint, np.ndarray):
        return Obstacles(obstacles, footprint, clearance=clearance), notes
    return Clearance(obstacles, footprint, clearance=clearance), notes


def control_caps(config, system, key: str, caps) -> dict:
    """``task.constraints.<key>`` as control name -> cap, every name a control of ``system``
    (:func:`~nhplan.constraints.controls.control_index`).

    Raises:
        ConfigError: an unknown control name, naming the key and the valid names.
    """
    from ..config.yaml_io import did_you_mean
    from ..constraints.controls import control_choices, control_index

    index = control_index(system)
    seen: dict[int, str] = {}
    for name, _ in caps:
        path = f"task.constraints.{key}"
        if name not in index:
            valid = ", ".join(control_choices(system))
            raise ConfigError(path, f"a control of the {system.kind} system ({valid})", name,
                              source=config.source, hint=did_you_mean(name, index))  # fmt: skip
        if index[name] in seen:
            raise fail(config, f"{path}.{name}", "one cap per control",
                       f"a second cap for {seen[index[name]]!r}")  # fmt: skip
        seen[index[name]] = name
    return dict(caps)


def _control_limits(config, system) -> list:
    """``speed_limits`` and ``acceleration_limits`` of ``task.constraints`` as constraints."""
    from ..constraints.controls import AccelerationLimits, SpeedLimits

    opts, out = config.constraints, []
    if opts is None:
        return out
    if opts.speed_limits:
        out.append(SpeedLimits(system, control_caps(config, system, "speed_limits",
                                                    opts.speed_limits)))  # fmt: skip
    if opts.acceleration_limits:
        caps = control_caps(config, system, "acceleration_limits", opts.acceleration_limits)
        out.append(AccelerationLimits(system, caps))
    return out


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
    out += _control_limits(config, system)
    lines = _caught_lines(caught)
    if config.has_world:
        con, notes = _obstacles(config, system)
        out.append(con)
        lines += notes
    return out, lines


def _pose_check(config, con, q, key: str, what: str, tol: float) -> None:
    """Refuse ``key`` when the footprint at the state ``q`` comes within the clearance of an
    obstacle, naming it."""
    d = con.per_obstacle(np.asarray(q, dtype=float)[None, :])[0]
    j = int(np.argmin(d))
    if d[j] < con.clearance - tol:
        raise fail(
            config,
            key,
            f"{what} whose footprint keeps the clearance {con.clearance:g} m from "
            f"{obstacle_name(config, j)}",
            f"distance {d[j]:.4g} m",
        )


def goal_pose(config, system):
    """The state at the goal for a system whose output is its base pose ``(x, y, theta)``
    (the other states as at the start); None for other outputs."""
    if tuple(system.output_names[:3]) != ("x [m]", "y [m]", "theta [rad]") or system.r != 3:
        return None
    goal = getattr(config.task, "goal", None)
    if not goal:
        return None
    q = np.asarray(config.q0, dtype=float).copy()
    q[:3] = np.asarray(goal, dtype=float)[:3]
    return q


def check_start(config, system, constraints: list, tol: float = 1e-9) -> None:
    """Refuse a start (or a goal pose) that already breaks a position constraint: the
    footprint at ``q0`` or at the goal within the clearance of an obstacle, or ``q0`` outside
    its joint limits.

    Raises:
        ConfigError: ``q0`` or ``task.goal``, naming the obstacle (``world.obstacles[i]``,
            ``world.map``) or the joint.
    """
    from ..constraints import JointLimits

    q0 = np.asarray(config.q0, dtype=float)[None, :]
    u0 = np.zeros((1, system.m))
    for con in constraints:
        if con.kind == "obstacle":
            _pose_check(config, con, q0[0], "q0", "a start", tol)
            qg = goal_pose(config, system)
            if qg is not None:
                _pose_check(config, con, qg, "task.goal", "a goal", tol)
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
