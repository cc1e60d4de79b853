"""The constraint layer: closed forms (Pioneer F, ball F and G, 3R M, bicycle G), properties of
every system (A G = 0, F symmetric positive definite, exact derivatives against finite
differences, Pinocchio's kinetic energy, velocities against Pinocchio's configuration), the
wheels read from real URDFs, and bad input."""

from __future__ import annotations

import json
import pathlib
import pickle

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import nhplan
from nhplan import ConfigError, ConstraintError, FrameNotFound, ModelError
from nhplan.systems.inspect import inspect_json, inspect_text

URDF = pathlib.Path(__file__).resolve().parent.parent / "urdf"
TIAGO = "erd:tiago_description/robots/tiago.urdf"
TIAGO_ARM = [f"arm_{i}_joint" for i in range(1, 8)]

SPECS = {
    "pioneer": (URDF / "pioneer2dx.urdf", "differential_drive", {}),
    "ball": (URDF / "rolling_ball.urdf", "rolling_ball", {}),
    "arm3r": (URDF / "planar_3r.urdf", "manipulator", {"frame": "ee"}),
    "car": (URDF / "car.urdf", "car", {}),
    "tiago_base": (TIAGO, "differential_drive", {}),
    "tiago_mm": (
        TIAGO,
        "mobile_manipulator",
        {"frame": "arm_tool_link", "joints": ["torso_lift_joint", *TIAGO_ARM]},
    ),
}
_CACHE: dict = {}


def system(name):
    if name not in _CACHE:
        path, kind, options = SPECS[name]
        _CACHE[name] = nhplan.load_system(path, kind, **options)
    return _CACHE[name]


def wheel_contacts(sys_):
    """(joint index, radius) of every rolling wheel of a wheeled system."""
    if sys_.kind == "car":
        out = [(w.info.index, w.radius) for w in sys_.rear]
        return out + [(sw.wheel.index, sw.radius) for sw in sys_.steered]
    if sys_.kind in ("differential_drive", "mobile_manipulator"):
        return [(w.info.index, w.radius) for w in sys_.wheels]
    return []


PROPERTY = settings(derandomize=True, max_examples=25, deadline=None)
small = st.floats(-1.2, 1.2, allow_nan=False, allow_infinity=False)


def state_and_control(sys_, data):
    q = data.draw(arrays(float, sys_.n, elements=small), label="q")
    u = data.draw(arrays(float, sys_.m, elements=st.floats(-2, 2)), label="u")
    return q, u


# -- closed forms ----------------------------------------------------------------------------
def test_pioneer_F_is_the_papers_diag():
    s = system("pioneer")
    rng = np.random.default_rng(0)
    for q in rng.uniform(-3, 3, size=(5, 3)):
        np.testing.assert_allclose(s.F(q), np.diag([8.67, 0.256]), atol=1e-6)
        np.testing.assert_allclose(s.F(q), np.diag([8.67, 0.256]), atol=1e-12)
        th = q[2]
        np.testing.assert_allclose(
            s.G(q)[:3], [[np.cos(th), 0], [np.sin(th), 0], [0, 1]], atol=1e-15
        )
    assert (s.radius, s.track) == (0.0825, 0.326)
    assert [w.joint for w in s.wheels] == ["left_wheel_joint", "right_wheel_joint"]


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


def arm_M_closed_form(q):
    r"""Planar 3R, unit rods (m = l = 1, centre 1/2, I_c = 1/12), derived by hand:
    M_ij = sum_k m J_vk^T J_vk + I_c J_wk^T J_wk over the links' centres."""
    c2, c3, c23 = np.cos(q[1]), np.cos(q[2]), np.cos(q[1] + q[2])
    M11 = 4 + 3 * c2 + c3 + c23
    M12 = 5 / 3 + 3 / 2 * c2 + c3 + 1 / 2 * c23
    M13 = 1 / 3 + 1 / 2 * c3 + 1 / 2 * c23
    M22 = 5 / 3 + c3
    M23 = 1 / 3 + 1 / 2 * c3
    M33 = 1 / 3
    return np.array([[M11, M12, M13], [M12, M22, M23], [M13, M23, M33]])


def arm_M_by_summation(q):
    """The same inertia, summed numerically over the three rods' centre Jacobians."""
    a = np.cumsum(q)
    M = np.zeros((3, 3))
    for k in range(3):
        Jv = np.zeros((2, 3))
        for j in range(k + 1):
            # centre of link k relative to joint j
            dx = sum(np.cos(a[i]) for i in range(j, k)) + 0.5 * np.cos(a[k])
            dy = sum(np.sin(a[i]) for i in range(j, k)) + 0.5 * np.sin(a[k])
            Jv[:, j] = [-dy, dx]
        Jw = np.array([[1.0 if j <= k else 0.0 for j in range(3)]])
        M += Jv.T @ Jv + Jw.T @ Jw / 12
    return M


@PROPERTY
@given(arrays(float, 3, elements=st.floats(-4, 4)))
def test_3r_M_closed_form(q):
    s = system("arm3r")
    np.testing.assert_allclose(s.M(q), arm_M_closed_form(q), atol=1e-12)
    np.testing.assert_allclose(arm_M_by_summation(q), arm_M_closed_form(q), atol=1e-12)


def test_3r_output_and_dimensions():
    s = system("arm3r")
    assert (s.n, s.m, s.r, s.planar, s.holonomic) == (3, 3, 2, True, True)
    q = np.array([0.0, np.pi / 3, 0.0])
    a = np.cumsum(q)
    np.testing.assert_allclose(s.k(q), [np.cos(a).sum(), np.sin(a).sum()], atol=1e-12)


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


def test_tiago_base_wheels_read_from_its_urdf():
    s = system("tiago_base")
    assert s.radius == pytest.approx(0.0985, abs=1e-12)
    assert s.track == pytest.approx(0.4044, abs=1e-12)
    assert [w.joint for w in s.wheels] == ["wheel_left_joint", "wheel_right_joint"]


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


def test_differential_drive_holds_other_joints_fixed():
    free = system("tiago_base")
    held = nhplan.load_system(TIAGO, "differential_drive", fixed={"arm_1_joint": 1.5})
    assert np.abs(free.F(np.zeros(3)) - held.F(np.zeros(3))).max() > 1e-3
    assert held.mass_matrix_is_constant  # arm held: M does not depend on (x, y, theta)


# -- properties of every system ------------------------------------------------------------
ALL = list(SPECS)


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
    h = 1e-6
    fd = np.column_stack([(s.G(q + h * e) @ u - s.G(q - h * e) @ u) / (2 * h) for e in np.eye(s.n)])
    np.testing.assert_allclose(s.dGu_dq(q, u), fd, atol=1e-6)


@pytest.mark.parametrize("name", ALL)
@PROPERTY
@given(data=st.data())
def test_C_against_finite_differences(name, data):
    s = system(name)
    q, _ = state_and_control(s, data)
    h = 1e-6
    fd = np.column_stack([(s.k(q + h * e) - s.k(q - h * e)) / (2 * h) for e in np.eye(s.n)])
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


@PROPERTY
@given(arrays(float, 3, elements=small), arrays(float, 3, elements=st.floats(-2, 2)))
def test_3r_holonomic_extras(q, qd):
    s = system("arm3r")
    h = 1e-6
    np.testing.assert_allclose(s.M(q), s.F(q), atol=0)
    np.testing.assert_allclose(s.J(q), s.C(q), atol=0)
    Mdot = (s.M(q + h * qd) - s.M(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(s.M_dot(q, qd), Mdot, atol=1e-6)
    Jdot_qd = (s.J(q + h * qd) - s.J(q - h * qd)) / (2 * h) @ qd
    np.testing.assert_allclose(s.Jdot_qdot(q, qd), Jdot_qd, atol=1e-6)


def test_systems_pickle():
    for name in ("pioneer", "ball", "arm3r", "car"):
        s = system(name)
        again = pickle.loads(pickle.dumps(s))
        q = np.full(s.n, 0.3)
        np.testing.assert_allclose(again.F(q), s.F(q), atol=0)
        np.testing.assert_allclose(again.G(q), s.G(q), atol=0)


# -- every shipped URDF loads with its kind ---------------------------------------------------
INTENDED = {
    "pioneer2dx.urdf": ("differential_drive", {}),
    "rolling_ball.urdf": ("rolling_ball", {}),
    "planar_3r.urdf": ("manipulator", {"frame": "ee"}),
    "car.urdf": ("car", {}),
}


@pytest.mark.parametrize("path", sorted(URDF.glob("*.urdf")), ids=lambda p: p.name)
def test_every_shipped_urdf_loads_with_its_kind(path):
    assert path.name in INTENDED, f"add {path.name} to INTENDED with its kind"
    kind, options = INTENDED[path.name]
    s = nhplan.load_system(path, kind, **options)
    q = np.full(s.n, 0.2)
    assert np.all(np.isfinite(s.F(q))) and np.linalg.eigvalsh(s.F(q)).min() > 0
    assert s.robot.visual_model.ngeoms > 0


# -- inspect ------------------------------------------------------------------------------
def test_inspect_json_and_text():
    s = system("pioneer")
    info = inspect_json(s, [1.0, 0.0, np.pi / 4])
    json.dumps(info)  # JSON-safe
    assert info["radius"] == 0.0825 and info["track"] == 0.326
    np.testing.assert_allclose(info["F"], np.diag([8.67, 0.256]), atol=1e-12)
    np.testing.assert_allclose(
        info["G"], [[np.sqrt(0.5), 0], [np.sqrt(0.5), 0], [0, 1]], atol=1e-15
    )
    assert [w["joint"] for w in info["wheels"]] == ["left_wheel_joint", "right_wheel_joint"]
    text = inspect_text(s)
    assert "radius: 0.0825 m" in text and "track: 0.326 m" in text and "8.67" in text
    with pytest.raises(nhplan.InputError, match="3 numbers"):
        inspect_json(s, [1.0, 2.0])


# -- bad input ------------------------------------------------------------------------------
def _edited(tmp_path, name, src, *replacements):
    text = src.read_text()
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ModelError, match="absent.urdf"):
        nhplan.load_system(tmp_path / "absent.urdf", "differential_drive")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="bad.urdf: malformed XML"):
        nhplan.load_system(bad, "rolling_ball")


def test_no_wheel_pair(tmp_path):
    with pytest.raises(ConstraintError, match="planar_3r.urdf.*no wheel pair.*found no wheel"):
        nhplan.load_system(URDF / "planar_3r.urdf", "differential_drive")


def test_only_one_wheel(tmp_path):
    path = _edited(
        tmp_path, "one_wheel.urdf", URDF / "pioneer2dx.urdf",
        ('<joint name="right_wheel_joint" type="continuous">',
         '<joint name="right_wheel_joint" type="fixed">'),
    )  # fmt: skip
    with pytest.raises(ConstraintError, match="one_wheel.urdf.*only one wheel joint 'left_wheel"):
        nhplan.load_system(path, "differential_drive")


def test_wheel_without_round_geometry(tmp_path):
    path = _edited(
        tmp_path, "square_wheels.urdf", URDF / "pioneer2dx.urdf",
        ('<geometry><cylinder radius="0.0825" length="0.037"/></geometry>',
         '<geometry><box size="0.1 0.1 0.1"/></geometry>'),
    )  # fmt: skip
    with pytest.raises(ConstraintError, match="square_wheels.urdf.*no cylinder or sphere"):
        nhplan.load_system(path, "differential_drive")


def test_ball_without_sphere(tmp_path):
    path = _edited(
        tmp_path, "cube.urdf", URDF / "rolling_ball.urdf",
        ('<geometry><sphere radius="0.1"/></geometry>',
         '<geometry><box size="0.2 0.2 0.2"/></geometry>'),
    )  # fmt: skip
    with pytest.raises(ConstraintError, match="cube.urdf.*expected a <sphere>"):
        nhplan.load_system(path, "rolling_ball")


def test_ball_with_moving_joints_refused():
    with pytest.raises(ConstraintError, match="planar_3r.urdf.*single rigid body"):
        nhplan.load_system(URDF / "planar_3r.urdf", "rolling_ball")


def test_car_without_steering(tmp_path):
    with pytest.raises(ConstraintError, match="pioneer2dx.urdf.*steered front wheel"):
        nhplan.load_system(URDF / "pioneer2dx.urdf", "car")


def test_unknown_kind_and_options():
    with pytest.raises(ConfigError, match="robot.system.*differential_drive.*car"):
        nhplan.load_system(URDF / "pioneer2dx.urdf", "hovercraft")
    with pytest.raises(ConfigError, match="robot.frame.*valid: wheels, fixed"):
        nhplan.load_system(URDF / "pioneer2dx.urdf", "differential_drive", frame="ee")
    with pytest.raises(ConfigError, match="robot.frame"):
        nhplan.load_system(URDF / "planar_3r.urdf", "manipulator")
    with pytest.raises(FrameNotFound, match="tool0.*ee"):
        nhplan.load_system(URDF / "planar_3r.urdf", "manipulator", frame="tool0")
    with pytest.raises(FrameNotFound, match="no joint named 'elbow'"):
        nhplan.load_system(URDF / "planar_3r.urdf", "manipulator", frame="ee", joints=["elbow"])
    with pytest.raises(ConfigError, match="robot.fixed.arm_1_joint"):
        nhplan.load_system(
            TIAGO, "mobile_manipulator", frame="arm_tool_link", fixed={"arm_1_joint": 0.1}
        )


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


def test_constant_mass_matrix_is_one_test_at_the_given_configurations():
    arm = system("arm3r").robot
    q0, q1 = np.zeros(3), np.array([0.0, 1.0, 0.0])
    assert arm.constant_mass_matrix([q0, q0]) is not None
    assert arm.constant_mass_matrix([q0, q1]) is None
    M = arm.constant_mass_matrix([q0])
    np.testing.assert_array_equal(M, arm.mass_matrix(q0))
    assert not M.flags.writeable
