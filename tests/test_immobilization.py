"""Immobilization: the directional derivatives of J and of the error against finite
differences, and ``immobilize`` dispatching to the endogenous and holonomic functions."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import ball_lam0, pioneer_lam0  # noqa: E402
from reference import Unicycle  # noqa: E402

from nhplan import InputError  # noqa: E402
from nhplan.endogenous.immobilization import directional_derivatives  # noqa: E402


@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_directional_derivatives_of_J_and_R_error_measured(which, ball_space, pioneer_space):
    """J' and R' along v by central differences (fd_step 1e-5): compared with a Richardson
    extrapolation of wider central differences (error O(delta^4) ~ 1e-11)."""
    space = ball_space if which == "ball" else pioneer_space
    lam = ball_lam0() if which == "ball" else pioneer_lam0()
    v = np.random.default_rng(4).normal(size=space.s)
    scale = max(1.0, np.linalg.norm(lam))
    Ja, Ra = directional_derivatives(space, lam, v, 2e-3 / scale)
    Jb, Rb = directional_derivatives(space, lam, v, 1e-3 / scale)
    J_ref, R_ref = (4 * Jb - Ja) / 3, (4 * Rb - Ra) / 3
    J1, R1 = directional_derivatives(space, lam, v)  # the step immobilize uses
    J_err = np.abs(J1 - J_ref).max() / np.abs(J_ref).max()
    assert J_err < 1e-8, J_err
    # second order: ten times the step, about a hundred times the error
    J2, _ = directional_derivatives(space, lam, v, 1e-4)
    J3, _ = directional_derivatives(space, lam, v, 1e-3)
    e2 = np.abs(J2 - J_ref).max()
    e3 = np.abs(J3 - J_ref).max()
    assert 50 < e3 / e2 < 200
    if which == "ball":
        R_err = np.abs(R1 - R_ref).max() / np.abs(R_ref).max()
        assert R_err < 1e-8, R_err
    else:  # constant F: R' = 0 up to rounding
        assert np.abs(R1).max() < 1e-6
    zJ, zR = directional_derivatives(space, lam, np.zeros(space.s))
    assert not zJ.any() and not zR.any()


def test_immobilize_dispatches_to_the_endogenous_and_holonomic_functions(pioneer_space):
    import nhplan
    from nhplan.endogenous import ImmobilizeOptions, immobilize_endogenous

    f0 = np.zeros(18)
    f0[1] = 0.3
    kw = dict(theta_end=0.2, samples=5, rtol=1e-8, atol=1e-10)
    a = nhplan.immobilize(pioneer_space, pioneer_lam0(), f0, **kw)
    b = immobilize_endogenous(pioneer_space, pioneer_lam0(), f0, options=ImmobilizeOptions(**kw))
    assert np.array_equal(a.lam, b.lam) and a.completed and a.max_drift < 1e-8
    arm = nhplan.load_system(
        Path(__file__).parent.parent / "urdf" / "planar_3r.urdf", kind="manipulator", frame="ee"
    )
    q0, f = [0.0, math.pi / 3, 0.0], [0.0, 0.0981, 0.0]
    h1 = nhplan.immobilize(arm, q0, f, duration=0.5, samples=5)
    h2 = nhplan.immobilize_holonomic(arm, q0, f, options=ImmobilizeOptions(duration=0.5, samples=5))
    assert np.array_equal(h1.lam, h2.lam) and h1.theta[-1] == 0.5 and h1.max_drift < 1e-6
    with pytest.raises(InputError, match="duration"):
        nhplan.immobilize_holonomic(arm, q0, f)
    with pytest.raises(InputError, match="EndogenousSpace or a holonomic system"):
        nhplan.immobilize(Unicycle(), [0.0, 0.0, 0.0], f)
