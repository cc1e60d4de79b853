"""The exact motion of a plan, independent of nhplan's RK4 grid: the controls rebuilt from the
coefficients and integrated by scipy's DOP853 at ``rtol = 1e-10``; the footprint against the
obstacles tested with shapely on samples at most 1 cm of travel apart.

The vector fields are written out here in closed form (the unicycle, the kinematic bicycle,
the rolling ball of the paper's sec. 5.2), not taken from :mod:`nhplan.systems`; only the
basis functions (tested against their closed form in test_basis.py) come from nhplan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.integrate import solve_ivp

#: the largest travel of a footprint point between two samples of the exact motion [m]
SAMPLE_TRAVEL = 0.01


def vector_field(system):
    """``f(q, u)`` of ``q' = G(q) u`` for the system's kind, in closed form."""
    kind = system.kind
    if kind == "differential_drive":
        return lambda q, u: [math.cos(q[2]) * u[0], math.sin(q[2]) * u[0], u[1]]
    if kind == "car":
        L = float(system.wheelbase)

        def car(q, u):
            v = u[0]
            return [math.cos(q[2]) * v, math.sin(q[2]) * v, math.tan(q[3]) * v / L, u[1]]

        return car
    if kind == "rolling_ball":
        R = float(system.radius)

        def ball(q, u):  # paper eq. (50): q = (x, y, q3, q4, q5), u = (u1, u2)
            s4, c4, s5, c5 = math.sin(q[3]), math.cos(q[3]), math.sin(q[4]), math.cos(q[4])
            return [R * s4 * s5 * u[0] + R * c5 * u[1], -R * s4 * c5 * u[0] + R * s5 * u[1],
                    u[0], u[1], -c4 * u[0]]  # fmt: skip

        return ball
    raise ValueError(f"no closed-form vector field for a {kind}")


@dataclass(frozen=True)
class Exact:
    """The exact motion: times ``t``, states ``q`` (dense, at most ``SAMPLE_TRAVEL`` apart for
    a base), the endpoint ``y`` and whether the integration got there (``ok``)."""

    t: np.ndarray
    q: np.ndarray
    y: np.ndarray
    ok: bool

    def miss(self, goal) -> float:
        """How far [units of y] the exact motion ends from ``goal`` (inf where it failed)."""
        return float(np.linalg.norm(self.y - np.asarray(goal, float))) if self.ok else math.inf


def exact_motion(system, basis, horizon: float, lam, q0, reach: float = 0.0) -> Exact:
    """The exact motion of ``lam`` (coefficients of ``basis`` on ``[0, horizon]``) from ``q0``;
    sampled so that a footprint point ``reach`` from the base origin moves at most
    :data:`SAMPLE_TRAVEL` between samples."""
    lam = np.asarray(lam, dtype=float)
    m = system.m
    f = vector_field(system)

    def rhs(t, q):
        u = basis.controls(basis.evaluate(np.atleast_1d(t), horizon), lam, m)[0]
        return f(q, u)

    with np.errstate(all="ignore"):
        sol = solve_ivp(rhs, (0.0, horizon), np.asarray(q0, float), method="DOP853",
                        rtol=1e-10, atol=1e-12, dense_output=True)  # fmt: skip
    if sol.status != 0 or not np.all(np.isfinite(sol.y)):
        n = len(q0)
        return Exact(np.zeros(1), np.full((1, n), np.nan), np.full(system.r, np.nan), False)
    t = np.linspace(0.0, horizon, 2001)
    q = sol.sol(t).T
    for _ in range(8):  # refine until no footprint point moves more than SAMPLE_TRAVEL
        d = np.diff(q, axis=0)
        travel = np.hypot(d[:, 0], d[:, 1]) + reach * np.abs(d[:, 2])
        worst = float(np.max(travel))
        if worst <= SAMPLE_TRAVEL:
            break
        t = np.linspace(0.0, horizon, int(len(t) * min(64.0, 1.2 * worst / SAMPLE_TRAVEL)))
        q = sol.sol(t).T
    q[-1] = sol.y[:, -1]
    return Exact(t, q, np.asarray(system.k(q[-1]), dtype=float), True)


def _shape(obstacle):
    """The shapely geometry of an nhplan Disc or Box."""
    name = type(obstacle).__name__
    if name == "Disc":
        return shapely.Point(*np.asarray(obstacle.center, float)).buffer(
            float(obstacle.radius), quad_segs=256
        )
    if name == "Box":
        cx, cy = np.asarray(obstacle.center, float)
        hx, hy = 0.5 * np.asarray(obstacle.size, float)
        c, s = math.cos(obstacle.yaw), math.sin(obstacle.yaw)
        corners = [(cx + c * x - s * y, cy + s * x + c * y)
                   for x, y in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]  # fmt: skip
        return shapely.Polygon(corners)
    raise ValueError(f"no shapely shape for a {name}")


def least_clearance(footprint, obstacles, q) -> float:
    """The least distance [m] between the footprint at the poses ``q[:, :3]`` and the
    obstacles (negative where they overlap: minus the square root of the overlap's area).
    ``footprint``: discs ``(k, 3)`` rows ``(x, y, radius)`` or a polygon ``(k, 2)`` of
    vertices, in the base frame."""
    fp = np.asarray(footprint, dtype=float)
    union = shapely.union_all([_shape(o) for o in obstacles])
    best = math.inf
    for x, y, th in np.asarray(q, float)[:, :3]:
        c, s = math.cos(th), math.sin(th)
        pts = np.column_stack([x + c * fp[:, 0] - s * fp[:, 1], y + s * fp[:, 0] + c * fp[:, 1]])
        if fp.shape[1] == 3:  # discs: the distance of their centres less the radius
            d = min(float(shapely.Point(p).distance(union)) - r
                    for p, r in zip(pts, fp[:, 2], strict=True))  # fmt: skip
            if d > 0.0 or any(union.contains(shapely.Point(p)) for p in pts) is False:
                best = min(best, d)
                continue
            body = shapely.union_all([shapely.Point(p).buffer(r, quad_segs=64)
                                      for p, r in zip(pts, fp[:, 2], strict=True)])  # fmt: skip
        else:
            body = shapely.Polygon(pts)
        d = float(body.distance(union))
        if d == 0.0:
            d = -(float(body.intersection(union).area) ** 0.5)  # overlapping: below zero
        best = min(best, d)
    return best
