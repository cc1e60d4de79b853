"""The constraint layer (issue 12): joint/steering/velocity limits and planar obstacles.

Every derivative against central differences, closed forms by hand, the covering discs as a
sampled property, limits against the URDF as nhplan.urdf_model reads it, and the augmented
state's exact discrete RK4 derivative (docs/constraints.md) against central differences.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import nhplan
from nhplan.constraints import (
    Box,
    ConstraintWarning,
    Disc,
    JointLimits,
    Obstacles,
    VelocityLimits,
    augmented_state,
    check,
    cover_rectangle,
    footprint_from_robot,
    footprint_from_system,
    integrand,
    penalty,
    stack,
    violation_norm,
)
from nhplan.exceptions import GeometryError, InputError, NhplanError

ROOT = Path(__file__).resolve().parents[1]
TIAGO = "erd:tiago_description/robots/tiago_no_hand.urdf"
TIAGO_JOINTS = ["torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_3_joint", "arm_4_joint"]


def _quiet(make):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConstraintWarning)
        return make()


@pytest.fixture(scope="module")
def car():
    return nhplan.load_system(ROOT / "urdf" / "car.urdf", "car")


@pytest.fixture(scope="module")
def pioneer():
    return nhplan.load_system(ROOT / "urdf" / "pioneer2dx.urdf", "differential_drive")


@pytest.fixture(scope="module")
def tiago():
    return nhplan.load_system(
        TIAGO, "mobile_manipulator", frame="arm_tool_link", joints=TIAGO_JOINTS
    )


def _states(system, count, seed, delta_max=1.2):
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-1.5, 1.5, size=(count, system.n))
    if system.kind == "car":
        Q[:, 3] = rng.uniform(-delta_max, delta_max, size=count)
    U = rng.uniform(-2.0, 2.0, size=(count, system.m))
    return Q, U


def _fd(fun, X, eps=1e-6):
    """Central differences of ``fun(X) -> (N, c)`` with respect to each column of ``X``."""
    N, d = X.shape
    out = None
    for i in range(d):
        Xp, Xm = X.copy(), X.copy()
        Xp[:, i] += eps
        Xm[:, i] -= eps
        col = (fun(Xp) - fun(Xm)) / (2 * eps)
        if out is None:
            out = np.zeros((N, col.shape[1], d))
        out[:, :, i] = col
    return out


def _assert_jacobians(con, Q, U):
    dq, du = con.jacobians(Q, U)
    fq = _fd(lambda X: con.values(X, U), Q)
    fu = _fd(lambda X: con.values(Q, X), U)
    scale = max(1.0, float(np.abs(fq).max(initial=0)), float(np.abs(fu).max(initial=0)))
    np.testing.assert_allclose(dq, fq, rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(du, fu, rtol=0, atol=1e-6 * scale)
    assert dq.shape == (Q.shape[0], con.size, Q.shape[1])


def _scene(footprint, clearance=0.1):
    obstacles = [
        Disc([1.0, 0.5], 0.4),
        Box([-0.5, 1.0], [1.2, 0.4], 0.3),
        Box([0.2, -1.0], [0.5, 0.5], -1.1),
    ]
    return Obstacles(obstacles, footprint, clearance)


# -- derivatives -------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["car", "pioneer", "tiago"])
def test_every_jacobian_matches_central_differences(which, request):
    system = request.getfixturevalue(which)
    Q, U = _states(system, 25, seed=11)
    footprint = _quiet(lambda: footprint_from_system(system))
    cons = _quiet(lambda: [JointLimits(system), VelocityLimits(system), _scene(footprint)])
    for con in cons:
        _assert_jacobians(con, Q, U)
    # the penalty integrand: states spread so that some constraints are violated
    for power in (2, 3):
        pen = penalty(power)
        c, cq, cu = integrand(cons, Q, U, pen)
        g = stack(cons, Q, U, derivatives=False)[0]
        assert (g > 0).any() and (c > 0).any()
        fq = _fd(lambda X, pen=pen: integrand(cons, X, U, pen)[0][:, None], Q)[:, 0]
        fu = _fd(lambda X, pen=pen: integrand(cons, Q, X, pen)[0][:, None], U)[:, 0]
        scale = max(1.0, float(np.abs(fq).max()))
        np.testing.assert_allclose(cq, fq, rtol=0, atol=1e-6 * scale)
        np.testing.assert_allclose(cu, fu, rtol=0, atol=1e-6 * scale)


def test_penalty_closed_form_and_order():
    g = np.array([-2.0, -1e-9, 0.0, 0.5, 2.0])
    p2, p3 = penalty(2), penalty(3)
    np.testing.assert_array_equal(p2.value(g), [0, 0, 0, 0.125, 2.0])
    np.testing.assert_array_equal(p2.derivative(g), [0, 0, 0, 0.5, 2.0])
    np.testing.assert_allclose(p3.value(g), [0, 0, 0, 0.125 / 3, 8 / 3])
    np.testing.assert_allclose(p3.derivative(g), [0, 0, 0, 0.25, 4.0])
    # the derivative is continuous at g = 0 (C1) and its slope jumps for p = 2 only
    eps = 1e-4
    assert p2.derivative(np.array([eps]))[0] / eps == pytest.approx(1.0)
    assert p3.derivative(np.array([eps]))[0] / eps == pytest.approx(eps)
    for bad in (1, 4, 2.5, True):
        with pytest.raises(InputError, match="expected 2 or 3"):
            penalty(bad)


# -- limits ------------------------------------------------------------------------------
def test_car_steering_limits_are_the_ackermann_angles_of_the_urdf_joints(car):
    jl = JointLimits(car)
    urdf = car.robot.urdf.joint_map
    steer = [sw.steer.name for sw in car.steered]
    assert {urdf[n].limit.upper for n in steer} == {0.7}
    assert jl.size == 4 and jl.missing == ()
    rng = np.random.default_rng(3)
    Q = np.zeros((40, 4))
    Q[:, 3] = rng.uniform(-1.2, 1.2, 40)
    g = jl.values(Q, np.zeros((40, 2)))
    for k, q in enumerate(Q):
        angles = car.steering_angles(q[3])
        expect = []
        for sw, a in zip(car.steered, angles, strict=True):
            expect += [sw.sign * a - urdf[sw.steer.name].limit.upper,
                       urdf[sw.steer.name].limit.lower - sw.sign * a]  # fmt: skip
        np.testing.assert_allclose(g[k], expect, atol=1e-14)
        # the planner's check agrees with the system's own report of the URDF limits
        assert (g[k].max() > 1e-9) == bool(car.limit_violations(q[None, :]))
    # |delta| <= 0.7 whenever the wheels are within their 0.7 rad limits (the inner wheel
    # turns more than the bicycle's angle)
    ok = g.max(axis=1) <= 0.0
    assert ok.any() and np.all(np.abs(Q[ok, 3]) <= 0.7)
    # by hand at delta = 0: both wheels straight, 0.7 rad from either limit
    np.testing.assert_allclose(jl.values(np.zeros((1, 4)), np.zeros((1, 2))), [[-0.7] * 4])


def test_car_velocity_rows_equal_the_system_velocity_map(car):
    vl = _quiet(lambda: VelocityLimits(car))
    assert vl.joints == tuple(sw.steer.name for sw in car.steered)
    np.testing.assert_array_equal(vl.limits, [2.0, 2.0])
    assert set(vl.missing) == {w.joint for w in car.rear} | {sw.wheel.name for sw in car.steered}
    Q, U = _states(car, 20, seed=5)
    R, _ = vl.rows(Q)
    for k, q in enumerate(Q):
        np.testing.assert_allclose(R[k], car.pin_velocity_map(q)[vl._idx], atol=1e-13)
    # closed form: |sigma delta_j'(delta) delta'| <= 2 rad/s
    g = vl.values(Q, U)
    for k, q in enumerate(Q):
        rates = car.steering_rates(q[3]) * U[k, 1]
        np.testing.assert_allclose(
            g[k, 0::2],
            [s.sign * r - 2 for s, r in zip(car.steered, rates, strict=True)],
            atol=1e-12,
        )  # noqa: E501


def test_car_wheel_rows_have_exact_derivatives(car):
    """The rear- and front-wheel spin rows (no URDF limit in car.urdf) through the same code,
    by giving them a limit in a copy of the constraint."""
    vl = _quiet(lambda: VelocityLimits(car))
    model = car.robot.model
    idx = [w.info.idx_v for w in car.rear] + [sw.wheel.idx_v for sw in car.steered]
    vl._idx = np.array(idx)
    vl.limits = np.full(len(idx), 30.0)
    vl.names = tuple(f"{i}{s}" for i in idx for s in "+-")
    vl._car_rows()
    Q, U = _states(car, 20, seed=8)
    R, _ = vl.rows(Q)
    for k, q in enumerate(Q):
        np.testing.assert_allclose(R[k], car.pin_velocity_map(q)[idx], atol=1e-12)
    _assert_jacobians(vl, Q, U)
    assert model.nv > len(idx)


def test_tiago_limits_from_the_urdf(tiago):
    urdf = tiago.robot.urdf.joint_map
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConstraintWarning)  # every joint has limits: no warning
        jl, vl = JointLimits(tiago), VelocityLimits(tiago)
    expect = []
    for name in TIAGO_JOINTS:
        lim = urdf[name].limit
        expect += [(name, lim.upper), (name, lim.lower)]
    assert jl.size == 10
    Q, U = _states(tiago, 15, seed=2)
    g = jl.values(Q, U)
    for k, (name, bound) in enumerate(expect):
        i = 3 + TIAGO_JOINTS.index(name)
        sign = 1.0 if k % 2 == 0 else -1.0
        np.testing.assert_allclose(g[:, k], sign * (Q[:, i] - bound), atol=1e-15)
    # velocity: arm rates |q_j'| <= limit, wheels |v +/- omega b/2| / r <= limit
    names = [*TIAGO_JOINTS, "wheel_left_joint", "wheel_right_joint"]
    assert vl.joints == tuple(names)
    np.testing.assert_allclose(vl.limits, [urdf[n].limit.velocity for n in names])
    gv = vl.values(Q, U)
    for j, name in enumerate(TIAGO_JOINTS):
        np.testing.assert_allclose(gv[:, 2 * j], U[:, 2 + j] - urdf[name].limit.velocity)
        np.testing.assert_allclose(gv[:, 2 * j + 1], -U[:, 2 + j] - urdf[name].limit.velocity)
    b, r = tiago.track, tiago.radius
    wmax = urdf["wheel_left_joint"].limit.velocity
    # the left wheel (+y side) is the inner one when turning left: v - omega b / 2
    left = np.abs(gv[:, 10] + wmax)  # the "+" row of each wheel, up to the axis sign
    right = np.abs(gv[:, 12] + wmax)
    np.testing.assert_allclose(left, np.abs(U[:, 0] - U[:, 1] * b / 2) / r, atol=1e-12)
    np.testing.assert_allclose(right, np.abs(U[:, 0] + U[:, 1] * b / 2) / r, atol=1e-12)
    np.testing.assert_allclose(gv[:, 10] + gv[:, 11], -2 * wmax, atol=1e-12)


def test_limits_asked_of_a_urdf_without_them_warn_once(pioneer):
    with warnings.catch_warnings():  # the base pose x, y, theta is no joint: nothing to say
        warnings.simplefilter("error", ConstraintWarning)
        jl = JointLimits(pioneer)
    assert jl.missing == () and jl.size == 0
    assert jl.values(np.zeros((3, 3)), np.zeros((3, 2))).shape == (3, 0)
    with pytest.warns(ConstraintWarning) as record:
        vl = VelocityLimits(pioneer)
    assert len(record) == 1
    assert record[0].message.missing == ("left_wheel_joint", "right_wheel_joint")
    assert vl.size == 0


# -- obstacles ---------------------------------------------------------------------------
def test_disc_and_box_distances_by_hand():
    q = np.zeros((1, 3))
    u = np.zeros((1, 2))
    fp = [[0.0, 0.0, 0.5]]
    # disc-disc: centres 2 m apart, radii 0.5 + 0.5
    ob = Obstacles([Disc([2.0, 0.0], 0.5)], fp, clearance=0.1)
    assert ob.min_clearance(q) == pytest.approx(1.0)
    assert ob.values(q, u)[0, 0] == pytest.approx(0.1 - 1.0)
    # a box side: box [2, 4] x [-0.5, 0.5]; the side x = 2 is 2 m from the origin
    box = Box([3.0, 0.0], [2.0, 1.0])
    assert Obstacles([box], fp).min_clearance(q) == pytest.approx(1.5)
    # a corner: (2, 0.5) from the disc at (0, 2.5) is sqrt(4 + 4)
    q2 = np.array([[0.0, 2.5, 0.0]])
    assert Obstacles([box], fp).min_clearance(q2) == pytest.approx(math.sqrt(8) - 0.5)
    # inside: the centre is 0.5 m deep (the nearest face is the long side)
    assert Obstacles([box], fp).min_clearance(np.array([[3.0, 0.0, 0.0]])) == pytest.approx(-1.0)
    # the same scene turned and moved rigidly gives the same distances
    a, t = 0.7, np.array([1.3, -2.0])
    Rm = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    turned = Box(Rm @ [3.0, 0.0] + t, [2.0, 1.0], a)
    p = Rm @ [0.0, 2.5] + t
    assert Obstacles([turned], fp).min_clearance(np.array([[*p, 0.3]])) == pytest.approx(
        math.sqrt(8) - 0.5
    )
    # a footprint disc off the base origin moves with the heading
    off = Obstacles([Disc([0.0, 3.0], 0.5)], [[1.0, 0.0, 0.5]])
    assert off.min_clearance(np.array([[0.0, 0.0, math.pi / 2]])) == pytest.approx(1.0)


def test_box_sdf_gradient_is_continuous_outside_and_at_corners():
    box = Box([0.0, 0.0], [2.0, 1.0], 0.4)
    rng = np.random.default_rng(9)
    P = rng.uniform(-3, 3, size=(400, 2))
    d, grad = box.sdf(P)
    out = d > 1e-3
    # outside: a unit gradient, and d is the distance to the nearest of dense boundary points
    np.testing.assert_allclose(np.linalg.norm(grad[out], axis=1), 1.0, atol=1e-12)
    s = np.linspace(-1, 1, 2001)
    long_sides = [np.stack([s, np.full_like(s, 0.5 * sgn)], 1) for sgn in (-1, 1)]
    short_sides = [np.stack([np.full_like(s, sgn), 0.5 * s], 1) for sgn in (-1, 1)]
    edge = np.concatenate(long_sides + short_sides)
    c, si = math.cos(0.4), math.sin(0.4)
    edge = edge @ np.array([[c, si], [-si, c]])
    brute = np.min(np.linalg.norm(P[out][:, None] - edge[None], axis=2), axis=1)
    np.testing.assert_allclose(d[out], brute, atol=2e-3)
    # around a corner the gradient turns continuously from one face normal to the other
    corner = np.array([1.0, 0.5]) @ np.array([[c, si], [-si, c]])
    angles = np.linspace(-0.01, math.pi / 2 + 0.01, 200) + 0.4
    ring = corner + 1e-3 * np.stack([np.cos(angles), np.sin(angles)], 1)
    g = box.sdf(ring)[1]
    assert np.max(np.linalg.norm(np.diff(g, axis=0), axis=1)) < 0.02


def test_covering_discs_cover_every_point_of_the_box():
    rng = np.random.default_rng(4)
    for _ in range(30):
        half = rng.uniform(0.05, 1.0, size=2)
        centre, yaw = rng.uniform(-1, 1, size=2), rng.uniform(-math.pi, math.pi)
        discs = cover_rectangle(centre, half, yaw)
        local = rng.uniform(-1, 1, size=(3000, 2)) * half
        local[:8] = [[sx * half[0], sy * half[1]] for sx in (-1, 1) for sy in (-1, 1)] * 2
        c, s = math.cos(yaw), math.sin(yaw)
        pts = local @ np.array([[c, s], [-s, c]]) + centre
        dist = np.linalg.norm(pts[:, None] - discs[None, :, :2], axis=2) - discs[None, :, 2]
        assert np.all(dist.min(axis=1) <= 1e-12)
        assert np.all(discs[:, 2] <= math.sqrt(2) * half.min() + 1e-12)
        assert len(discs) == max(1, math.ceil(half.max() / half.min() - 1e-9))


def test_footprint_from_the_car_urdf_covers_its_collision_box(car):
    fp = footprint_from_robot(car.robot)
    # base_link's collision box 0.78 x 0.32 centred 0.25 m ahead of the root: 3 discs
    assert fp.shape == (3, 3)
    np.testing.assert_allclose(fp[:, 2], math.hypot(0.13, 0.16))
    np.testing.assert_allclose(fp[:, 0], [0.25 - 0.26, 0.25, 0.25 + 0.26])
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1, 1, size=(5000, 2)) * [0.39, 0.16] + [0.25, 0.0]
    dist = np.linalg.norm(pts[:, None] - fp[None, :, :2], axis=2) - fp[None, :, 2]
    assert np.all(dist.min(axis=1) <= 1e-12)
    # the car's state frame is the rear axle under the root: the same discs
    np.testing.assert_allclose(footprint_from_system(car), fp, atol=1e-12)
    assert footprint_from_robot(car.robot, "base_link").shape == (3, 3)
    with pytest.raises(GeometryError, match="robot.footprint"):
        footprint_from_robot(car.robot, "no_such_link")


def test_tiago_footprint_covers_its_round_base(tiago):
    fp = footprint_from_system(tiago, "base_link")
    # base_link's mesh spans about 0.5 x 0.5 m around the axle: every mesh vertex is covered
    geom = next(g for g in tiago.robot.collision_model.geometryObjects if g.name == "base_link_0")
    M = np.asarray(geom.placement.homogeneous)
    verts = np.asarray(geom.geometry.vertices()) @ M[:3, :3].T + M[:3, 3]
    dist = np.linalg.norm(verts[:, None, :2] - fp[None, :, :2], axis=2) - fp[None, :, 2]
    assert np.all(dist.min(axis=1) <= 1e-12)
    assert fp[:, 2].max() < 0.3


def test_check_reports_the_largest_violation_and_least_clearance(car):
    jl = JointLimits(car)
    ob = Obstacles([Disc([3.0, 0.0], 0.5)], [[0.0, 0.0, 0.2]], clearance=0.05)
    # a delta at which the inner wheel is at 0.8 rad: 0.1 rad beyond the 0.7 limit
    L, y = car.wheelbase, max(sw.y for sw in car.steered)
    delta = math.atan(L * math.tan(0.8) / (L + y * math.tan(0.8)))
    assert max(car.steering_angles(delta)) == pytest.approx(0.8)
    Q = np.array([[0.0, 0.0, 0.0, 0.1], [1.0, 0.0, 0.0, delta], [2.0, 0.0, 0.0, -0.2]])
    res = check([jl, ob], Q, np.zeros((3, 2)))
    assert res.max_violation == pytest.approx(0.1)
    assert res.min_clearance == pytest.approx(3.0 - 2.0 - 0.5 - 0.2)
    assert res.max_obstacle_violation == 0.0 and not res.satisfied()
    ok = check([jl, ob], Q[[0, 2]], np.zeros((2, 2)))
    assert ok.max_violation == 0.0 and ok.satisfied()
    assert check([jl], Q, np.zeros((3, 2))).min_clearance is None
    near = check([ob], np.array([[2.28, 0.0, 0.0, 0.0]]), np.zeros((1, 2)))
    assert near.max_obstacle_violation == pytest.approx(0.05 - 0.02) and not near.satisfied()
    # the integrand is zero exactly where everything holds
    c = integrand([jl, ob], Q, np.zeros((3, 2)))[0]
    assert c[0] == 0.0 and c[2] == 0.0 and c[1] == pytest.approx(0.1**2 / 2)


# -- bad input ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("make", "what"),
    [
        (lambda: Disc([0, 0], -0.1), "radius"),
        (lambda: Disc([0, float("nan")], 0.1), "center[1]"),
        (lambda: Disc([0, 0, 0], 0.1), "center"),
        (lambda: Disc("ab", 0.1), "center"),
        (lambda: Box([0, 0], [0.0, 1.0]), "size[0]"),
        (lambda: Box([0, 0], [1.0, -1.0]), "size[1]"),
        (lambda: Box([0, 0], [1.0, 1.0], float("inf")), "yaw"),
        (lambda: Obstacles([Disc([0, 0], 1)], [[0, 0, 0.1]], "abc"), "clearance"),
        (lambda: Obstacles([Disc([0, 0], 1)], [[0, 0, 0.1]], True), "clearance"),
        (lambda: Obstacles([Disc([0, 0], 1)], [[0, 0, 0.1]], -0.1), "clearance"),
        (lambda: Obstacles([Disc([0, 0], 1)], [[0, 0, -0.1]], 0.1), "footprint[0][2]"),
        (lambda: Obstacles([Disc([0, 0], 1)], [[0, 0]], 0.1), "footprint"),
        (lambda: Obstacles([Disc([0, 0], 1)], [], 0.1), "footprint"),
        (lambda: Obstacles([Disc([0, 0], 1)], [[0, float("nan"), 1]], 0.1), "footprint"),
        (lambda: Obstacles([{"kind": "disc"}], [[0, 0, 0.1]], 0.1), "obstacles[0]"),
    ],
)
def test_bad_geometry_is_an_nhplan_error_naming_the_argument(make, what):
    with pytest.raises(GeometryError) as info:
        make()
    assert isinstance(info.value, NhplanError) and isinstance(info.value, InputError)
    assert info.value.what == what
    assert str(info.value).startswith(f"{what}: expected ")


def test_batches_of_different_lengths_are_refused(car):
    with pytest.raises(InputError, match="same N"):
        JointLimits(car).values(np.zeros((3, 4)), np.zeros((2, 2)))


# -- the augmented state through RK4 (the integration design of docs/constraints.md) -------
def _augmented_rollout(system, q0, T, steps, basis, lam, cons):
    """Reference RK4 of the planner (u at t_k, t_k + h/2, t_k + h) with z' = c(q, u): a plain
    loop for z and dz/dlam, and the stage arrays that the integration is to expose."""
    h = T / steps
    t = np.linspace(0.0, T, steps + 1)
    pn, pm = basis.evaluate(t, T), basis.evaluate(t[:-1] + h / 2, T)
    m, sp = system.m, basis.s_per_input
    un, um = basis.controls(pn, lam, m), basis.controls(pm, lam, m)

    def Pblock(p):  # du/dlam, (m, s)
        return np.kron(np.eye(m), p[None, :])

    q, S = np.array(q0, float), np.zeros((system.n, m * sp))
    z, dz = 0.0, np.zeros(m * sp)
    stages = {"Q": [], "U": [], "P": [], "S": []}
    w = np.array([1.0, 2.0, 2.0, 1.0]) * h / 6
    for k in range(steps):
        us = (un[k], um[k], um[k], un[k + 1])
        ps = (pn[k], pm[k], pm[k], pn[k + 1])
        kq, dk, qs_all, Ss_all = [], [], [], []
        for i, cst in enumerate((0.0, 0.5, 0.5, 1.0)):
            qs = q + cst * h * kq[-1] if i else q.copy()
            Ss = S + cst * h * dk[-1] if i else S.copy()
            kq.append(system.G(qs) @ us[i])
            dk.append(system.dGu_dq(qs, us[i]) @ Ss + system.G(qs) @ Pblock(ps[i]))
            qs_all.append(qs)
            Ss_all.append(Ss)
        for i in range(4):
            c, cq, cu = integrand(cons, qs_all[i][None], us[i][None])
            z += w[i] * c[0]
            dz += w[i] * (cq[0] @ Ss_all[i] + cu[0] @ Pblock(ps[i]))
        for key, val in zip("QUPS", (qs_all, us, ps, Ss_all), strict=True):
            stages[key].append(np.array(val))
        q = q + h / 6 * (kq[0] + 2 * kq[1] + 2 * kq[2] + kq[3])
        S = S + h / 6 * (dk[0] + 2 * dk[1] + 2 * dk[2] + dk[3])
    return q, z, dz, {key: np.array(v) for key, v in stages.items()}


def test_augmented_state_derivative_through_rk4_stages(car):
    from nhplan.endogenous import EndogenousSpace, TrigonometricBasis

    basis = TrigonometricBasis(1)
    rng = np.random.default_rng(21)
    lam = np.array([0.6, 0.1, -0.2, 0.2, 2.0, -0.6]) + 0.05 * rng.normal(size=6)
    cons = [
        JointLimits(car),
        _quiet(lambda: VelocityLimits(car)),
        Obstacles([Disc([0.8, 0.3], 0.2), Box([0.3, -0.5], [0.4, 0.3], 0.2)],
                  footprint_from_system(car), 0.05),
    ]  # fmt: skip
    q0, T, steps = np.zeros(4), 1.5, 30
    qT, z, dz, st = _augmented_rollout(car, q0, T, steps, basis, lam, cons)
    # the reference is the planner's discrete map (same endpoint), and z is active
    space = EndogenousSpace(car, q0, T, basis, steps=steps)
    np.testing.assert_allclose(qT[:3], space.endpoint(lam), atol=1e-12)
    # every kind is violated somewhere (steering angle, steering rate, clearance), so each
    # contributes to z through q, through u, or both
    flat_q, flat_u = st["Q"].reshape(-1, car.n), st["U"].reshape(-1, car.m)
    assert all(con.values(flat_q, flat_u).max() > 1e-3 for con in cons)
    eps = 1e-6
    fd = np.array([
        (_augmented_rollout(car, q0, T, steps, basis, lam + eps * e, cons)[1]
         - _augmented_rollout(car, q0, T, steps, basis, lam - eps * e, cons)[1]) / (2 * eps)
        for e in np.eye(6)
    ])  # fmt: skip
    np.testing.assert_allclose(dz, fd, rtol=0, atol=1e-6 * max(1.0, np.abs(fd).max()))
    # the batched form the integration calls gives the same z and dz from the stage arrays
    h = T / steps
    z2, dz2 = augmented_state(cons, st["Q"], st["U"], h, st["P"], st["S"])
    assert z2 == pytest.approx(z, rel=1e-12)
    np.testing.assert_allclose(dz2, dz, rtol=1e-10, atol=1e-14)
    assert augmented_state(cons, st["Q"], st["U"], h)[1] is None
    # sigma = sqrt(2 z): its derivative by the chain rule, and zero when feasible
    sigma, dsigma = violation_norm(z2, dz2)
    assert sigma == pytest.approx(math.sqrt(2 * z)) and np.allclose(dsigma * sigma, dz2)
    assert violation_norm(0.0, dz2)[0] == 0.0 and not violation_norm(0.0, dz2)[1].any()
    # every constraint holds at every stage point exactly when z(T) = 0
    g = stack(cons, st["Q"].reshape(-1, car.n), st["U"].reshape(-1, car.m), derivatives=False)[0]
    assert (g.max() > 0) == (z > 0)
