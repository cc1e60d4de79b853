"""Small dense linear algebra for the fixed loop: Cholesky factor and solve, and the extreme
eigenvalues of a small symmetric matrix (numba's own would pull LAPACK's bindings into the
compile)."""

from __future__ import annotations

import math

from .compiler import jit as _jit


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
