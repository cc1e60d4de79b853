"""The endpoint map of the endogenous space: the fast rollout and metric against the slow
reference of ``tests/reference.py``, the Jacobian and the per-node sensitivities against finite
differences, and bad input to the space."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import (  # noqa: E402
    BALL_Q0,
    PIONEER_Q0,
    ball_lam0,
    endpoint_central_differences,
    pioneer_lam0,
)
from reference import Ball, Unicycle, slow_metric, slow_rollout  # noqa: E402

from nhplan import InputError, NhplanError  # noqa: E402
from nhplan.endogenous import (  # noqa: E402
    EndogenousSpace,
    TrigonometricBasis,
    plan_motion,
)


# -- rollout, metric, Jacobian ------------------------------------------------------------
@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_fast_rollout_agrees_with_slow_reference(which, ball_space, pioneer_space):
    space = ball_space if which == "ball" else pioneer_space
    H = space.basis.harmonics
    rng = np.random.default_rng(2)
    for lam in (ball_lam0() if which == "ball" else pioneer_lam0(), rng.normal(size=space.s)):
        Q_ref = slow_rollout(space.system, space.q0, space.horizon, H, space.steps, lam)
        ev = space.evaluate(lam, jacobian=True, metric=True)
        assert np.abs(ev.q - Q_ref).max() < 1e-12
        assert np.abs(space.rollout(lam).q - Q_ref).max() < 1e-12
        assert np.abs(ev.y - space.system.k(Q_ref[-1])).max() < 1e-12


@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_metric_matches_direct_slow_quadrature(which, ball_space, pioneer_space):
    space = ball_space if which == "ball" else pioneer_space
    lam = ball_lam0() if which == "ball" else pioneer_lam0()
    ev = space.evaluate(lam, jacobian=False, metric=True)
    R_ref = slow_metric(space.system, ev.q, space.horizon, space.basis.harmonics)
    assert np.abs(ev.R - R_ref).max() < 1e-12 * max(1.0, np.abs(R_ref).max())
    assert np.allclose(ev.R, ev.R.T, atol=0)
    assert np.linalg.eigvalsh(ev.R).min() > 0


def test_metric_of_constant_inertia_is_exactly_blockdiagonal(pioneer_space):
    R = pioneer_space.metric(pioneer_lam0())
    expected = np.diag([8.67] * 9 + [0.256] * 9)
    assert np.abs(R - expected).max() < 1e-12


def test_ball_metric_depends_on_lambda(ball_space):
    R0 = ball_space.metric(ball_lam0())
    R1 = ball_space.metric(ball_lam0() + 0.5)
    assert np.abs(R1 - R0).max() > 1e-4


@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_jacobian_matches_central_differences(which, ball_space, pioneer_space):
    space = ball_space if which == "ball" else pioneer_space
    rng = np.random.default_rng(3)
    lams = [ball_lam0() if which == "ball" else pioneer_lam0(), 0.5 * rng.normal(size=space.s)]
    for lam in lams:
        y, J = space.jacobian(lam)
        J_fd = endpoint_central_differences(space, lam, 1e-6)
        rel = np.abs(J - J_fd).max() / np.abs(J).max()
        assert rel < 1e-6, rel
        assert np.abs(y - space.endpoint(lam)).max() == 0.0


def test_exact_discrete_jacobian_even_on_a_coarse_grid():
    # With 7 RK4 steps the discrete map is far from the continuous one, but J is its derivative.
    space = EndogenousSpace(Ball(), BALL_Q0, 5.0, TrigonometricBasis(3), steps=7)
    lam = ball_lam0()
    _, J = space.jacobian(lam)
    J_fd = endpoint_central_differences(space, lam, 1e-6)
    assert np.abs(J - J_fd).max() / np.abs(J).max() < 1e-7


def test_sensitivities_on_every_node_match_finite_differences(ball_space):
    lam = ball_lam0()
    ev = ball_space.evaluate(lam, sensitivities=True)
    assert ev.S.shape == (201, 5, 14)
    assert np.abs(ev.S[-1][[0, 1, 4]] - ev.J).max() < 1e-14
    eps = 1e-6
    d = np.zeros(14)
    d[3] = eps
    dq = (ball_space.rollout(lam + d).q - ball_space.rollout(lam - d).q) / (2 * eps)
    assert np.abs(ev.S[:, :, 3] - dq).max() < 1e-7


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(q0=[0.0, 0.0]), "q0"),
        (dict(q0=[0.0, np.nan, 0.0]), "q0"),
        (dict(horizon=0.0), "horizon"),
        (dict(horizon=-1.0), "horizon"),
        (dict(horizon="long"), "horizon"),
        (dict(steps=0), "steps"),
        (dict(steps=2.5), "steps"),
        (dict(basis="trig"), "basis"),
    ],
)
def test_space_rejects_bad_input(kwargs, match):
    args = dict(q0=PIONEER_Q0, horizon=5.0, basis=TrigonometricBasis(2), steps=20)
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        EndogenousSpace(Unicycle(), **args)


def test_space_rejects_bad_lambda(pioneer_space):
    for bad in (np.ones(17), np.full(18, np.nan), "abc", np.ones((18, 1))):
        with pytest.raises(NhplanError):
            pioneer_space.endpoint(bad)


def test_non_finite_start_is_a_rollout_error_naming_lam0(ball_space):
    from nhplan import RolloutError

    lam = ball_lam0()
    lam[0] = 1e300  # finite coefficients whose rollout overflows
    with pytest.raises(RolloutError) as info, np.errstate(all="ignore"):
        plan_motion(ball_space, lam, [1.0, 0.0, 0.0])
    assert info.value.argument == "lam0" and isinstance(info.value, InputError)
