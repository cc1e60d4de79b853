r"""Every compiled (numba) function of nhplan: the kinds' kinematics, ``F`` for constant
``M``, and the fused RK4 rollout and metric that inline them.

Each kinematics kernel has the signature ``kernel(q, u, prm, f, A, G)`` and writes, for the
state ``q`` and control ``u`` of its kind,

* ``f = G(q) u``   (``(n,)``),
* ``A = d(G(q) u)/dq``   (``(n, n)``, eq. (6)),
* ``G = G(q)``   (``(n, m)``),

with the kind's constants in the float array ``prm``. They are the same closed forms as the
kinds' NumPy methods (``G``, ``dGu_dq``), which stay the reference: the test suite checks each
kernel against them at random states to 1e-14. A kind names its kernel by the id below
(:meth:`nhplan.systems.System.kinematics_kernel`); :func:`kinematics` dispatches on it.

:func:`rollout` is the same discrete map as :func:`nhplan.endogenous.endpoint._rollout` --
RK4 on the grid with ``u`` at ``t_k, t_k + h/2, t_k + h`` -- and the same exact chain rule
through every stage,

.. math::
    k_i = G(q_i) u_i, \qquad dk_i = A(q_i, u_i)\, S_i + G(q_i) P(t_i), \qquad
    S_i = S_k + c_i h\, dk_{i-1},

    q_{k+1} = q_k + \tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4), \qquad
    S_{k+1} = S_k + \tfrac h6 (dk_1 + 2dk_2 + 2dk_3 + dk_4),

fused in one loop over preallocated arrays. ``G P`` is applied through its block structure
(``u_j = p(t) . lam_j``), so a stage costs ``O(n^2 s)``.

All of them live in this one file because numba's on-disk cache (``cache=True``, in the
per-user folder :data:`CACHE_DIR` of :mod:`nhplan.compile_cache`) is keyed on the source file of
each compiled function only: a kernel edited
here invalidates the cached rollout that inlines it. Without numba importable,
:data:`AVAILABLE` is False and the solver uses its NumPy path (see README for why numba).
"""

from __future__ import annotations

import math

import numpy as np

try:  # pragma: no cover - exercised when numba is installed (it is a dependency)
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover
    numba = None
    AVAILABLE = False

# the on-disk cache: a per-user folder, never the package (see nhplan.compile_cache); chosen
# here, once, from NHPLAN_CACHE_DIR / NUMBA_CACHE_DIR / the user cache folder
if AVAILABLE:
    from .. import compile_cache as _cc

    CACHE_DIR, CACHE_DIR_SOURCE = _cc.cache_dir()
    _cc.watch(__name__)
else:  # pragma: no cover
    CACHE_DIR, CACHE_DIR_SOURCE = None, "numba missing"


def _jit(fn):
    if not AVAILABLE:
        return None
    return _cc.jit(fn, CACHE_DIR, nogil=True)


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
# Used only when Pinocchio's mass matrix was found constant at load time
# (System.detect_constant_M), so M is Pinocchio's own; the kernels only evaluate the velocity
# map V(q) and the product.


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


# -- the fused RK4 rollout with exact discrete sensitivities, and the metric ------------------
# Rows are copied element by element: numba's array-to-array setitem (``Q[k] = q``) drags its
# broadcasting error messages, and with them numba's string library, into the compilation
# (about half of the cold compile time of the rollout); the copies are the same values.
def _copy_row(src, dst, k):
    for a in range(src.shape[0]):
        dst[k, a] = src[a]


def _copy_block(src, dst, k):
    for a in range(src.shape[0]):
        for b in range(src.shape[1]):
            dst[k, a, b] = src[a, b]


def _zero_rows(dst, k):
    for a in range(dst.shape[1]):
        for b in range(dst.shape[2]):
            dst[k, a, b] = 0.0


_copy_row = _jit(_copy_row)
_copy_block = _jit(_copy_block)
_zero_rows = _jit(_zero_rows)


# In this module so that numba's on-disk cache, which is keyed on a function's own source
# file, is invalidated whenever a kernel they inline changes.
def _rollout(
    kind, prm, q0, h, u_nodes, u_mid, p_nodes, p_mid, with_sens, Q, S_all,
    Q_stage=None, S_stage=None,
):  # fmt: skip
    """Fill ``Q`` ``(N+1, n)`` and, when ``with_sens``, ``S_all`` ``(N+1 or 1, n, s)``.

    ``S_all`` with one row keeps only the running sensitivity (the final one on return);
    with ``N+1`` rows it keeps every node's. The optional outputs (constraints, issue 12)
    ``Q_stage`` ``(N, 4, n)`` and, with ``with_sens``, ``S_stage`` ``(N, 4, n, s)`` receive
    the RK4 stage states and stage sensitivities ``S_k + c_i h dk_{i-1}``; omitted, the
    compiled loop is the one without them (numba prunes the branches).
    """
    N = u_mid.shape[0]
    n = q0.shape[0]
    m = u_nodes.shape[1]
    sp = p_nodes.shape[1]
    s = m * sp
    keep = S_all.shape[0] == N + 1
    f = np.empty(n)
    A = np.empty((n, n))
    G = np.empty((n, m))
    kq = np.empty((4, n))
    dk = np.empty((4, n, s))
    qs = np.empty(n)
    S = np.zeros((n, s))
    q = q0.copy()
    _copy_row(q, Q, 0)
    if with_sens:
        _zero_rows(S_all, 0)
    coef = (0.0, 0.5, 0.5, 1.0)
    for k in range(N):
        for st in range(4):
            c = coef[st] * h
            if st == 0:
                for a in range(n):
                    qs[a] = q[a]
            else:
                for a in range(n):
                    qs[a] = q[a] + c * kq[st - 1, a]
            if Q_stage is not None:
                Q_stage[k, st] = qs
            if S_stage is not None and with_sens:
                if st == 0:
                    S_stage[k, 0] = S
                else:
                    for a in range(n):
                        for b in range(s):
                            S_stage[k, st, a, b] = S[a, b] + c * dk[st - 1, a, b]
            if st == 0:
                uu = u_nodes[k]
                pp = p_nodes[k]
            elif st == 3:
                uu = u_nodes[k + 1]
                pp = p_nodes[k + 1]
            else:
                uu = u_mid[k]
                pp = p_mid[k]
            kinematics(kind, qs, uu, prm, f, A, G)
            for a in range(n):
                kq[st, a] = f[a]
            if with_sens:
                # A is sparse for every kind (ball: 5 of 25 entries): skip its zeros, form
                # the stage sensitivity S + c dk_{i-1} only where A needs it, and keep the
                # contiguous s-loop innermost
                for a in range(n):
                    for b in range(s):
                        dk[st, a, b] = 0.0
                    for e in range(n):
                        Aae = A[a, e]
                        if Aae != 0.0:
                            if st == 0:
                                for b in range(s):
                                    dk[st, a, b] += Aae * S[e, b]
                            else:
                                for b in range(s):
                                    dk[st, a, b] += Aae * (S[e, b] + c * dk[st - 1, e, b])
                    for j in range(m):
                        g = G[a, j]
                        if g != 0.0:
                            for c2 in range(sp):
                                dk[st, a, j * sp + c2] += g * pp[c2]
        h6 = h / 6.0
        for a in range(n):
            q[a] = q[a] + h6 * (kq[0, a] + 2.0 * kq[1, a] + 2.0 * kq[2, a] + kq[3, a])
        _copy_row(q, Q, k + 1)
        if with_sens:
            for a in range(n):
                for b in range(s):
                    S[a, b] += h6 * (
                        dk[0, a, b] + 2.0 * dk[1, a, b] + 2.0 * dk[2, a, b] + dk[3, a, b]
                    )
            if keep:
                _copy_block(S, S_all, k + 1)
    if with_sens and not keep:
        _copy_block(S, S_all, 0)


def _metric(kind, prm, Q, w, p_nodes, m):
    r"""``R = sum_k w_k P_k^T F(q_k) P_k`` with ``F`` from :func:`inertia`, ``(m sp, m sp)``."""
    K = Q.shape[0]
    sp = p_nodes.shape[1]
    R = np.zeros((m * sp, m * sp))
    F = np.empty((m, m))
    work = np.empty(64)
    for k in range(K):
        inertia(kind, Q[k], prm, F, work)
        p = p_nodes[k]
        for a in range(m):
            for b in range(a, m):
                c = w[k] * F[a, b]
                for i in range(sp):
                    ci = c * p[i]
                    for j in range(sp):
                        R[a * sp + i, b * sp + j] += ci * p[j]
    for a in range(m):
        for b in range(a + 1, m):
            for i in range(sp):
                for j in range(sp):
                    R[b * sp + j, a * sp + i] = R[a * sp + i, b * sp + j]
    return R


rollout = _jit(_rollout)
metric = _jit(_metric)


def warm_up() -> None:
    """Compile (or load from the disk cache) the specialisations a run calls -- the rollout and
    the metric on float64 C arrays, as :mod:`nhplan.endogenous.endpoint` calls them -- on
    arrays of one element. The kind is a run-time argument, so this covers every kind.
    ``nhplan run`` starts it in a background thread while it loads the robot
    (:func:`nhplan.compile_cache.warm_up_in_background`)."""
    if not AVAILABLE:  # pragma: no cover
        return
    one = np.zeros(1)
    nodes, mid = np.zeros((2, 1)), np.zeros((1, 1))
    rollout(IDENTITY, one, one.copy(), 0.1, nodes, mid, nodes, mid, True, np.empty((2, 1)),
            np.empty((1, 1, 1)))  # fmt: skip
    metric(CONST_F, one.copy(), np.zeros((2, 1)), np.zeros(2), np.zeros((2, 1)), 1)
