"""nhplan's own URDF reader (nhplan/urdf_model.py) against yourdfpy, the reader it replaces.

Every URDF of urdf/, tests/data/ and example-robot-data is read by both; every field nhplan's
dataclasses carry must be equal, numbers bit for bit (origins, inertias, limits, geometry).
Then the hostile cases: each refused with a message naming the element, and a run that never
imports yourdfpy or trimesh.
"""

from __future__ import annotations

import dataclasses
import io
import math
import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from nhplan import ModelError, UnexpandedXacro
from nhplan.robot import _erd_share_dir, load_robot
from nhplan.urdf_model import UrdfModel, origin_matrix, parse_urdf
from nhplan.urdf_source import check_not_xacro, check_tree, deduplicate_materials

yourdfpy = pytest.importorskip("yourdfpy")  # the reference ([test] extra)

ROOT = Path(__file__).resolve().parents[1]


def _corpus() -> list[Path]:
    files = sorted((ROOT / "urdf").glob("*.urdf")) + sorted((ROOT / "tests").rglob("*.urdf"))
    share = _erd_share_dir()
    if share is not None:
        files += sorted((share / "example-robot-data" / "robots").rglob("*.urdf"))
    return files


CORPUS = _corpus()


def _ids(path: Path) -> str:
    parts = path.parts
    return "/".join(parts[-3:]) if "robots" in parts else "/".join(parts[-2:])


def _both(path: Path):
    """(yourdfpy.URDF, UrdfModel) of ``path`` read as nhplan.robot.load_robot reads it (the
    text checks first, repeated materials dropped); (None, the ModelError) when yourdfpy
    refuses the file and nhplan's reader does too."""
    source = str(path)
    root = check_not_xacro(path.read_text(), source)
    check_tree(root, source)
    xml = deduplicate_materials(root, source)
    try:
        theirs = yourdfpy.URDF.load(
            str(path) if xml is None else io.BytesIO(xml.encode()),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
        valid = theirs.validate()
    except Exception:  # noqa: BLE001 -- yourdfpy's parser raises many kinds
        valid = False
    if not valid:
        with pytest.raises(ModelError, match="invalid URDF") as info:
            parse_urdf(root, source)
        return None, info.value
    return theirs, parse_urdf(root, source)


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def _same(mine, theirs, where: str) -> int:
    """Assert ``mine`` equals ``theirs`` bit for bit, over the fields of nhplan's dataclasses;
    returns how many numbers were compared."""
    if dataclasses.is_dataclass(mine):
        assert theirs is not None, where
        return sum(
            _same(getattr(mine, f.name), getattr(theirs, f.name), f"{where}.{f.name}")
            for f in dataclasses.fields(mine)
        )
    if isinstance(mine, list):
        assert isinstance(theirs, list) and len(mine) == len(theirs), where
        pairs = enumerate(zip(mine, theirs, strict=True))
        return sum(_same(a, b, f"{where}[{i}]") for i, (a, b) in pairs)
    if isinstance(mine, np.ndarray):
        assert isinstance(theirs, np.ndarray), where
        assert (mine.dtype, mine.shape) == (theirs.dtype, theirs.shape), where
        assert mine.tobytes() == theirs.tobytes(), f"{where}: {mine} != {theirs}"
        return mine.size
    if isinstance(mine, float):
        assert type(theirs) is float and _bits(mine) == _bits(theirs), f"{where}: {theirs}"
        return 1
    assert type(mine) is type(theirs) and mine == theirs, f"{where}: {mine!r} != {theirs!r}"
    return 0


@pytest.mark.parametrize("path", CORPUS, ids=[_ids(p) for p in CORPUS])
def test_every_field_equals_yourdfpy_bit_for_bit(path):
    try:
        theirs, mine = _both(path)
    except UnexpandedXacro:
        pytest.skip("xacro: refused before any reader sees it")
    if theirs is None:  # refused by both
        assert str(path) in str(mine)
        return
    assert isinstance(mine, UrdfModel)
    numbers = _same(mine.robot, theirs.robot, "robot")
    assert numbers > 0
    assert list(mine.link_map) == list(theirs.link_map)
    assert list(mine.joint_map) == list(theirs.joint_map)
    for name, joint in mine.joint_map.items():
        assert joint is mine.robot.joints[[j.name for j in mine.robot.joints].index(name)]


def test_the_corpus_is_large_and_holds_every_kind_of_field():
    """The parity test above sees real variety: dozens of files, all joint types nhplan meets,
    rotated origins, meshes with scales, limits with and without bounds."""
    assert len(CORPUS) >= 80
    kinds, scaled, rotated = set(), 0, 0
    for path in CORPUS:
        try:
            _, mine = _both(path)
        except UnexpandedXacro:
            continue
        if not isinstance(mine, UrdfModel):
            continue
        kinds |= {j.type for j in mine.robot.joints}
        for link in mine.robot.links:
            for e in (*link.visuals, *link.collisions):
                scaled += e.geometry.mesh is not None and e.geometry.mesh.scale is not None
                rotated += e.origin is not None and not np.allclose(e.origin[:3, :3], np.eye(3))
    assert {"revolute", "continuous", "prismatic", "fixed"} <= kinds
    assert scaled > 10 and rotated > 10


def test_origin_matrix_is_translation_then_fixed_axis_rpy():
    """By hand: rpy = (0, 0, pi/2) turns x into y, then the translation is added."""
    T = origin_matrix(np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.0, math.pi / 2]))
    np.testing.assert_allclose(T[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_array_equal(T[:3, 3], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])
    # roll about x first, then pitch about y (fixed axes): R = Ry(pitch) Rx(roll)
    r, p = 0.3, -0.7
    Rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    R = origin_matrix(np.zeros(3), np.array([r, p, 0.0]))[:3, :3]
    np.testing.assert_allclose(R, Ry @ Rx, atol=1e-15)


# -- hostile URDFs: refused, naming the element --------------------------------------------------
INERTIAL = (
    '<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>'
    "</inertial>"
)


def _robot(body: str, link_a: str = "") -> str:
    return (
        f'<robot name="r"><link name="a">{INERTIAL}{link_a}</link>'
        f'<link name="b">{INERTIAL}</link>{body}</robot>'
    )


def _joint(attrs='type="revolute"', inner='<limit lower="-1" upper="1" effort="1" velocity="1"/>'):
    return f'<joint name="j" {attrs}><parent link="a"/><child link="b"/>{inner}</joint>'


HOSTILE = [
    ("robot without name", '<robot><link name="a"/></robot>', "<robot> has no 'name'"),
    ("no links", '<robot name="r"></robot>', "robot 'r': no <link>"),
    ("link without name", '<robot name="r"><link/></robot>', "<link> 1: <link> has no 'name'"),
    ("joint without name", _robot(_joint().replace('name="j" ', "")), "<joint> 1: <joint> has no"),
    ("joint without type", _robot(_joint(attrs="")), "joint 'j': no 'type' attribute"),
    ("bad joint type", _robot(_joint(attrs='type="hinge"')), "joint 'j': type 'hinge'; expected"),
    ("no parent", _robot(_joint().replace('<parent link="a"/>', "")), "joint 'j': no <parent"),
    ("empty child", _robot(_joint().replace('child link="b"', 'child link=""')), "no <child"),
    ("revolute without limit", _robot(_joint(inner="")), "revolute joint has no <limit>"),
    ("limit without upper", _robot(_joint(inner='<limit lower="0" effort="1" velocity="1"/>')),
     "joint 'j': <limit> has no 'upper'"),
    ("limit without effort", _robot(_joint('type="continuous"', '<limit velocity="1"/>')),
     "joint 'j': <limit> has no 'effort'"),
    ("limit not a number",
     _robot(_joint(inner='<limit lower="-1" upper="one" effort="1" velocity="1"/>')),
     "joint 'j': <limit upper='one'> is not a number"),
    ("axis of two numbers", _robot(_joint('type="continuous"', '<axis xyz="0 1"/>')),
     "joint 'j': <axis xyz='0 1'> has 2 numbers; expected 3"),
    ("origin not numbers", _robot(_joint('type="fixed"', '<origin xyz="0 0 up"/>')),
     "joint 'j': <origin xyz='0 0 up'> is not a list of numbers"),
    ("two shapes", _robot("", '<visual><geometry><box size="1 1 1"/><sphere radius="1"/>'
                              "</geometry></visual>"),
     "link 'a', <visual> 1: <geometry> holds <box>, <sphere>; expected exactly one"),
    ("empty geometry", _robot("", "<collision><geometry/></collision>"),
     "link 'a', <collision> 1: <geometry> holds nothing"),
    ("no geometry", _robot("", "<visual/>"), "link 'a', <visual> 1: <visual> has no <geometry>"),
    ("unknown shape", _robot("", '<visual><geometry><capsule radius="1" length="1"/></geometry>'
                                 "</visual>"), "unknown shape <capsule>"),
    ("sphere without radius", _robot("", "<visual><geometry><sphere/></geometry></visual>"),
     "link 'a', <visual> 1, <sphere>: <sphere> has no 'radius'"),
    ("cylinder radius not a number",
     _robot("", '<collision><geometry><cylinder radius="r" length="1"/></geometry></collision>'),
     "<cylinder radius='r'> is not a number"),
    ("box of two numbers", _robot("", '<visual><geometry><box size="1 1"/></geometry></visual>'),
     "<box size='1 1'> is not 3 numbers"),
    ("mass not a number", _robot("").replace('<mass value="1"/>', '<mass value="heavy"/>', 1),
     "link 'a', <inertial>: <mass value='heavy'> is not a number"),
    ("inertia not a number", _robot("").replace('iyy="1"', 'iyy="big"', 1),
     "link 'a', <inertial>: <inertia iyy='big'> is not a number"),
]  # fmt: skip


@pytest.mark.parametrize(("case", "text", "needle"), HOSTILE, ids=[c[0] for c in HOSTILE])
def test_hostile_urdf_refused_naming_the_element(case, text, needle, tmp_path):
    path = tmp_path / "hostile.urdf"
    path.write_text(text)
    with pytest.raises(ModelError) as info:
        load_robot(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and needle in message, message


def test_malformed_xml_and_a_foreign_root_refused(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='r'><link name='a'></robot")
    with pytest.raises(ModelError, match="broken.urdf: malformed XML"):
        load_robot(path)
    foreign = check_not_xacro("<sdf><model name='m'/></sdf>", str(path))  # as load_robot parses
    with pytest.raises(ModelError, match="invalid URDF: <sdf>: expected a <robot> root"):
        parse_urdf(foreign, str(path))


def test_a_run_imports_neither_yourdfpy_nor_trimesh():
    """Loading the rolling ball (a sphere, no meshes) and building its system reads the URDF
    with nhplan's own reader: yourdfpy (and trimesh, networkx, ... under it) stay unimported."""
    code = (
        "import sys, nhplan\n"
        f"s = nhplan.load_system({str(ROOT / 'urdf' / 'rolling_ball.urdf')!r}, "
        "kind='rolling_ball')\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('yourdfpy', 'trimesh'))\n"
        "print(type(s.robot.urdf).__name__, bad)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    ).stdout
    assert out.strip() == "UrdfModel []", out
