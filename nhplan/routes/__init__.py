r"""Global routes: a collision-free route of the base from OMPL, fitted into the coefficients
the constrained walk starts from (``task.seed``; docs/routes.md).

:func:`seed_plan` is the whole of it: :func:`~nhplan.routes.search.find_route` (OMPL,
Reeds-Shepp, the exact footprint), :func:`~nhplan.routes.fit.fit_controls` (the route as
controls that start and stop at rest at every reversal) and the basis size the route needs.
:mod:`nhplan.routes.measure` gives the length and the reversals of any path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .measure import cusps, path_length, speed_cusps
from .search import PLANNERS, Route, planner_name

__all__ = ["PLANNERS", "Route", "Seed", "cusps", "path_length", "planner_name", "seed_plan",
           "speed_cusps", "turning_radius"]  # fmt: skip

#: kinds whose output is the base pose (x, y, theta): the ones a route can seed
ROUTE_KINDS = ("differential_drive", "car")
#: a car's route turns on this multiple of its least radius, so that the fitted steering
#: (a least-squares fit of the route's piecewise-constant curvature) stays within the limits
CAR_RADIUS_MARGIN = 1.15


@dataclass(frozen=True)
class Seed:
    """What a seed gives the walk.

    Attributes:
        route: the :class:`~nhplan.routes.search.Route` (``found`` False: nothing else set).
        lam: the fitted coefficients in the walk's basis, or None.
        horizon: the route's duration at the reference speeds [s] (the seed's timing), or None.
        harmonics: the harmonics per input the route needs.
        targets: the timed route ``(t, poses)`` the coefficients follow (for
            :func:`~nhplan.routes.track.track`), or None.
    """

    route: Route
    lam: np.ndarray | None = None
    horizon: float | None = None
    harmonics: int = 0
    targets: tuple | None = None


def turning_radius(system, footprint_radius: float, max_steering: float | None = None) -> float:
    """The Reeds-Shepp radius [m] of ``system``'s routes: a car's ``L / tan(delta_max)``
    (``max_steering``, by default :func:`~nhplan.routes.fit.bicycle_limit`) times
    :data:`CAR_RADIUS_MARGIN`, a differential drive's a quarter of its footprint radius."""
    from .fit import bicycle_limit
    from .search import DIFF_DRIVE_RADIUS

    if system.kind == "car":  # a margin over the least radius: the fit overshoots a little
        delta = bicycle_limit(system) if max_steering is None else max_steering
        return float(CAR_RADIUS_MARGIN * system.wheelbase / np.tan(delta))
    return float(max(DIFF_DRIVE_RADIUS * footprint_radius, 0.02))


def seed_plan(system, q0, goal, checker, footprint_radius: float, planner: str,
              time_limit_s: float, basis_for, harmonics: int | None = None,
              horizon: float | None = None) -> Seed:  # fmt: skip
    """A route from the pose of ``q0`` to ``goal`` and its coefficients.

    Args:
        checker: the obstacles and the padded footprint
            (:class:`~nhplan.routes.search.Checker`).
        footprint_radius: the footprint's radius [m] (a differential drive's turning radius).
        planner, time_limit_s: the OMPL planner (a key of :data:`PLANNERS`) and its time.
        basis_for: ``basis_for(harmonics)`` -> the walk's one-input basis.
        harmonics: the run's harmonics, or None to take what the route needs.
        horizon: the run's horizon [s] (the route's timing scaled to it), or None.
    """
    from .fit import bicycle_limit, durations, fit_controls, harmonics_for, samples, segments
    from .search import find_route

    q0 = np.asarray(q0, dtype=float)
    car = system.kind == "car"
    max_steering = bicycle_limit(system) if car else None
    radius = turning_radius(system, footprint_radius, max_steering)
    route = find_route(q0[:3], goal, checker, radius, planner, time_limit_s)
    if not route.found:
        return Seed(route)
    segs = segments(route.poses)
    H = harmonics if harmonics is not None else harmonics_for(segs)
    times = durations(segs, footprint_radius)
    if horizon is not None:
        times = times * (float(horizon) / float(np.sum(times)))
    basis = basis_for(H)
    extra = {"wheelbase": float(system.wheelbase), "max_steering": max_steering} if car else {}
    route_samples = samples(segs, times)
    T = float(np.sum(times))
    lam = fit_controls(system.kind, route_samples, T, basis, q0, **extra)
    if hasattr(basis, "expand"):
        lam = basis.expand(lam, system.m)
    return Seed(route, lam, T, H, (route_samples[0], route_samples[2]))
