"""Wheels read from URDFs: masses and radii as physics says, the TIAGo base's wheels, rolling
without slipping in Pinocchio, the axle pieces the car shares with the differential drive,
and wheel faults in the file (no pair, one wheel, no round geometry)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import (
    PROPERTY,
    URDF,
    edited_urdf,
    state_and_control,
    system,
    wheel_contacts,
)
from hypothesis import given
from hypothesis import strategies as st

import nhplan
from nhplan import ConstraintError


def test_heavy_wheels_change_F_as_physics_says(tmp_path):
    """F includes the wheels' own translation and spin: heavier wheels -> closed form."""
    text = (URDF / "pioneer2dx.urdf").read_text()
    mw, r, width, l_half = 3.0, 0.0825, 0.037, 0.163
    Is, It = mw * r**2 / 2, mw * r**2 / 4 + mw * width**2 / 12
    wheel_inertial = (
        '<mass value="0.5"/>\n      <inertia ixx="0.00090782291666666667" ixy="0" ixz="0" '
        'iyy="0.0017015625" iyz="0"\n               izz="0.00090782291666666667"/>'
    )
    assert text.count(wheel_inertial) == 2
    heavy = text.replace(
        wheel_inertial,
        f'<mass value="{mw}"/><inertia ixx="{It!r}" ixy="0" ixz="0" iyy="{Is!r}" iyz="0" '
        f'izz="{It!r}"/>',
    )
    path = tmp_path / "heavy_pioneer.urdf"
    path.write_text(heavy)
    s = nhplan.load_system(path, "differential_drive")
    mb, Ib = 7.17, 0.21433085416666667
    expected = np.diag(
        [
            mb + 2 * mw + 2 * Is / r**2,
            Ib + 2 * It + 2 * mw * l_half**2 + 2 * Is * l_half**2 / r**2,
        ]
    )
    np.testing.assert_allclose(s.F(np.zeros(3)), expected, rtol=1e-12, atol=1e-15)
    assert abs(s.F(np.zeros(3))[0, 0] - 8.67) > 1.0


def test_tiago_base_wheels_read_from_its_urdf():
    s = system("tiago_base")
    assert s.radius == pytest.approx(0.0985, abs=1e-12)
    assert s.track == pytest.approx(0.4044, abs=1e-12)
    assert [w.joint for w in s.wheels] == ["wheel_left_joint", "wheel_right_joint"]


@pytest.mark.parametrize("name", ["pioneer", "car", "tiago_base", "tiago_mm"])
@PROPERTY
@given(data=st.data())
def test_wheels_roll_without_slipping_in_pinocchio(name, data):
    """With v_pin = V(q) u every wheel's contact point (centre - r e_z) is at rest."""
    s = system(name)
    q, u = state_and_control(s, data)
    model = s.robot.model
    pdata = model.createData()
    pin.forwardKinematics(model, pdata, s.pin_configuration(q), s.pin_velocity_map(q) @ u)
    contacts = wheel_contacts(s)
    assert len(contacts) == (4 if name == "car" else 2)
    for j, radius in contacts:
        vel = pin.getVelocity(model, pdata, j, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        contact = vel.linear + np.cross(vel.angular, [0.0, 0.0, -radius])
        np.testing.assert_allclose(contact, 0, atol=1e-9)


def test_the_car_and_the_differential_drive_share_the_axle_pieces():
    """The car's rear-axle velocity map is the one a differential drive on the same axle has."""
    car = system("car")
    dd = nhplan.load_system(URDF / "car.urdf", "differential_drive")
    assert [w.joint for w in car.rear] == [w.joint for w in dd.wheels]
    np.testing.assert_array_equal(car.axle.velocity_map(car.robot.model.nv), dd.pin_velocity_map(0))
    # straight ahead (delta = 0) the car's V(q) for v is the drive's V column for v plus the
    # front wheels' spin
    V = car.pin_velocity_map(np.zeros(4))[:, 0]
    rear = [w.info.idx_v for w in car.rear] + [0, 1, 2]
    np.testing.assert_allclose(V[rear], dd.pin_velocity_map(0)[rear, 0], atol=1e-15)


def test_no_wheel_pair(tmp_path):
    with pytest.raises(ConstraintError, match="planar_3r.urdf.*no wheel pair.*found no wheel"):
        nhplan.load_system(URDF / "planar_3r.urdf", "differential_drive")


def test_only_one_wheel(tmp_path):
    path = edited_urdf(
        tmp_path, "one_wheel.urdf", URDF / "pioneer2dx.urdf",
        ('<joint name="right_wheel_joint" type="continuous">',
         '<joint name="right_wheel_joint" type="fixed">'),
    )  # fmt: skip
    with pytest.raises(ConstraintError, match="one_wheel.urdf.*only one wheel joint 'left_wheel"):
        nhplan.load_system(path, "differential_drive")


def test_wheel_without_round_geometry(tmp_path):
    path = edited_urdf(
        tmp_path, "square_wheels.urdf", URDF / "pioneer2dx.urdf",
        ('<geometry><cylinder radius="0.0825" length="0.037"/></geometry>',
         '<geometry><box size="0.1 0.1 0.1"/></geometry>'),
    )  # fmt: skip
    with pytest.raises(ConstraintError, match="square_wheels.urdf.*no cylinder or sphere"):
        nhplan.load_system(path, "differential_drive")
