r"""A self-contained Meshcat page (``animation.html``) that plays planned motions offline.

The page is composed of two parts: the scene (:mod:`nhplan.viz.scene`: the robot's links, the
floor grid, obstacles, paths and the motion tracks as meshcat commands, and the page's
metadata) and the page (:mod:`nhplan.viz.page`: those commands, meshcat's viewer and the player
in one offline HTML file from the template ``templates/page.html``). This module writes the
page of a set of motions and keeps the names the rest of nhplan uses.
"""

from __future__ import annotations

import os

import numpy as np

from .page import encode_commands, render_html
from .scene import (
    MOTION_COLOR_NAMES,
    MOTION_COLORS,
    OBSTACLE_COLOR,
    OBSTACLE_HEIGHT,
    TRACE_COLOR_NAMES,
    TRACE_COLORS,
    Motion,
    add_map,
    add_obstacles,
    build_commands,
    floor_grid,
)

__all__ = [
    "MOTION_COLORS",
    "MOTION_COLOR_NAMES",
    "OBSTACLE_COLOR",
    "OBSTACLE_HEIGHT",
    "TRACE_COLORS",
    "TRACE_COLOR_NAMES",
    "Motion",
    "add_map",
    "add_obstacles",
    "build_commands",
    "encode_commands",
    "floor_grid",
    "motions_from_trajectories",
    "render_html",
    "write_animation",
]


def motions_from_trajectories(system, trajectories: dict) -> list[Motion]:
    """``{label: Trajectory}`` -> :class:`Motion` via ``system.pin_configuration(q)``."""
    out = []
    for label, traj in trajectories.items():
        q = np.asarray(traj.q, dtype=float)
        qp = np.array([system.pin_configuration(qi) for qi in q])
        out.append(Motion(label, np.asarray(traj.t, dtype=float), qp))
    return out


def write_animation(
    path: str | os.PathLike,
    system,
    motions: list[Motion],
    title: str,
    obstacles=(),
    world_map=None,
    goal=None,
) -> dict:
    """Write ``animation.html`` atomically (with ``obstacles`` and ``world_map`` on the floor
    and a marker at ``goal``, see :func:`build_commands`); returns the page metadata."""
    from ..atomic import write_text

    commands, meta = build_commands(
        system, motions, obstacles=obstacles, world_map=world_map, goal=goal
    )
    write_text(path, render_html(commands, meta, title=title))
    return meta
