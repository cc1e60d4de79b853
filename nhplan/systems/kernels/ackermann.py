r"""The Ackermann steering of a car's front wheels, written once.

A steered wheel at lateral offset ``y`` [m] from the car's centre line, on the steering line a
wheelbase ``L`` [m] ahead of the rear axle, turns by

.. math::
    \delta_i(\delta) = \operatorname{atan2}(L \sin\delta,\ L\cos\delta - y \sin\delta),
    \qquad \frac{d\delta_i}{d\delta} = \frac{L^2}{D}, \qquad
    D = (L \sin\delta)^2 + (L\cos\delta - y\sin\delta)^2

for the bicycle's steering angle :math:`\delta`, so every wheel rolls without slipping about
one instantaneous centre (:class:`nhplan.systems.car.Car`).

:func:`ackermann` is plain Python on floats and on NumPy arrays (give ``atan2=np.arctan2``),
and numba compiles the same function for the car's compiled metric
(:func:`nhplan.systems.kernels.maps.tree_map`): one formula for :meth:`Car.steering_angles
<nhplan.systems.car.Car.steering_angles>`, the steering limits
(:mod:`nhplan.constraints.limits`) and the kernel. Each caller brings its own sine and cosine
(``math`` or NumPy, as it always did), so every number is the one it computed before.
``x ** 2`` is Python's ``pow`` on floats and a product in NumPy and numba: the float and the
compiled rates may differ in the last bit (the test suite checks they agree to rounding).
"""

from __future__ import annotations

import math


def ackermann(L, y, s, c, atan2=math.atan2):
    r"""The Ackermann angle of a steered wheel and its rate (module doc).

    Args:
        L: wheelbase [m].
        y: the wheel's lateral offset [m] (float or array).
        s: :math:`\sin\delta` of the bicycle's steering angle (float or array).
        c: :math:`\cos\delta`.
        atan2: ``math.atan2`` for floats (also under numba), ``np.arctan2`` for arrays.

    Returns:
        ``(angle [rad], rate d angle / d delta [1])``, broadcast over the inputs.
    """
    a = L * s
    b = L * c - y * s
    return atan2(a, b), L * L / (a**2 + b**2)


def ackermann_rate_slope(L, y, s, c):
    r""":math:`d^2\delta_i / d\delta^2 = -L^2 D' / D^2` of :func:`ackermann`'s wheel, with
    :math:`D' = 2 y^2 s c - 2 L y (c^2 - s^2)` (floats or arrays) [1/rad]."""
    D = (L * s) ** 2 + (L * c - y * s) ** 2  # = L^2 + y^2 s^2 - 2 L y s c
    dD = 2.0 * y * y * s * c - 2.0 * L * y * (c * c - s * s)
    return -L * L * dD / (D * D)
