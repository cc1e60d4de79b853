"""The robot model: URDF loading, package paths, errors, Pinocchio's M(q) and energy."""

from __future__ import annotations

import pathlib
import pickle

import numpy as np
import pinocchio as pin
import pytest

from nhplan import FrameNotFound, InputError, ModelError
from nhplan.robot import load_robot

URDF = pathlib.Path(__file__).resolve().parent.parent / "urdf"
TIAGO = "erd:tiago_description/robots/tiago.urdf"


def test_missing_file_names_the_file(tmp_path):
    path = tmp_path / "nothing_here.urdf"
    with pytest.raises(ModelError, match="nothing_here.urdf") as info:
        load_robot(path)
    assert "not found" in str(info.value)


def test_malformed_xml_names_the_file(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'></robot")
    with pytest.raises(ModelError, match="broken.urdf") as info:
        load_robot(path)
    assert "malformed XML" in str(info.value)


def test_not_a_robot_names_the_file(tmp_path):
    path = tmp_path / "empty.urdf"
    path.write_text("<robot name='x'></robot>")
    with pytest.raises(ModelError, match="empty.urdf"):
        load_robot(path)


def test_massless_model_refused(tmp_path):
    path = tmp_path / "massless.urdf"
    path.write_text("<robot name='x'><link name='a'/></robot>")
    with pytest.raises(ModelError, match="massless.urdf.*no mass"):
        load_robot(path)


def test_unknown_root_refused():
    with pytest.raises(InputError, match="planar"):
        load_robot(URDF / "planar_3r.urdf", root="floating")


def test_unknown_erd_file_names_it():
    with pytest.raises(ModelError, match="erd:nope/robot.urdf"):
        load_robot("erd:nope/robot.urdf")


def test_root_joints_dimensions():
    assert load_robot(URDF / "planar_3r.urdf").model.nq == 3
    pioneer = load_robot(URDF / "pioneer2dx.urdf", root="planar")
    assert (pioneer.model.nq, pioneer.model.nv) == (4 + 2 * 2, 3 + 2)  # continuous wheels: cos/sin
    ball = load_robot(URDF / "rolling_ball.urdf", root="free_flyer")
    assert (ball.model.nq, ball.model.nv) == (7, 6)


def test_frame_not_found_lists_frames():
    robot = load_robot(URDF / "planar_3r.urdf")
    with pytest.raises(FrameNotFound) as info:
        robot.frame_id("tool0")
    assert "ee" in info.value.available and "planar_3r.urdf" in str(info.value)
    assert robot.frame_id("ee") == robot.model.getFrameId("ee")


def test_frame_placement_of_3r_tip():
    robot = load_robot(URDF / "planar_3r.urdf")
    q = np.array([0.4, -0.3, 1.2])
    p = robot.frame_placement(q, "ee").translation
    a = np.cumsum(q)
    np.testing.assert_allclose(p[:2], [np.cos(a).sum(), np.sin(a).sum()], atol=1e-12)


def test_mass_matrix_symmetric_and_equal_to_crba():
    robot = load_robot(TIAGO, root="planar")
    q = robot.random_configurations(1, seed=3)[0]
    M = robot.mass_matrix(q)
    np.testing.assert_array_equal(M, M.T)
    ref = pin.crba(robot.model, robot.model.createData(), q)
    np.testing.assert_allclose(np.triu(M), np.triu(ref), atol=1e-12)
    assert np.linalg.eigvalsh(M).min() > 0


def test_kinetic_energy_is_half_vMv():
    robot = load_robot(URDF / "planar_3r.urdf")
    rng = np.random.default_rng(5)
    q, v = rng.normal(size=3), rng.normal(size=3)
    assert robot.kinetic_energy(q, v) == pytest.approx(0.5 * v @ robot.mass_matrix(q) @ v, 1e-12)


def test_constant_mass_matrix_detected_honestly():
    ball = load_robot(URDF / "rolling_ball.urdf", root="free_flyer")
    assert ball.mass_matrix_is_constant  # one rigid body, body-frame velocity
    np.testing.assert_allclose(
        ball.mass_matrix(ball.neutral()), np.diag([1, 1, 1, 0.004, 0.004, 0.004]), atol=1e-15
    )
    pioneer = load_robot(URDF / "pioneer2dx.urdf", root="planar")
    assert pioneer.mass_matrix_is_constant  # axisymmetric wheels
    arm = load_robot(URDF / "planar_3r.urdf")
    assert not arm.mass_matrix_is_constant
    # the cached matrix is what crba gives anywhere
    q = pioneer.random_configurations(1, seed=9)[0]
    np.testing.assert_allclose(pioneer.mass_matrix(q), pioneer._crba(q), rtol=1e-12, atol=1e-14)


def test_tiago_meshes_resolve_through_package_paths():
    robot = load_robot(TIAGO, root="planar")
    visuals = robot.visual_model
    meshes = [g.meshPath for g in visuals.geometryObjects if g.meshPath.endswith((".stl", ".dae"))]
    assert meshes and all(pathlib.Path(p).is_file() for p in meshes)
    assert any(p.endswith("wheel.stl") for p in meshes)


def test_robot_pickles_by_reloading():
    robot = load_robot(URDF / "planar_3r.urdf")
    again = pickle.loads(pickle.dumps(robot))
    q = np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(again.mass_matrix(q), robot.mass_matrix(q), atol=0)
