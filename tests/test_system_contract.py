"""What every system kind satisfies (the ``ControlSystem`` contract): A G = 0, F symmetric
positive definite, exact derivatives against finite differences, Pinocchio's kinetic energy and
configuration velocities, F_batch, constant mass matrices where physics says, pickling, the
solver protocol, the drawing hooks, and the URDF joint limits."""

from __future__ import annotations

import pickle

import numpy as np
import pinocchio as pin
import pytest
from helpers import (
    ALL,
    PROPERTY,
    URDF,
    central_differences,
    state_and_control,
    system,
    wheel_contacts,
)
from hypothesis import given
from hypothesis import strategies as st

import nhplan


@pytest.mark.parametrize("name", ALL)
@PROPERTY
@given(data=st.data())
def test_constraints_annihilate_G(name, data):
    s = system(name)
    q, _ = state_and_control(s, data)
    A, G = s.constraint_matrix(q), s.G(q)
    assert A.shape == (s.n - s.m, s.n) and G.shape == (s.n, s.m)
    if A.size:
        np.testing.assert_allclose(A @ G, 0, atol=1e-12)
        assert np.linalg.matrix_rank(A) == s.n - s.m
    assert np.linalg.matrix_rank(G) == s.m


@pytest.mark.parametrize("name", ALL)
@PROPERTY
@given(data=st.data())
def test_F_symmetric_positive_definite(name, data):
    s = system(name)
    q, _ = state_and_control(s, data)
    F = s.F(q)
    assert F.shape == (s.m, s.m)
    np.testing.assert_array_equal(F, F.T)
    eig = np.linalg.eigvalsh(F)
    if name == "ball":  # singular exactly at the poles, sin(theta) = 0
        assert eig.min() >= -1e-15
        assert eig.min() == pytest.approx(0.014 * min(np.sin(q[3]) ** 2, 1), abs=1e-12)
    else:
        assert eig.min() > 0


@pytest.mark.parametrize("name", ALL)
@PROPERTY
@given(data=st.data())
def test_dGu_dq_against_finite_differences(name, data):
    s = system(name)
    q, u = state_and_control(s, data)
    fd = central_differences(lambda x: s.G(x) @ u, q, 1e-6)
    np.testing.assert_allclose(s.dGu_dq(q, u), fd, atol=1e-6)


@pytest.mark.parametrize("name", ALL)
@PROPERTY
@given(data=st.data())
def test_C_against_finite_differences(name, data):
    s = system(name)
    q, _ = state_and_control(s, data)
    fd = central_differences(s.k, q, 1e-6)
    np.testing.assert_allclose(s.C(q), fd, atol=1e-6)


@pytest.mark.parametrize("name", ALL)
@PROPERTY
@given(data=st.data())
def test_kinetic_energy_is_pinocchios(name, data):
    s = system(name)
    q, u = state_and_control(s, data)
    v_pin = s.pin_velocity_map(q) @ u
    ke = pin.computeKineticEnergy(
        s.robot.model, s.robot.model.createData(), s.pin_configuration(q), v_pin
    )
    assert 0.5 * u @ s.F(q) @ u == pytest.approx(ke, rel=1e-10, abs=1e-14)


@pytest.mark.parametrize("name", ALL)
@PROPERTY
@given(data=st.data())
def test_pin_velocity_is_the_derivative_of_pin_configuration(name, data):
    """v_pin = V(q) u equals d/dt q_pin(q(t)) along q' = G u (finite differences on
    Pinocchio's manifold); wheel spins are not states, so their rows are checked by rolling
    (next test)."""
    s = system(name)
    q, u = state_and_control(s, data)
    model = s.robot.model
    h = 1e-6
    dq = s.G(q) @ u
    fd = pin.difference(model, s.pin_configuration(q - h * dq), s.pin_configuration(q + h * dq))
    fd /= 2 * h
    v = s.pin_velocity_map(q) @ u
    rows = np.ones(model.nv, bool)
    for j, _ in wheel_contacts(s):
        rows[model.idx_vs[j]] = False
        assert fd[model.idx_vs[j]] == 0.0  # wheel angles are held, not states
    np.testing.assert_allclose(v[rows], fd[rows], atol=1e-6)


@pytest.mark.parametrize("name", ALL)
def test_F_batch_equals_F(name):
    s = system(name)
    Q = np.random.default_rng(4).uniform(-1.2, 1.2, size=(7, s.n))
    Fb = s.F_batch(Q)
    assert Fb.shape == (7, s.m, s.m)
    for q, F in zip(Q, Fb, strict=True):
        np.testing.assert_allclose(F, s.F(q), rtol=1e-12, atol=1e-15)
        V = s.pin_velocity_map(q)
        M = s.robot._crba(s.pin_configuration(q))
        np.testing.assert_allclose(F, V.T @ M @ V, rtol=1e-10, atol=1e-14)


def test_constant_mass_matrix_where_physics_says():
    assert system("pioneer").mass_matrix_is_constant
    assert system("ball").mass_matrix_is_constant
    assert system("tiago_base").mass_matrix_is_constant  # arm held, wheel angles held
    assert not system("arm3r").mass_matrix_is_constant
    assert not system("tiago_mm").mass_matrix_is_constant


def test_constant_mass_matrix_is_one_test_at_the_given_configurations():
    arm = system("arm3r").robot
    q0, q1 = np.zeros(3), np.array([0.0, 1.0, 0.0])
    assert arm.constant_mass_matrix([q0, q0]) is not None
    assert arm.constant_mass_matrix([q0, q1]) is None
    M = arm.constant_mass_matrix([q0])
    np.testing.assert_array_equal(M, arm.mass_matrix(q0))
    assert not M.flags.writeable


def test_systems_pickle():
    for name in ("pioneer", "ball", "arm3r", "car"):
        s = system(name)
        again = pickle.loads(pickle.dumps(s))
        q = np.full(s.n, 0.3)
        np.testing.assert_allclose(again.F(q), s.F(q), atol=0)
        np.testing.assert_allclose(again.G(q), s.G(q), atol=0)


# -- the System contract: hooks the solver and the faces ask ---------------------------------
def test_every_kind_and_the_references_satisfy_the_solver_protocol():
    from reference import Ball, Unicycle

    from nhplan.systems import ControlSystem

    for name in ALL:
        assert isinstance(system(name), ControlSystem)
    assert isinstance(Unicycle(), ControlSystem) and isinstance(Ball(), ControlSystem)
    assert not isinstance(object(), ControlSystem)


def test_drawing_hooks_follow_the_kind():
    Q = np.random.default_rng(12).uniform(-1.0, 1.0, size=(4, 3))
    pioneer, arm, ball = system("pioneer"), system("arm3r"), system("ball")
    np.testing.assert_array_equal(pioneer.planar_path(Q), Q[:, :2])
    assert pioneer.output_path(Q) is None
    ee = np.array([arm.k(q)[:2] for q in Q])
    np.testing.assert_array_equal(arm.planar_path(Q), ee)
    assert pioneer.display_frame() == ("joint", 1)
    assert arm.display_frame() == ("frame", arm.robot.frame_id("ee"))
    assert ball.rolling_markers and not pioneer.rolling_markers and not arm.rolling_markers
    mm = system("tiago_mm")
    Qm = np.random.default_rng(13).uniform(-0.5, 0.5, size=(3, mm.n))
    np.testing.assert_array_equal(mm.planar_path(Qm), Qm[:, :2])
    np.testing.assert_array_equal(mm.output_path(Qm), np.array([mm.k(q)[:2] for q in Qm]))


# -- URDF joint limits (reported, not enforced) ------------------------------------------------
def test_limit_violations_read_the_urdf_limits():
    car = nhplan.load_system(URDF / "car.urdf", kind="car")
    Q = np.zeros((3, 4))
    Q[:, 3] = [0.0, 0.3, 0.6]  # Ackermann: the inner wheel turns more than the bicycle angle
    inner = max(abs(a) for a in car.steering_angles(0.6))
    notes = car.limit_violations(Q)
    assert (inner > 0.7) == bool(notes), (inner, notes)
    Q[:, 3] = [0.0, 0.2, 0.4]
    assert car.limit_violations(Q) == []
    Q[:, 3] = [0.0, -1.2, 0.0]
    notes = car.limit_violations(Q)
    assert len(notes) == 2 and all("URDF limits [-0.7, 0.7]" in n for n in notes)
    arm = nhplan.load_system(URDF / "planar_3r.urdf", kind="manipulator", frame="ee")
    lo, hi = arm.state_limits()
    np.testing.assert_allclose(hi, 2 * np.pi)
    np.testing.assert_allclose(lo, -2 * np.pi)
    assert arm.limit_violations(np.array([[0.0, 1.0, -1.0], [7.0, 0.0, 0.0]])) == [
        "joint1 [rad] spans [0, 7], outside the URDF limits [-6.283, 6.283]"
    ]
