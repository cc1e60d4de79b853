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
(:meth:`nhplan.systems.System.kinematics_kernel`); :func:`rollout` branches on it and calls
the kernel directly (:func:`kinematics` is the same look-up from Python).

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
    _cc.seed(CACHE_DIR, __file__)  # the kernels compiled when pip built nhplan, if any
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


# -- kind ids. The rollout and the metric branch on them themselves and call the kernel
# -- directly, which LLVM inlines: a compiled dispatcher between them passed its seven arrays
# -- field by field at every stage (about 70 ns, two thirds of a ball rollout without
# -- sensitivities). ``kinematics``/``inertia`` below are the same look-up from Python.
UNICYCLE_CHAIN, CAR, BALL, IDENTITY = 0, 1, 2, 3
CONST_F, BALL_F = 0, 1
KINEMATICS = {UNICYCLE_CHAIN: unicycle_chain, CAR: car, BALL: ball, IDENTITY: identity}
INERTIA = {CONST_F: const_F, BALL_F: ball_F}


def kinematics(kind, q, u, prm, f, A, G) -> None:
    """Call the kinematics kernel of kind id ``kind`` (the one :func:`rollout` calls)."""
    KINEMATICS[int(kind)](q, u, prm, f, A, G)


def inertia(kind, q, prm, F, work) -> None:
    """Call the ``F`` kernel of id ``kind`` (the one :func:`metric` calls)."""
    INERTIA[int(kind)](q, prm, F, work)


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


def _copy_from(src, k, dst):
    for a in range(dst.shape[0]):
        dst[a] = src[k, a]


_copy_row = _jit(_copy_row)
_copy_block = _jit(_copy_block)
_zero_rows = _jit(_zero_rows)
_copy_from = _jit(_copy_from)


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
    uu = np.empty(m)
    pp = np.empty(sp)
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
            # the stage's control and basis row copied, not viewed (a view costs its
            # reference count), and the kind's kernel called here (see the kind ids)
            if st == 0:
                _copy_from(u_nodes, k, uu)
                _copy_from(p_nodes, k, pp)
            elif st == 3:
                _copy_from(u_nodes, k + 1, uu)
                _copy_from(p_nodes, k + 1, pp)
            else:
                _copy_from(u_mid, k, uu)
                _copy_from(p_mid, k, pp)
            if kind == BALL:
                ball(qs, uu, prm, f, A, G)
            elif kind == CAR:
                car(qs, uu, prm, f, A, G)
            elif kind == UNICYCLE_CHAIN:
                unicycle_chain(qs, uu, prm, f, A, G)
            else:
                identity(qs, uu, prm, f, A, G)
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
    qk = np.empty(Q.shape[1])
    for k in range(K):
        # as in the rollout: the row copied and the kernel called here
        _copy_from(Q, k, qk)
        if kind == CONST_F:
            const_F(qk, prm, F, work)
        else:
            ball_F(qk, prm, F, work)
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


# -- F(q) = V(q)^T M(q_pin) V(q) for a posture-dependent M (nhplan.systems.inertia_tree) -------
# As the kinetic energy of a reduced body tree: F = sum_b v_b^T I_b v_b with the body velocities
# v_b (6 x m, per unit control) propagated from the root. The kind's map gives the moving
# joints' values ``jv`` and the velocity map ``V`` at each state.
MAP_CHAIN, MAP_CAR = 0, 1


def _tree_map(map_kind, prm, V_const, q, jv, V):
    # MAP_CHAIN (mobile manipulator): joint i is q[3 + i], V constant.
    # MAP_CAR: prm = (L, forward (3), left (3), nv, V_rear (nv x 2 row-major), then per steered
    # wheel (y, sign, radius, idx_v steer, idx_v wheel, axis0 (3))); jv[i] = sign_i delta_i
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
        a = L * sd
        b = L * cd - y * sd
        angle = math.atan2(a, b)
        rate = L * L / (a * a + b * b)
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


def _tree_F(jv, V, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, F, vel):
    # vel: (B, 6, m) scratch; writes F (m, m). Body b moves with the controls 0..ncol[b]-1
    # only (the columns of its ancestors' rows of V): the other columns are skipped
    B = parent.shape[0]
    m = V.shape[1]
    R = np.empty((3, 3))
    p = np.empty(3)
    for c in range(m):
        vel[0, 0, c] = V[0, c]
        vel[0, 1, c] = V[1, c]
        vel[0, 2, c] = 0.0
        vel[0, 3, c] = 0.0
        vel[0, 4, c] = 0.0
        vel[0, 5, c] = V[2, c]
    for b in range(1, B):
        jt = jtype[b]
        if jt == 1:
            # R = P_R Rot(axis, theta) (Rodrigues)
            th = jv[qsrc[b]]
            ct = math.cos(th)
            st = math.sin(th)
            vt = 1.0 - ct
            x = axis[b, 0]
            y = axis[b, 1]
            z = axis[b, 2]
            r00 = ct + x * x * vt
            r01 = x * y * vt - z * st
            r02 = x * z * vt + y * st
            r10 = y * x * vt + z * st
            r11 = ct + y * y * vt
            r12 = y * z * vt - x * st
            r20 = z * x * vt - y * st
            r21 = z * y * vt + x * st
            r22 = ct + z * z * vt
            for i in range(3):
                R[i, 0] = P_R[b, i, 0] * r00 + P_R[b, i, 1] * r10 + P_R[b, i, 2] * r20
                R[i, 1] = P_R[b, i, 0] * r01 + P_R[b, i, 1] * r11 + P_R[b, i, 2] * r21
                R[i, 2] = P_R[b, i, 0] * r02 + P_R[b, i, 1] * r12 + P_R[b, i, 2] * r22
                p[i] = P_p[b, i]
        elif jt == 2:
            d = jv[qsrc[b]]
            for i in range(3):
                for k in range(3):
                    R[i, k] = P_R[b, i, k]
                along = P_R[b, i, 0] * axis[b, 0] + P_R[b, i, 1] * axis[b, 1]
                p[i] = P_p[b, i] + d * (along + P_R[b, i, 2] * axis[b, 2])
        else:
            for i in range(3):
                for k in range(3):
                    R[i, k] = P_R[b, i, k]
                p[i] = P_p[b, i]
        a = parent[b]
        row = vrow[b]
        rev = jt == 1 or jt == -1
        for c in range(ncol[b]):
            if c >= ncol[a]:  # a control that moves this joint and not its parent
                for i in range(6):
                    vel[b, i, c] = 0.0
                if row >= 0:
                    off = 3 if rev else 0
                    for i in range(3):
                        vel[b, off + i, c] = V[row, c] * axis[b, i]
                continue
            v0 = vel[a, 0, c]
            v1 = vel[a, 1, c]
            v2 = vel[a, 2, c]
            w0 = vel[a, 3, c]
            w1 = vel[a, 4, c]
            w2 = vel[a, 5, c]
            # the parent's motion seen at this joint's origin (v - p x w), in its axes (R^T)
            u0 = v0 - (p[1] * w2 - p[2] * w1)
            u1 = v1 - (p[2] * w0 - p[0] * w2)
            u2 = v2 - (p[0] * w1 - p[1] * w0)
            for i in range(3):
                vel[b, i, c] = R[0, i] * u0 + R[1, i] * u1 + R[2, i] * u2
                vel[b, 3 + i, c] = R[0, i] * w0 + R[1, i] * w1 + R[2, i] * w2
            if row >= 0:
                g = V[row, c]
                if g != 0.0:
                    off = 3 if rev else 0
                    for i in range(3):
                        vel[b, off + i, c] += g * axis[b, i]
    for i in range(m):
        for j in range(m):
            F[i, j] = 0.0
    for b in range(B):
        for j in range(ncol[b]):
            for r in range(6):
                acc = 0.0
                for k in range(6):
                    acc += Ib[b, r, k] * vel[b, k, j]
                if acc != 0.0:
                    for i in range(j + 1):
                        F[i, j] += vel[b, r, i] * acc
    for i in range(m):
        for j in range(i + 1, m):
            F[j, i] = F[i, j]


tree_map = _jit(_tree_map)
tree_F = _jit(_tree_F)


def _tree_scratch(V_const, parent, qsrc, m):
    # the moving joints' count and the work arrays of tree_map/tree_F: (nmov, jv, V, F, vel)
    nmov = 0
    for b in range(qsrc.shape[0]):
        if qsrc[b] >= 0:
            nmov += 1
    jv = np.empty(max(nmov, 1))
    V = np.empty(V_const.shape)
    F = np.empty((m, m))
    vel = np.empty((parent.shape[0], 6, m))
    return nmov, jv, V, F, vel


tree_scratch = _jit(_tree_scratch)


def _tree_F_at(map_kind, prm, V_const, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, q):
    # F at one state (the load-time check against Pinocchio's crba)
    nmov, jv, V, F, vel = tree_scratch(V_const, parent, qsrc, V_const.shape[1])
    tree_map(map_kind, prm, V_const, q, jv[:nmov], V)
    tree_F(jv, V, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, F, vel)
    return F


def _map_F_at(map_kind, prm, V_const, nmov, M, q):
    # F = V^T M V at one state, constant M (the load-time check)
    jv = np.empty(max(nmov, 1))
    V = np.empty(V_const.shape)
    F = np.empty((V_const.shape[1], V_const.shape[1]))
    tree_map(map_kind, prm, V_const, q, jv[:nmov], V)
    vmv(V, M, F)
    return F


def _accumulate_metric(R, wk, F, p, m):
    # R[(a, i), (b, j)] += w_k F[a, b] p_i p_j for a <= b (upper blocks; mirrored at the end)
    sp = p.shape[0]
    for a in range(m):
        for b in range(a, m):
            c = wk * F[a, b]
            for i in range(sp):
                ci = c * p[i]
                for j in range(sp):
                    R[a * sp + i, b * sp + j] += ci * p[j]


def _mirror_metric(R, m, sp):
    # the diagonal blocks symmetrised ((c p_i) p_j and (c p_j) p_i differ by rounding), then
    # the upper blocks copied below
    for a in range(m):
        for i in range(sp):
            for j in range(i + 1, sp):
                x = 0.5 * (R[a * sp + i, a * sp + j] + R[a * sp + j, a * sp + i])
                R[a * sp + i, a * sp + j] = x
                R[a * sp + j, a * sp + i] = x
    for a in range(m):
        for b in range(a + 1, m):
            for i in range(sp):
                for j in range(sp):
                    R[b * sp + j, a * sp + i] = R[a * sp + i, b * sp + j]


accumulate_metric = _jit(_accumulate_metric)
mirror_metric = _jit(_mirror_metric)


def _tree_metric(
    map_kind, prm, V_const, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, Q, w, p_nodes, m
):
    r"""``R = sum_k w_k P_k^T F(q_k) P_k`` with ``F`` from the reduced tree, ``(m sp, m sp)``."""
    K = Q.shape[0]
    sp = p_nodes.shape[1]
    nmov, jv, V, F, vel = tree_scratch(V_const, parent, qsrc, m)
    R = np.zeros((m * sp, m * sp))
    jm = jv[:nmov]
    qk = np.empty(Q.shape[1])
    pk = np.empty(sp)
    for k in range(K):
        # rows copied, not viewed (as in the rollout)
        _copy_from(Q, k, qk)
        _copy_from(p_nodes, k, pk)
        tree_map(map_kind, prm, V_const, qk, jm, V)
        tree_F(jv, V, parent, P_R, P_p, jtype, axis, qsrc, vrow, ncol, Ib, F, vel)
        accumulate_metric(R, w[k], F, pk, m)
    mirror_metric(R, m, sp)
    return R


tree_F_at = _jit(_tree_F_at)
tree_metric = _jit(_tree_metric)


def _vmv(V, M, F):
    # F = V^T M V, symmetrised (M: Pinocchio's constant mass matrix)
    nv = V.shape[0]
    m = V.shape[1]
    F[:, :] = 0.0
    for b in range(m):
        for i in range(nv):
            acc = 0.0
            for k in range(nv):
                acc += M[i, k] * V[k, b]
            if acc != 0.0:
                for a in range(b + 1):
                    F[a, b] += V[i, a] * acc
    for a in range(m):
        for b in range(a + 1, m):
            F[b, a] = F[a, b]


vmv = _jit(_vmv)


def _map_metric(map_kind, prm, V_const, nmov, M, Q, w, p_nodes, m):
    r"""``R = sum_k w_k P_k^T V_k^T M V_k P_k`` with ``V_k`` from :func:`tree_map`, constant
    ``M`` (the car, whose ``F`` changes with ``delta`` through ``V`` only)."""
    K = Q.shape[0]
    sp = p_nodes.shape[1]
    jv = np.empty(max(nmov, 1))
    V = np.empty(V_const.shape)
    F = np.empty((m, m))
    R = np.zeros((m * sp, m * sp))
    jm = jv[:nmov]
    qk = np.empty(Q.shape[1])
    pk = np.empty(sp)
    for k in range(K):
        _copy_from(Q, k, qk)
        _copy_from(p_nodes, k, pk)
        tree_map(map_kind, prm, V_const, qk, jm, V)
        vmv(V, M, F)
        accumulate_metric(R, w[k], F, pk, m)
    mirror_metric(R, m, sp)
    return R


map_metric = _jit(_map_metric)
map_F_at = _jit(_map_F_at)


# -- the paper's fixed iteration, whole (nhplan.endogenous.fixed_compiled) ---------------------
# lam <- lam - gamma J# (K(lam) - y_d) with the rollout, the metric (constant-M inertia kernel)
# and the right inverse (Cholesky of R and of D, cond(D) from Jacobi eigenvalues) in one compiled
# loop: the same steps, tests and stops as nhplan.endogenous.planner with mode="fixed", no damping.
FIXED_CONVERGED, FIXED_MAX_ITER, FIXED_SINGULAR_METRIC, FIXED_SINGULAR_COND = 0, 1, 2, 3
FIXED_SINGULAR_CHOL, FIXED_NONFINITE, FIXED_DIVERGED, FIXED_NONFINITE_START = 4, 5, 6, 7
FIXED_CHUNK = 8


def _cholesky(A, L):
    # lower Cholesky factor of A into L; False when A is not positive definite (LAPACK dpotrf's
    # test: a pivot <= 0 or NaN)
    n = A.shape[0]
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return False
        ljj = math.sqrt(d)
        L[j, j] = ljj
        for i in range(j + 1, n):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = acc / ljj
        for i in range(j):
            L[i, j] = 0.0
    return True


def _cho_solve(L, B):
    # solve (L L^T) X = B in place, B (n, k)
    n = L.shape[0]
    for c in range(B.shape[1]):
        for i in range(n):
            acc = B[i, c]
            for k in range(i):
                acc -= L[i, k] * B[k, c]
            B[i, c] = acc / L[i, i]
        for i in range(n - 1, -1, -1):
            acc = B[i, c]
            for k in range(i + 1, n):
                acc -= L[k, i] * B[k, c]
            B[i, c] = acc / L[i, i]


def _sym_eig_range(D):
    # (smallest, largest) eigenvalue of a small symmetric D by cyclic Jacobi rotations (to
    # rounding; numba's eigvalsh would pull LAPACK's bindings into the compile)
    n = D.shape[0]
    A = D.copy()
    for _sweep in range(100):
        off = 0.0
        scale = 0.0
        for i in range(n):
            scale += A[i, i] * A[i, i]
            for j in range(i + 1, n):
                off += A[i, j] * A[i, j]
        if off <= 1e-36 * scale or off == 0.0:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = A[p, q]
                if apq == 0.0:
                    continue
                theta = (A[q, q] - A[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                sn = t * c
                for k in range(n):
                    akp = A[k, p]
                    akq = A[k, q]
                    A[k, p] = c * akp - sn * akq
                    A[k, q] = sn * akp + c * akq
                for k in range(n):
                    apk = A[p, k]
                    aqk = A[q, k]
                    A[p, k] = c * apk - sn * aqk
                    A[q, k] = sn * apk + c * aqk
    lmin = A[0, 0]
    lmax = A[0, 0]
    for i in range(1, n):
        lmin = min(lmin, A[i, i])
        lmax = max(lmax, A[i, i])
    return lmin, lmax


cholesky = _jit(_cholesky)
cho_solve = _jit(_cho_solve)
sym_eig_range = _jit(_sym_eig_range)


def _fixed_evaluate(
    kind, prm, mkind, mprm, dc, sel, q0, h, p_nodes, p_mid, w, lam, m, Q, S1, y, J, with_sens
):  # fmt: skip
    # one evaluation: fills Q, S1 (1, n, s), y, J; returns (R or an empty array, finite)
    sp = p_nodes.shape[1]
    K = p_nodes.shape[0]
    u_nodes = np.empty((K, m))
    u_mid = np.empty((K - 1, m))
    for k in range(K):
        for j in range(m):
            acc = 0.0
            for i in range(sp):
                acc += p_nodes[k, i] * lam[j * sp + i]
            u_nodes[k, j] = acc
    for k in range(K - 1):
        for j in range(m):
            acc = 0.0
            for i in range(sp):
                acc += p_mid[k, i] * lam[j * sp + i]
            u_mid[k, j] = acc
    # ``with_sens`` from the caller's (non-literal) flag: a literal True would be a second
    # specialisation of the rollout, compiled apart from the one the endpoint map calls
    rollout(kind, prm, q0, h, u_nodes, u_mid, p_nodes, p_mid, with_sens, Q, S1)
    r = sel.shape[0]
    for a in range(r):
        y[a] = Q[K - 1, sel[a]]
        for b in range(J.shape[1]):
            J[a, b] = S1[0, sel[a], b]
    finite = np.isfinite(Q.sum()) and np.isfinite(J.sum())
    if dc:
        R = metric(mkind, mprm, Q, w, p_nodes, m)
        finite = finite and np.isfinite(R.sum())
    else:
        R = np.empty((0, 0))
    return R, finite


fixed_evaluate = _jit(_fixed_evaluate)


def _fixed_plan(
    kind, prm, mkind, mprm, dc, sel, q0, h, p_nodes, p_mid, w, m, lam, goal, gamma, tol,
    it_start, it_stop, max_iterations, err0, divergence_factor, cond_limit, errs, conds,
    lam_hist, info, restart,
):  # fmt: skip
    """Iterate from ``lam`` (updated in place) at iteration ``it_start`` until a stop or
    ``it_stop`` (``restart``: ``lam`` was evaluated by the previous call, its evaluation is
    not counted again); ``errs[i]``/``conds[i]``/``lam_hist[i]`` of each iteration
    (``lam_hist`` with one row: not kept). Returns ``(status, iterations, evaluations)``;
    ``info`` gets the numbers of the stop's words (sigma_min, cond(D)), ``info[2]`` the last
    error.

    One call site of :func:`fixed_evaluate` (the start point, then each trial point): the
    compile is then about that of one evaluation."""
    K = p_nodes.shape[0]
    n = q0.shape[0]
    s = lam.shape[0]
    r = sel.shape[0]
    keep = lam_hist.shape[0] > 1
    Q = np.empty((K, n))
    S1 = np.empty((1, n, s))
    y = np.empty(r)
    J = np.empty((r, s))
    LW = np.zeros((s, s))
    LD = np.zeros((r, r))
    X = np.empty((s, r))
    D = np.empty((r, r))
    e = np.empty((r, 1))
    trial = lam.copy()
    with_sens = s > 0  # always: a computed flag, not the literal True (see fixed_evaluate)
    n_eval = 0
    it = it_start
    first = True
    while True:
        if not (first and restart):
            n_eval += 1  # a restarted chunk re-evaluates its start point: not counted
        R, finite = fixed_evaluate(kind, prm, mkind, mprm, dc, sel, q0, h, p_nodes, p_mid, w,
                                   trial, m, Q, S1, y, J, with_sens)  # fmt: skip
        if not finite:  # lam stays the last finite iterate
            return (FIXED_NONFINITE_START if first else FIXED_NONFINITE), it, n_eval
        err = 0.0
        for a in range(r):
            err += (y[a] - goal[a]) ** 2
        err = math.sqrt(err)
        info[2] = err
        if first:
            if it == 0:
                errs[0] = err
                err0 = err
                if keep:
                    _copy_row(lam, lam_hist, 0)
            if err < tol:
                return FIXED_CONVERGED, it, n_eval
        else:
            for b in range(s):
                lam[b] = trial[b]
            it += 1
            errs[it] = err
            if keep:
                _copy_row(lam, lam_hist, it)
            if err < tol:
                return FIXED_CONVERGED, it, n_eval
            if err > divergence_factor * max(err0, tol):
                return FIXED_DIVERGED, it, n_eval
        first = False
        if it >= max_iterations:
            return FIXED_MAX_ITER, it, n_eval
        if it >= it_stop:
            return FIXED_CHUNK, it, n_eval
        # the right inverse: X = W^-1 J^T, D = J X
        for a in range(r):
            for b in range(s):
                X[b, a] = J[a, b]
        if dc:
            if not cholesky(R, LW):
                return FIXED_SINGULAR_METRIC, it, n_eval
            cho_solve(LW, X)
        for a in range(r):
            for b in range(r):
                acc = 0.0
                for c in range(s):
                    acc += J[a, c] * X[c, b]
                D[a, b] = acc
        for a in range(r):
            for b in range(a + 1, r):
                d = 0.5 * (D[a, b] + D[b, a])
                D[a, b] = d
                D[b, a] = d
        if np.isfinite(D.sum()):
            lmin, lmax = sym_eig_range(D)
        else:
            lmin = math.nan
            lmax = math.nan
        if not np.isfinite(lmin) or lmax <= 0.0:
            cond = math.inf
            smin = 0.0
        else:
            smin = math.sqrt(max(lmin, 0.0))
            cond = lmax / lmin if lmin > 0.0 else math.inf
        info[0] = smin
        info[1] = cond
        if not cond <= cond_limit:
            return FIXED_SINGULAR_COND, it, n_eval
        if not np.isfinite(D.sum()) or not cholesky(D, LD):
            return FIXED_SINGULAR_CHOL, it, n_eval
        conds[it] = cond
        # direction X D^-1 e; the trial point lam - gamma direction
        for a in range(r):
            e[a, 0] = y[a] - goal[a]
        cho_solve(LD, e)
        for b in range(s):
            acc = 0.0
            for a in range(r):
                acc += X[b, a] * e[a, 0]
            trial[b] = lam[b] - gamma * acc


fixed_plan = _jit(_fixed_plan)


def warm_up() -> None:
    """Compile (or load from the disk cache) the specialisations every run calls: the endpoint
    map's rollout and metric (the first signature of each in :func:`entry_signatures`). The
    kind is a run-time argument, so this covers every kind. ``nhplan run`` starts it in a
    background thread while it loads the robot
    (:func:`nhplan.compile_cache.warm_up_in_background`)."""
    precompile(("rollout", "metric"), first_only=True)


def entry_signatures() -> dict:
    """The compiled entry points nhplan calls from Python, each with the argument types of its
    calls (float64 C arrays; the inertia maps' ``V``/``M`` read-only), for :func:`precompile`.
    A call with other types still works: numba compiles that specialisation on first use. The
    test suite checks that every specialisation its runs create is in this list."""
    from numba import types as t

    f8, i8, b1 = t.float64, t.int64, t.boolean
    A1, A2, A3, A4 = (t.Array(f8, nd, "C") for nd in (1, 2, 3, 4))
    R2 = t.Array(f8, 2, "C", readonly=True)
    I1 = t.Array(i8, 1, "C")
    none = t.Omitted(None)
    grid = (i8, A1, A1, f8, A2, A2, A2, A2, b1, A2, A3)
    tree = (I1, A3, A2, I1, A2, I1, I1, I1, A3)
    return {
        "rollout": [grid + (none, none), grid + (A3, A4)],
        "metric": [(i8, A1, A2, A1, A2, i8)],
        "map_F_at": [(i8, A1, A2, i8, R2, A1)],
        "map_metric": [(i8, A1, A2, i8, R2, A2, A1, A2, i8)],
        "tree_F_at": [(i8, A1, R2) + tree + (A1,)],
        "tree_metric": [(i8, A1, R2) + tree + (A2, A1, A2, i8)],
        # kind..m, lam, goal, gamma, tol, it_start..max_iterations, err0..cond_limit,
        # errs, conds, lam_hist, info, restart
        "fixed_plan": [
            (i8, A1, i8, A1, b1, I1, A1, f8, A2, A2, A1, i8)
            + (A1, A1, f8, f8, i8, i8, i8, f8, f8, f8, A1, A1, A2, A1, b1)
        ],
    }


def precompile(names=None, first_only: bool = False) -> int:
    """Compile every entry point (or those in ``names``) for the signatures of
    :func:`entry_signatures` (``first_only``: the first of each) into the disk cache, or load
    them from it; returns how many specialisations that was. ``pip install`` runs it for all
    when it builds nhplan (``nhplan/_build_kernels.py``), so that the first run after an
    install finds them compiled."""
    if not AVAILABLE:  # pragma: no cover
        return 0
    count = 0
    for name, sigs in entry_signatures().items():
        if names is not None and name not in names:
            continue
        for sig in sigs[:1] if first_only else sigs:
            globals()[name].compile(sig)
            count += 1
    return count
