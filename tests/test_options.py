"""Planner options: an options object and keywords give the same walk, options are validated
once with their field names, unknown keywords and non-options are refused."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from helpers import ball_lam0  # noqa: E402

from nhplan import InputError  # noqa: E402
from nhplan.endogenous import (  # noqa: E402
    plan_motion,
)


# -- the solver's options: one object, checked once -----------------------------------------
def test_plan_options_object_and_keywords_give_the_same_walk(ball_space):
    from nhplan.endogenous import PlanOptions

    goal = [1.0, 0.0, -math.pi / 2]
    by_kw = plan_motion(ball_space, ball_lam0(), goal, mode="adaptive", tol=1e-6)
    opts = PlanOptions(mode="adaptive", tol=1e-6)
    by_obj = plan_motion(ball_space, ball_lam0(), goal, options=opts)
    assert by_kw.converged and by_kw.error < 1e-6
    assert np.array_equal(by_kw.lam, by_obj.lam) and by_kw.iterations == by_obj.iterations
    # keywords replace the fields of the object: a tolerance 100x looser stops earlier
    loose = plan_motion(ball_space, ball_lam0(), goal, options=opts, tol=1e-4)
    assert loose.error < 1e-4 and loose.iterations <= by_obj.iterations
    assert opts.tol == 1e-6  # frozen: the object given is not changed


def test_plan_options_validated_once_with_fields():
    from nhplan import OptionError
    from nhplan.endogenous import PlanOptions

    assert PlanOptions().gamma == 0.02 and PlanOptions().tol == 1e-4
    assert PlanOptions(mode="adaptive", gamma=1.5).gamma == 1.5  # > 1 only refused in fixed
    for kw, name, expected in [
        ({"gamma": 1.5}, "gamma", "a number in (0, 1] in fixed mode"),
        ({"gamma": 0.0, "mode": "adaptive"}, "gamma", "a number > 0"),
        ({"tol": -1.0}, "tol", "a number > 0"),
        ({"tol": math.nan}, "tol", "a finite number > 0"),
        ({"damping": -0.1}, "damping", "a number >= 0"),
        ({"max_iterations": 2.5}, "max_iterations", "an integer >= 0"),
        ({"mode": "newton"}, "mode", "one of ['fixed', 'adaptive']"),
    ]:
        with pytest.raises(OptionError) as info:
            PlanOptions(**kw)
        assert isinstance(info.value, InputError)
        assert (info.value.name, info.value.expected) == (name, expected)
        assert str(info.value).startswith(f"plan_motion: {name}: expected {expected}")


def test_plan_motion_refuses_unknown_keywords_and_non_options(ball_space):
    with pytest.raises(TypeError, match="tolerance"):
        plan_motion(ball_space, ball_lam0(), [1.0, 0.0, 0.0], tolerance=1e-4)
    with pytest.raises(InputError, match="PlanOptions"):
        plan_motion(ball_space, ball_lam0(), [1.0, 0.0, 0.0], options={"tol": 1e-4})
