r"""A route of the base fitted into control coefficients: the walk's ``lambda0`` of a seed.

The route (dense poses from :mod:`nhplan.routes.search`) is cut at its cusps into segments
driven one way. Each segment gets a duration and a speed profile that starts and stops at rest
(``v = (l / T_i)(1 - cos 2 pi tau)``, so reversals are smooth), its heading or steering
along the path at that speed. The coefficients are least-squares fits in the run's basis
(``P(t)``, per input, on a fine time grid):

* differential drive ``u = (v, omega)``: ``v`` to the profile; ``omega`` so that
  ``theta(t) = theta_0 + int_0^t P omega`` fits the route's heading (the integral of the
  basis, by the trapezoid rule), which also carries the turns on the spot;
* car ``u = (v, delta')``: ``v`` to the profile; ``delta'`` so that
  ``delta(t) = delta_0 + int_0^t P delta'`` fits ``atan(L kappa)``, the route's curvature
  ``kappa`` as a bicycle angle.

The fitted controls drive the base near the route, not onto the goal: the constrained walk
starts there and decides the plan. The number of harmonics a route needs grows with its
segments (:func:`harmonics_for`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .measure import along, path_length

#: the reference speeds of a seed's timing [m/s, rad/s] (``horizon: auto`` rescales after)
V_REF, OMEGA_REF = 1.0, 1.0
#: the shortest duration of a segment [s], at the reference speeds
T_MIN = 1.0
#: samples of each segment on the fit's time grid
SAMPLES = 240


@dataclass(frozen=True)
class Segment:
    """One way of the route: its poses, direction (+1 forward, -1 reverse), length [m]."""

    poses: np.ndarray
    direction: float
    length: float

    @property
    def turn(self) -> float:
        """Its change of heading [rad]."""
        return float(self.poses[-1, 2] - self.poses[0, 2])


def segments(poses) -> list[Segment]:
    """The route cut at its reversals (moves along the heading change sign)."""
    P = np.asarray(poses, dtype=float)
    a = along(P)
    sign = np.where(np.abs(a) > 1e-9, np.sign(a), 0.0)
    for i in range(1, sign.size):  # turns on the spot keep the direction before them
        if sign[i] == 0.0:
            sign[i] = sign[i - 1]
    nz = np.flatnonzero(sign)
    if nz.size:
        sign[: nz[0]] = sign[nz[0]]
    else:
        sign[:] = 1.0
    cuts = np.flatnonzero(sign[1:] != sign[:-1]) + 1
    out = []
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, sign.size], strict=True):
        seg = P[a : b + 1]
        out.append(Segment(seg, float(sign[a]), path_length(seg)))
    return out


def harmonics_for(route_segments) -> int:
    """Harmonics per input a route of these segments needs: four per segment and two more,
    within ``[6, 30]`` (measured on the TPCAP cases: fewer leave the fit far from a route of
    several reversals, more make every step dearer)."""
    return int(min(30, max(6, 4 * len(route_segments) + 2)))


def durations(route_segments, footprint_radius: float) -> np.ndarray:
    """Each segment's duration [s] at the reference speeds: the peak of its speed profile is
    twice its mean, so ``2 l / V_REF``, and its turn (on the spot too) as far as the
    footprint's rim: ``2 |turn| / OMEGA_REF``."""
    out = []
    for seg in route_segments:
        out.append(max(2.0 * seg.length / V_REF, 2.0 * abs(seg.turn) / OMEGA_REF, T_MIN))
    return np.asarray(out, dtype=float)


def _profile(seg: Segment, t0: float, Ti: float):
    """Times, speeds and poses of one segment along its rest-to-rest profile."""
    tau = np.linspace(0.0, 1.0, SAMPLES)
    s = seg.length * (tau - np.sin(2.0 * np.pi * tau) / (2.0 * np.pi))
    v = seg.direction * seg.length / Ti * (1.0 - np.cos(2.0 * np.pi * tau))
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(seg.poses[:, :2], axis=0).T))])
    if seg.length > 1e-9:
        # heading along the arc; a turn on the spot (no length) over time instead
        theta = np.interp(s, arc, seg.poses[:, 2])
    else:
        theta = seg.poses[0, 2] + seg.turn * (tau - np.sin(2.0 * np.pi * tau) / (2.0 * np.pi))
    return t0 + tau * Ti, v, theta, s, arc


def samples(route_segments, times):
    """The route at the fit's times: ``(t, v, poses, kappa)``: the speed profile, the poses
    ``(x, y, theta)`` it reaches and ``kappa`` the curvature along the driving direction (zero
    where a segment has no length). ``(t, poses)`` is the timed route the tracking follows."""
    ts, vs, ps, ks = [], [], [], []
    t0 = 0.0
    for seg, Ti in zip(route_segments, times, strict=True):
        t, v, theta, s, arc = _profile(seg, t0, Ti)
        if seg.length > 1e-9:
            xy = np.column_stack([np.interp(s, arc, seg.poses[:, i]) for i in (0, 1)])
        else:
            xy = np.repeat(seg.poses[:1, :2], len(t), axis=0)
        dth = np.diff(seg.poses[:, 2])
        dl = np.diff(arc)
        kap = np.where(dl > 1e-9, dth / np.maximum(dl, 1e-12), 0.0) * seg.direction
        mid = 0.5 * (arc[1:] + arc[:-1])
        k = np.interp(s, mid, kap) if mid.size > 1 else np.zeros_like(s)
        ts.append(t), vs.append(v), ps.append(np.column_stack([xy, theta])), ks.append(k)
        t0 += Ti
    return np.concatenate(ts), np.concatenate(vs), np.vstack(ps), np.concatenate(ks)


def _integrated(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``int_0^t p`` of basis values ``p`` ``(N, sp)`` at increasing times (trapezoid)."""
    dt = np.diff(t)[:, None]
    steps = 0.5 * (p[1:] + p[:-1]) * dt
    return np.vstack([np.zeros((1, p.shape[1])), np.cumsum(steps, axis=0)])


def smoothed(t: np.ndarray, x: np.ndarray, width: float) -> np.ndarray:
    """``x(t)`` averaged over a Hann window of ``width`` [s] (on a uniform grid, the ends
    held): a jump becomes a ramp over ``width``, which a basis of that resolution follows
    without overshoot."""
    grid = np.linspace(t[0], t[-1], 4096)
    xs = np.interp(grid, t, x)
    half = int(round(0.5 * width / (grid[1] - grid[0])))
    if half < 1:
        return x
    w = np.hanning(2 * half + 1)
    w /= w.sum()
    padded = np.concatenate([np.full(half, xs[0]), xs, np.full(half, xs[-1])])
    return np.interp(t, grid, np.convolve(padded, w, mode="valid"))


def _lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.lstsq(A, b, rcond=None)[0]


def fit_controls(kind: str, route_samples, horizon: float, basis, q0,
                 wheelbase: float = 0.0, max_steering: float = 1.0):  # fmt: skip
    """The coefficients (the walk's basis: full or rest) whose controls follow the route.

    Args:
        kind: ``"differential_drive"`` or ``"car"``.
        route_samples: :func:`samples` of the route.
        horizon: the sum of its segments' durations [s].
        basis: the run's one-input basis (``evaluate(t, T)``).
        q0: the start state (the car's ``delta_0`` is ``q0[3]``).
        wheelbase: the car's ``L`` [m].
        max_steering: the car's ``|delta|`` limit [rad]: the route's curvature is held to it
            (a short piece of a route, sampled densely, can show a larger one).
    """
    t, v, poses, kappa = route_samples
    T = float(horizon)
    p = basis.evaluate(t, T)
    lam_v = _lstsq(p, v)
    pint = _integrated(p, t)
    if kind == "car":  # the curvature's jumps smoothed at the basis' resolution (no ringing)
        harmonics = max((basis.s_per_input - 1) // 2, 1)
        delta = np.clip(np.arctan(wheelbase * kappa), -max_steering, max_steering)
        delta = smoothed(t, delta, T / (2.0 * harmonics))
        lam_w = _lstsq(pint, delta - float(q0[3]))
    else:
        lam_w = _lstsq(pint, poses[:, 2] - float(q0[2]))
    return np.concatenate([lam_v, lam_w])


def bicycle_limit(system) -> float:
    r"""The largest bicycle angle ``|delta|`` [rad] the car's steering joints allow (every
    steered wheel's Ackermann angle within its joint's limits, both ways); ``pi/4`` for joints
    without limits."""
    model = system.robot.model
    lim = math.pi / 2.0 - 1e-3
    for direction in (1.0, -1.0):
        lo, hi = 0.0, math.pi / 2.0 - 1e-3
        if _steer_ok(system, model, direction * hi):
            lim = min(lim, hi)
            continue
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _steer_ok(system, model, direction * mid) else (lo, mid)
        lim = min(lim, lo)
    return lim if lim < math.pi / 2.0 - 2e-3 else math.pi / 4.0


def _steer_ok(system, model, delta: float) -> bool:
    angles = system.steering_angles(delta)
    for a, sw in zip(angles, system.steered, strict=True):
        if sw.steer.nq != 1:
            continue  # a continuous hinge: no limits
        lo = float(model.lowerPositionLimit[sw.steer.idx_q])
        hi = float(model.upperPositionLimit[sw.steer.idx_q])
        joint = sw.sign * a
        if np.isfinite(lo) and np.isfinite(hi) and hi > lo and not (lo <= joint <= hi):
            return False
    return True
