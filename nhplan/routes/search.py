r"""A collision-free route of the base from OMPL: the global part of a plan (``task.seed``).

The local walk of the endogenous space finds a plan only where its initial guess lies in the
right homotopy class. A sampling planner of OMPL (PyPI ``ompl``) finds one: the base's pose
``(x, y, theta)`` in a Reeds-Shepp space (forward and reverse arcs of a least turning radius,
the car's from its steering limit; a differential drive, which turns on the spot, gets a
small radius so that its routes are rotate-and-drive motions a unicycle follows), every state
checked by the exact footprint, padded by the clearance, against the obstacles (the compiled
separating-axis test of :mod:`nhplan.systems.kernels.sat`). The route only starts the walk:
:mod:`nhplan.routes.fit` turns it into control coefficients and the constrained walk decides
the plan.

OMPL's random numbers are seeded (:data:`RNG_SEED`) and RRTConnect stops at its first
solution, so a route is the same on every run of the same input; the simplification after it
(shortcuts, vertex reduction) runs on the same seeded generator.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .measure import cusps, path_length

#: planner names of ``task.seed.planner`` -> OMPL geometric planner classes
PLANNERS = {
    "rrtconnect": "RRTConnect",
    "rrtstar": "RRTstar",
    "informedrrtstar": "InformedRRTstar",
    "bitstar": "BITstar",
    "prm": "PRM",
    "kpiece": "KPIECE1",
}
#: planners that improve their route until the time limit (they optimise the path length)
OPTIMISING = ("rrtstar", "informedrrtstar", "bitstar")
#: OMPL's random seed (repeatable routes); a route searched again takes the next one
RNG_SEED = 20261221
#: searches at most for a route that ends on the goal's turn (see :func:`find_route`)
ATTEMPTS = 4
#: the turning radius [m] of a differential drive's Reeds-Shepp space, as a fraction of its
#: footprint radius (small: near rotate-and-drive, still a metric the planner can use)
DIFF_DRIVE_RADIUS = 0.25
#: the route's states are checked at most this far apart [m] (and 1/400 of the space); the
#: seed only starts the walk, whose constraints are certified between its own points
CHECK_STEP = 0.05
#: padding [m] of the footprint beyond the clearance, so that the walk starts clear
PAD = 0.02


@dataclass(frozen=True)
class Route:
    """A route found (or not) by OMPL.

    Attributes:
        planner: the OMPL planner's name (``"RRTConnect"``).
        found: an exact solution was found in the time limit.
        time_s: wall time of the search and simplification [s].
        poses: ``(k, 3)`` poses ``(x, y, theta)`` densely along the route (``theta``
            continuous, starting at the start's), empty when not found.
        radius: the turning radius [m] of the space.
    """

    planner: str
    found: bool
    time_s: float
    poses: np.ndarray
    radius: float

    @property
    def length(self) -> float:
        """Path length [m] of the base's reference point."""
        return path_length(self.poses) if self.found else 0.0

    @property
    def cusps(self) -> int:
        """Reversals of the driving direction along the route."""
        return cusps(self.poses) if self.found else 0

    def block(self) -> dict:
        """The ``seed`` block of ``result.json``."""
        return {
            "planner": self.planner,
            "found": bool(self.found),
            "time_s": float(self.time_s),
            "path_length_m": float(self.length),
            "cusps": int(self.cusps),
        }


def planner_name(name: str) -> str | None:
    """The key of :data:`PLANNERS` for ``name`` (case and ``_``/``-``/``*`` ignored), or None."""
    key = str(name).lower().replace("_", "").replace("-", "").replace("*", "star")
    return key if key in PLANNERS else None


def _packed(pieces, what: str) -> tuple[np.ndarray, np.ndarray]:
    """Convex pieces as one ``(k, 2)`` array of counter-clockwise vertices and offsets."""
    from ..constraints.clearance import convex_ccw

    pieces = [convex_ccw(P, f"{what} {i}") for i, P in enumerate(pieces)]
    off = np.zeros(len(pieces) + 1, dtype=np.int64)
    off[1:] = np.cumsum([len(P) for P in pieces])
    V = np.vstack(pieces) if pieces else np.zeros((0, 2))
    return np.ascontiguousarray(V, dtype=float), off


def _kernel_args(obstacles, footprint):
    """The compiled test's arrays (:func:`nhplan.systems.kernels.sat.pose_clear`)."""
    if isinstance(footprint, np.ndarray):  # covering discs
        F, F_off = np.zeros((0, 2)), np.zeros(1, dtype=np.int64)
        F_disc = np.ascontiguousarray(footprint, dtype=float).reshape(-1, 3)
        reach = float(np.max(np.hypot(F_disc[:, 0], F_disc[:, 1]) + F_disc[:, 2]))
    else:
        F, F_off = _packed(footprint.pieces, "footprint piece")
        F_disc = np.zeros((0, 3))
        reach = float(np.max(np.hypot(F[:, 0], F[:, 1])))
    pieces, discs = [], []
    for ob in obstacles:
        if ob.kind == "disc":
            discs.append([ob.center[0], ob.center[1], ob.radius])
        else:
            pieces.extend(ob.pieces)
    Ov, O_off = _packed(pieces, "obstacle piece")
    circ = np.zeros((len(pieces), 3))
    for j in range(len(pieces)):
        P = Ov[O_off[j] : O_off[j + 1]]
        c = P.mean(axis=0)
        circ[j] = c[0], c[1], float(np.max(np.hypot(*(P - c).T)))
    O_disc = np.ascontiguousarray(np.asarray(discs, dtype=float).reshape(-1, 3))
    return (F, F_off, F_disc, Ov, O_off, circ, O_disc, reach)


class Checker:
    """Is the footprint at a pose clear of the obstacles? The separating-axis test of
    :mod:`nhplan.systems.kernels.sat`: compiled, or its Python reference without numba."""

    def __init__(self, obstacles, footprint, pad: float):
        from ..systems.kernels.sat import pose_clear, pose_clear_py

        self._test = pose_clear if pose_clear is not None else pose_clear_py
        self._args = _kernel_args(tuple(obstacles), footprint)
        self.pad = float(pad)

    def clear(self, x: float, y: float, theta: float) -> bool:
        return bool(self._test(x, y, theta, *self._args, self.pad))

    def bounds(self, points, margin: float) -> tuple[np.ndarray, np.ndarray]:
        """A box around the obstacles and ``points`` grown by ``margin``."""
        Ov, O_disc = self._args[3], self._args[6]
        P = np.vstack([np.asarray(points, dtype=float).reshape(-1, 2), Ov,
                       O_disc[:, :2] - O_disc[:, 2:], O_disc[:, :2] + O_disc[:, 2:]])  # fmt: skip
        return P.min(axis=0) - margin, P.max(axis=0) + margin


def _quiet():
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)


def _space(radius: float, lo, hi):
    from ompl import base as ob

    space = ob.ReedsSheppStateSpace(float(radius))
    b = ob.RealVectorBounds(2)
    for i in range(2):
        b.setLow(i, float(lo[i]))
        b.setHigh(i, float(hi[i]))
    space.setBounds(b)
    return space


def _state(space, pose):
    st = space.allocState()
    st.setX(float(pose[0]))
    st.setY(float(pose[1]))
    st.setYaw(math.remainder(float(pose[2]), 2.0 * math.pi))  # SE(2) yaw in [-pi, pi]
    return st


def _poses(path, step: float, theta0: float) -> np.ndarray:
    """Dense poses along OMPL's path, ``theta`` unwrapped from ``theta0``."""
    n = max(int(math.ceil(path.length() / step)) + 1, 2)
    path.interpolate(n)
    P = np.array([[s.getX(), s.getY(), s.getYaw()] for s in path.getStates()], dtype=float)
    P[:, 2] = np.unwrap(P[:, 2])
    P[:, 2] += 2.0 * math.pi * round((theta0 - P[0, 2]) / (2.0 * math.pi))
    return P


def _search(space, checker, start, goal, planner: str, time_s: float, resolution: float):
    """One OMPL search and its simplification: dense poses, or None."""
    from ompl import base as ob
    from ompl import geometric as og

    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: checker.clear(s.getX(), s.getY(), s.getYaw()))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(resolution)
    ss.setStartAndGoalStates(_state(space, start), _state(space, goal))
    ss.setPlanner(getattr(og, PLANNERS[planner])(si))
    if planner in OPTIMISING:
        ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    status = ss.solve(float(time_s))
    if not (bool(status) and ss.haveExactSolutionPath()):
        return None
    ss.simplifySolution(max(0.2 * float(time_s), 0.05))
    poses = _poses(ss.getSolutionPath(), CHECK_STEP * 2, float(start[2]))
    poses[-1] = _goal_end(poses[-1], goal)
    return poses


def _turns(poses, goal) -> int:
    """Whole turns by which the route's heading at its end misses the goal's."""
    return int(round((poses[-1, 2] - float(goal[2])) / (2.0 * math.pi)))


def find_route(start, goal, checker: Checker, radius: float, planner: str = "rrtconnect",
               time_limit_s: float = 5.0, margin: float = 5.0) -> Route:  # fmt: skip
    """A route of the base from ``start`` to ``goal`` (poses ``(x, y, theta)``).

    OMPL's SE(2) wraps the heading; nhplan's does not, so a route that loops ends a whole
    turn away from the goal's ``theta`` and the walk would have to unwind it. Such a route is
    searched again (the next seed of the generator, in the time left, at most
    :data:`ATTEMPTS` searches); the first route ending on the goal's turn is taken, else the
    first found.

    Args:
        checker: the obstacles and the footprint (:class:`Checker`).
        radius: the Reeds-Shepp turning radius [m].
        planner: a key of :data:`PLANNERS`.
        time_limit_s: the planner's time limit [s] (optimising planners use all of it).
        margin: the space's bounds: the obstacles, start and goal grown by this [m].
    """
    from ompl import util as ou

    _quiet()
    t0 = time.perf_counter()
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    lo, hi = checker.bounds(np.vstack([start[:2], goal[:2]]), margin)
    space = _space(radius, lo, hi)
    resolution = min(CHECK_STEP / float(np.max(hi - lo)), 1.0 / 400.0)
    first = None
    for attempt in range(ATTEMPTS):
        left = float(time_limit_s) - (time.perf_counter() - t0)
        if left <= 0.0 or (attempt and planner in OPTIMISING):
            break
        ou.RNG.setSeed(RNG_SEED + attempt)
        poses = _search(space, checker, start, goal, planner, left, resolution)
        if poses is None:
            break  # no route in the time left
        first = poses if first is None else first
        if _turns(poses, goal) == 0:
            first = poses
            break
    found = first is not None
    poses = first if found else np.zeros((0, 3))
    return Route(PLANNERS[planner], found, time.perf_counter() - t0, poses, float(radius))


def _goal_end(last, goal) -> np.ndarray:
    """The route's last pose set exactly to the goal (its angle as continued)."""
    th = float(goal[2]) + 2.0 * math.pi * round((last[2] - goal[2]) / (2.0 * math.pi))
    return np.array([goal[0], goal[1], th])
