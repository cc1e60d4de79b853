"""The mobile manipulator (TIAGo from example-robot-data): its numbers follow the file, F
depends on the arm, default joints and heading, the endogenous Jacobian against finite
differences, the metric against Pinocchio's kinetic energy, the paper's immobilization (DC stays
put, pinv drifts) with a configuration-dependent metric, and an end-effector goal 0.5 m beyond
the arm's reach."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import (
    TIAGO,
    TIAGO_ARM,
    endpoint_central_differences,
    system,
)

import nhplan

TIAGO_NO_HAND = "erd:tiago_description/robots/tiago_no_hand.urdf"


def test_tiago_numbers_follow_the_file(tmp_path):
    """Edit the file: radius and track change accordingly (they are read, not assumed)."""
    src = nhplan.robot.resolve_urdf_path(TIAGO)
    text = src.read_text()
    assert text.count('radius="0.0985"') == 2
    text = text.replace('radius="0.0985"', 'radius="0.11"')
    text = text.replace('xyz="0 -0.2022 0"', 'xyz="0 -0.25 0"').replace(
        'xyz="0 0.2022 0"', 'xyz="0 0.25 0"'
    )
    path = tmp_path / "tiago_edited.urdf"
    path.write_text(text)
    s = nhplan.load_system(path, "differential_drive")
    assert (s.radius, s.track) == (pytest.approx(0.11), pytest.approx(0.5))


def test_mobile_manipulator_F_depends_on_the_arm():
    s = system("tiago_mm")
    assert (s.n, s.m, s.r) == (3 + 8, 2 + 8, 3)
    q1 = np.zeros(s.n)
    q2 = q1.copy()
    q2[3 + 1], q2[3 + 2] = 1.2, -0.8  # arm_1, arm_2
    F1, F2 = s.F(q1), s.F(q2)
    assert np.abs(F1 - F2).max() > 1e-2
    assert not s.mass_matrix_is_constant
    # the base block does not depend on where the base is, only on the arm
    q3 = q1.copy()
    q3[:3] = [2.0, -1.0, 0.7]
    np.testing.assert_allclose(s.F(q3), F1, atol=1e-10)
    # the output is the frame Pinocchio places
    p = s.robot.frame_placement(s.pin_configuration(q2), "arm_tool_link").translation
    np.testing.assert_allclose(s.k(q2), p, atol=1e-14)


def test_mobile_manipulator_default_joints_and_heading():
    s = nhplan.load_system(TIAGO, "mobile_manipulator", frame="arm_tool_link", heading=True)
    assert [j.name for j in s.joints] == ["torso_lift_joint", *TIAGO_ARM]
    q = np.linspace(-0.5, 0.5, s.n)
    assert s.r == 4 and s.k(q)[3] == q[2]
    h = 1e-6
    dq = np.linspace(1, -1, s.n)
    fd = (s.k(q + h * dq) - s.k(q - h * dq)) / (2 * h)
    np.testing.assert_allclose(s.C(q) @ dq, fd, atol=1e-6)


JOINTS = ["torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_3_joint", "arm_4_joint"]


WRIST = {"arm_5_joint": -1.57, "arm_6_joint": 1.37, "arm_7_joint": 0.0}


ARM = [f"arm_{i}_joint" for i in range(1, 8)]


#: base at the origin, torso 0.15 m up, the arm in TIAGo's tucked home posture
Q0 = np.array([0.0, 0.0, 0.0, 0.15, 0.2, -1.34, -0.2, 1.94])


# one block (1/sqrt(T), sin, cos) per input: v, omega, torso, arm_1..arm_4 (as the config)
LAM0 = np.array(
    [0.5, 0, 0.1, 0, 0.2, 0, 0, 0, 0, 0.3, 0, 0, 0, 0.2, 0, 0, 0, 0.2, 0, 0, 0], dtype=float
)


F0 = 0.1 * np.array([0, 1, 0, 0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, -1, 1, 0, 0, 0, -1, 1], dtype=float)


@pytest.fixture(scope="module")
def tiago():
    return nhplan.load_system(
        TIAGO_NO_HAND, "mobile_manipulator", frame="arm_tool_link", joints=JOINTS, fixed=WRIST
    )


def tiago_space(system, steps=60, harmonics=1, q0=Q0, horizon=5.0):
    basis = nhplan.TrigonometricBasis(harmonics=harmonics)
    return nhplan.EndogenousSpace(system, q0, horizon=horizon, basis=basis, steps=steps)


# -- TIAGo: the endogenous Jacobian and the metric ------------------------------------------
def test_tiago_jacobian_against_central_differences(tiago):
    space = tiago_space(tiago, steps=40)
    rng = np.random.default_rng(11)
    lam = LAM0 + 0.1 * rng.normal(size=space.s)
    y, J = space.jacobian(lam)
    assert J.shape == (3, 21)
    fd = endpoint_central_differences(space, lam, 1e-6)
    # the exact derivative of the discrete map: agreement to the central difference's error
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-8)
    assert np.abs(J).max() > 0.1  # and J is not trivially small
    # every input (base and each joint) moves the tool frame
    blocks = np.abs(J).reshape(3, 7, 3).max(axis=(0, 2))
    assert blocks.min() > 1e-3


def test_tiago_metric_is_pinocchios_kinetic_energy(tiago):
    r"""``v^T R v = int_0^T 2 E_kin(q(t), u = P(t) v) dt`` with ``E_kin`` from Pinocchio's
    ``computeKineticEnergy`` over the whole robot (trapezoid on the grid, as ``R``)."""
    space = tiago_space(tiago, steps=40)
    ev = space.evaluate(LAM0, jacobian=False, metric=True)
    model = tiago.robot.model
    data = model.createData()
    rng = np.random.default_rng(5)
    for v in rng.normal(size=(3, space.s)):
        u = space.controls(v)  # u(t) = P(t) v on the nodes
        energy = [
            pin.computeKineticEnergy(
                model, data, tiago.pin_configuration(q), tiago.pin_velocity_map(q) @ uk
            )
            for q, uk in zip(ev.q, u, strict=True)
        ]
        assert v @ ev.R @ v == pytest.approx(2.0 * space.weights @ np.array(energy), rel=1e-10)


def test_tiago_metric_depends_on_the_arm_motion(tiago):
    """The same base motion with the arm moving differently gives a different metric (the
    inertia the base sees changes with the arm): relative change measured 1.3e-2."""
    space = tiago_space(tiago, steps=40)
    other = LAM0.copy()
    other[9:21] = 0.0  # arm_1..arm_4 still
    R1, R2 = space.metric(LAM0), space.metric(other)
    rel = np.linalg.norm(R1 - R2) / np.linalg.norm(R1)
    assert rel > 5e-3
    # ...while on a constant-inertia base (arm held) the metric does not depend on lambda
    base = nhplan.load_system(TIAGO_NO_HAND, "differential_drive")
    bspace = nhplan.EndogenousSpace(base, [0, 0, 0], 5.0, nhplan.TrigonometricBasis(1), 40)
    lb = np.array([0.5, 0, 0.1, 0, 0.2, 0])
    np.testing.assert_allclose(bspace.metric(lb), bspace.metric(2 * lb), rtol=1e-12, atol=1e-12)


# -- TIAGo: immobilization (paper sec. 5.1, eq. (46)) with a configuration-dependent metric ---
@pytest.fixture(scope="module")
def tiago_immobilization(tiago):
    space = tiago_space(tiago, steps=60)
    out = {
        inv: nhplan.immobilize(space, LAM0, F0, inverse=inv, theta_end=0.3, samples=11)
        for inv in ("dc", "pinv")
    }
    return space, out


def test_tiago_dc_immobilization_stays_put_pinv_drifts(tiago_immobilization):
    space, res = tiago_immobilization
    dc, pv = res["dc"], res["pinv"]
    assert dc.max_drift <= 1e-6  # measured 4e-13
    assert pv.max_drift >= 1e-3  # measured 1.7e-2
    # the internal force did move the system: lambda changed by the same order in both
    assert np.linalg.norm(dc.lam[-1] - dc.lam[0]) > 0.03
    assert np.linalg.norm(pv.lam[-1] - pv.lam[0]) > 0.03
    # and y is the tool frame's position K(lambda) at every sample
    np.testing.assert_allclose(dc.y[-1], space.endpoint(dc.lam[-1]), atol=1e-12)


def test_tiago_immobilization_metric_changes_along_theta(tiago_immobilization):
    """What makes this case beyond the paper's Pioneer: R(lambda(theta)) is not constant."""
    space, res = tiago_immobilization
    lam = res["dc"].lam
    R0, R1 = space.metric(lam[0]), space.metric(lam[-1])
    assert np.linalg.norm(R1 - R0) / np.linalg.norm(R0) > 1e-4  # measured 5e-4
    # and F(q(t)) changes along one motion, through the arm's posture
    q = space.rollout(lam[0]).q
    Fs = np.array([space.system.F(qk) for qk in q[::10]])
    assert np.abs(Fs - Fs[0]).max() / np.abs(Fs[0]).max() > 5e-3  # measured 1.4e-2


# -- TIAGo: an end-effector goal 0.5 m beyond the arm's reach ----------------------------------
def arm_length_and_shoulder(system, q):
    """Total link length from the shoulder (arm_1's axis) to the tool frame [m] and the
    shoulder's world position, at state ``q``."""
    model = system.robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, system.pin_configuration(q))
    pts = [data.oMi[model.getJointId(j)].translation.copy() for j in ARM]
    pts.append(data.oMf[model.getFrameId("arm_tool_link")].translation.copy())
    return sum(np.linalg.norm(b - a) for a, b in zip(pts, pts[1:], strict=False)), pts[0]


def test_reach_bound_is_an_upper_bound_of_the_arm(tiago):
    """The link-length sum does not depend on the posture and bounds |tool - shoulder|; the
    shoulder moves only vertically with the torso (so a horizontal distance beyond it is out
    of reach for every torso height and arm posture while the base stays put)."""
    full = nhplan.load_system(TIAGO_NO_HAND, "mobile_manipulator", frame="arm_tool_link")
    assert [j.name for j in full.joints] == ["torso_lift_joint", *ARM]
    rng = np.random.default_rng(3)
    q = np.zeros(full.n)
    L0, s0 = arm_length_and_shoulder(full, q)
    assert 0.7 < L0 < 0.9  # measured 0.805 m
    for _ in range(200):
        q = np.zeros(full.n)
        q[3] = rng.uniform(0.0, 0.35)  # torso limits
        q[4:] = rng.uniform(-np.pi, np.pi, 7)
        L, s = arm_length_and_shoulder(full, q)
        assert L == pytest.approx(L0, abs=1e-9)
        np.testing.assert_allclose(s[:2], s0[:2], atol=1e-12)
        assert np.linalg.norm(full.k(q) - s) <= L + 1e-12


@pytest.mark.parametrize("inverse", ["dc", "pinv"])
def test_tiago_reaches_a_goal_beyond_the_arm(tiago, inverse):
    length, shoulder = arm_length_and_shoulder(tiago, Q0)
    goal = np.array([1.5, 0.5, 0.9])
    beyond = np.linalg.norm(goal[:2] - shoulder[:2]) - length
    assert beyond >= 0.5  # measured 0.68 m beyond the total link length
    space = tiago_space(tiago, steps=60)
    res = nhplan.plan_motion(
        space, LAM0, goal, inverse=inverse, mode="adaptive", tol=1e-4, max_iterations=100
    )
    assert res.converged, res.reason
    assert res.error < 1e-4
    np.testing.assert_allclose(space.endpoint(res.lam), goal, atol=1e-4)
    # the base had to move: the tool is within the arm's length of the final shoulder
    q_end = res.trajectory.q[-1]
    length_end, shoulder_end = arm_length_and_shoulder(tiago, q_end)
    assert np.linalg.norm(goal - shoulder_end) <= length_end
    assert np.linalg.norm(q_end[:2] - Q0[:2]) > beyond
    assert np.all(np.isfinite(res.trajectory.q))
