"""``task.seed`` of a plan: a route of OMPL fitted into the coefficients the walk starts from.

The route is searched with the run's own obstacle constraint (its obstacles and footprint,
the footprint grown by the clearance and a little more) in the frame the run is computed in;
:func:`seed_run` returns the run with the seed's ``lambda0`` (and, where the file gives no
``lambda0``, the basis the route needs) and the :class:`~nhplan.routes.Route`. A seed that
finds no route says so and leaves the run as it is (docs/routes.md).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from ..exceptions import NhplanWarning
from .base import fail, run_basis

#: with the route's basis (no ``lambda0``), at least this many RK4 steps per period of its
#: highest harmonic (TPCAP case 11, 59 m, 22 harmonics: 300 steps end 1.4 mm off the exact
#: motion, 440 steps 0.3 mm)
STEPS_PER_PERIOD = 20
#: ``auto``: the planner and its time limit [s]
AUTO = (("planner", "rrtconnect"), ("time_limit_s", 5.0))


def read_seed(c, value, path: str):
    """``task.seed`` of a file: ``auto``, ``none`` or ``{planner: NAME, time_limit_s: t > 0}``
    (the mapping as pairs in the file's order, both keys filled in); ``c`` the file's
    :class:`~nhplan.config.yaml_io.Checker`."""
    from ..config.yaml_io import did_you_mean
    from ..routes.search import PLANNERS, planner_name

    if isinstance(value, str) and value in ("auto", "none"):
        return value
    if not isinstance(value, dict):
        hint = did_you_mean(value, ("auto", "none")) if isinstance(value, str) else ""
        raise c.fail(path, "auto, none or a mapping {planner, time_limit_s}", value, hint)
    defaults = dict(AUTO)
    c.keys(value, path, set(defaults))
    name = value.get("planner", defaults["planner"])
    key = planner_name(name) if isinstance(name, str) else None
    if key is None:
        hint = did_you_mean(str(name).lower(), PLANNERS)
        raise c.fail(f"{path}.planner", f"one of {list(PLANNERS)}", name, hint)
    limit = c.positive(value.get("time_limit_s", defaults["time_limit_s"]),
                       f"{path}.time_limit_s")  # fmt: skip
    return (("planner", key), ("time_limit_s", limit))


def seed_settings(config) -> tuple[str, float] | None:
    """``(planner, time_limit_s)`` of the run's seed, None when it has none."""
    seed = config.seed
    if seed == "none":
        return None
    pairs = dict(AUTO if seed == "auto" else seed)
    return str(pairs["planner"]), float(pairs["time_limit_s"])


def wants_seed(config) -> bool:
    """The run seeds its walk: a seed asked for and a world to route around."""
    return seed_settings(config) is not None and config.has_world


def check_seed(config, system) -> None:
    """Refuse a seed the run cannot use, naming the key."""
    from ..routes import ROUTE_KINDS

    if seed_settings(config) is None:
        return
    if system.kind not in ROUTE_KINDS:
        raise fail(config, "task.seed", f"none for a {system.kind} (a route seeds a "
                   f"{' or a '.join(ROUTE_KINDS)}: a base whose output is its pose)",
                   config.seed)  # fmt: skip
    if config.lambda0 is None and not config.has_world:
        raise fail(config, "lambda0", "a list of numbers (the initial coefficients; task.seed "
                   "seeds them only with world obstacles or a map)", "nothing")  # fmt: skip


def _obstacle_constraint(constraints):
    for c in constraints:
        if getattr(c, "kind", "") == "obstacle":
            return c
    return None


def _checker(con):
    from ..routes.search import PAD, Checker

    footprint = con.footprint
    radius = float(getattr(footprint, "radius", 0.0) or con.width)
    return Checker(con.obstacles, footprint, con.clearance + PAD), radius


class SeedNotice(NhplanWarning):
    """A seed that found no route (the run goes on from ``lambda0``)."""


def seed_run(config, system, goal, constraints, horizon: float | None):
    """``(run, route, space)``: the run with the seed's ``lambda0`` (and the route's harmonics
    when the file has no ``lambda0``) and the endogenous space it walks in; or the run as it
    is and None when no route was found.

    Args:
        horizon: the horizon the walk runs on [s], or None (``horizon: auto``: the route's
            duration at the reference speeds).
    """
    from ..routes import seed_plan

    planner, limit = seed_settings(config)
    con = _obstacle_constraint(constraints)
    checker, radius = _checker(con)
    q0 = np.asarray(config.q0, dtype=float)
    harmonics = None if config.lambda0 is None else config.basis.harmonics

    def basis_for(h):
        return run_basis(dataclasses.replace(config, basis=dataclasses.replace(
            config.basis, harmonics=h)))  # fmt: skip

    seed = seed_plan(system, q0, goal, checker, radius, planner, limit, basis_for,
                     harmonics=harmonics, horizon=horizon)  # fmt: skip
    route = seed.route
    if not route.found:
        fallback = "walking from lambda0" if config.lambda0 is not None else "no lambda0"
        warnings.warn(SeedNotice(f"task.seed: {route.planner} found no route in "
                                 f"{limit:g} s; {fallback}"), stacklevel=2)  # fmt: skip
        return config, route, None
    steps = config.steps
    if config.lambda0 is None:  # the route's basis: RK4 steps enough for its highest harmonic
        steps = max(steps, STEPS_PER_PERIOD * seed.harmonics)
    run = dataclasses.replace(
        config,
        basis=dataclasses.replace(config.basis, harmonics=seed.harmonics),
        horizon=config.horizon if horizon is not None else seed.horizon,
        steps=steps,
    )
    lam, space = _tracked(run, system, seed)
    return dataclasses.replace(run, lambda0=tuple(float(x) for x in lam)), route, space


def _tracked(run, system, seed):
    """The seed's coefficients pulled onto its route (:func:`~nhplan.routes.track.track`) in
    the walk's space, given back in the full basis, and that space."""
    from ..routes.track import track
    from .base import build_space

    space = build_space(run, system)
    basis = space.basis
    lam = basis.reduce(seed.lam, system.m) if hasattr(basis, "reduce") else seed.lam
    lam, _ = track(space, lam, *seed.targets)
    return (basis.expand(lam, system.m) if hasattr(basis, "expand") else lam), space
