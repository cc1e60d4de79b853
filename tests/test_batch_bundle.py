"""Issue 13: a robot's files packed for a worker that does not see the client's disk
(nhplan/bundle.py): what the unpacked URDF loads is what the client's URDF loads."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from nhplan.bundle import pack_folder, pack_robot, referenced_files, unpack, unpack_files
from nhplan.exceptions import MeshWarning
from nhplan.robot import load_robot
from nhplan.urdf_source import mesh_file

URDF = """<?xml version="1.0"?>
<robot name="meshy">
  <link name="base">
    <inertial><mass value="1.0"/><origin xyz="0 0 0"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="{up}"/></geometry></visual>
    <visual><geometry><mesh filename="{absolute}"/></geometry></visual>
    <collision><geometry><mesh filename="{url}" scale="2 2 2"/></geometry></collision>
  </link>
  <link name="arm">
    <inertial><mass value="0.5"/><origin xyz="0 0 0"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="{up}"/></geometry></visual>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def _stl(seed: int) -> bytes:
    """A one-triangle ASCII STL (distinct per seed)."""
    return (
        f"solid t{seed}\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex {seed + 1} 0 0\n"
        f"vertex 0 1 0\nendloop\nendfacet\nendsolid t{seed}\n"
    ).encode()


def _mesh_paths(robot) -> list[str]:
    """The mesh files of the visual then the collision model (primitives have none)."""
    out = []
    for model in (robot.visual_model, robot.collision_model):
        out += sorted(g.meshPath for g in model.geometryObjects if Path(g.meshPath).is_file())
    return out


def test_relative_climbing_absolute_and_file_url_meshes_are_sent_and_resolve(tmp_path):
    client = tmp_path / "client"
    (client / "robots" / "urdf").mkdir(parents=True)
    (client / "robots" / "meshes").mkdir()
    (client / "elsewhere").mkdir()
    (client / "robots" / "meshes" / "a.stl").write_bytes(_stl(1))
    (client / "elsewhere" / "b.stl").write_bytes(_stl(2))
    (client / "elsewhere" / "c.stl").write_bytes(_stl(3))
    urdf = client / "robots" / "urdf" / "meshy.urdf"
    urdf.write_text(
        URDF.format(
            up="../meshes/a.stl",
            absolute=str(client / "elsewhere" / "b.stl"),
            url=f"file://{client / 'elsewhere' / 'c.stl'}",
        )
    )
    bundle = pack_robot(urdf)
    assert len(bundle.files) == 4  # the URDF and three meshes, a.stl once
    assert bundle.size == sum(len(b) for b in bundle.files.values())
    assert all(not n.startswith("/") and ".." not in n.split("/") for n in bundle.files)

    worker = tmp_path / "worker"
    local = unpack(bundle, worker)
    shutil.rmtree(client)  # nothing of the client's is left to be found
    robot = load_robot(local, root="fixed")
    paths = _mesh_paths(robot)
    assert len(paths) == 4 and all(Path(p).resolve().is_relative_to(worker) for p in paths)
    contents = sorted(Path(p).read_bytes() for p in set(paths))
    assert contents == sorted([_stl(1), _stl(2), _stl(3)])
    # same model as the client's: the kinematics do not depend on where the meshes are
    assert robot.model.nq == 1 and abs(robot.total_mass - 1.5) < 1e-15
    again = pack_robot(local)  # the worker's copy packs to the same files
    assert sorted(again.files.values(), key=len) == sorted(bundle.files.values(), key=len)


def test_package_meshes_of_an_installed_robot_travel_with_it(tmp_path):
    erd = pytest.importorskip("example_robot_data.robots_loader")
    rel = "tiago_description/robots/tiago_no_hand.urdf"
    client = load_robot(Path(erd.getModelPath(rel)) / rel, root="planar")
    bundle = pack_robot(client.path)
    refs = referenced_files(client.path.read_text())
    assert refs and all(r.startswith("package://") for r in refs)
    assert len(bundle.files) == 1 + len(refs)
    local = unpack(bundle, tmp_path / "w")
    robot = load_robot(local, root="planar")
    mine, theirs = _mesh_paths(robot), _mesh_paths(client)
    assert len(mine) == len(theirs) > 10
    assert all(Path(p).resolve().is_relative_to((tmp_path / "w").resolve()) for p in mine)
    for a, b in zip(mine, theirs, strict=True):  # the same files, byte for byte
        assert Path(a).read_bytes() == Path(b).read_bytes()
    assert robot.model.nq == client.model.nq and robot.total_mass == client.total_mass


def test_a_mesh_that_does_not_resolve_is_not_sent_and_the_worker_warns_as_the_client(tmp_path):
    client = tmp_path / "client"
    client.mkdir()
    (client / "c.stl").write_bytes(_stl(3))
    urdf = client / "r.urdf"
    urdf.write_text(URDF.format(up="meshes/nope.stl", absolute="/nope/b.stl", url="c.stl"))
    with pytest.warns(MeshWarning) as mine:
        load_robot(urdf)
    bundle = pack_robot(urdf)  # no error: only c.stl is sent
    assert bundle.missing == ("meshes/nope.stl", "/nope/b.stl")
    assert sorted(bundle.files) == ["c.stl", "r.urdf"] and bundle.urdf_text == urdf.read_text()
    local = unpack(bundle, tmp_path / "worker")
    shutil.rmtree(client)
    with pytest.warns(MeshWarning) as theirs:
        robot = load_robot(local)
    assert len(mine) == len(theirs) == 1
    lines = [w.message.details.replace(str(urdf), "URDF") for w in (*mine, *theirs)]
    assert lines[0] == lines[1].replace(str(local), "URDF")  # the same warning
    assert "link 'base': meshes/nope.stl, /nope/b.stl; link 'arm': meshes/nope.stl" in lines[1]
    missed = [(link, name) for link, _kind, name, _where in robot.missing_meshes]
    assert missed == [
        ("base", "meshes/nope.stl"),
        ("base", "/nope/b.stl"),
        ("arm", "meshes/nope.stl"),
    ]


def test_case_files_round_trip_and_unsafe_names_are_refused(tmp_path):
    src = tmp_path / "case"
    (src / "dc").mkdir(parents=True)
    (src / "dc" / "result.json").write_text("{}\n")
    (src / "config.yaml").write_bytes(b"\x00\x01binary")
    files = pack_folder(src)
    assert files == {"config.yaml": b"\x00\x01binary", "dc/result.json": b"{}\n"}
    unpack_files(files, tmp_path / "copy")
    assert pack_folder(tmp_path / "copy") == files
    for bad in ("../x", "/etc/x", "a/../../x", "a//b", ""):
        with pytest.raises(ValueError, match="refusing"):
            unpack_files({bad: b"x"}, tmp_path / "bad")
    assert not (tmp_path / "x").exists()


def test_a_case_sends_no_file_and_the_robot_goes_once_for_every_case(tmp_path):
    pytest.importorskip("dask.distributed")
    import pickle

    from conftest import CONFIGS

    from nhplan.batch import Job
    from nhplan.batch.cluster import _prepare
    from nhplan.config import load_batch

    batch = load_batch(CONFIGS / "batch_ball_goals.yaml")
    jobs = [Job.for_case(batch, c) for c in batch.cases]
    told = []
    ready, bundles = _prepare(jobs, tmp_path, lambda job, rows: told.append(rows))
    assert not told and len(ready) == len(jobs) == 50
    [bundle] = bundles.values()  # one robot for the 50 cases
    urdf = (CONFIGS.parent / "urdf" / "rolling_ball.urdf").resolve()
    assert bundle.files[bundle.urdf] == urdf.read_bytes()
    for wire in ready:
        assert wire.robot.digest == bundle.digest and wire.robot.urdf == str(urdf)
        assert wire.job.base_dir is None  # no client folder
        assert len(pickle.dumps(wire)) < 2000  # the run mapping, not the robot's bytes


def _published_arm(robots: Path, refs: list[str]) -> Path:
    """The paper's planar 3R arm with its rods drawn by the meshes ``refs`` (link1, link2, ...)."""
    from conftest import ROOT

    text = (ROOT / "urdf" / "planar_3r.urdf").read_text()
    rod = '<geometry><cylinder radius="0.03" length="1.0"/></geometry>'
    for ref in refs:
        assert rod in text
        text = text.replace(rod, f'<geometry><mesh filename="{ref}"/></geometry>', 1)
    robots.mkdir(parents=True)
    (robots / "arm.urdf").write_text(text)
    return robots / "arm.urdf"


def _arm_job(tmp_path: Path, urdf: Path, base_dir: Path, package_dirs: list[str]):
    """A short immobilization of the arm as a batch case (what cluster._prepare takes)."""
    from conftest import CONFIGS, absolute_run

    from nhplan.batch import Job

    data = absolute_run(CONFIGS / "arm3r_immobilization.yaml", {"task.duration": 0.5})
    data["robot"] = dict(data["robot"], urdf=str(urdf), package_dirs=package_dirs)
    data["task"]["inverse"] = ["dc"]
    data["output"] = {"animation": False, "plots": False}
    return Job(0, "arm", overrides={}, data=data, source="batch.yaml (case arm)", base_dir=base_dir)


def test_package_meshes_found_through_package_dirs_and_ros_package_path_reach_the_worker(
    tmp_path, monkeypatch
):
    """link1's mesh is only in robot.package_dirs, link2's only on ROS_PACKAGE_PATH: the
    worker, without the client's folders, loads the same files and writes the client's
    config.yaml."""
    pytest.importorskip("dask.distributed")
    import pickle

    import yaml

    from nhplan.batch import WorkerRobot, run_case
    from nhplan.batch.cluster import _prepare
    from nhplan.config import parse_run
    from nhplan.run import load_system_for

    client = tmp_path / "client"
    (client / "pkgs" / "mypkg" / "meshes").mkdir(parents=True)
    (client / "pkgs" / "mypkg" / "meshes" / "a.stl").write_bytes(_stl(1))
    (client / "ros" / "src" / "rospkg" / "meshes").mkdir(parents=True)
    (client / "ros" / "src" / "rospkg" / "meshes" / "b.stl").write_bytes(_stl(2))
    (client / "cfg").mkdir()
    refs = ["package://mypkg/meshes/a.stl", "package://rospkg/meshes/b.stl"]
    urdf = _published_arm(client / "robots", refs)
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    assert pack_robot(urdf).missing == tuple(refs)  # neither is next to the URDF
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(client / "ros"))
    assert pack_robot(urdf).missing == tuple(refs[:1])  # mypkg only through package_dirs

    job = _arm_job(tmp_path, urdf, client / "cfg", ["../pkgs"])
    mine = load_robot(urdf, package_dirs=[client / "pkgs"])  # what a local run loads
    expected = [Path(p).read_bytes() for p in _mesh_paths(mine)]
    assert sorted(expected) == sorted([_stl(1), _stl(2)])
    told = []
    ready, bundles = _prepare([job], tmp_path / "out", lambda job, rows: told.append(rows))
    assert not told
    [wire] = ready
    [bundle] = bundles.values()
    assert bundle.missing == () and sorted(bundle.files) == [
        "arm.urdf",
        "mypkg/meshes/a.stl",
        "rospkg/meshes/b.stl",
    ]
    assert wire.job.data["robot"]["package_dirs"] == ["."]  # no client folder goes to the worker
    assert str(client) not in repr(wire.job.data["robot"]["package_dirs"])
    assert wire.robot.package_dirs == (str((client / "pkgs").resolve()),)
    assert str(tmp_path) not in pickle.dumps(bundle).decode("latin-1")

    client.rename(tmp_path / "gone")  # the worker sees none of the client's files
    local = unpack(pickle.loads(pickle.dumps(bundle)), tmp_path / "worker")
    data = dict(wire.job.data, robot=dict(wire.job.data["robot"], urdf=str(local)))
    config = parse_run(data, source=wire.job.source, base_dir=local.parent)  # as run_case does
    theirs = load_system_for(config).robot
    assert [Path(p).read_bytes() for p in _mesh_paths(theirs)] == expected
    assert all(Path(p).is_relative_to(tmp_path / "worker") for p in _mesh_paths(theirs))
    assert theirs.missing_meshes == []

    folder = tmp_path / "case"
    folder.mkdir()
    [row] = run_case(wire.job, folder, WorkerRobot(str(local), wire.robot))
    assert row.status == "done", row
    written = yaml.safe_load((folder / "config.yaml").read_text())["robot"]
    assert written["urdf"] == str(urdf)  # the client's paths, as a local run writes them
    assert written["package_dirs"] == [str((client / "pkgs").resolve())]


def test_a_package_mesh_missing_at_the_client_gives_the_worker_the_same_warning(tmp_path):
    pytest.importorskip("dask.distributed")
    from nhplan.batch.cluster import _prepare
    from nhplan.config import parse_run
    from nhplan.run import load_system_for

    client = tmp_path / "client"
    (client / "pkgs" / "mypkg" / "meshes").mkdir(parents=True)
    (client / "pkgs" / "mypkg" / "meshes" / "a.stl").write_bytes(_stl(1))
    refs = ["package://mypkg/meshes/a.stl", "package://gone/meshes/b.stl"]
    urdf = _published_arm(client / "robots", refs)
    job = _arm_job(tmp_path, urdf, client, ["pkgs"])
    with pytest.warns(MeshWarning) as mine:
        load_robot(urdf, package_dirs=[client / "pkgs"])
    with pytest.warns(MeshWarning) as at_client:  # the client says it too, as a local run would
        ready, bundles = _prepare([job], tmp_path / "out", lambda job, rows: None)
    assert [str(w.message) for w in at_client] == [str(w.message) for w in mine]
    [wire] = ready
    [bundle] = bundles.values()
    assert bundle.missing == ("package://gone/meshes/b.stl",)
    assert sorted(bundle.files) == ["arm.urdf", "mypkg/meshes/a.stl"]

    shutil.rmtree(client)
    local = unpack(bundle, tmp_path / "worker")
    data = dict(wire.job.data, robot=dict(wire.job.data["robot"], urdf=str(local)))
    config = parse_run(data, source=wire.job.source, base_dir=local.parent)
    with pytest.warns(MeshWarning) as theirs:
        robot = load_system_for(config).robot
    assert len(mine) == len(theirs) == 1
    for w in (*mine, *theirs):  # one line naming the same link and file
        assert "meshes of 1 link(s)" in str(w.message) and "b.stl" in str(w.message)
        assert "link 'link2': package://gone/meshes/b.stl" in w.message.details
    assert [m[:3] for m in robot.missing_meshes] == [
        ("link2", "visual", "package://gone/meshes/b.stl")
    ]
    # the mesh that did resolve resolves to the worker's copy (Pinocchio's geometry refuses a
    # missing mesh; the viewer substitutes it, nhplan.viz.stand_ins.viewer_xml)
    found, _ = mesh_file(refs[0], robot.path, robot.package_dirs)
    assert found.is_relative_to(tmp_path / "worker") and found.read_bytes() == _stl(1)


_DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_images>
    <image id="wood"><init_from>tex/wood%20grain.png</init_from></image>
    <image id="gone"><init_from>tex/absent.png</init_from></image>
    <image id="abs"><init_from>/nowhere/abs.png</init_from></image>
  </library_images>
</COLLADA>
"""


def test_dae_textures_travel_next_to_their_mesh(tmp_path):
    from nhplan.bundle import dae_images

    client = tmp_path / "client"
    (client / "meshes" / "tex").mkdir(parents=True)
    (client / "meshes" / "body.dae").write_text(_DAE)
    (client / "meshes" / "tex" / "wood grain.png").write_bytes(b"\x89PNG wood")
    urdf = client / "r.urdf"
    urdf.write_text(
        '<robot name="r"><link name="base"><visual><geometry>'
        '<mesh filename="meshes/body.dae"/></geometry></visual></link></robot>'
    )
    assert dae_images(_DAE.encode()) == ["tex/wood grain.png", "tex/absent.png"]
    bundle = pack_robot(urdf)
    assert sorted(bundle.files) == ["meshes/body.dae", "meshes/tex/wood grain.png", "r.urdf"]
    assert bundle.missing == ()  # the URDF's own references all resolve
    local = unpack(bundle, tmp_path / "worker")
    assert (local.parent / "meshes" / "tex" / "wood grain.png").read_bytes() == b"\x89PNG wood"
    assert dae_images(b"not xml") == []
