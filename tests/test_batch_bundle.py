"""Issue 13: a robot's files packed for a worker that does not see the client's disk
(nhplan/bundle.py): what the unpacked URDF loads is what the client's URDF loads."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from nhplan.bundle import pack_folder, pack_robot, referenced_files, unpack, unpack_files
from nhplan.exceptions import ModelError
from nhplan.robot import load_robot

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


def test_a_mesh_that_does_not_resolve_is_refused_at_the_client(tmp_path):
    urdf = tmp_path / "r.urdf"
    urdf.write_text(URDF.format(up="meshes/nope.stl", absolute="/nope/b.stl", url="c.stl"))
    with pytest.raises(ModelError, match="meshes/nope.stl"):
        pack_robot(urdf)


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

    from nhplan.cluster import _prepare
    from nhplan.config import load_batch

    batch = load_batch(CONFIGS / "batch_ball_goals.yaml")
    jobs = [
        {
            "index": c.index,
            "name": c.name,
            "overrides": c.overrides,
            "data": c.data,
            "base_dir": batch.base_dir,
            "source": f"{batch.source} (case {c.name})",
            "out_dir": str(tmp_path),
        }
        for c in batch.cases
    ]
    told = []
    ready, bundles = _prepare(jobs, tmp_path, lambda job, rows: told.append(rows))
    assert not told and len(ready) == len(jobs) == 50
    [bundle] = bundles.values()  # one robot for the 50 cases
    urdf = (CONFIGS.parent / "urdf" / "rolling_ball.urdf").resolve()
    assert bundle.files[bundle.urdf] == urdf.read_bytes()
    for _, wire in ready:
        assert wire["robot_digest"] == bundle.digest and wire["robot_urdf"] == str(urdf)
        assert "out_dir" not in wire and "base_dir" not in wire
        assert len(pickle.dumps(wire)) < 2000  # the run mapping, not the robot's bytes
