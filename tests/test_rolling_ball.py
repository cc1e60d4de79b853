"""The rolling ball: F and G in closed form (the paper's matrices), the radius read from the
file, pose without spin or slip, and files that are not a ball."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import (
    PROPERTY,
    URDF,
    edited_urdf,
    system,
)
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import nhplan
from nhplan import ConstraintError


@PROPERTY
@given(arrays(float, 5, elements=st.floats(-4, 4)))
def test_ball_F_closed_form(q):
    s = system("ball")
    m, R = 1.0, 0.1
    I = 2 / 5 * m * R**2  # noqa: E741
    np.testing.assert_allclose(
        s.F(q), (I + m * R**2) * np.diag([np.sin(q[3]) ** 2, 1.0]), atol=1e-9
    )


@PROPERTY
@given(arrays(float, 5, elements=st.floats(-4, 4)))
def test_ball_G_is_the_papers_matrix(q):
    s = system("ball")
    R = 0.1
    s4, c4, s5, c5 = np.sin(q[3]), np.cos(q[3]), np.sin(q[4]), np.cos(q[4])
    paper = np.array([[R * s4 * s5, R * c5], [-R * s4 * c5, R * s5], [1, 0], [0, 1], [-c4, 0]])
    np.testing.assert_allclose(s.G(q), paper, atol=1e-15)
    np.testing.assert_allclose(s.k(q), q[[0, 1, 4]], atol=0)


def test_ball_read_from_file():
    s = system("ball")
    assert (s.radius, s.mass) == (0.1, 1.0)
    np.testing.assert_allclose(s.inertia, 0.004 * np.eye(3), atol=1e-15)


def test_ball_pose_no_spin_and_no_slip():
    """The Pinocchio pose realises rolling: contact point at rest, no vertical spin."""
    s = system("ball")
    model = s.robot.model
    data = model.createData()
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, u = rng.uniform(-2, 2, 5), rng.normal(size=2)
        v = s.pin_velocity_map(q) @ u
        pin.forwardKinematics(model, data, s.pin_configuration(q), v)
        vel = pin.getVelocity(model, data, 1, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert abs(vel.angular[2]) < 1e-12
        contact = vel.linear + np.cross(vel.angular, [0, 0, -0.1])
        np.testing.assert_allclose(contact, 0, atol=1e-12)
        assert data.oMi[1].translation[2] == pytest.approx(0.1, abs=1e-15)


def test_ball_without_sphere(tmp_path):
    path = edited_urdf(
        tmp_path, "cube.urdf", URDF / "rolling_ball.urdf",
        ('<geometry><sphere radius="0.1"/></geometry>',
         '<geometry><box size="0.2 0.2 0.2"/></geometry>'),
    )  # fmt: skip
    with pytest.raises(ConstraintError, match="cube.urdf.*expected a <sphere>"):
        nhplan.load_system(path, "rolling_ball")


def test_ball_with_moving_joints_refused():
    with pytest.raises(ConstraintError, match="planar_3r.urdf.*single rigid body"):
        nhplan.load_system(URDF / "planar_3r.urdf", "rolling_ball")
