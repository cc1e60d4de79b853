"""Robots' own URDFs, as their makers publish them.

The corpus is tests/data/published/ (meshes not shipped) with manifest.yaml: for each file the
kind, the options, and radius / track / wheelbase / mass / spin inertia read from the file by
hand. Every loadable file is loaded, its numbers checked, ``F``'s forward term compared with
the hand sum ``m_total + sum I_spin / r^2`` and a short motion planned (adaptive DC); the
broken files are refused with the reasons the manifest gives.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

import nhplan
from nhplan import (
    ConfigError,
    ConstraintError,
    EndogenousSpace,
    MeshWarning,
    ModelError,
    TrigonometricBasis,
    UnexpandedXacro,
    plan_motion,
)
from nhplan.cli import main

DATA = Path(__file__).parent / "data" / "published"
MANIFEST = yaml.safe_load((DATA / "manifest.yaml").read_text())["robots"]
LOADS = [r for r in MANIFEST if r["expect"] == "load"]
REFUSED = {r["file"]: r for r in MANIFEST if r["expect"] == "refuse"}
#: every loadable entry, plus its alternatives (one wheel pair named), as (id, entry, options)
CASES = [(r["file"], r, r["options"] or {}) for r in LOADS] + [
    (f"{r['file']}-{'-'.join(a['options']['wheels'])}", {**r, **a}, a["options"])
    for r in LOADS
    for a in r.get("alternatives", ())
]


def load(file: str, kind: str, **options):
    """``load_system`` on a corpus file, the mesh warning caught (and returned)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        system = nhplan.load_system(DATA / file, kind=kind, **options)
    return system, [w for w in caught if issubclass(w.category, MeshWarning)]


def short_plan(system):
    """Plan from lam0 to the output of another coefficient vector (reachable by construction):
    H = 1, 40 RK4 steps, adaptive DC."""
    H, m = 1, system.m
    space = EndogenousSpace(system, np.zeros(system.n), 2.0, TrigonometricBasis(H), steps=40)
    lam0 = np.zeros(m * (2 * H + 1))
    lam0[0], lam0[3] = 0.1, 0.05  # forward speed, then turning (yaw rate or steering rate)
    lam_goal = lam0.copy()
    lam_goal[[0, 1, 3, 5]] += [0.05, 0.04, 0.03, 0.02]
    goal = space.endpoint(lam_goal)
    result = plan_motion(
        space, lam0, goal, inverse="dc", mode="adaptive", tol=1e-6, max_iterations=200
    )
    return result, goal, space.endpoint(lam0)


@pytest.mark.parametrize(("case", "entry", "options"), CASES, ids=[c[0] for c in CASES])
def test_published_urdf_loads_with_the_hand_numbers_and_plans(case, entry, options):
    system, mesh_warnings = load(entry["file"], entry["kind"], **options)
    # meshes are not shipped: one warning line naming links and files, not an error
    assert len(mesh_warnings) == 1
    text, full = str(mesh_warnings[0].message), mesh_warnings[0].message.details
    assert "\n" not in text and len(text) < 200 and text.startswith(entry["file"] + ": meshes of ")
    assert re.search(r"link '[^']+': \S+\.(stl|STL|dae|mtl|obj)", full)  # the full list
    axle = system.axle
    for wheel in axle.rolling:
        assert wheel.radius == pytest.approx(entry["radius"], abs=1e-4)
    assert axle.track == pytest.approx(entry["track"], abs=1e-4)
    if entry["kind"] == "car":
        assert system.wheelbase == pytest.approx(entry["wheelbase"], abs=1e-4)
        for sw in system.steered:
            assert sw.radius == pytest.approx(entry["radius"], abs=1e-4)
    assert system.robot.total_mass == pytest.approx(entry["mass"], rel=1e-9)
    # F's forward term: driving straight at v moves every body with v and spins each rolling
    # wheel at v / r, hand sum from the manifest's numbers
    hand = entry["mass"] + entry["spin_inertia"] / entry["radius"] ** 2
    F = system.F(np.zeros(system.n))
    assert F[0, 0] == pytest.approx(hand, rel=1e-8)
    assert F[0, 0] == pytest.approx(entry["forward_F"], rel=1e-9)
    assert np.all(np.linalg.eigvalsh(F) > 0)
    result, goal, start = short_plan(system)
    assert np.linalg.norm(goal - start) > 1e-3  # a real motion
    assert result.converged, result.reason
    assert np.linalg.norm(result.y - goal) < 1e-6


def test_skid_steer_ties_each_side_and_names_one_pair_on_request():
    husky, _ = load("husky.urdf", "differential_drive")
    assert husky.axle.skid_steer and len(husky.axle.rolling) == 4
    # turning on the spot: the wheels of a side spin together, the sides opposite
    V = husky.pin_velocity_map(np.zeros(3))
    spins = {w.joint: V[w.info.idx_v] for w in husky.axle.rolling}
    half = husky.axle.track / 2 / husky.axle.radius
    for name, (v, w) in spins.items():
        side = 1.0 if "left" in name else -1.0
        assert v == pytest.approx(1 / husky.axle.radius) and w == pytest.approx(-side * half)
    pair = ["rear_left_wheel_joint", "rear_right_wheel_joint"]
    rear, _ = load("husky.urdf", "differential_drive", wheels=pair)
    assert not rear.axle.skid_steer
    assert [w.joint for w in rear.wheels] == ["rear_left_wheel_joint", "rear_right_wheel_joint"]
    # a car is not a skid-steer base: the refusal says so and how to pick a pair
    with pytest.raises(ConstraintError, match="two coaxial pairs.*robot.wheels"):
        load("jackal.urdf", "car")


def test_refused_files_name_the_reason():
    with pytest.raises(ModelError) as info:
        load("rosbot.urdf", "differential_drive", **REFUSED["rosbot.urdf"]["options"])
    assert not isinstance(info.value, ConstraintError)
    msg = str(info.value)
    assert "'base_link'" in msg and "-0.0041" in msg and "0.0241" in msg
    with pytest.raises(UnexpandedXacro) as info:
        load("turtlebot3_waffle_namespace_xacro.urdf", "differential_drive")
    msg = str(info.value)
    assert "xacro" in msg and "expanded first" in msg
    assert "<xacro:arg name='namespace'>" in msg and "${namespace}base_footprint" in msg


def test_xacro_without_a_namespace_declaration_is_refused_as_xacro(tmp_path):
    text = (DATA / "kobuki_standalone.urdf").read_text()
    text = text.replace("</robot>", '<xacro:include filename="$(find x)/y.xacro"/>\n</robot>')
    path = tmp_path / "k.urdf"
    path.write_text(text)
    with pytest.raises(UnexpandedXacro, match="xacro:include"):
        nhplan.load_system(path, kind="differential_drive")


def test_mesh_only_wheels_need_a_radius_and_the_refusal_names_every_joint():
    opts = dict(MANIFEST_BY_FILE["fetch.urdf"]["options"])
    opts.pop("wheel_radius")
    with pytest.raises(ConstraintError) as info:
        load("fetch.urdf", "mobile_manipulator", **opts)
    msg = str(info.value)
    for joint in ("l_wheel_joint", "r_wheel_joint"):
        assert re.search(
            rf"{joint} \(link '\w+' has no cylinder or sphere and its meshes .*"
            r"do not resolve: give the radius with robot.wheel_radius",
            msg,
        )
    # the others it looked at: wrong parent, tilted axes (rad), prismatic
    assert (
        "shoulder_pan_joint (not on the base body: it moves with joint 'torso_lift_joint')" in msg
    )
    assert "head_pan_joint (not on the base body: it moves with joint 'torso_lift_joint')" in msg
    assert "torso_lift_joint (prismatic, not a wheel)" in msg
    with pytest.raises(ConfigError, match="robot.wheel_radius"):
        load("fetch.urdf", "mobile_manipulator", **opts, wheel_radius=-0.05)


def test_mesh_radius_from_the_bounding_box_when_the_mesh_resolves(tmp_path, monkeypatch):
    import trimesh

    pkg = tmp_path / "ws" / "src" / "fetch_description" / "meshes"
    pkg.mkdir(parents=True)
    wheel = trimesh.creation.cylinder(radius=0.0613, height=0.05, sections=64)
    wheel.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    for side in "lr":
        wheel.export(pkg / f"{side}_wheel_link_collision.STL")
    opts = dict(MANIFEST_BY_FILE["fetch.urdf"]["options"])
    opts.pop("wheel_radius")
    for how in ("package_dirs", "ROS_PACKAGE_PATH"):
        if how == "package_dirs":
            system, _ = load("fetch.urdf", "mobile_manipulator", **opts,
                             package_dirs=[str(tmp_path / "ws" / "src")])  # fmt: skip
        else:
            monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws"))
            system, _ = load("fetch.urdf", "mobile_manipulator", **opts)
        assert [w.radius for w in system.wheels] == pytest.approx(
            [0.0613, 0.0613], abs=1e-7
        )  # STL: float32
        assert any(str(pkg.parent.parent) == d for d in system.robot.package_dirs)
    with pytest.raises(ConfigError, match=r"robot.package_dirs\[0\]"):
        load("fetch.urdf", "mobile_manipulator", **opts, package_dirs=[str(tmp_path / "no")])


def test_rounded_angles_within_1e_3_rad_only(tmp_path):
    burger = (DATA / "turtlebot3_burger.urdf").read_text()
    wheels = ('xyz="0.0 0.08 0.023" rpy="-1.57 0 0"', 'xyz="0.0 -0.080 0.023" rpy="-1.57 0 0"')
    assert all(w in burger for w in wheels)  # 7.96e-4 rad off: accepted (loads above)
    for w in wheels:
        burger = burger.replace(w, w.replace("-1.57 ", "-1.568 "))  # 2.796e-3 rad off
    path = tmp_path / "tilted.urdf"
    path.write_text(burger)
    # the copy in tmp_path finds no meshes: warned, as any load of it is, before the refusal
    with pytest.raises(ConstraintError) as info, pytest.warns(MeshWarning, match="4 link"):
        nhplan.load_system(path, kind="differential_drive")
    for joint in ("wheel_left_joint", "wheel_right_joint"):
        assert f"{joint} (axis tilted 0.002796 rad from horizontal, more than 0.001 rad)" in str(
            info.value
        )


def test_racecar_steering_joints_and_not_the_lidar():
    car, _ = load("mit_racecar.urdf", "car")
    steer = sorted(sw.steer.name for sw in car.steered)
    assert steer == ["left_steering_hinge_joint", "right_steering_hinge_joint"]
    assert car.robot.model.nqs[car.robot.model.getJointId("right_steering_hinge_joint")] == 2
    # limit check skips the continuous hinge, checks the revolute one
    Q = np.array([[0, 0, 0, 0.3]])
    assert all("right_steering" not in v for v in car.limit_violations(Q))


def _car_text(order: str) -> str:
    """A small Ackermann car whose front chains are steer->spin or spin->steer."""
    wheel_inertia = '<inertia ixx="0.002" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/>'

    def wheel_link(name):
        return (f'<link name="{name}"><inertial><mass value="0.5"/>{wheel_inertia}</inertial>'
                '<collision><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.06" '
                'length="0.03"/></geometry></collision></link>')  # fmt: skip

    def joint(name, kind, parent, child, xyz, axis):
        return (f'<joint name="{name}" type="{kind}"><origin xyz="{xyz}"/><parent link="{parent}"/>'
                f'<child link="{child}"/><axis xyz="{axis}"/>'
                '<limit lower="-0.6" upper="0.6" effort="1" velocity="1"/></joint>')  # fmt: skip

    small = '<inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>'  # noqa: E501
    parts = ['<robot name="c"><link name="base"><inertial><mass value="3"/><inertia ixx="0.1" '
             'iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>']  # fmt: skip
    for side, y in (("l", 0.12), ("r", -0.12)):
        parts.append(wheel_link(f"{side}_rear"))
        mid, front, at = f"{side}_mid", f"{side}_front", f"0.4 {y} 0"
        parts.append(
            joint(f"{side}_rear_j", "continuous", "base", f"{side}_rear", f"0 {y} 0", "0 1 0")
        )
        parts.append(wheel_link(front))
        parts.append(f'<link name="{mid}">{small}</link>')
        if order == "steer_spin":
            parts.append(joint(f"{side}_steer", "revolute", "base", mid, at, "0 0 1"))
            parts.append(joint(f"{side}_spin", "continuous", mid, front, "0 0 0", "0 1 0"))
        else:
            parts.append(joint(f"{side}_spin", "continuous", "base", mid, at, "0 1 0"))
            parts.append(joint(f"{side}_steer", "revolute", mid, front, "0 0 0", "0 0 1"))
    return "\n".join(parts) + "</robot>"


def test_car_chains_steer_then_spin_and_spin_then_steer(tmp_path):
    cars = {}
    for order in ("steer_spin", "spin_steer"):
        path = tmp_path / f"{order}.urdf"
        path.write_text(_car_text(order))
        cars[order] = nhplan.load_system(path, kind="car")
    for order, car in cars.items():
        assert car.wheelbase == pytest.approx(0.4) and car.axle.track == pytest.approx(0.24)
        assert sorted(sw.steer.name for sw in car.steered) == ["l_steer", "r_steer"]
        assert sorted(sw.wheel.name for sw in car.steered) == ["l_spin", "r_spin"]
        assert {sw.radius for sw in car.steered} == {0.06}
        # all four wheels roll at v / r: F00 = m_total + 4 I / r^2 (I = 0.002 about the axle);
        # spin -> steer: the link between the joints spins with the wheel (I = 1e-5)
        spinning_mid = 2 * 1e-5 if order == "spin_steer" else 0.0
        hand = 3 + 4 * 0.5 + 2 * 0.05 + (4 * 0.002 + spinning_mid) / 0.06**2
        assert car.F(np.zeros(4))[0, 0] == pytest.approx(hand, rel=1e-9)
    q = np.array([0.1, -0.2, 0.3, 0.25])
    np.testing.assert_allclose(cars["steer_spin"].G(q), cars["spin_steer"].G(q))


def test_duplicate_materials(tmp_path):
    racecar = (DATA / "bullet_racecar.urdf").read_text()
    assert len(re.findall(r'<material name="white">', racecar)) >= 2
    load("bullet_racecar.urdf", "car")  # the same colour twice: harmless, loads (README)
    first = racecar.index('<material name="white">')
    second = racecar.index('<material name="white">', first + 1)
    end = racecar.index("</material>", second)
    path = tmp_path / "two_whites.urdf"
    path.write_text(racecar[:second] + '<material name="white"><color rgba="0.5 0.5 0.5 1"/>'
                    + racecar[end:])  # fmt: skip
    with pytest.raises(ModelError, match="material 'white' is defined twice"):
        nhplan.load_system(path, kind="car")


def test_animation_draws_missing_meshes_from_collision_shapes_or_markers(caplog):
    from nhplan.viz.meshcat_export import Motion, build_commands

    car, _ = load("mit_racecar.urdf", "car")
    q = np.array([car.pin_configuration(np.array([0.1 * i, 0, 0, 0])) for i in range(3)])
    with caplog.at_level("WARNING"):
        _commands, meta = build_commands(car, [Motion("dc", np.arange(3.0), q)])
    subs = meta["substituted"]
    assert subs["left_rear_wheel"] == "collision geometry"  # a cylinder
    assert subs["chassis"] == "marker"  # its collision is the same missing mesh
    assert "left_rear_wheel" in caplog.text and "drawn instead" in caplog.text
    assert len(meta["nodes"]["dc"]["geometries"]) == len(car.robot.urdf.robot.links) - sum(
        1 for link in car.robot.urdf.robot.links if not link.visuals
    )


MANIFEST_BY_FILE = {r["file"]: r for r in MANIFEST}


# -- nhplan inspect: every robot option, erd: paths -------------------------------------------
def _inspect(args, capsys):
    code = main(["inspect", *map(str, args)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_inspect_takes_the_robot_options(capsys, tmp_path):
    code, out, err = _inspect([DATA / "husky.urdf", "--system", "differential_drive"], capsys)
    assert code == 0 and "skid steer" in out and out.count("wheel left") == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith("nhplan inspect: warning:")
    assert len(err.strip()) < 200 and "wheel.mtl" in err and "--package-dir" in err
    pair = ["rear_left_wheel_joint", "rear_right_wheel_joint"]
    husky = [DATA / "husky.urdf", "--system", "differential_drive", "--json", "--wheels", *pair]
    code, out, _ = _inspect(husky, capsys)
    info = yaml.safe_load(out)
    assert code == 0 and [w["joint"] for w in info["wheels"]] == [
        "rear_left_wheel_joint", "rear_right_wheel_joint"]  # fmt: skip
    assert info["F"][0][0] == pytest.approx(MANIFEST_BY_FILE["husky.urdf"]["alternatives"][0]
                                            ["forward_F"], rel=1e-9)  # fmt: skip
    fetch = MANIFEST_BY_FILE["fetch.urdf"]["options"]
    args = [DATA / "fetch.urdf", "--system", "mobile_manipulator", "--json", "--frame",
            fetch["frame"], "--joints", *fetch["joints"], "--wheel-radius", "0.055325",
            "--fixed", "head_tilt_joint=0.3", "--heading", "--package-dir", tmp_path,
            "--debug"]  # fmt: skip
    code, out, err = _inspect(args, capsys)
    info = yaml.safe_load(out)
    assert code == 0 and info["radius"] == 0.055325 and info["r"] == 4
    assert str(tmp_path) in err  # the package dir was searched (--debug: the warning in full)
    assert info["F"][0][0] == pytest.approx(MANIFEST_BY_FILE["fetch.urdf"]["forward_F"], rel=1e-6)
    code, out, err = _inspect(["erd:tiago_description/robots/tiago_no_hand.urdf", "--system",
                               "differential_drive"], capsys)  # fmt: skip
    assert code == 0 and "wheel_left_joint" in out and err == ""


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--system", "diffdrive"], "--system: expected one of differential_drive"),
        (["--system", "differential_drive", "--wheel-radius", "-1"], "--wheel-radius: expected"),
        (["--system", "differential_drive", "--wheels", "a", "b"], "'a' is not a wheel joint"),
        (["--system", "differential_drive", "--package-dir", "/no/such"], "--package-dir[0]"),
        (
            ["--system", "mobile_manipulator", "--frame", "base_link", "--fixed", "x"],
            "--fixed: expected JOINT=VALUE",
        ),
        (["--system", "differential_drive", "--frame", "base_link"], "--frame: expected an option"),
    ],
)
def test_inspect_refusals_name_the_flag(args, needle, capsys):
    code, _out, err = _inspect([DATA / "kobuki_standalone.urdf", *args], capsys)
    lines = [line for line in err.strip().splitlines() if "warning" not in line]
    assert code == 2 and len(lines) == 1 and needle in lines[0] and "robot." not in lines[0]


def test_yaml_robot_keys_for_published_urdfs(tmp_path, write_run):
    from nhplan.config import load_run
    from nhplan.run import load_system_for

    (tmp_path / "pkgs").mkdir()
    data = {
        "robot": {"urdf": str(DATA / "stretch_s2.urdf"), "system": "mobile_manipulator",
                  "frame": "link_wrist_yaw", "joints": ["joint_lift", "joint_arm_l0"],
                  "wheel_radius": 0.0508, "package_dirs": ["pkgs"]},
        "q0": [0, 0, 0, 0.5, 0.1], "horizon": 2.0, "lambda0": [0.0] * 12,
        "basis": {"kind": "trigonometric", "harmonics": 1},
        "task": {"kind": "plan", "goal": [0.1, 0.0, 0.5]},
    }  # fmt: skip
    with pytest.warns(MeshWarning, match="23 link"):  # the empty package folder has none
        config = load_run(write_run(data))
    assert config.robot.package_dirs == (str((tmp_path / "pkgs").resolve()),)
    system = load_system_for(config)
    assert system.radius == 0.0508 and str(tmp_path / "pkgs") in system.robot.package_dirs
    data["robot"]["wheel_radius"] = 0
    with pytest.raises(ConfigError, match="robot.wheel_radius: expected a radius > 0"):
        load_run(write_run(data))
    data["robot"]["wheel_radius"], data["robot"]["package_dirs"] = 0.05, ["nowhere"]
    with pytest.raises(ConfigError, match=r"robot.package_dirs\[0\]: expected an existing"):
        load_run(write_run(data))


def test_car_refusal_names_the_joints_it_looked_at(tmp_path):
    text = (DATA / "mit_racecar.urdf").read_text()
    for side in ("left", "right"):  # weld the front wheels: no steering joint remains
        for kind in ("revolute", "continuous"):
            hinge = f'<joint name="{side}_steering_hinge_joint" type='
            text = text.replace(f'{hinge}"{kind}">', f'{hinge}"fixed">')
    path = tmp_path / "welded.urdf"
    path.write_text(text)
    with pytest.raises(ConstraintError) as info:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", MeshWarning)
            rear = ["left_rear_wheel_joint", "right_rear_wheel_joint"]
            nhplan.load_system(path, kind="car", wheels=rear)
    msg = str(info.value)
    assert "expected a steered front wheel" in msg
    assert "hokuyo_joint (vertical, but carries no horizontal wheel joint)" in msg
    assert "left_front_wheel_joint (horizontal, not on the rear axle" in msg


def test_a_robot_with_package_dirs_pickles_for_batch_workers(tmp_path):
    import pickle

    system, _ = load("kobuki_standalone.urdf", "differential_drive", package_dirs=[tmp_path])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        robot = pickle.loads(pickle.dumps(system.robot))
    assert robot.user_package_dirs == (str(tmp_path.resolve()),)
    assert robot.package_dirs == system.robot.package_dirs


def test_missing_mesh_warning_stays_one_readable_line_for_many_links():
    """Stretch's 23 mesh links: the first SHOWN with their files, the rest by name."""
    from nhplan.urdf_source import SHOWN

    entry = next(r for r in LOADS if r["file"] == "stretch_s2.urdf")
    _system, caught = load(entry["file"], entry["kind"], **(entry["options"] or {}))
    assert len(caught) == 1
    text = caught[0].message.details  # the full list; the warning's own text is short
    n_links = int(text.split(": ", 1)[1].split(" link(s)")[0])
    assert n_links > SHOWN
    assert f"and {n_links - SHOWN} more link(s): " in text
    assert text.count(".dae") + text.count(".stl") + text.count(".STL") <= 2 * SHOWN
    assert "\n" not in text
