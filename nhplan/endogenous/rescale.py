r"""Time rescaling of a driftless plan: the shortest horizon that keeps the speed limits.

A driftless system :math:`\dot q = G(q) u` keeps its path when time is rescaled: with
:math:`T' = c T` and :math:`u'(c t) = u(t) / c`, the state :math:`q'(c t) = q(t)`. In an
orthonormal basis on :math:`[0, T]` whose functions scale as
:math:`p_{T'}(c t) = p_T(t) / \sqrt c` (the trigonometric basis: :math:`1/\sqrt{cT}` and
:math:`\sqrt{2/(cT)} \sin(k \omega' c t)` with :math:`\omega' = \omega / c`, and its rest
restriction, whose ``N`` does not depend on ``T``), the rescaled control is

.. math:: u'(c t) = p_{T'}(c t)\,\lambda' = p_T(t)\,\lambda' / \sqrt c
          \overset{!}{=} p_T(t)\,\lambda / c
          \quad\Longleftrightarrow\quad \lambda' = \lambda / \sqrt c .

RK4 with the same number of steps gives the same discrete path: :math:`h' = c h` and
:math:`f' = G(q) u / c`, so every stage :math:`h' f' = h f`. A limit on :math:`|A u|` scales
with :math:`1/c`, one on :math:`|A \dot u|` with :math:`1/c^2`; position limits and
obstacles do not change. :func:`time_scale` gives the least ``c`` for which every such limit
holds on the whole horizon: on the resample :func:`resample_times` (which holds every RK4
stage time, so the dense check's points are among them) and, by a bound of the controls'
derivatives, between its points; :func:`nominal_horizon` the horizon a plan is first walked
with.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..exceptions import InputError

#: resample points per RK4 step (even: the step midpoints are among them)
RESAMPLE_PER_STEP = 8

#: the nominal horizon is this factor times the straight-line time at the limit
NOMINAL_FACTOR = 2.0

Rows = Sequence[tuple[np.ndarray, np.ndarray]]


def rescaled_coefficients(lam, c: float) -> np.ndarray:
    r"""The coefficients :math:`\lambda / \sqrt c` of the same path on the horizon ``c T``."""
    return np.asarray(lam, dtype=float) / np.sqrt(float(c))


def resample_times(horizon: float, steps: int) -> np.ndarray:
    """``RESAMPLE_PER_STEP`` equal intervals per RK4 step on ``[0, horizon]`` (the nodes and
    the step midpoints among them)."""
    return np.linspace(0.0, float(horizon), int(steps) * RESAMPLE_PER_STEP + 1)


def _check_rows(rows: Rows, m: int, what: str) -> list[tuple[np.ndarray, np.ndarray]]:
    out = []
    for i, (A, b) in enumerate(rows):
        A = np.atleast_2d(np.asarray(A, dtype=float))
        b = np.atleast_1d(np.asarray(b, dtype=float))
        if A.shape != (b.shape[0], m) or not np.all(b > 0) or not np.all(np.isfinite(A)):
            raise InputError(
                f"time_scale: {what}[{i}]: expected rows A ({b.shape[0]}, {m}) and caps b > 0, "
                f"found A {A.shape}, b {b.tolist()}"
            )
        out.append((A, b))
    return out


def time_scale(basis, horizon: float, steps: int, lam, m: int, speed_rows: Rows = (),
               accel_rows: Rows = ()) -> float:  # fmt: skip
    r"""The least ``c`` with :math:`|A u| \le b` for every speed row and :math:`|A \dot u| \le
    b` for every acceleration row on the horizon ``c T`` (controls ``u = P(t) lam``).

    ``c = max(max_t |A u| / b, sqrt(max_t |A u'| / b))`` over :func:`resample_times`, each
    sample's value raised by what the control can reach between two samples (``h^2 / 8``
    times the basis' bound of its second derivative, :meth:`~nhplan.endogenous.basis.
    TrigonometricBasis.derivative_bound`), so the limits hold on the whole motion, not only
    on the samples: after the rescaling the largest sampled ratio is at most 1 (and within
    that bound of it). ``c < 1`` makes the plan faster.

    Args:
        basis: the one-input basis (with ``derivative`` for acceleration rows).
        horizon: the horizon ``T`` [s] the plan was computed on.
        steps: its RK4 steps.
        lam: its coefficients ``(m sp,)``.
        m: the number of controls.
        speed_rows: pairs ``(A (k, m), b (k,))``: limits :math:`|A u| \le b`.
        accel_rows: pairs ``(A, b)``: limits :math:`|A \dot u| \le b`.

    Raises:
        InputError: without any row, rows of the wrong shape, caps not ``> 0``, or controls
            that are zero everywhere (no horizon is then the shortest).
    """
    speed = _check_rows(speed_rows, m, "speed_rows")
    accel = _check_rows(accel_rows, m, "accel_rows")
    if not speed and not accel:
        raise InputError("time_scale: expected a speed or acceleration limit, found none")
    t = resample_times(horizon, steps)
    lam = np.asarray(lam, dtype=float)
    u = basis.controls(basis.evaluate(t, horizon), lam, m)
    gap = 0.125 * (t[1] - t[0]) ** 2  # linear interpolation's error is <= h^2 / 8 max|f''|
    ratio = 0.0
    for A, b in speed:
        between = gap * (np.abs(A) @ _bound(basis, lam, m, horizon, 2))
        ratio = max(ratio, float(np.max((np.abs(u @ A.T) + between) / b)))
    if accel:
        du = basis.controls(basis.derivative(t, horizon), lam, m)
        for A, b in accel:
            between = gap * (np.abs(A) @ _bound(basis, lam, m, horizon, 3))
            ratio = max(ratio, float(np.sqrt(np.max((np.abs(du @ A.T) + between) / b))))
    if not ratio > 0.0 or not np.isfinite(ratio):
        raise InputError(f"time_scale: lam: expected controls that move, found a ratio {ratio}")
    return ratio


def _bound(basis, lam, m: int, horizon: float, order: int) -> np.ndarray:
    """``max |u_j^(order)|`` per control (the basis' bound), zeros for a basis without one."""
    bound = getattr(basis, "derivative_bound", None)
    return np.zeros(m) if bound is None else np.asarray(bound(lam, m, horizon, order))


def nominal_horizon(distance: float, speed_rows: Rows = (), accel_rows: Rows = ()) -> float:
    r"""The horizon [s] a plan with ``horizon: auto`` is walked with before it is rescaled.

    ``NOMINAL_FACTOR`` times the time a straight motion over ``distance`` takes at the
    limit: ``distance / v`` with ``v = min_i b_i / ||A_i||`` of the speed rows; without them
    ``2 sqrt(distance / a)`` (accelerate half-way, then brake) with ``a`` the least
    acceleration cap likewise. 1 s when ``distance`` is 0. The rescaling fixes the horizon
    afterwards; this one only sets how ``lambda0`` is read (as on that horizon).
    """
    d = float(distance)
    if not d > 0.0:
        return 1.0

    def least(rows: Rows) -> float:
        return min(float(np.min(np.asarray(b, dtype=float) /
                                np.maximum(np.linalg.norm(np.atleast_2d(A), axis=1), 1e-300)))
                   for A, b in rows)  # fmt: skip

    if speed_rows:
        return NOMINAL_FACTOR * d / least(speed_rows)
    return NOMINAL_FACTOR * 2.0 * np.sqrt(d / least(accel_rows))
