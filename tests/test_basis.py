"""The trigonometric basis: orthonormal on the grid quadrature (and not when the grid is
too coarse), the coefficient order of the spec, the block-diagonal basis matrix, bad input."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import PIONEER_Q0  # noqa: E402
from reference import Unicycle  # noqa: E402

from nhplan import InputError  # noqa: E402
from nhplan.endogenous import (  # noqa: E402
    EndogenousSpace,
    TrigonometricBasis,
)


# -- basis --------------------------------------------------------------------------------
@pytest.mark.parametrize("harmonics", [0, 1, 3, 4, 7])
@pytest.mark.parametrize("steps", [17, 60, 200])
def test_basis_orthonormal_on_grid_quadrature(harmonics, steps):
    T = 5.0
    space = EndogenousSpace(Unicycle(), PIONEER_Q0, T, TrigonometricBasis(harmonics), steps)
    p = space._p_nodes
    gram = p.T @ (space.weights[:, None] * p)
    assert np.abs(gram - np.eye(2 * harmonics + 1)).max() < 1e-12


def test_basis_quadrature_is_not_exact_when_grid_too_coarse():
    # N = 2H puts sin(H w t) to zero on every node: the Gram matrix loses a unit diagonal.
    H = 4
    space = EndogenousSpace(Unicycle(), PIONEER_Q0, 5.0, TrigonometricBasis(H), steps=2 * H)
    p = space._p_nodes
    gram = p.T @ (space.weights[:, None] * p)
    assert np.abs(gram - np.eye(2 * H + 1)).max() > 0.5


def test_basis_coefficient_order_matches_spec():
    T, H = 5.0, 3
    t = np.array([0.0, 0.3, 1.7, 4.2])
    p = TrigonometricBasis(H).evaluate(t, T)
    w = 2 * math.pi / T
    for row, tt in zip(p, t, strict=True):
        assert row[0] == pytest.approx(1 / math.sqrt(T), abs=1e-15)
        for k in range(1, H + 1):
            assert row[2 * k - 1] == pytest.approx(
                math.sqrt(2 / T) * math.sin(k * w * tt), abs=1e-14
            )
            assert row[2 * k] == pytest.approx(math.sqrt(2 / T) * math.cos(k * w * tt), abs=1e-14)


def test_basis_matrix_is_block_diagonal_and_gives_controls():
    rng = np.random.default_rng(1)
    basis = TrigonometricBasis(2)
    lam = rng.normal(size=10)
    t = np.linspace(0, 3, 7)
    P = basis.matrix(t, 3.0, 2)
    assert P.shape == (7, 2, 10)
    assert np.all(P[:, 0, 5:] == 0) and np.all(P[:, 1, :5] == 0)
    u = np.einsum("kis,s->ki", P, lam)
    assert np.abs(u - basis.controls(basis.evaluate(t, 3.0), lam, 2)).max() < 1e-14


def test_basis_rejects_negative_harmonics():
    with pytest.raises(InputError, match="harmonics"):
        TrigonometricBasis(-1)
    with pytest.raises(InputError, match="harmonics"):
        TrigonometricBasis(1.5)
