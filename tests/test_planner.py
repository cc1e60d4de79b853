"""The motion planner (``plan_motion``): callback, history and record, the stopping rules,
singular controls, divergence and non-finite iterates, and bad input."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import (  # noqa: E402
    BALL_Q0,
    PIONEER_Q0,
    Exploding,  # noqa: E402
    ball_lam0,
    pioneer_lam0,
)
from reference import Ball  # noqa: E402

from nhplan import InputError  # noqa: E402
from nhplan.endogenous import (  # noqa: E402
    EndogenousSpace,
    TrigonometricBasis,
    plan_motion,
)


# -- planner behaviour --------------------------------------------------------------------
def test_plan_callback_history_and_record(pioneer_space):
    seen = []
    goal = pioneer_space.endpoint(pioneer_lam0()) + np.array([0.1, -0.1, 0.2])
    res = plan_motion(
        pioneer_space,
        pioneer_lam0(),
        goal,
        gamma=0.5,
        record_lam=True,
        callback=lambda i, e: seen.append((i, e)),
    )
    assert res.converged and res.reason == "converged" and res.error < 1e-4
    assert [i for i, _ in seen] == list(range(1, res.iterations + 1))
    assert np.allclose([e for _, e in seen], res.error_history[1:])
    assert res.lam_history.shape == (res.iterations + 1, 18)
    assert np.abs(pioneer_space.endpoint(res.lam) - goal).max() < 1e-4
    assert res.jacobian_evaluations == res.iterations + 1
    # with gamma = 0.5 the error halves per step, up to the non-linearity
    ratios = res.error_history[1:] / res.error_history[:-1]
    assert np.all(ratios < 0.6)
    assert np.abs(res.trajectory.q - pioneer_space.rollout(res.lam).q).max() == 0


def test_plan_stops_on_max_iterations_and_time_limit(ball_space):
    goal = [1.0, 0.0, -math.pi / 2]
    res = plan_motion(ball_space, ball_lam0(), goal, max_iterations=3)
    assert not res.converged and res.iterations == 3 and "max_iterations" in res.reason
    assert len(res.error_history) == 4 and np.all(np.isfinite(res.error_history))
    res = plan_motion(ball_space, ball_lam0(), goal, time_limit_s=1e-9)
    assert not res.converged and "time limit" in res.reason and res.iterations <= 1


def test_plan_zero_controls_singular_stops_or_damps(pioneer_space):
    goal = [1.5, 0.3, 1.0]
    res = plan_motion(pioneer_space, np.zeros(18), goal)
    assert not res.converged and "singular Jacobian" in res.reason and "sigma_min" in res.reason
    assert res.iterations == 0 and np.all(np.isfinite(res.lam))
    res = plan_motion(
        pioneer_space, np.zeros(18), goal, damping=1e-2, gamma=0.5, mode="fixed", max_iterations=200
    )
    assert res.damping[0] == 1e-2 and np.all(np.isfinite(res.condition_history))
    assert np.all(np.isfinite(res.error_history)) and np.all(np.isfinite(res.lam))
    assert res.converged


class _WrongJacobian(Ball):
    """A ball whose reported output Jacobian has the wrong sign: the iteration walks uphill."""

    def C(self, q):
        return -super().C(q)


def test_plan_divergence_and_non_finite_are_reported():
    space = EndogenousSpace(_WrongJacobian(), BALL_Q0, 5.0, TrigonometricBasis(3), 50)
    res = plan_motion(
        space,
        ball_lam0(),
        [1.0, 0.0, -math.pi / 2],
        gamma=0.5,
        divergence_factor=3.0,
        max_iterations=200,
    )
    assert not res.converged and res.reason.startswith("diverged")
    assert np.all(np.isfinite(res.lam)) and np.isfinite(res.error)
    space = EndogenousSpace(Exploding(), PIONEER_Q0, 5.0, TrigonometricBasis(1), 50)
    lam = np.zeros(6)
    lam[0], lam[3] = 0.1, 0.01
    res = plan_motion(space, lam, [3.0, 1.0, 0.5], gamma=1.0, max_iterations=50)
    assert not res.converged and "non-finite" in res.reason
    assert np.all(np.isfinite(res.lam)) and np.all(np.isfinite(res.trajectory.q))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(goal=[1.0, 0.0]), "goal"),
        (dict(goal=[1.0, np.nan, 0.0]), "goal"),
        (dict(inverse="transpose"), "inverse"),
        (dict(mode="newton"), "mode"),
        (dict(gamma=0.0), "gamma"),
        (dict(gamma=1.5), "gamma"),
        (dict(tol=-1.0), "tol"),
        (dict(max_iterations=-1), "max_iterations"),
        (dict(damping=-0.1), "damping"),
        (dict(time_limit_s=0.0), "time_limit_s"),
        (dict(lam0=np.ones(13)), "lam0"),
        (dict(lam0=np.full(14, np.inf)), "lam0"),
    ],
)
def test_plan_rejects_bad_input(ball_space, kwargs, match):
    args = dict(lam0=ball_lam0(), goal=[1.0, 0.0, -math.pi / 2])
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        plan_motion(ball_space, **args)


def test_ball_on_the_pole_singular_metric_stops_or_damps():
    # q4 = 0 and u2 = 0: the ball stays on the north pole, F = diag(0, .) and R is singular
    space = EndogenousSpace(Ball(), [0, 0, 0, 0, 0], 5.0, TrigonometricBasis(3), 200)
    lam = np.zeros(14)
    lam[0] = 1.0
    goal = [1.0, 0.0, -math.pi / 2]
    assert np.abs(space.rollout(lam).q[:, 3]).max() == 0.0
    res = plan_motion(space, lam, goal, inverse="dc")
    assert not res.converged and "singular metric" in res.reason and res.iterations == 0
    res = plan_motion(space, lam, goal, inverse="pinv")  # R unused, but J loses rank too
    assert not res.converged and "singular Jacobian" in res.reason
    for inverse in ("dc", "pinv"):
        res = plan_motion(space, lam, goal, inverse=inverse, mode="adaptive", damping=1e-3)
        assert res.converged and res.error < 1e-4 and res.damping[0] == 1e-3
        assert np.all(np.isfinite(res.lam)) and np.all(np.isfinite(res.condition_history))
