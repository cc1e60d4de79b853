"""Short warnings and did-you-mean: the missing-mesh warning is one short line (the full list on
the warning), a batch forwards it from its workers once, the base pose of a differential drive
is not an unlimited joint, misspelt frame and joint names name the nearest valid ones."""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import cli, cli_process

from nhplan.exceptions import MeshWarning
from nhplan.robot import load_robot

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "published"
BOX = '<geometry><box size="0.40 0.26 0.01"/></geometry>'


def _pioneer_with_missing_mesh(folder: Path) -> Path:
    """The Pioneer with its chassis box replaced by a mesh of a package that is not there."""
    text = (ROOT / "urdf" / "pioneer2dx.urdf").read_text()
    assert text.count(BOX) == 1
    mesh = '<geometry><mesh filename="package://gone_pkg/meshes/chassis.stl"/></geometry>'
    urdf = folder / "pioneer_missing.urdf"
    urdf.write_text(text.replace(BOX, mesh))
    return urdf


def _caught(path: Path) -> list:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load_robot(path)
    return [w for w in caught if issubclass(w.category, MeshWarning)]


# -- 1. one short line, the full list kept ----------------------------------------------------
@pytest.mark.parametrize("name", ["stretch_s2.urdf", "fetch.urdf", "husky.urdf"])
def test_the_mesh_warning_is_one_short_line_with_count_first_files_and_fix(name):
    [w] = _caught(DATA / name)
    text, warning = str(w.message), w.message
    missing = warning.missing
    links = list(dict.fromkeys(link for link, *_ in missing))
    files = list(dict.fromkeys(f.rsplit("/", 1)[-1] for _l, _k, f, _w in missing))
    assert "\n" not in text and len(text) < 200
    assert text.startswith(f"{name}: meshes of {len(links)} link(s) do not resolve (")
    shown = text.split(" (", 1)[1].split(")", 1)[0].split(", ")
    more = int(shown[-1].split()[0][1:]) if shown[-1].endswith(" more") else 0
    names = [s for s in shown if not s.endswith(" more")]
    assert 1 <= len(names) <= 3 and names == files[: len(names)]
    assert len(names) + more == len(files)  # the count of the rest is right
    assert text.endswith("set robot.package_dirs / --package-dir / ROS_PACKAGE_PATH")
    # the full list: every link named, the package and where it was searched
    assert all(repr(link) in warning.details for link in links)
    assert str(DATA / name) in warning.details and "not found in" in warning.details
    again = pickle.loads(pickle.dumps(warning))  # as a worker sends it
    assert (str(again), again.details, again.missing) == (text, warning.details, missing)


def test_without_packages_the_fix_is_to_put_the_files_where_the_urdf_names_them(tmp_path):
    text = (ROOT / "urdf" / "pioneer2dx.urdf").read_text()
    (tmp_path / "r.urdf").write_text(text.replace(BOX, '<geometry><mesh filename="m/a.stl"/>'
                                                       "</geometry>"))  # fmt: skip
    [w] = _caught(tmp_path / "r.urdf")
    assert str(w.message) == (
        "r.urdf: meshes of 1 link(s) do not resolve (a.stl); "
        "put the files where the URDF names them"
    )
    assert [m[:3] for m in w.message.missing] == [("base_link", "visual", "m/a.stl")]


def test_debug_adds_the_full_line():
    husky = DATA / "husky.urdf"
    short = cli("inspect", husky, "--system", "differential_drive")  # main, in-process
    full = cli_process("inspect", husky, "--system", "differential_drive", "--debug")
    assert short.returncode == full.returncode == 0
    [line] = short.stderr.splitlines()
    assert line.startswith("nhplan inspect: warning: husky.urdf: meshes of ")
    first, second = full.stderr.splitlines()
    assert first == line and "link 'front_left_wheel': package://husky_description" in second


# -- 2. a batch forwards its workers' warning once --------------------------------------------
@pytest.mark.parametrize("quiet", [True, False])
def test_a_batch_gives_the_workers_mesh_warning_once_as_the_run_does(tmp_path, quiet):
    urdf = _pioneer_with_missing_mesh(tmp_path)
    run = (ROOT / "configs" / "pioneer_plan.yaml").read_text()
    run = run.replace("../urdf/pioneer2dx.urdf", urdf.name).replace("[dc, pinv]", "dc")
    run = run.replace("{animation: true, plots: true}", "{animation: false, plots: false}")
    (tmp_path / "run.yaml").write_text(run)
    goals = ", ".join(f"{{task.goal: [{0.5 + 0.1 * i}, 0.5, 0]}}" for i in range(4))
    (tmp_path / "b.yaml").write_text(f"base: run.yaml\ncases: [{goals}]\n")
    quiet_flag = ["-q"] if quiet else []
    # the batch's parent in a fresh interpreter once (not quiet), in-process when quiet: the
    # workers are their own processes either way
    run_cli = cli if quiet else cli_process
    done = run_cli("batch", "b.yaml", "--out", "out", "--workers", 2, *quiet_flag, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = [line for line in done.stderr.splitlines() if "do not resolve" in line]
    assert lines == [
        "nhplan batch: warning: pioneer_missing.urdf: meshes of 1 link(s) do not resolve "
        "(chassis.stl); set robot.package_dirs / --package-dir / ROS_PACKAGE_PATH"
    ]
    assert "MeshWarning" not in done.stderr and "warnings.warn" not in done.stderr
    assert ".py:" not in done.stderr  # no source line of a raw Python warning
    assert len(list((tmp_path / "out").glob("*/dc/result.json"))) == 4


# -- 3. the base pose is no unlimited joint ---------------------------------------------------
def test_position_limits_warn_about_real_joints_only(tmp_path):
    import nhplan
    from nhplan.constraints import JointLimits
    from nhplan.constraints.base import ConstraintWarning

    pioneer = nhplan.load_system(ROOT / "urdf" / "pioneer2dx.urdf", "differential_drive")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ConstraintWarning)
        assert JointLimits(pioneer).missing == ()  # x, y, theta never have URDF limits
    text = (ROOT / "urdf" / "planar_3r.urdf").read_text()
    head, tail = text.split('<joint name="joint3" type="revolute">')
    limit = (
        '<limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="10"/>'
    )
    tail = tail.replace(limit, "", 1)
    (tmp_path / "arm.urdf").write_text(head + '<joint name="joint3" type="continuous">' + tail)
    arm = nhplan.load_system(tmp_path / "arm.urdf", "manipulator", frame="ee")
    with pytest.warns(ConstraintWarning) as record:
        jl = JointLimits(arm)
    assert len(record) == 1 and jl.missing == ("joint3 [rad]",)
    assert str(record[0].message).endswith(
        "the URDF sets no position limits for joint3 [rad]; planning without them"
    )
    assert jl.size == 4  # joint1 and joint2 each limited on both sides
    g = jl.values(np.array([[6.3, 0.0, 100.0]]), np.zeros((1, 3)))
    np.testing.assert_allclose(g[0], [6.3 - 2 * np.pi, -6.3 - 2 * np.pi, -2 * np.pi, -2 * np.pi])


# -- 4. did-you-mean for frame and joint names ------------------------------------------------
def _refusal(kind, urdf="planar_3r.urdf", **options) -> str:
    import nhplan
    from nhplan.exceptions import NhplanError

    with pytest.raises(NhplanError) as info:
        nhplan.load_system(ROOT / "urdf" / urdf, kind, **options)
    return str(info.value)


def test_a_misspelt_frame_or_joint_names_the_nearest_valid_ones():
    from nhplan.config.yaml_io import did_you_mean

    assert _refusal("manipulator", frame="e_e").endswith(
        "no frame named 'e_e' (did you mean 'ee'?); available: universe, base_link, joint1, "
        "link1, joint2, link2, joint3, link3, ee_joint, ee"
    )
    text = _refusal("manipulator", frame="ee", joints=["joint1", "jiont2"])
    assert "no joint named 'jiont2' (did you mean 'joint2'" in text
    near = did_you_mean("jiont2", ["joint1", "joint2", "joint3"], n=3)
    assert near.startswith("; did you mean 'joint2', ") and near.count("'") == 6
    text = _refusal("manipulator", frame="ee", joints=["joint1"], fixed={"joint_3": 0.1})
    assert "no joint named 'joint_3' (did you mean 'joint3', " in text
    text = _refusal("differential_drive", "pioneer2dx.urdf", wheels=["left_wheel", "right_wheel"])
    assert "'left_wheel' is not a wheel joint on the base (did you mean " in text
    assert "'left_wheel_joint'" in text.split("(did you mean", 1)[1].split(")")[0]
    # nothing near: no guess, the list as before
    text = _refusal("manipulator", frame="tool0")
    assert "did you mean" not in text and "no frame named 'tool0'; available: " in text
    assert did_you_mean("horizn", ["horizon", "steps"]) == "; did you mean 'horizon'?"


# -- 5. an immobilization in time says t [s] --------------------------------------------------
def test_the_result_line_of_an_immobilization_names_its_variable():
    from nhplan.tasks import for_record

    rec = {"max_drift": 1.25e-7, "theta": [0.0, 5.0, 10.0], "wall_time_s": 0.5}
    arm = for_record({"task": "immobilize", "system": "manipulator"})
    base = for_record({"task": "immobilize", "system": "differential_drive"})
    assert arm.result_lines("dc", rec, True, "") == [
        "[dc] max drift 1.250e-07 over t [s] in [0, 10], 0.50 s"
    ]
    assert base.result_lines("dc", rec, True, "") == [
        "[dc] max drift 1.250e-07 over theta in [0, 10], 0.50 s"
    ]
