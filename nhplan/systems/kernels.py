r"""Compiled (numba) kinematics kernels of the constraint kinds, for the fast rollout.

Each kernel has the signature ``kernel(q, u, prm, f, A, G)`` and writes, for the state ``q``
and control ``u`` of its kind,

* ``f = G(q) u``   (``(n,)``),
* ``A = d(G(q) u)/dq``   (``(n, n)``, eq. (6)),
* ``G = G(q)``   (``(n, m)``),

with the kind's constants in the float array ``prm``. They are the same closed forms as the
kinds' NumPy methods (``G``, ``dGu_dq``), which stay the reference: the test suite checks each
kernel against them at random states to 1e-14.

numba is used because the RK4 recursion with sensitivities is inherently sequential (800
small stage evaluations for 200 steps): as Python calls it costs milliseconds, compiled it
costs about a tenth of one (measured in ``scripts/bench.py``). Without numba importable,
:data:`AVAILABLE` is False and the solver falls back to its NumPy path.
"""

from __future__ import annotations

import math

try:  # pragma: no cover - exercised when numba is installed (it is a dependency)
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover
    numba = None
    AVAILABLE = False


def _jit(fn):
    if not AVAILABLE:
        return None
    return numba.njit(cache=True, nogil=True)(fn)


def _unicycle_chain(q, u, prm, f, A, G):
    # q = (x, y, theta, z...), u = (v, omega, w...): differential-drive base with a tail of
    # holonomic joints (mobile manipulator); G = blockdiag(G_unicycle, I).
    n = q.shape[0]
    m = u.shape[0]
    c = math.cos(q[2])
    s = math.sin(q[2])
    G[:, :] = 0.0
    A[:, :] = 0.0
    G[0, 0] = c
    G[1, 0] = s
    G[2, 1] = 1.0
    f[0] = c * u[0]
    f[1] = s * u[0]
    f[2] = u[1]
    for i in range(3, n):
        G[i, i - 1] = 1.0
        f[i] = u[i - 1] if i - 1 < m else 0.0
    A[0, 2] = -s * u[0]
    A[1, 2] = c * u[0]


def _car(q, u, prm, f, A, G):
    # kinematic bicycle: q = (x, y, theta, delta), u = (v, delta_dot), prm = (wheelbase,);
    # outside its domain |delta| < pi/2 everything is NaN (as Car.G / Car.dGu_dq)
    L = prm[0]
    if not abs(q[3]) < 0.5 * math.pi:
        G[:, :] = math.nan
        A[:, :] = math.nan
        f[:] = math.nan
        return
    c = math.cos(q[2])
    s = math.sin(q[2])
    cd = math.cos(q[3])
    td = math.tan(q[3])
    G[:, :] = 0.0
    A[:, :] = 0.0
    G[0, 0] = c
    G[1, 0] = s
    G[2, 0] = td / L
    G[3, 1] = 1.0
    f[0] = c * u[0]
    f[1] = s * u[0]
    f[2] = td / L * u[0]
    f[3] = u[1]
    A[0, 2] = -s * u[0]
    A[1, 2] = c * u[0]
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
    A[:, :] = 0.0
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


# -- the inertia matrix F(q) = V(q)^T M V(q) of eq. (10), with Pinocchio's constant M ---------
# Used only when Pinocchio's mass matrix was found constant at load time (BatchF), so M is
# Pinocchio's own; the kernels only evaluate the velocity map V(q) and the product.


def _const_F(q, prm, F, work):
    # F itself is constant (planar base, axisymmetric wheels): prm = F row-major
    m = F.shape[0]
    for i in range(m):
        for j in range(m):
            F[i, j] = prm[i * m + j]


def _ball_F(q, prm, F, work):
    # prm = (radius, centre_x, centre_y, centre_z, M (6x6 row-major)); free-flyer body velocity
    # v_pin = (R^T v_c - w_loc x c, R^T w) per unit control, R = Rz(psi) Ry(theta) Rz(phi);
    # work: scratch of >= 12 floats holding V (6 x 2, row-major)
    Rr = prm[0]
    cx = prm[1]
    cy = prm[2]
    cz = prm[3]
    c1 = math.cos(q[2])
    s1 = math.sin(q[2])
    c2 = math.cos(q[3])
    s2 = math.sin(q[3])
    c3 = math.cos(q[4])
    s3 = math.sin(q[4])
    r00 = c3 * c2 * c1 - s3 * s1
    r01 = -c3 * c2 * s1 - s3 * c1
    r02 = c3 * s2
    r10 = s3 * c2 * c1 + c3 * s1
    r11 = -s3 * c2 * s1 + c3 * c1
    r12 = s3 * s2
    for j in range(2):
        # world angular velocity per unit control j (vertical part zero)
        if j == 0:
            w0 = s2 * c3
            w1 = s2 * s3
        else:
            w0 = -s3
            w1 = c3
        wl0 = r00 * w0 + r10 * w1
        wl1 = r01 * w0 + r11 * w1
        wl2 = r02 * w0 + r12 * w1
        vx = Rr * w1
        vy = -Rr * w0
        work[0 * 2 + j] = r00 * vx + r10 * vy - (wl1 * cz - wl2 * cy)
        work[1 * 2 + j] = r01 * vx + r11 * vy - (wl2 * cx - wl0 * cz)
        work[2 * 2 + j] = r02 * vx + r12 * vy - (wl0 * cy - wl1 * cx)
        work[3 * 2 + j] = wl0
        work[4 * 2 + j] = wl1
        work[5 * 2 + j] = wl2
    for a in range(2):
        for b in range(2):
            acc = 0.0
            for i in range(6):
                vi = work[i * 2 + a]
                for k in range(6):
                    acc += vi * prm[4 + i * 6 + k] * work[k * 2 + b]
            F[a, b] = acc
    off = 0.5 * (F[0, 1] + F[1, 0])
    F[0, 1] = off
    F[1, 0] = off


const_F = _jit(_const_F)
ball_F = _jit(_ball_F)


# -- dispatch by kind id: one compiled entry point, the kernels inlined (no function objects
# -- crossing the Python/numba boundary, whose typing costs tens of microseconds per call)
UNICYCLE_CHAIN, CAR, BALL, IDENTITY = 0, 1, 2, 3
CONST_F, BALL_F = 0, 1


def _kinematics(kind, q, u, prm, f, A, G):
    if kind == UNICYCLE_CHAIN:
        unicycle_chain(q, u, prm, f, A, G)
    elif kind == CAR:
        car(q, u, prm, f, A, G)
    elif kind == BALL:
        ball(q, u, prm, f, A, G)
    else:
        identity(q, u, prm, f, A, G)


def _inertia(kind, q, prm, F, work):
    if kind == CONST_F:
        const_F(q, prm, F, work)
    else:
        ball_F(q, prm, F, work)


kinematics = _jit(_kinematics)
inertia = _jit(_inertia)
