"""The compiled fixed iteration (nhplan.endogenous.fixed_compiled) against the Python loop of
plan_motion (the reference, ``fixed_compiled=False``): the same iterates to 1e-10, the same
stop reasons and the same histories that PlanResult reports."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import nhplan
from nhplan.endogenous.fixed_compiled import CHUNK, covers
from nhplan.exceptions import RolloutError
from nhplan.systems import kernels

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not importable")

ROOT = Path(__file__).resolve().parents[1]
PI = np.pi


@pytest.fixture(scope="module")
def ball():
    system = nhplan.load_system(ROOT / "urdf/rolling_ball.urdf", kind="rolling_ball")
    space = nhplan.EndogenousSpace(
        system, [0, 0, 0, PI / 4, PI / 2], 5.0, nhplan.TrigonometricBasis(3), steps=200
    )
    lam0 = np.zeros(space.s)
    lam0[0], lam0[space.s // 2] = 5.0, 0.1
    return space, lam0, np.array([1.0, 0.0, -PI / 2])


@pytest.fixture(scope="module")
def pioneer():
    system = nhplan.load_system(ROOT / "urdf/pioneer2dx.urdf", kind="differential_drive")
    space = nhplan.EndogenousSpace(system, [0, 0, 0], 5.0, nhplan.TrigonometricBasis(2), steps=200)
    lam0 = np.zeros(space.s)
    lam0[0], lam0[space.s // 2 + 1] = 0.2, 0.1
    return space, lam0, np.array([1.0, 1.0, PI / 2])


@pytest.fixture(scope="module")
def car():
    system = nhplan.load_system(ROOT / "urdf/car.urdf", kind="car")
    space = nhplan.EndogenousSpace(system, [0, 0, 0, 0], 8.0, nhplan.TrigonometricBasis(3), 200)
    lam0 = np.zeros(space.s)
    lam0[0], lam0[7] = 0.1, 0.1
    return space, lam0, np.array([0.0, 0.5, 0.0])


def both(space, lam0, goal, **kw):
    """(compiled, Python) results of the same fixed-mode plan."""
    kw = {"mode": "fixed", "record_lam": True, **kw}
    fast = nhplan.plan_motion(space, lam0, goal, **kw)
    ref = nhplan.plan_motion(space, lam0, goal, fixed_compiled=False, **kw)
    return fast, ref


def assert_same(fast, ref, tol=1e-10):
    assert fast.reason == ref.reason
    assert fast.converged == ref.converged
    assert fast.iterations == ref.iterations
    assert fast.jacobian_evaluations == ref.jacobian_evaluations
    assert fast.lam_history.shape == ref.lam_history.shape
    np.testing.assert_allclose(fast.lam_history, ref.lam_history, rtol=0, atol=tol)
    np.testing.assert_allclose(fast.lam, ref.lam, rtol=0, atol=tol)
    np.testing.assert_allclose(fast.error_history, ref.error_history, rtol=0, atol=tol)
    assert fast.error == pytest.approx(ref.error, abs=tol)
    np.testing.assert_allclose(fast.y, ref.y, rtol=0, atol=tol)
    assert fast.condition_history.shape == ref.condition_history.shape
    np.testing.assert_allclose(fast.condition_history, ref.condition_history, rtol=tol)
    np.testing.assert_array_equal(fast.damping, ref.damping)
    np.testing.assert_allclose(fast.trajectory.q, ref.trajectory.q, rtol=0, atol=tol)
    np.testing.assert_allclose(fast.trajectory.u, ref.trajectory.u, rtol=0, atol=tol)


@pytest.mark.parametrize("case", ["ball", "pioneer"])
@pytest.mark.parametrize("inverse", ["dc", "pinv"])
def test_same_iterates_as_the_python_loop(case, inverse, request):
    space, lam0, goal = request.getfixturevalue(case)
    assert covers(space, nhplan.PlanOptions(inverse=inverse))  # the compiled loop is taken
    fast, ref = both(space, lam0, goal, inverse=inverse, gamma=0.02, tol=1e-4)
    assert ref.converged and ref.iterations > 400  # the paper's long walk (522 for the ball)
    assert_same(fast, ref)


def test_max_iterations(ball):
    fast, ref = both(*ball, gamma=0.02, max_iterations=7)
    assert ref.reason == "max_iterations (7)"
    assert_same(fast, ref)


def test_singular_metric_and_jacobian(ball):
    space, _, goal = ball
    # theta = 0 and no theta' : F = c diag(sin^2 theta, 1) loses its first direction
    flat = nhplan.EndogenousSpace(
        space.system, [0, 0, 0, 0, PI / 2], 5.0, nhplan.TrigonometricBasis(3), steps=50
    )
    lam0 = np.zeros(flat.s)
    lam0[0] = 1.0
    fast, ref = both(flat, lam0, goal, inverse="dc")
    assert ref.reason.startswith("singular metric")
    assert_same(fast, ref)
    fast, ref = both(flat, lam0, goal, inverse="pinv")
    assert ref.reason.startswith("singular Jacobian (sigma_min")
    assert_same(fast, ref)


def test_cond_limit(ball):
    fast, ref = both(*ball, gamma=0.02, cond_limit=1.0001)
    assert "cond(D)" in ref.reason
    assert_same(fast, ref)


def test_divergence_and_non_finite_rollout(car, pioneer):
    fast, ref = both(*car, inverse="pinv", gamma=0.05, divergence_factor=1.0)
    assert ref.reason.startswith("diverged (||e|| =")
    assert_same(fast, ref)
    # steering across |delta| = pi/2: NaN rollout, the last finite iterate is kept
    fast, ref = both(*car, inverse="pinv", gamma=0.5)
    assert ref.reason.startswith("diverged (non-finite rollout after a step of gamma = 0.5;")
    assert "smaller gamma" in ref.reason
    assert_same(fast, ref)
    space, lam0, _ = pioneer
    fast, ref = both(space, lam0, [0.1, 2.0, -2.0], inverse="dc", gamma=1.0, divergence_factor=1.0)
    assert ref.reason.startswith("diverged (||e|| =")
    assert_same(fast, ref)


def test_non_finite_start(car):
    space, lam0, goal = car
    lam = lam0.copy()
    lam[7] = 5.0
    for fc in (True, False):
        with pytest.raises(RolloutError):
            nhplan.plan_motion(space, lam, goal, mode="fixed", inverse="pinv", fixed_compiled=fc)


def test_callback_and_time_limit_run_in_chunks(ball):
    space, lam0, goal = ball
    seen = {True: [], False: []}
    results = {}
    for fc in (True, False):
        results[fc] = nhplan.plan_motion(
            space, lam0, goal, mode="fixed", gamma=0.02, fixed_compiled=fc, time_limit_s=1e6,
            callback=lambda i, e, fc=fc: seen[fc].append((i, e)), record_lam=True,
        )  # fmt: skip
        assert results[fc].converged
    assert_same(results[True], results[False])  # evaluations too: restarts are not counted
    assert len(seen[True]) == len(seen[False]) > 2 * CHUNK
    np.testing.assert_array_equal([i for i, _ in seen[True]], [i for i, _ in seen[False]])
    np.testing.assert_allclose([e for _, e in seen[True]], [e for _, e in seen[False]], atol=1e-10)


def test_damping_and_adaptive_take_the_python_loop(ball):
    # damped steps and the adaptive mode are not compiled: bit-identical to the reference
    for kw in ({"mode": "fixed", "damping": 1e-3, "gamma": 0.02}, {"mode": "adaptive"}):
        a = nhplan.plan_motion(*ball, max_iterations=30, **kw)
        b = nhplan.plan_motion(*ball, max_iterations=30, fixed_compiled=False, **kw)
        np.testing.assert_array_equal(a.lam, b.lam)
        np.testing.assert_array_equal(a.error_history, b.error_history)


def test_tree_systems_fall_back_for_dc(car):
    space, lam0, goal = car
    # the car's metric is not the constant-M kernel
    assert not covers(space, nhplan.PlanOptions(inverse="dc"))
    assert covers(space, nhplan.PlanOptions(inverse="pinv"))


def test_time_limit_before_the_first_step(ball):
    fast, ref = both(*ball, gamma=0.02, time_limit_s=1e-9)
    assert ref.reason == "time limit (1e-09 s)" and ref.iterations == 0
    assert_same(fast, ref)
