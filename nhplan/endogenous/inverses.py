r"""Right inverses of a Jacobian ``J`` (``r x s``, full row rank), by factorizations.

* Moore-Penrose (paper eq. (24), parametrised): :math:`J^{\#P} = J^T (J J^T)^{-1}`.
* Dynamically consistent (eq. (31); parametrised form after eq. (43)):
  :math:`J^{\#DC} = \mathscr R^{-1} J^T \mathscr D^{-1}`,
  :math:`\mathscr D = J \mathscr R^{-1} J^T` the dexterity matrix (eq. (32)).
* Holonomic DC (eq. (17)): the same with the inertia matrix ``M`` as weight.
* Damped (singularity-robust) variants replace ``D`` by ``D + mu^2 I``.

All of them are the weighted minimum-norm solution of ``J v = w`` with weight ``W``
(``W = I`` for the pseudoinverse). ``W`` and ``D`` are factorised with Cholesky; a failed
factorization or ``cond(D)`` above ``cond_limit`` flags the configuration as singular.
``sigma_min`` is the smallest singular value of the weighted Jacobian ``J W^{-1/2}``,
i.e. ``sqrt(lambda_min(D))``.

:func:`right_inverse` builds the named one (``"dc"`` with the metric ``R``, or ``"pinv"``) as a
:class:`RightInverse`, factorised once; :func:`pseudoinverse` and :func:`holonomic_dc_inverse`
give the matrices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import LinAlgError
from scipy.linalg.lapack import dpotrf, dpotrs

from ..exceptions import InputError


def cho_factor(A, lower=True, check_finite=True):
    """Lower Cholesky factor of a symmetric positive definite ``A`` by LAPACK ``dpotrf``.

    Same contract as :func:`scipy.linalg.cho_factor` as used here (raises ``ValueError`` on
    non-finite input, :class:`LinAlgError` when ``A`` is not positive definite), without its
    per-call wrapper overhead (docs/systems-notes.md).
    """
    A = np.asarray(A, dtype=float)
    if check_finite and not np.isfinite(A.sum()):
        raise ValueError("array must not contain infs or NaNs")
    c, info = dpotrf(A, lower=1, clean=0)
    if info != 0:
        raise LinAlgError(f"matrix not positive definite (dpotrf info = {info})")
    return c


def cho_solve(c, b):
    """Solve ``A x = b`` with the factor from :func:`cho_factor` (LAPACK ``dpotrs``)."""
    x, info = dpotrs(c, np.asarray(b, dtype=float), lower=1)
    if info != 0:  # pragma: no cover - only on malformed arguments
        raise LinAlgError(f"dpotrs info = {info}")
    return x


INVERSES = ("dc", "pinv")
DEFAULT_COND_LIMIT = 1e12


@dataclass(frozen=True)
class InverseDiagnostics:
    """What the factorizations said about ``J`` (and the weight).

    Attributes:
        D: the dexterity matrix ``J W^-1 J^T`` (``r x r``), before damping.
        condition: its 2-norm condition number (``inf`` when singular).
        sigma_min: smallest singular value of ``J W^{-1/2}`` (``sqrt(lambda_min(D))``).
        singular: ``True`` when a factorization failed or ``condition > cond_limit``.
        damping: the damping ``mu`` given (0 when none); with ``mu > 0`` a singular weight
            is also regularised to ``W + mu^2 I``.
        reason: words for a singular case (``""`` otherwise).
    """

    D: np.ndarray
    condition: float
    sigma_min: float
    singular: bool
    damping: float = 0.0
    reason: str = ""


class RightInverse:
    r"""A right inverse of ``J`` with weight ``W`` (identity for ``"pinv"``), factorised once.

    Args:
        J: Jacobian ``(r, s)``.
        W: symmetric positive definite weight ``(s, s)`` (``R`` or ``M``) or None (identity).
        damping: ``mu >= 0``; with ``mu > 0``, ``D + mu^2 I`` is used (damped variant).
        cond_limit: ``cond(D)`` above which the configuration counts as singular.

    After construction, :attr:`diagnostics` tells whether ``J`` was singular; :meth:`apply`
    and :meth:`matrix` are only meaningful when it is not (or when damping was used).
    """

    def __init__(self, J, W=None, damping: float = 0.0, cond_limit: float = DEFAULT_COND_LIMIT):
        J = np.asarray(J, dtype=float)
        self.J = J
        r, s = J.shape
        self.damping = float(damping)
        self.metric_regularised = False
        reason = ""
        self._W = None
        if W is None:
            X = J.T.copy()  # W^-1 J^T
        else:
            W = np.asarray(W, dtype=float)
            try:
                self._W = cho_factor(W, lower=True, check_finite=True)
                X = cho_solve(self._W, J.T)
            except (LinAlgError, ValueError):
                self._W = None
                X = None
                reason = "singular metric (Cholesky of the weight failed)"
                if self.damping > 0.0 and np.all(np.isfinite(W)):
                    # singularity-robust metric: W + mu^2 I
                    try:
                        self._W = cho_factor(W + self.damping**2 * np.eye(s), lower=True)
                        X = cho_solve(self._W, J.T)
                        self.metric_regularised = True
                    except LinAlgError:
                        self._W = None
                        X = None
        self._X = X
        if X is None:
            D = np.full((r, r), np.nan)
            cond, smin, singular = np.inf, 0.0, True
        else:
            D = J @ X
            D = 0.5 * (D + D.T)
            ev = np.linalg.eigvalsh(D) if np.all(np.isfinite(D)) else np.array([np.nan])
            lmin, lmax = float(ev.min()), float(ev.max())
            if not np.isfinite(lmin) or lmax <= 0.0:
                cond, smin = np.inf, 0.0
            else:
                smin = float(np.sqrt(max(lmin, 0.0)))
                cond = lmax / lmin if lmin > 0.0 else np.inf
            singular = not (cond <= cond_limit)
            if singular:
                reason = f"singular Jacobian (sigma_min = {smin:.3g}, cond(D) = {cond:.3g})"
            if self.metric_regularised:
                singular = True
                reason = "singular metric (regularised to R + mu^2 I)" + (
                    f"; {reason}" if reason else ""
                )
        self._D_fac = None
        if X is not None:
            Dd = D + self.damping**2 * np.eye(r) if self.damping > 0.0 else D
            try:
                self._D_fac = cho_factor(Dd, lower=True, check_finite=True)
            except (LinAlgError, ValueError):
                self._D_fac = None
                singular = True
                reason = (
                    reason or f"singular Jacobian (sigma_min = {smin:.3g}, Cholesky of D failed)"
                )
        usable = self._D_fac is not None and (not singular or self.damping > 0.0)
        self.usable = usable
        self.diagnostics = InverseDiagnostics(
            D=D,
            condition=float(cond),
            sigma_min=float(smin),
            singular=bool(singular),
            damping=self.damping,
            reason=reason,
        )

    def apply(self, w) -> np.ndarray:
        """``J# w``, shape ``(s,)`` (or ``(s, k)`` for ``w`` of shape ``(r, k)``)."""
        return self._X @ cho_solve(self._D_fac, np.asarray(w, dtype=float))

    def matrix(self) -> np.ndarray:
        """The matrix ``J# = W^-1 J^T D^-1``, shape ``(s, r)``."""
        return self._X @ cho_solve(self._D_fac, np.eye(self.J.shape[0]))

    def transpose_apply(self, f) -> np.ndarray:
        """``J#^T f = D^-1 J W^-1 f``, shape ``(r,)``."""
        return cho_solve(self._D_fac, self._X.T @ np.asarray(f, dtype=float))

    def solve_D(self, x) -> np.ndarray:
        """``(D + mu^2 I)^-1 x``."""
        return cho_solve(self._D_fac, np.asarray(x, dtype=float))

    def solve_weight(self, x) -> np.ndarray:
        """``W^-1 x`` (identity weight: ``x``)."""
        return np.asarray(x, dtype=float) if self._W is None else cho_solve(self._W, x)


def right_inverse(
    J, inverse: str = "dc", R=None, damping: float = 0.0, cond_limit: float = DEFAULT_COND_LIMIT
) -> RightInverse:
    """Build the named right inverse: ``"dc"`` (needs the metric ``R``) or ``"pinv"``."""
    if inverse == "dc":
        if R is None:
            raise InputError("right_inverse: inverse 'dc' needs the metric R")
        return RightInverse(J, R, damping=damping, cond_limit=cond_limit)
    if inverse == "pinv":
        return RightInverse(J, None, damping=damping, cond_limit=cond_limit)
    raise InputError(f"right_inverse: inverse: expected one of {list(INVERSES)}, found {inverse!r}")


def pseudoinverse(J, damping: float = 0.0) -> np.ndarray:
    r"""Moore-Penrose right inverse :math:`J^T (J J^T + \mu^2 I)^{-1}` (eq. (24)), ``(s, r)``."""
    return RightInverse(J, None, damping=damping).matrix()


def holonomic_dc_inverse(J, M, damping: float = 0.0) -> np.ndarray:
    r"""Holonomic DC inverse :math:`M^{-1} J^T (J M^{-1} J^T)^{-1}`, eq. (17), ``(n, r)``."""
    return RightInverse(J, M, damping=damping).matrix()
