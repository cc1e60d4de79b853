"""The planner with constraints (issue 12, solver half): limits and obstacles in the
endogenous-space continuation, both inverses; the constrained endpoint map's derivative; no
change without constraints. Each check is against something computed independently of the
constraint layer (the URDF read as XML, a finer hand-written RK4, central differences)."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import nhplan
from nhplan.constraints import footprint_from_system
from nhplan.endogenous import EndogenousSpace, TrigonometricBasis
from nhplan.endogenous.backend import NumpyRollout
from nhplan.robot import resolve_urdf_path

ROOT = Path(__file__).resolve().parents[1]
TIAGO = "erd:tiago_description/robots/tiago_no_hand.urdf"
TIAGO_JOINTS = ["torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_3_joint", "arm_4_joint"]


def _quiet_load(*args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return nhplan.load_system(*args, **kwargs)


pytestmark = pytest.mark.filterwarnings("ignore::nhplan.constraints.ConstraintWarning")


def _urdf_limits(path) -> dict[str, tuple[float, float]]:
    """``{joint: (lower, upper)}`` straight from the URDF XML (independent of Pinocchio)."""
    tree = ET.parse(resolve_urdf_path(path))
    out = {}
    for j in tree.getroot().iter("joint"):
        lim = j.find("limit")
        if lim is not None and "lower" in lim.attrib and "upper" in lim.attrib:
            out[j.get("name")] = (float(lim.get("lower")), float(lim.get("upper")))
    return out


def _dense(space, lam, constraints):
    """States on every RK4 stage point plus the final node (the planner's own grid)."""
    ev = space.evaluate(lam, jacobian=False, constraints=constraints)
    return np.vstack([ev.Q_stage.reshape(-1, space.n), ev.q[-1:]])


@pytest.fixture(scope="module")
def car():
    return _quiet_load(ROOT / "urdf" / "car.urdf", "car")


def _car_space(car, steps=100):
    return EndogenousSpace(car, np.zeros(4), 8.0, TrigonometricBasis(3), steps=steps)


CAR_LAM0 = np.array([0.1, 0, 0, 0, 0, 0, 0, 0, 0, 0.1, 0, 0, 0, 0], dtype=float)
CAR_GOAL = np.array([0.0, 0.5, 0.0])


@pytest.mark.parametrize("inverse", ["dc", "pinv"])
def test_car_parks_with_steering_within_its_limit(car, inverse):
    space = _car_space(car)
    steer = _urdf_limits(ROOT / "urdf" / "car.urdf")
    bound = min(min(-lo, hi) for name, (lo, hi) in steer.items() if "steer" in name)
    assert bound == pytest.approx(0.7)
    free = nhplan.plan_motion(space, CAR_LAM0, CAR_GOAL, inverse=inverse, mode="adaptive")
    res = nhplan.plan_motion(
        space,
        CAR_LAM0,
        CAR_GOAL,
        inverse=inverse,
        mode="adaptive",
        max_iterations=300,
        constraints=[nhplan.JointLimits(car)],
    )
    assert free.constraints is None
    # without limits the manoeuvre steers beyond them (the motivation)
    assert np.abs(free.trajectory.q[:, 3]).max() > bound
    assert res.converged, res.reason
    assert res.error < 1e-4
    assert res.constraints.satisfied
    assert res.constraints.max_limit_violation <= 1e-6
    assert res.constraints.min_clearance is None
    dense = space.evaluate(res.lam, jacobian=False, constraints=[nhplan.JointLimits(car)])
    Qd = np.vstack([dense.Q_stage.reshape(-1, 4), dense.q[-1:]])
    assert np.abs(Qd[:, 3]).max() <= bound + 1e-6
    # the endpoint the result reports is the rollout's
    np.testing.assert_allclose(dense.y, res.y, rtol=0, atol=0)


def test_car_egalitarian_form_converges_too(car):
    res = nhplan.plan_motion(
        _car_space(car),
        CAR_LAM0,
        CAR_GOAL,
        inverse="dc",
        mode="adaptive",
        max_iterations=300,
        constraints=[nhplan.JointLimits(car)],
        constraint_form="egalitarian",
    )
    assert res.converged, res.reason
    assert np.abs(res.trajectory.q[:, 3]).max() <= 0.7


@pytest.fixture(scope="module")
def tiago():
    return _quiet_load(TIAGO, "mobile_manipulator", frame="arm_tool_link", joints=TIAGO_JOINTS)


@pytest.mark.parametrize("inverse", ["dc", "pinv"])
def test_tiago_reaches_with_torso_and_arm_inside_urdf_ranges(tiago, inverse):
    space = EndogenousSpace(tiago, np.zeros(8), 5.0, TrigonometricBasis(1), steps=50)
    lam0 = np.zeros(21)
    lam0[0], lam0[3] = 0.3, 0.1
    lam0[6::3] = 0.05
    goal = [1.0, 0.8, 0.6]
    limits = _urdf_limits(TIAGO)
    lo = np.array([limits[j][0] for j in TIAGO_JOINTS])
    hi = np.array([limits[j][1] for j in TIAGO_JOINTS])

    def worst(Q):  # largest excursion of the joint coordinates (q[3:]) outside the URDF's
        return float(np.max(np.maximum(Q[:, 3:] - hi, lo - Q[:, 3:])))

    free = nhplan.plan_motion(space, lam0, goal, inverse=inverse, mode="adaptive")
    assert free.converged and worst(free.trajectory.q) > 0.05
    cons = [nhplan.JointLimits(tiago)]
    res = nhplan.plan_motion(
        space, lam0, goal, inverse=inverse, mode="adaptive", max_iterations=300, constraints=cons
    )
    assert res.converged, res.reason
    assert np.linalg.norm(res.y - goal) < 1e-4
    ev = space.evaluate(res.lam, jacobian=False, constraints=cons)
    Qd = np.vstack([ev.Q_stage.reshape(-1, 8), ev.q[-1:]])
    assert worst(Qd) <= 1e-6


def _fine_unicycle(space, lam, factor):
    """A hand-written RK4 of the unicycle on a grid ``factor`` times finer, controls from the
    basis at the fine stage times (independent of the planner's rollout)."""
    T, N = space.horizon, space.steps * factor
    h = T / N
    basis, m = space.basis, space.m

    def u(t):
        return basis.controls(basis.evaluate(np.atleast_1d(t), T), lam, m)[0]

    def f(q, uu):
        return np.array([np.cos(q[2]) * uu[0], np.sin(q[2]) * uu[0], uu[1]])

    q = space.q0.copy()
    out = [q]
    for k in range(N):
        t = k * h
        u0, um, u1 = u(t), u(t + h / 2), u(t + h)
        k1 = f(q, u0)
        k2 = f(q + h / 2 * k1, um)
        k3 = f(q + h / 2 * k2, um)
        k4 = f(q + h * k3, u1)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(q)
    return np.array(out)


@pytest.mark.parametrize("inverse", ["dc", "pinv"])
def test_pioneer_goes_around_a_disc_on_its_straight_line(inverse):
    robot = _quiet_load(ROOT / "urdf" / "pioneer2dx.urdf", "differential_drive")
    space = EndogenousSpace(robot, np.zeros(3), 8.0, TrigonometricBasis(2), steps=100)
    lam0 = np.zeros(space.s)
    lam0[0] = 3.0 / np.sqrt(8.0)  # v constant: straight through the disc to x = 3
    goal = np.array([3.0, 0.0, 0.0])
    centre, radius, clearance = np.array([1.5, 0.05]), 0.4, 0.05
    fp = footprint_from_system(robot)
    obstacles = nhplan.Obstacles([nhplan.Disc(centre, radius)], footprint=fp, clearance=clearance)

    def least_distance(Q):  # footprint discs to the disc, by hand
        c, s = np.cos(Q[:, 2]), np.sin(Q[:, 2])
        d = []
        for x, y, r in fp:
            p = np.stack([Q[:, 0] + c * x - s * y, Q[:, 1] + s * x + c * y], axis=1)
            d.append(np.linalg.norm(p - centre, axis=1) - radius - r)
        return float(np.min(d))

    assert least_distance(space.rollout(lam0).q) < 0  # the straight line hits the disc
    res = nhplan.plan_motion(
        space, lam0, goal, inverse=inverse, mode="adaptive", constraints=[obstacles]
    )
    assert res.converged, res.reason
    assert np.linalg.norm(res.y - goal) < 1e-4
    fine = _fine_unicycle(space, res.lam, 8)
    np.testing.assert_allclose(fine[-1], res.y, atol=1e-6)  # the same motion
    assert least_distance(fine) >= clearance
    # the reported clearance is the lesser of the stage points' and the one certified between
    # the nodes, which follows the 8x finer motion to its interpolation error
    least = res.constraints.min_clearance
    assert least <= least_distance(_dense(space, res.lam, [obstacles])) + 1e-12
    assert least == pytest.approx(least_distance(fine), abs=1e-4)


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("windows", [1, 7])
def test_constrained_endpoint_jacobian_equals_central_differences(car, compiled, windows):
    space = _car_space(car, steps=40)
    if not compiled:
        space.backend = space.backend._replace(rollout=NumpyRollout(car))
    assert (space.compiled is not None) == compiled
    rng = np.random.default_rng(3)
    lam = CAR_LAM0 + 0.3 * rng.standard_normal(space.s)
    cons = [
        nhplan.JointLimits(car),
        nhplan.VelocityLimits(car),
        nhplan.Obstacles([nhplan.Disc([0.5, 0.1], 0.3)], footprint=[[0, 0, 0.3]], clearance=0.05),
    ]
    kw = dict(constraints=cons, margin=0.02, windows=windows)
    ev = space.evaluate(lam, **kw)
    assert ev.z.shape == (windows,) and ev.dz.shape == (windows, space.s)
    assert np.count_nonzero(ev.z) >= min(windows, 3)  # violated somewhere, in several windows
    eps = 1e-6
    fd = np.empty((3 + windows, space.s))
    for i in range(space.s):
        d = np.zeros(space.s)
        d[i] = eps
        a = space.evaluate(lam + d, jacobian=False, **kw)
        b = space.evaluate(lam - d, jacobian=False, **kw)
        fd[:, i] = np.concatenate([a.y - b.y, a.z - b.z]) / (2 * eps)
    Jz = np.vstack([ev.J, ev.dz])
    assert np.abs(Jz - fd).max() <= 1e-6 * np.abs(fd).max()
    # the task part is the unconstrained evaluation's, bit for bit
    plain = space.evaluate(lam)
    assert np.array_equal(plain.y, ev.y) and np.array_equal(plain.J, ev.J)
    assert plain.z is None and plain.Q_stage is None


def test_compiled_and_numpy_stage_arrays_agree(car):
    space = _car_space(car, steps=30)
    ref = _car_space(car, steps=30)
    ref.backend = ref.backend._replace(rollout=NumpyRollout(car))
    lam = CAR_LAM0 + 0.2
    cons = [nhplan.JointLimits(car), nhplan.VelocityLimits(car)]
    a = space.evaluate(lam, constraints=cons, margin=0.01, windows=5)
    b = ref.evaluate(lam, constraints=cons, margin=0.01, windows=5)
    np.testing.assert_allclose(a.Q_stage, b.Q_stage, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a.z, b.z, rtol=1e-11, atol=1e-15)
    np.testing.assert_allclose(a.dz, b.dz, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("mode", ["fixed", "adaptive"])
def test_without_constraints_the_plan_is_bit_identical(car, mode):
    space = _car_space(car, steps=50)
    kw = dict(inverse="dc", mode=mode, max_iterations=20, gamma=0.2)
    base = nhplan.plan_motion(space, CAR_LAM0, CAR_GOAL, **kw)
    for cons in (None, []):
        res = nhplan.plan_motion(space, CAR_LAM0, CAR_GOAL, constraints=cons, **kw)
        assert res.constraints is None
        assert np.array_equal(res.lam, base.lam)
        assert np.array_equal(res.error_history, base.error_history)
        assert np.array_equal(res.trajectory.q, base.trajectory.q)


@pytest.mark.parametrize("inverse", ["dc", "pinv"])
def test_fixed_mode_goes_around_the_disc_too(inverse):
    # the car's parking diverges in fixed mode even without limits (its first full steps
    # steer past pi/2); the Pioneer's detour is the fixed-mode case
    robot = _quiet_load(ROOT / "urdf" / "pioneer2dx.urdf", "differential_drive")
    space = EndogenousSpace(robot, np.zeros(3), 8.0, TrigonometricBasis(2), steps=100)
    lam0 = np.zeros(space.s)
    lam0[0] = 3.0 / np.sqrt(8.0)
    fp = footprint_from_system(robot)
    obstacles = nhplan.Obstacles([nhplan.Disc([1.5, 0.05], 0.4)], footprint=fp, clearance=0.05)
    res = nhplan.plan_motion(
        space, lam0, [3.0, 0.0, 0.0], inverse=inverse, mode="fixed", gamma=0.5,
        max_iterations=300, constraints=[obstacles], max_steps=3200,  # 100 do not resolve it
    )  # fmt: skip
    assert res.converged, res.reason
    assert res.constraints.satisfied and res.constraints.min_clearance >= 0.05 - 1e-6


def test_bad_constraints_argument_is_an_input_error(car):
    space = _car_space(car, steps=10)
    with pytest.raises(nhplan.InputError, match="constraints"):
        nhplan.plan_motion(space, CAR_LAM0, CAR_GOAL, constraints=[3.0])
    with pytest.raises(nhplan.InputError, match="constraints"):
        nhplan.plan_motion(space, CAR_LAM0, CAR_GOAL, constraints=5)
    with pytest.raises(nhplan.OptionError, match="constraint_form"):
        nhplan.plan_motion(space, CAR_LAM0, CAR_GOAL, constraint_form="both")
    with pytest.raises(nhplan.OptionError, match="constraint_margin"):
        nhplan.plan_motion(space, CAR_LAM0, CAR_GOAL, constraint_margin=-1.0)


def test_a_start_outside_a_limit_or_an_obstacle_is_refused(car):
    space = EndogenousSpace(car, [0, 0, 0, 0.8], 8.0, TrigonometricBasis(3), steps=10)
    with pytest.raises(nhplan.InputError, match=r"q0: .*steer.* <= 0\.7"):
        nhplan.plan_motion(space, CAR_LAM0, CAR_GOAL, constraints=[nhplan.JointLimits(car)])
    inside = nhplan.Obstacles([nhplan.Disc([0.1, 0.0], 0.2)], footprint=[[0, 0, 0.1]])
    with pytest.raises(
        nhplan.InputError, match=r"q0: .*Disc\(center=\[0\.1, 0\.0\].*footprint disc 0"
    ):
        nhplan.plan_motion(_car_space(car, steps=10), CAR_LAM0, CAR_GOAL, constraints=[inside])


def test_car_parks_between_two_boxes(car):
    # two parked cars (boxes) ahead of and behind the slot at y = 0.5; the footprint from the
    # URDF's collision geometry; the clearance checked by hand on the corners' distances
    fp = footprint_from_system(car)
    boxes = [nhplan.Box([2.25, 0.55], [0.8, 0.4]), nhplan.Box([-1.75, 0.55], [0.8, 0.4])]
    cons = [nhplan.JointLimits(car), nhplan.Obstacles(boxes, footprint=fp, clearance=0.05)]
    space = _car_space(car)
    res = nhplan.plan_motion(
        space, CAR_LAM0, CAR_GOAL, inverse="pinv", mode="adaptive", constraints=cons
    )
    assert res.converged, res.reason
    Q = _dense(space, res.lam, cons)
    c, s = np.cos(Q[:, 2]), np.sin(Q[:, 2])
    least = np.inf
    for x, y, r in fp:
        P = np.stack([Q[:, 0] + c * x - s * y, Q[:, 1] + s * x + c * y], axis=1)
        for b in boxes:  # axis-aligned: distance to the rectangle, outside
            d = np.maximum(np.abs(P - b.center) - b.size / 2, 0.0)
            least = min(least, float(np.min(np.linalg.norm(d, axis=1) - r)))
    assert least >= 0.05 - 1e-6
    assert res.constraints.min_clearance == pytest.approx(least, abs=1e-9)
