r"""The footprint-obstacle clearance certified over the continuous motion between checked
points (docs/constraints.md, "Clearance between checked points").

Between nodes ``q_a, q_b`` (times ``t_a, t_b``, derivatives ``f_a, f_b``) the motion is the
cubic Hermite interpolant, a Bezier curve with the control points
:math:`q_a,\ q_a + \Delta t f_a / 3,\ q_b - \Delta t f_b / 3,\ q_b`. Two lower bounds of a
(footprint piece, obstacle piece) pair's signed distance over the interval hold:

* Lipschitz: every footprint point travels at most
  :math:`L = \ell(x, y) + \rho\, \ell(\theta)` (:math:`\ell` the length of the control
  polygon, which bounds the curve's; :math:`\rho` the footprint's radius), and the signed
  distance (a maximum of separations along directions, each moved by at most the displacement)
  is 1-Lipschitz in it, so :math:`\min d \ge (d_a + d_b - L) / 2`;
* along a fixed direction ``n`` (the one of the distance at either node): the separation along
  ``n``, which is at most ``d``, bounded below by the convex-hull property of the curve
  (:meth:`~nhplan.constraints.clearance.Clearance.swept_bound`) -- exact for a straight motion
  along a wall, where the Lipschitz bound alone would need intervals of 2e-6 m.

Each pair takes the larger; the interval the least over the pairs. A branch and bound halves
(de Casteljau) the intervals whose bound is below the best distance found at a node or split
point (less ``1e-7`` m), until the bound is within ``1e-6`` m of it or a cap on the exact
evaluations is reached, and returns the certified lower bound.
"""

from __future__ import annotations

import math

import numpy as np

from .clearance import Clearance
from .obstacles import Obstacles

#: target gap of the certificate [m] and the pruning slack
_GAP, _SLACK = 1e-6, 1e-7
#: cap on the exact evaluations (split points) of one certificate
MAX_SPLITS = 200_000


def _table(con, Q):
    """Pair distances ``(N, P)`` (exact where they can hold the minimum, lower bounds
    elsewhere) and their directions ``(N, P, 2)`` (None for disc footprints)."""
    if isinstance(con, Clearance):
        return con.pair_table(Q, normals=True)
    d, _ = con.distances(Q)
    return d.reshape(len(Q), -1), None


def point_clearance(con, Q) -> np.ndarray:
    """The least footprint-obstacle distance ``(N,)`` [m] at each pose of ``Q[:, :3]``."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    return np.min(_table(con, Q[:, :3])[0], axis=1)


def footprint_lever(con) -> float:
    """Largest distance from the base origin of a footprint point the distance depends on."""
    if isinstance(con, Obstacles):
        return float(np.max(np.hypot(con.footprint[:, 0], con.footprint[:, 1])))
    return con.footprint.radius


def _travel(C, lever):
    """Bound ``L`` ``(S,)`` of every footprint point's path over Bezier segments ``C``
    ``(S, 4, 3)`` (control points of ``(x, y, theta)``)."""
    dc = np.diff(C, axis=1)
    return np.hypot(dc[..., 0], dc[..., 1]).sum(axis=1) + lever * np.abs(dc[..., 2]).sum(axis=1)


def _halve(C):
    """De Casteljau halves of Bezier segments ``(S, 4, k)``: ``(left, right, midpoint)``."""
    p01, p12, p23 = 0.5 * (C[:, 0] + C[:, 1]), 0.5 * (C[:, 1] + C[:, 2]), 0.5 * (C[:, 2] + C[:, 3])
    a, b = 0.5 * (p01 + p12), 0.5 * (p12 + p23)
    m = 0.5 * (a + b)
    return np.stack([C[:, 0], p01, a, m], axis=1), np.stack([m, b, p23, C[:, 3]], axis=1), m


def hermite_segments(t, q, dq) -> np.ndarray:
    """Bezier control points ``(N - 1, 4, n)`` of the cubic Hermite interpolant of the nodes
    ``q`` ``(N, n)`` at times ``t`` ``(N,)`` with derivatives ``dq`` ``(N, n)``."""
    t, q, dq = np.asarray(t, float), np.asarray(q, float), np.asarray(dq, float)
    dt = np.diff(t)[:, None]
    return np.stack([q[:-1], q[:-1] + dt * dq[:-1] / 3.0, q[1:] - dt * dq[1:] / 3.0, q[1:]], axis=1)


class _Intervals:
    """The open intervals of the branch and bound: Bezier controls ``C`` ``(S, 4, 3)`` and the
    pair tables at both ends (``Da``, ``Db`` ``(S, P)``, directions ``Na``, ``Nb``)."""

    def __init__(self, C, Da, Db, Na, Nb):
        self.C, self.Da, self.Db, self.Na, self.Nb = C, Da, Db, Na, Nb

    def bound(self, con, lever) -> np.ndarray:
        """Lower bound ``(S,)`` of the least distance over each interval (module doc)."""
        L = _travel(self.C, lever)
        lb = 0.5 * (self.Da + self.Db - L[:, None])
        if self.Na is not None:
            lb = np.maximum(lb, con.swept_bound(self.C, self.Na))
            lb = np.maximum(lb, con.swept_bound(self.C, self.Nb))
        return lb.min(axis=1)

    def take(self, sel) -> _Intervals:
        pick = [None if a is None else a[sel] for a in (self.Na, self.Nb)]
        return _Intervals(self.C[sel], self.Da[sel], self.Db[sel], *pick)

    def split(self, con) -> tuple[_Intervals, np.ndarray]:
        """Both halves of every interval and the least distance at the split points."""
        left, right, mid = _halve(self.C)
        qm = np.zeros((len(mid), 3))
        qm[:] = mid
        Dm, Nm = _table(con, qm)
        cat = np.concatenate
        N = None if Nm is None else (cat([self.Na, Nm]), cat([Nm, self.Nb]))
        out = _Intervals(
            cat([left, right]), cat([self.Da, Dm]), cat([Dm, self.Db]), *(N or (None, None))
        )
        return out, Dm.min(axis=1)


def certified_clearance(con, t, q, dq, max_splits: int = MAX_SPLITS) -> float:
    r"""A certified lower bound [m] of the least footprint-obstacle signed distance over the
    cubic Hermite motion through the nodes ``q`` ``(N, n)`` at times ``t`` ``(N,)`` with the
    derivatives ``dq`` ``(N, n)`` (module doc), within ``1e-6`` m of the true minimum unless
    ``max_splits`` exact evaluations did not suffice.

    Args:
        con: a :class:`~nhplan.constraints.clearance.Clearance` or an
            :class:`~nhplan.constraints.obstacles.Obstacles` with at least one obstacle.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    lever = footprint_lever(con)
    D, Nrm = _table(con, q[:, :3])
    best = float(np.min(D))
    if len(q) < 2:
        return best
    C = hermite_segments(t, q, dq)[:, :, :3]
    pick = (None, None) if Nrm is None else (Nrm[:-1], Nrm[1:])
    iv = _Intervals(C, D[:-1], D[1:], *pick)
    floor, spent = math.inf, 0
    while len(iv.C):
        bound = iv.bound(con, lever)
        keep = bound < best - _SLACK
        if not keep.all():
            floor = min(floor, float(np.min(bound[~keep])))
        iv, bound = iv.take(keep), bound[keep]
        if not len(iv.C) or best - float(np.min(bound)) <= _GAP or spent >= max_splits:
            break
        if spent + len(iv.C) > max_splits:  # the lowest bounds first, the others stay bounds
            order = np.argsort(bound)
            sel, rest = order[: max_splits - spent], order[max_splits - spent :]
            floor = min(floor, float(np.min(bound[rest])))
            iv = iv.take(sel)
        spent += len(iv.C)
        iv, dm = iv.split(con)
        best = min(best, float(np.min(dm)))
    rest = iv.bound(con, lever) if len(iv.C) else np.array([math.inf])
    return float(min(best, floor, float(np.min(rest))))
