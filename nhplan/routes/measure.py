"""Length and reversals of a wheeled base's path (``result.json``: ``path_length_m``,
``cusps``; the ``seed`` block).

A path is a sequence of base poses ``(x, y, theta, ...)``. Its length is the sum of the chords
between consecutive positions (the reference point's travel; dense samples make it the arc
length). A cusp is a reversal of the driving direction: the sign of the displacement along
the heading changes between two moves; moves shorter than :data:`STILL` (turning on the spot)
keep the direction they follow.
"""

from __future__ import annotations

import numpy as np

#: moves shorter than this [m] have no direction
STILL = 1e-6
#: a run of one driving direction shorter than this [m] is not a manoeuvre (no cusp)
TRAVEL = 1e-3


def path_length(poses) -> float:
    """Sum of the chords between consecutive positions [m]."""
    P = np.asarray(poses, dtype=float)
    if P.shape[0] < 2:
        return 0.0
    return float(np.sum(np.hypot(*np.diff(P[:, :2], axis=0).T)))


def _reversals(signs: np.ndarray) -> int:
    s = signs[signs != 0]
    return int(np.count_nonzero(s[1:] != s[:-1])) if s.size > 1 else 0


def along(poses) -> np.ndarray:
    """Each move's displacement along the heading it starts with [m], ``(k - 1,)``: positive
    forwards, negative in reverse."""
    P = np.asarray(poses, dtype=float)
    d = np.diff(P[:, :2], axis=0)
    return d[:, 0] * np.cos(P[:-1, 2]) + d[:, 1] * np.sin(P[:-1, 2])


def cusps(poses) -> int:
    """Reversals of the driving direction along poses ``(k, >= 3)``."""
    P = np.asarray(poses, dtype=float)
    if P.shape[0] < 3:
        return 0
    a = along(P)
    return _reversals(np.where(np.abs(a) > STILL, np.sign(a), 0.0))


def speed_cusps(t, v, travel: float = TRAVEL) -> int:
    """Reversals of a forward speed ``v(t)``: sign changes between runs of one direction that
    each travel at least ``travel`` [m] (a dip of a few micrometres through zero near a stop
    is not a reversal); the runs shorter than that join their neighbours."""
    t, v = np.asarray(t, dtype=float), np.asarray(v, dtype=float)
    if v.size < 2:
        return 0
    dist = 0.5 * (np.abs(v[1:]) + np.abs(v[:-1])) * np.diff(t)  # travel of each step
    mid = 0.5 * (v[1:] + v[:-1])
    sign = np.sign(mid)
    runs = []  # (direction, travel) of each run of one sign
    for sg, d in zip(sign, dist, strict=True):
        if sg == 0.0:
            continue
        if runs and runs[-1][0] == sg:
            runs[-1][1] += d
        else:
            runs.append([sg, d])
    kept = [r[0] for r in runs if r[1] >= travel]
    return _reversals(np.asarray(kept, dtype=float))
