r"""The kinds' kinematics kernels, and the kind ids that name them.

Each kernel has the signature ``kernel(q, u, prm, f, A, G)`` and writes, for the state ``q``
and control ``u`` of its kind,

* ``f = G(q) u``   (``(n,)``),
* ``A = d(G(q) u)/dq``   (``(n, n)``, eq. (6)),
* ``G = G(q)``   (``(n, m)``),

with the kind's constants in the float array ``prm``. They are the same closed forms as the
kinds' NumPy methods (``G``, ``dGu_dq``), which stay the reference: the test suite checks each
kernel against them at random states to 1e-14. A kind names its kernel by the id below
(:meth:`nhplan.systems.System.kinematics_kernel`); :func:`nhplan.systems.kernels.rollout`
branches on it and calls the kernel directly (:func:`kinematics` is the same look-up from
Python).
"""

from __future__ import annotations

import math

from .compiler import jit as _jit


def _base_rows(q, u, f, A, G):
    # zero A and G, then the rows (x, y) of a planar base driven forward by v = u[0] at the
    # heading theta = q[2] (the unicycle's, and the car's rear axle)
    c = math.cos(q[2])
    s = math.sin(q[2])
    G[:, :] = 0.0
    A[:, :] = 0.0
    G[0, 0] = c
    G[1, 0] = s
    f[0] = c * u[0]
    f[1] = s * u[0]
    A[0, 2] = -s * u[0]
    A[1, 2] = c * u[0]


base_rows = _jit(_base_rows)


def _unicycle_chain(q, u, prm, f, A, G):
    # q = (x, y, theta, z...), u = (v, omega, w...): differential-drive base with a tail of
    # holonomic joints (mobile manipulator); G = blockdiag(G_unicycle, I).
    n = q.shape[0]
    m = u.shape[0]
    base_rows(q, u, f, A, G)
    G[2, 1] = 1.0
    f[2] = u[1]
    for i in range(3, n):
        G[i, i - 1] = 1.0
        f[i] = u[i - 1] if i - 1 < m else 0.0


def _car(q, u, prm, f, A, G):
    # kinematic bicycle: q = (x, y, theta, delta), u = (v, delta_dot), prm = (wheelbase,);
    # outside its domain |delta| < pi/2 everything is NaN (as Car.G / Car.dGu_dq)
    L = prm[0]
    if not abs(q[3]) < 0.5 * math.pi:
        G[:, :] = math.nan
        A[:, :] = math.nan
        f[:] = math.nan
        return
    base_rows(q, u, f, A, G)
    cd = math.cos(q[3])
    td = math.tan(q[3])
    G[2, 0] = td / L
    G[3, 1] = 1.0
    f[2] = td / L * u[0]
    f[3] = u[1]
    A[2, 3] = u[0] / (L * cd * cd)


def _ball(q, u, prm, f, A, G):
    # the paper's rolling ball, sec. 5.2: q = (x, y, phi, theta, psi), prm = (radius,)
    R = prm[0]
    s4 = math.sin(q[3])
    c4 = math.cos(q[3])
    s5 = math.sin(q[4])
    c5 = math.cos(q[4])
    G[0, 0] = R * s4 * s5
    G[0, 1] = R * c5
    G[1, 0] = -R * s4 * c5
    G[1, 1] = R * s5
    G[2, 0] = 1.0
    G[2, 1] = 0.0
    G[3, 0] = 0.0
    G[3, 1] = 1.0
    G[4, 0] = -c4
    G[4, 1] = 0.0
    for i in range(5):
        f[i] = G[i, 0] * u[0] + G[i, 1] * u[1]
    for i in range(5):
        for j in range(5):
            A[i, j] = 0.0
    A[0, 3] = R * c4 * s5 * u[0]
    A[0, 4] = R * s4 * c5 * u[0] - R * s5 * u[1]
    A[1, 3] = -R * c4 * c5 * u[0]
    A[1, 4] = R * s4 * s5 * u[0] + R * c5 * u[1]
    A[4, 3] = s4 * u[0]


def _identity(q, u, prm, f, A, G):
    # holonomic: G = I, A = 0
    n = q.shape[0]
    G[:, :] = 0.0
    A[:, :] = 0.0
    for i in range(n):
        G[i, i] = 1.0
        f[i] = u[i]


unicycle_chain = _jit(_unicycle_chain)
car = _jit(_car)
ball = _jit(_ball)
identity = _jit(_identity)


# -- kind ids. The rollout branches on them itself and calls the kernel directly, which LLVM
# -- inlines: a compiled dispatcher between them passed its seven arrays field by field at every
# -- stage (about 70 ns, two thirds of a ball rollout without sensitivities). ``kinematics``
# -- below is the same look-up from Python.
UNICYCLE_CHAIN, CAR, BALL, IDENTITY = 0, 1, 2, 3
KINEMATICS = {UNICYCLE_CHAIN: unicycle_chain, CAR: car, BALL: ball, IDENTITY: identity}


def kinematics(kind, q, u, prm, f, A, G) -> None:
    """Call the kinematics kernel of kind id ``kind`` (the one
    :func:`~nhplan.systems.kernels.rollout` calls)."""
    KINEMATICS[int(kind)](q, u, prm, f, A, G)
