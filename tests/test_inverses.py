"""The Jacobian inverses: the DC inverse is a right inverse that annihilates internal forces,
the holonomic DC inverse (eq. 17), the damped inverse and its diagnostics."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import ball_lam0, pioneer_lam0  # noqa: E402
from reference import Planar3R  # noqa: E402

from nhplan import InputError  # noqa: E402
from nhplan.endogenous import (  # noqa: E402
    right_inverse,
)
from nhplan.endogenous.inverses import holonomic_dc_inverse, pseudoinverse  # noqa: E402


# -- inverses -----------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_dc_is_right_inverse_and_annihilates_internal_forces(which, ball_space, pioneer_space):
    space = ball_space if which == "ball" else pioneer_space
    lam = ball_lam0() if which == "ball" else pioneer_lam0()
    ev = space.evaluate(lam, metric=True)
    J, R = ev.J, ev.R
    Rinv_JT = np.linalg.solve(R, np.eye(space.s))
    results = {}
    for name in ("dc", "pinv"):
        inv = right_inverse(J, name, R)
        assert not inv.diagnostics.singular
        Jsharp = inv.matrix()
        assert np.abs(J @ Jsharp - np.eye(space.r)).max() < 1e-10
        leak = J @ Rinv_JT @ (np.eye(space.s) - J.T @ Jsharp.T)
        results[name] = np.abs(leak).max() / np.abs(J @ Rinv_JT).max()
        v = inv.apply(np.array([1.0, -2.0, 0.5]))
        assert np.abs(v - Jsharp @ [1.0, -2.0, 0.5]).max() < 1e-12
    assert results["dc"] < 1e-10
    assert results["pinv"] > 1e-3
    # the DC inverse is the R-weighted minimum-norm solution (eq. 43's optimisation)
    w = np.array([0.3, -0.1, 0.2])
    v_dc = right_inverse(J, "dc", R).apply(w)
    null = np.linalg.svd(J)[2][space.r :].T
    rng = np.random.default_rng(5)
    for _ in range(5):
        other = v_dc + null @ rng.normal(size=null.shape[1])
        assert other @ R @ other > v_dc @ R @ v_dc
    assert np.abs(right_inverse(J, "pinv").matrix() - np.linalg.pinv(J)).max() < 1e-10


def test_holonomic_dc_inverse_eq17():
    arm = Planar3R()
    q = np.array([0.2, 1.0, -0.4])
    J, M = arm.J(q), arm.M(q)
    Jdc = holonomic_dc_inverse(J, M)
    Minv = np.linalg.inv(M)
    expected = Minv @ J.T @ np.linalg.inv(J @ Minv @ J.T)
    assert np.abs(Jdc - expected).max() < 1e-12
    assert np.abs(J @ Minv @ (np.eye(3) - J.T @ Jdc.T)).max() < 1e-12
    Jp = pseudoinverse(J)
    assert np.abs(J @ Minv @ (np.eye(3) - J.T @ Jp.T)).max() > 1e-2


def test_damped_inverse_and_diagnostics():
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1e-9, 0.0]])
    inv = right_inverse(J, "pinv")
    assert inv.diagnostics.singular and "singular Jacobian" in inv.diagnostics.reason
    assert inv.diagnostics.sigma_min == pytest.approx(1e-9, rel=1e-6)
    damped = right_inverse(J, "pinv", damping=1e-3)
    v = damped.apply(np.array([1.0, 1.0]))
    assert np.all(np.isfinite(v)) and np.abs(v).max() < 1e3
    assert damped.diagnostics.damping == 1e-3
    good = right_inverse(np.array([[2.0, 0.0], [0.0, 1.0]]), "dc", np.diag([1.0, 4.0]))
    assert good.diagnostics.condition == pytest.approx(16.0)  # D = diag(4, 1/4)
    sing_R = right_inverse(np.eye(2), "dc", np.diag([1.0, -1.0]))
    assert sing_R.diagnostics.singular and not sing_R.usable
    with pytest.raises(InputError):
        right_inverse(J, "dc")
    with pytest.raises(InputError, match="inverse"):
        right_inverse(J, "transpose")
