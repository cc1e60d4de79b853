r"""Control bases: ``u(t) = P(t) lambda``, ``int_0^T P^T P dt = I_s`` (paper eq. after (43)).

A basis describes the functions of *one* input (``s_per_input`` of them); the matrix
:math:`P(t)` of the paper is block-diagonal over the ``m`` inputs, input 1 first, so that
:math:`\lambda` is ``m`` consecutive blocks of ``s_per_input`` coefficients and
:math:`s = m \cdot s_{per\,input}`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..exceptions import InputError


class Basis(ABC):
    """Functions of one input on ``[0, T]``, orthonormal in :math:`L^2[0, T]`.

    Subclasses define :attr:`s_per_input` and :meth:`evaluate`; :meth:`matrix` builds the
    block-diagonal ``P(t)`` of the paper from them.
    """

    name: str = ""

    @property
    @abstractmethod
    def s_per_input(self) -> int:
        """Number of coefficients per control input."""

    @abstractmethod
    def evaluate(self, t: np.ndarray, horizon: float) -> np.ndarray:
        """Basis functions at times ``t`` [s], shape ``(len(t), s_per_input)``."""

    def derivative(self, t: np.ndarray, horizon: float) -> np.ndarray:
        """Time derivatives of the basis functions at times ``t`` [s], ``(len(t), s_per_input)``
        [1/s per function]: ``u'(t) = P'(t) lambda``.

        Raises:
            NotImplementedError: a basis without a derivative.
        """
        raise NotImplementedError(f"{type(self).__name__}: no time derivative")

    def size(self, m: int) -> int:
        """Dimension ``s`` of the coefficient vector for ``m`` inputs."""
        return m * self.s_per_input

    def matrix(self, t: np.ndarray, horizon: float, m: int) -> np.ndarray:
        r"""The paper's :math:`P(t)` at times ``t``: shape ``(len(t), m, s)``, block-diagonal.

        ``P[k, i, i*sp:(i+1)*sp] = evaluate(t)[k]`` and zero elsewhere, ``sp = s_per_input``.
        """
        p = self.evaluate(np.atleast_1d(np.asarray(t, dtype=float)), horizon)
        sp = self.s_per_input
        P = np.zeros((p.shape[0], m, m * sp))
        for i in range(m):
            P[:, i, i * sp : (i + 1) * sp] = p
        return P

    def controls(self, p: np.ndarray, lam: np.ndarray, m: int) -> np.ndarray:
        r"""Controls :math:`u = P \lambda` from precomputed ``p = evaluate(t)``: ``(len(t), m)``."""
        return p @ np.asarray(lam, dtype=float).reshape(m, self.s_per_input).T


class TrigonometricBasis(Basis):
    r"""Orthonormal trigonometric basis with ``H`` harmonics.

    The coefficients of one input are, in this order,

    .. math:: \frac{1}{\sqrt T},\;
              \sqrt{\tfrac 2T}\sin(\omega t),\; \sqrt{\tfrac 2T}\cos(\omega t),\;\dots,\;
              \sqrt{\tfrac 2T}\sin(H\omega t),\; \sqrt{\tfrac 2T}\cos(H\omega t),
              \qquad \omega = 2\pi / T,

    so ``s_per_input = 2H + 1``. Orthonormal on :math:`[0, T]`; the trapezoid rule on a
    uniform grid of ``N`` intervals integrates their products exactly when ``N > 2H``.

    Args:
        harmonics: number of harmonics ``H >= 0`` (``H = 0`` gives constant controls).
    """

    name = "trigonometric"

    def __init__(self, harmonics: int):
        if isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)):
            raise InputError(
                f"TrigonometricBasis: harmonics: expected an integer >= 0, found {harmonics!r}"
            )
        if harmonics < 0:
            raise InputError(
                f"TrigonometricBasis: harmonics: expected an integer >= 0, found {harmonics}"
            )
        self.harmonics = int(harmonics)

    @property
    def s_per_input(self) -> int:
        return 2 * self.harmonics + 1

    def evaluate(self, t: np.ndarray, horizon: float) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        T = float(horizon)
        out = np.empty((t.shape[0], self.s_per_input))
        out[:, 0] = 1.0 / np.sqrt(T)
        if self.harmonics:
            w = 2.0 * np.pi / T
            kwt = np.outer(t, w * np.arange(1, self.harmonics + 1))
            c = np.sqrt(2.0 / T)
            out[:, 1::2] = c * np.sin(kwt)
            out[:, 2::2] = c * np.cos(kwt)
        return out

    def derivative(self, t: np.ndarray, horizon: float) -> np.ndarray:
        r"""Closed form: :math:`\tfrac{d}{dt}\sin(k\omega t) = k\omega\cos(k\omega t)`,
        :math:`\tfrac{d}{dt}\cos(k\omega t) = -k\omega\sin(k\omega t)`, the constant's 0."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        T = float(horizon)
        out = np.zeros((t.shape[0], self.s_per_input))
        if self.harmonics:
            kw = (2.0 * np.pi / T) * np.arange(1, self.harmonics + 1)
            kwt = np.outer(t, kw)
            c = np.sqrt(2.0 / T) * kw[None, :]
            out[:, 1::2] = c * np.cos(kwt)
            out[:, 2::2] = -c * np.sin(kwt)
        return out

    def derivative_bound(self, lam, m: int, horizon: float, order: int) -> np.ndarray:
        r"""A bound of :math:`\max_t |u_j^{(order)}(t)|` per control ``j`` over ``[0, T]``:
        :math:`\sqrt{2/T} \sum_k (k\omega)^{order} (|a_k| + |b_k|)` (``order >= 1``), since
        :math:`|a \sin x + b \cos x| \le |a| + |b|`."""
        L = np.asarray(lam, dtype=float).reshape(m, self.s_per_input)
        if not self.harmonics:
            return np.zeros(m)
        kw = (2.0 * np.pi / float(horizon)) * np.arange(1, self.harmonics + 1)
        amp = np.abs(L[:, 1::2]) + np.abs(L[:, 2::2])
        return np.sqrt(2.0 / float(horizon)) * (amp @ kw**order)

    def __repr__(self) -> str:
        return f"TrigonometricBasis(harmonics={self.harmonics})"


class RestBasis(Basis):
    r"""The functions of ``base`` that vanish at ``t = 0`` and ``t = T``: rest to rest.

    ``p_rest(t) = N^T p(t)`` with ``N`` (``sp x k``) an orthonormal basis of the null space of
    ``[p(0); p(T)]`` (from an SVD; for the trigonometric basis ``p(0) = p(T)``, so
    ``k = sp - 1 = 2H``). Every control ``u = P_rest(t) mu`` is then zero at both ends by
    construction, and the functions stay orthonormal on :math:`[0, T]`:
    :math:`\int N^T p p^T N\,dt = N^T N = I_k`, so the metric and the inverses hold unchanged.
    ``N`` is computed on ``T = 1``; it is the same for every horizon when the directions of
    ``p(0)`` and ``p(T)`` do not depend on ``T`` (true for the trigonometric basis, whose
    values there are :math:`T^{-1/2} (1, 0, \sqrt 2, 0, \sqrt 2, \dots)`).

    A coefficient vector ``mu`` (``m k`` numbers) is ``lam = N mu`` per input in the full basis
    (:meth:`expand`); :meth:`reduce` gives ``N^T lam``, so ``expand(reduce(lam))`` is the
    projection ``N N^T lam`` onto the controls at rest at both ends.

    Args:
        base: the basis restricted (a :class:`TrigonometricBasis` with ``H >= 1``).

    Raises:
        InputError: when no function of ``base`` vanishes at both ends (``H = 0``).
    """

    name = "rest"

    def __init__(self, base: Basis):
        if not isinstance(base, Basis):
            raise InputError(f"RestBasis: base: expected a Basis, found {type(base).__name__}")
        ends = base.evaluate(np.array([0.0, 1.0]), 1.0)  # p(0), p(T) on T = 1
        _, sv, vt = np.linalg.svd(ends, full_matrices=True)
        rank = int(np.sum(sv > sv[0] * 1e-12 * ends.shape[1])) if sv.size and sv[0] > 0 else 0
        null = vt[rank:].T
        if null.shape[1] == 0:
            raise InputError(
                f"RestBasis: base: expected a basis with functions vanishing at t = 0 and "
                f"t = T, found {base!r} (every function is constant; use harmonics >= 1)"
            )
        self.base = base
        self.null = np.ascontiguousarray(null)

    @property
    def s_per_input(self) -> int:
        return int(self.null.shape[1])

    def evaluate(self, t: np.ndarray, horizon: float) -> np.ndarray:
        return self.base.evaluate(t, horizon) @ self.null

    def derivative(self, t: np.ndarray, horizon: float) -> np.ndarray:
        """Time derivatives of the functions at ``t`` [1/s]: ``N^T p'(t)``."""
        return self.base.derivative(t, horizon) @ self.null

    def derivative_bound(self, lam, m: int, horizon: float, order: int) -> np.ndarray:
        """The bound of the full basis' controls (:meth:`TrigonometricBasis.derivative_bound`)."""
        return self.base.derivative_bound(self.expand(lam, m), m, horizon, order)

    def expand(self, mu, m: int) -> np.ndarray:
        """The coefficients ``N mu`` (per input) in the full basis, ``(m sp,)``."""
        return (np.asarray(mu, dtype=float).reshape(m, -1) @ self.null.T).reshape(-1)

    def reduce(self, lam, m: int) -> np.ndarray:
        """The coefficients ``N^T lam`` (per input) of the full-basis ``lam``, ``(m k,)``."""
        return (np.asarray(lam, dtype=float).reshape(m, -1) @ self.null).reshape(-1)

    def __repr__(self) -> str:
        return f"RestBasis({self.base!r})"
