r"""The kinds' maps for the compiled posture-dependent inertia: from a state ``q``, the values
``jv`` of the joints that move and the velocity map ``V(q)`` (Pinocchio velocity per unit
control, ``(nv, m)``), read by :mod:`nhplan.systems.kernels.body_tree`.

* :data:`MAP_CHAIN` (the mobile manipulator): joint ``i`` is ``q[3 + i]``, ``V`` constant
  (``V_const``); no parameters.
* :data:`MAP_CAR` (:class:`nhplan.systems.car.Car`): the steered wheels' Ackermann angles
  (:func:`~nhplan.systems.kernels.ackermann.ackermann`) and ``V(delta)``: the base and rear
  wheels ``V_rear (1, tan(delta) / L)``, the steering joints' rates, the front wheels' spins.
  Its parameters are packed by :func:`car_map_params`, which documents their layout.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .ackermann import ackermann as _ackermann
from .compiler import jit as _jit

MAP_CHAIN, MAP_CAR = 0, 1


class CarWheel(NamedTuple):
    """A steered wheel as :data:`MAP_CAR` reads it."""

    y: float  #: lateral offset in the axle frame [m]
    sign: float  #: +1 when the steering joint's axis is +z, -1 when -z
    radius: float  #: [m]
    steer_row: int  #: the steering joint's Pinocchio velocity index (``idx_v``)
    wheel_row: int  #: the wheel (spin) joint's
    axis0: np.ndarray  #: ``(3,)`` the wheel's spin axis at zero steering, root frame, unit


def car_map_params(wheelbase, forward, left, V_rear, wheels) -> np.ndarray:
    """The parameters ``prm`` of :data:`MAP_CAR`, as :func:`tree_map` reads them.

    Layout (float64; indices stored as floats):

    =====================  =====================================================================
    ``prm[0]``             ``L``, the wheelbase [m]
    ``prm[1:4]``           the base's forward unit vector (root frame)
    ``prm[4:7]``           its left unit vector
    ``prm[7]``             ``nv``, Pinocchio's velocity dimension
    ``prm[8 : 8 + 2 nv]``  ``V_rear`` ``(nv, 2)`` row-major: ``V[:, 0] = V_rear (1, rho)``,
                           ``rho = tan(delta) / L`` (base and rear wheels)
    then per wheel ``w``   8 floats from ``o = 8 + 2 nv + 8 w``: ``y, sign, radius, steer_row,
                           wheel_row, axis0 (3)`` (:class:`CarWheel`)
    =====================  =====================================================================

    Args:
        wheelbase: ``L`` [m].
        forward: ``(3,)`` the base's forward unit vector.
        left: ``(3,)`` its left unit vector.
        V_rear: ``(nv, 2)`` Pinocchio velocity per ``(v, omega)`` of the base and rear wheels.
        wheels: the steered wheels, :class:`CarWheel` each.

    Returns:
        ``(8 + 2 nv + 8 len(wheels),)``.
    """
    V_rear = np.asarray(V_rear, dtype=float)
    prm = [wheelbase, *forward, *left, V_rear.shape[0], *V_rear.ravel()]
    for w in wheels:
        prm += [w.y, w.sign, w.radius, w.steer_row, w.wheel_row, *w.axis0]
    return np.array(prm, dtype=float)


def _tree_map(map_kind, prm, V_const, q, jv, V):
    # MAP_CHAIN (mobile manipulator): joint i is q[3 + i], V constant.
    # MAP_CAR: prm as car_map_params packs it; jv[i] = sign_i delta_i
    if map_kind == MAP_CHAIN:
        for i in range(jv.shape[0]):
            jv[i] = q[3 + i]
        for i in range(V.shape[0]):
            for j in range(V.shape[1]):
                V[i, j] = V_const[i, j]
        return
    L = prm[0]
    nv = int(prm[7])
    delta = q[3]
    rho = math.tan(delta) / L
    sd = math.sin(delta)
    cd = math.cos(delta)
    for i in range(nv):
        V[i, 0] = prm[8 + 2 * i] + prm[9 + 2 * i] * rho
        V[i, 1] = 0.0
    base = 8 + 2 * nv
    for w in range(jv.shape[0]):
        o = base + 8 * w
        y = prm[o]
        sign = prm[o + 1]
        radius = prm[o + 2]
        i_steer = int(prm[o + 3])
        i_wheel = int(prm[o + 4])
        angle, rate = compiled_ackermann(L, y, sd, cd)
        jv[w] = sign * angle
        V[i_steer, 1] = sign * rate
        ca = math.cos(angle)
        sa = math.sin(angle)
        ax = ca * prm[o + 5] - sa * prm[o + 6]
        ay = sa * prm[o + 5] + ca * prm[o + 6]
        # centre velocity (1 - y rho) forward + L rho left; wheel spin (axis x e_z) . vc / r
        f1 = 1.0 - y * rho
        f2 = L * rho
        vx = f1 * prm[1] + f2 * prm[4]
        vy = f1 * prm[2] + f2 * prm[5]
        V[i_wheel, 0] = (ay * vx - ax * vy) / radius


#: :func:`~nhplan.systems.kernels.ackermann.ackermann` compiled (floats, ``math.atan2``)
compiled_ackermann = _jit(_ackermann)
tree_map = _jit(_tree_map)
