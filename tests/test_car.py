"""The car-like robot: G is the bicycle's, the geometry and the width read from the file, NaN
outside the bicycle's steering domain, parallel parking by one car width, a file without
steering."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from helpers import (
    PROPERTY,
    URDF,
    small,
    system,
)
from hypothesis import given
from hypothesis.extra.numpy import arrays

import nhplan
from nhplan import ConstraintError
from nhplan.systems import kernels


@PROPERTY
@given(arrays(float, 4, elements=small))
def test_car_G_is_the_bicycle(q):
    s = system("car")
    L = 0.5
    th, de = q[2], q[3]
    bicycle = np.array([[np.cos(th), 0], [np.sin(th), 0], [np.tan(de) / L, 0], [0, 1]])
    np.testing.assert_allclose(s.G(q), bicycle, atol=1e-14)


def test_car_geometry_read_from_file():
    s = system("car")
    d = s.describe()
    assert (s.wheelbase, d["track"], d["radius"]) == (0.5, 0.4, 0.08)
    assert {sw.steer.name for sw in s.steered} == {
        "front_left_steering_joint",
        "front_right_steering_joint",
    }
    # Ackermann: inner wheel steers more; tan(d_i) = L tan(d) / (L - y_i tan(d))
    de = 0.3
    angles = s.steering_angles(de)
    for sw, a in zip(s.steered, angles, strict=True):
        assert np.tan(a) == pytest.approx(0.5 * np.tan(de) / (0.5 - sw.y * np.tan(de)), rel=1e-12)


def test_car_without_steering(tmp_path):
    with pytest.raises(ConstraintError, match="pioneer2dx.urdf.*steered front wheel"):
        nhplan.load_system(URDF / "pioneer2dx.urdf", "car")


ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def car():
    return nhplan.load_system(ROOT / "urdf" / "car.urdf", "car")


# -- the car: steering domain and parallel parking ------------------------------------------
def test_car_outside_the_bicycle_domain_is_nan(car):
    inside, outside = np.array([0, 0, 0.3, 1.5]), np.array([0, 0, 0.3, -1.6])
    assert np.all(np.isfinite(car.G(inside))) and np.all(np.isnan(car.G(outside)))
    assert np.all(np.isnan(car.dGu_dq(outside, np.ones(2))))
    if kernels.AVAILABLE:  # the compiled kinematics agree
        kind, prm = car.numba_kernel()
        for q, finite in ((inside, True), (outside, False)):
            f, A, G = np.zeros(4), np.zeros((4, 4)), np.zeros((4, 2))
            kernels.kinematics(kind, q, np.ones(2), prm, f, A, G)
            assert np.all(np.isfinite(G)) == finite and np.all(np.isfinite(A)) == finite
            if finite:
                np.testing.assert_allclose(G, car.G(q), atol=1e-14)
    # a rollout that steers across pi/2 is non-finite (so the planner backtracks or stops)
    space = nhplan.EndogenousSpace(car, np.zeros(4), 5.0, nhplan.TrigonometricBasis(1), 50)
    lam = np.zeros(space.s)
    lam[0], lam[3] = 0.3, 1.0 * math.sqrt(5.0)  # delta' = 1 rad/s: delta(5 s) = 5 rad
    assert not space.evaluate(lam).finite
    lam[3] = 0.2 * math.sqrt(5.0)  # delta(5 s) = 1 rad: inside
    assert space.evaluate(lam).finite


# -- the Ackermann formula, once (nhplan.systems.kernels.ackermann) --------------------------
#: the last-place units two implementations of one formula may differ by
ULPS = 4


def test_ackermann_is_one_formula_for_the_car_the_limits_and_the_kernel(car):
    """Car.steering_angles/_rates, the steering limits (NumPy arrays) and the compiled map call
    the same function: they agree to a few units in the last place (``x ** 2`` is Python's
    ``pow`` on floats, a product in NumPy and numba; ``atan2`` is the C library's in math and
    numba, NumPy's own SIMD loop in newer NumPy, which differ in the last bit)."""
    from nhplan.constraints.limits import _ackermann
    from nhplan.systems.kernels.ackermann import ackermann

    deltas = np.random.default_rng(2).uniform(-1.5, 1.5, 200)
    L, ys = car.wheelbase, [sw.y for sw in car.steered]
    angle, rate, slope = _ackermann(car, deltas)
    for k, d in enumerate(deltas):
        np.testing.assert_array_max_ulp(angle[k], car.steering_angles(d), maxulp=ULPS)
        np.testing.assert_array_max_ulp(rate[k], car.steering_rates(d), maxulp=ULPS)
        for j, y in enumerate(ys):
            s, c = math.sin(d), math.cos(d)
            np.testing.assert_array_max_ulp(ackermann(L, y, s, c)[0], angle[k, j], maxulp=ULPS)
            if kernels.AVAILABLE:
                a, r = kernels.compiled_ackermann(L, y, s, c)
                np.testing.assert_array_max_ulp(a, angle[k, j], maxulp=ULPS)
                np.testing.assert_array_max_ulp(r, rate[k, j], maxulp=ULPS)
    # the slope is the rate's derivative
    h = 1e-6
    up, down = _ackermann(car, deltas + h)[1], _ackermann(car, deltas - h)[1]
    np.testing.assert_allclose(slope, (up - down) / (2 * h), rtol=1e-6, atol=1e-8)


@pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not importable")
def test_car_map_params_are_read_as_packed(car):
    """kernels.car_map_params packs what kernels.tree_map reads: the joint values and V(delta)
    of the car's Ackermann map are Car's (pin_configuration's angles, pin_velocity_map)."""
    tm = car.tree_metric_kernel()
    assert tm.map_kind == kernels.MAP_CAR
    nv, w = car.robot.model.nv, len(car.steered)
    assert tm.map_prm.shape == (8 + 2 * nv + 8 * w,)
    for d in (-0.9, -0.2, 0.0, 0.4, 1.2):
        q = np.array([0.3, -0.2, 0.7, d])
        jv, V = np.empty(w), np.empty((nv, 2))
        kernels.tree_map(tm.map_kind, tm.map_prm, tm.V_const, q, jv, V)
        signs = np.array([sw.sign for sw in car.steered])
        np.testing.assert_allclose(jv, signs * car.steering_angles(d), rtol=0, atol=1e-15)
        np.testing.assert_allclose(V, car.pin_velocity_map(q), rtol=0, atol=1e-13)


def car_width(car) -> float:
    """Overall width [m] of the car's collision geometry (lateral extent at q = 0)."""
    robot = car.robot
    gm = robot.collision_model
    gd = pin.GeometryData(gm)
    data = robot.model.createData()
    pin.updateGeometryPlacements(robot.model, data, gm, gd, car.pin_configuration(np.zeros(4)))
    ys = []
    for i, go in enumerate(gm.geometryObjects):
        go.geometry.computeLocalAABB()
        lo, hi = go.geometry.aabb_local.min_, go.geometry.aabb_local.max_
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])  # fmt: skip
        M = gd.oMg[i]
        ys.extend((M.rotation @ corners.T).T[:, 1] + M.translation[1])
    return float(max(ys) - min(ys))


def test_car_width_read_from_the_file(car):
    # wheels centred at +/-0.2 m (the track the constraint layer reads), 0.05 m wide
    assert car.describe()["track"] == pytest.approx(0.4, abs=1e-12)
    assert car_width(car) == pytest.approx(0.45, abs=1e-9)


@pytest.mark.parametrize("inverse", ["dc", "pinv"])
def test_car_parallel_parking(car, inverse):
    """Sideways by one car width, same heading, in T = 10 s (H = 2, 100 RK4 steps, refined
    where they do not resolve the motion: DC's, error estimate 3.9e-4 on 100 steps)."""
    width = car_width(car)
    goal = np.array([0.0, width, 0.0])
    space = nhplan.EndogenousSpace(car, np.zeros(4), 10.0, nhplan.TrigonometricBasis(2), 100)
    lam0 = np.zeros(space.s)
    lam0[1], lam0[5] = 0.3, 0.3  # v ~ sin(w t), steering rate ~ 1/sqrt(T)
    res = nhplan.plan_motion(
        space,
        lam0,
        goal,
        inverse=inverse,
        mode="adaptive",
        tol=1e-4,
        max_iterations=100,
        max_steps=3200,
    )
    assert res.converged, res.reason
    assert res.error < 1e-4
    q = res.trajectory.q
    np.testing.assert_allclose(q[-1, :3], goal, atol=1e-4)
    assert np.abs(q[:, 3]).max() < math.pi / 2  # stayed inside the bicycle's domain
    # a parallel park needs both gears: v changes sign along the motion
    v = res.trajectory.u[:, 0]
    assert v.max() > 1e-2 and v.min() < -1e-2
