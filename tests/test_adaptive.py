"""The planner's adaptive mode: a trust region and the rejection of non-finite, singular or
worse trial points (the car parks with DC), the ball still within 15 Jacobians, bad trust
arguments."""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import CONFIGS

sys.path.insert(0, str(Path(__file__).resolve().parent))
from helpers import (  # noqa: E402
    PIONEER_Q0,
    Exploding,  # noqa: E402
    all_finite,
    space_of,
)
from reference import Unicycle  # noqa: E402

import nhplan  # noqa: E402
from nhplan.config import load_run  # noqa: E402
from nhplan.run import build_space, load_system_for  # noqa: E402


def config_space(stem: str, **changes):
    cfg = load_run(CONFIGS / f"{stem}.yaml")
    cfg = dataclasses.replace(cfg, **changes)
    return cfg, build_space(cfg, load_system_for(cfg))


# -- item 2: the adaptive line search ----------------------------------------------------------
def test_car_parks_with_dc_in_adaptive_mode():
    """The first DC Newton step is ~146 ||lam0|| and drives the steering through pi/2; the trust
    region and the rejection of non-finite / singular / worse trial points keep the walk in
    |delta| < pi/2 (it used to stop with cond(D) = 1.9e12)."""
    cfg, space = config_space("car_parallel_park", steps=60)
    lam0, goal = np.array(cfg.lambda0), np.array(cfg.task.goal)
    for inverse in ("dc", "pinv"):
        res = nhplan.plan_motion(
            space,
            lam0,
            goal,
            inverse=inverse,
            mode="adaptive",
            tol=1e-4,
            max_iterations=300,
            record_lam=True,
            max_steps=3200,
        )  # fmt: skip  (60 steps do not resolve DC's)
        assert res.converged and res.error < 1e-4, res.reason
        assert all_finite(res)
        assert np.abs(res.trajectory.q[:, 3]).max() < math.pi / 2
        assert res.condition_history.max() < 1e12  # no accepted iterate was singular
        # every accepted step lowered the error (Armijo), on each grid: the error rises only
        # where the walk moved on to a doubled grid (the same lambda, its finer endpoint)
        doublings = round(math.log2(res.integration.steps / 60))
        assert np.sum(np.diff(res.error_history) >= 0) <= doublings
        # and stayed inside the trust region, which starts at max(1, ||lam0||) = 1
        steps = np.linalg.norm(np.diff(res.lam_history, axis=0), axis=1)
        assert steps[0] <= 1.0 + 1e-12
    # without the trust region (radius 1e9: plain Newton + backtracking) the trial points
    # outside the steering's domain are rejected as non-finite: it converges too, in more trials
    plain = nhplan.plan_motion(space, lam0, goal, inverse="dc", mode="adaptive",
                               max_iterations=300, trust_radius=1e9, max_steps=3200)  # fmt: skip
    assert plain.converged and all_finite(plain)
    assert np.abs(plain.trajectory.q[:, 3]).max() < math.pi / 2


def test_ball_adaptive_still_takes_at_most_15_jacobians():
    cfg, space = config_space("ball_planning")
    for inverse, most in (("dc", 15), ("pinv", 15)):
        res = nhplan.plan_motion(space, cfg.lambda0, cfg.task.goal, inverse=inverse,
                                 mode="adaptive", tol=1e-4)  # fmt: skip
        assert res.converged and res.error < 1e-4
        assert res.jacobian_evaluations <= most, (inverse, res.jacobian_evaluations)


def test_adaptive_rejects_non_finite_trial_points():
    space = nhplan.EndogenousSpace(Exploding(), PIONEER_Q0, 5.0, nhplan.TrigonometricBasis(1), 50)
    lam = np.zeros(6)
    lam[0], lam[3] = 0.1, 0.01
    # a goal inside the finite region, far enough that the first Newton step overshoots
    res = nhplan.plan_motion(space, lam, [1.25, 0.6, 1.2], mode="adaptive", trust_radius=100.0,
                             max_iterations=100, record_lam=True)  # fmt: skip
    assert all_finite(res)
    assert res.converged and res.error < 1e-4
    assert np.abs(res.trajectory.q[:, 0]).max() <= 1.3
    # a goal beyond it cannot be reached: the run stops with the reason, finite
    res = nhplan.plan_motion(space, lam, [3.0, 1.0, 0.5], mode="adaptive", max_iterations=100)
    assert not res.converged and all_finite(res)
    assert "line search failed" in res.reason and "non-finite rollout" in res.reason


def test_adaptive_bad_trust_arguments():
    space = space_of(Unicycle(), PIONEER_Q0, harmonics=1, steps=20)
    for kw in ({"trust_radius": 0.0}, {"trust_radius": math.nan}, {"min_alpha": -1.0}):
        with pytest.raises(nhplan.InputError, match=next(iter(kw))):
            nhplan.plan_motion(space, np.ones(6), [1, 0, 0], mode="adaptive", **kw)
