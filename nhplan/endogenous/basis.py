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

    def __repr__(self) -> str:
        return f"TrigonometricBasis(harmonics={self.harmonics})"
