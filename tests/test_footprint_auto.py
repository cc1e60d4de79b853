"""``robot.footprint: auto`` (constraints/footprint.py): the convex pieces of every collision
geometry that moves with the base, checked against closed forms from the URDF text (box
corners, wheel cylinders, the steered wheel over its steering range, the uniform box of the
base's inertia) with shapely as the oracle for containment; the visual/inertial fallback and
its notes; ``nhplan inspect`` printing the footprint."""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers import URDF, edited_urdf
from shapely import affinity
from shapely.geometry import MultiPoint, Point, box
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.ops import unary_union

import nhplan
from nhplan.cli import main
from nhplan.constraints import footprint as fp_module
from nhplan.constraints import footprint_polygons
from nhplan.exceptions import GeometryError

PUBLISHED = Path(__file__).parent / "data" / "published"
#: the circumscribed 16-gon of a circle of radius r reaches r / cos(pi / 16) along its vertices
CIRC = 1.0 / math.cos(math.pi / 16)


def load(path, kind, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return nhplan.load_system(path, kind, **options)


def union(pieces):
    return unary_union([ShapelyPolygon(p) for p in pieces])


def holds(shape, inner, tol=1e-9):
    """``shape`` contains ``inner`` up to ``tol`` [m] (the oracle: shapely)."""
    return shape.buffer(tol).contains(inner)


def is_convex_ccw(p):
    e = np.roll(p, -1, axis=0) - p
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    return bool(np.all(cross > 0.0))


@pytest.fixture(scope="module")
def car():
    return load(URDF / "car.urdf", "car")


# -- car.urdf: the chassis box, the rear wheels, the steered front wheels --------------------
# base frame = rear axle midpoint (rear wheels at base_link (0, +-0.2)), x forward
CHASSIS = box(0.25 - 0.39, -0.16, 0.25 + 0.39, 0.16)  # box 0.78 x 0.32 at x = 0.25
WHEEL_R, WHEEL_HALF_W = 0.08, 0.025  # cylinder radius 0.08, length 0.05, axis along y
STEER = 0.7  # front steering joints: limit -0.7 .. 0.7


def wheel_rect(x, y, delta=0.0):
    """Ground projection of a car wheel at ``(x, y)`` steered by ``delta``."""
    r = box(x - WHEEL_R, y - WHEEL_HALF_W, x + WHEEL_R, y + WHEEL_HALF_W)
    return affinity.rotate(r, delta, origin=(x, y), use_radians=True)


def test_car_footprint_holds_the_chassis_and_every_wheel(car):
    pieces, notes = footprint_polygons(car)
    assert notes == ()
    assert len(pieces) == 5 and all(is_convex_ccw(p) for p in pieces)
    shape = union(pieces)
    assert holds(shape, CHASSIS)
    for y in (0.2, -0.2):
        assert holds(shape, wheel_rect(0.0, y))
    # the chassis piece is the box itself: its 4 corners
    chassis = [p for p in pieces if len(p) == 4 and np.ptp(p[:, 0]) > 0.7]
    assert len(chassis) == 1
    assert ShapelyPolygon(chassis[0]).symmetric_difference(CHASSIS).area < 1e-12
    # a rear wheel: its cylinder's ends as circumscribed 16-gons, seen side-on
    rear = [p for p in pieces if abs(p[:, 0].mean()) < 1e-9 and p[:, 1].mean() > 0.1]
    assert len(rear) == 1
    lo, hi = rear[0].min(axis=0), rear[0].max(axis=0)
    np.testing.assert_allclose(lo, [-WHEEL_R * CIRC, 0.2 - WHEEL_HALF_W], atol=1e-12)
    np.testing.assert_allclose(hi, [WHEEL_R * CIRC, 0.2 + WHEEL_HALF_W], atol=1e-12)


def test_car_front_wheel_is_inside_at_every_steering_angle(car):
    pieces, _ = footprint_polygons(car)
    shape = union(pieces)
    for delta in np.linspace(-STEER, STEER, 141):
        for y in (0.2, -0.2):
            assert holds(shape, wheel_rect(0.5, y, delta)), delta
    # outside the limit the wheel's corner leaves it: the sweep follows the URDF's range
    reach = max(
        WHEEL_R * math.sin(d) + WHEEL_HALF_W * math.cos(d) for d in np.linspace(0, STEER, 701)
    )
    np.testing.assert_allclose(reach, 0.08 * math.sin(0.7) + 0.025 * math.cos(0.7), rtol=1e-12)
    ymax = max(p[:, 1].max() for p in pieces)
    # at least the exact reach of the corner at the limit, at most 1 % beyond it (the
    # circumscribed polygons)
    assert 0.2 + reach <= ymax <= 0.2 + 1.01 * math.hypot(WHEEL_R * CIRC, WHEEL_HALF_W)
    assert ymax - (0.2 + reach) < 0.002


def test_pioneer2dx_extent_is_its_box_and_wheels():
    system = load(URDF / "pioneer2dx.urdf", "differential_drive")
    pieces, notes = footprint_polygons(system)
    allp = np.vstack(pieces)
    # collision box 0.44 x 0.28 at x = -0.045; wheels r 0.0825, length 0.037 at y = +-0.163
    np.testing.assert_allclose(allp[:, 0].min(), -0.045 - 0.22, atol=1e-12)
    np.testing.assert_allclose(allp[:, 0].max(), -0.045 + 0.22, atol=1e-12)
    np.testing.assert_allclose(allp[:, 1].max(), 0.163 + 0.0185, atol=1e-12)
    np.testing.assert_allclose(allp[:, 1].min(), -0.163 - 0.0185, atol=1e-12)
    assert len(pieces) == 3 and notes == ()
    assert holds(union(pieces), box(-0.265, -0.14, 0.175, 0.14))


def test_old_names_are_the_moved_functions():
    from nhplan import constraints
    from nhplan.constraints import obstacles

    for name in ("footprint_from_robot", "footprint_from_system", "cover_rectangle"):
        assert getattr(obstacles, name) is getattr(fp_module, name)
        assert getattr(constraints, name) is getattr(fp_module, name)
    assert obstacles._geometry_outline is fp_module._geometry_outline


# -- fallbacks: visual geometry, the box of the inertia, nothing -------------------------------
CAR_COLLISION = """    <collision>
      <origin xyz="0.25 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.78 0.32 0.1"/></geometry>
    </collision>
  </link>

  <joint name="rear_left_wheel_joint\""""
CAR_VISUALS = """    <visual>
      <origin xyz="0.25 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.78 0.32 0.1"/></geometry>
      <material name="teal"/>
    </visual>
    <visual>
      <origin xyz="0.18 0 0.14" rpy="0 0 0"/>
      <geometry><box size="0.34 0.28 0.08"/></geometry>
      <material name="white"/>
    </visual>
"""
NO_COLLISION = (CAR_COLLISION, '  </link>\n\n  <joint name="rear_left_wheel_joint"')


def test_no_collision_on_the_base_uses_its_visual_geometry_and_says_so(tmp_path):
    path = edited_urdf(tmp_path, "car.urdf", URDF / "car.urdf", NO_COLLISION)
    pieces, notes = footprint_polygons(load(path, "car"))
    assert len(notes) == 1
    assert "'base_link'" in notes[0] and "visual geometry" in notes[0]
    assert "robot.footprint: {polygon: [[x, y], ...]}" in notes[0] and "\n" not in notes[0]
    shape = union(pieces)
    assert holds(shape, CHASSIS) and holds(shape, box(0.01, -0.14, 0.35, 0.14))
    # the chassis visual box (0.78 x 0.32) is the outermost: the extent is unchanged
    allp = np.vstack(pieces)
    np.testing.assert_allclose([allp[:, 0].min(), allp[:, 0].max()], [-0.14, 0.64], atol=1e-12)


def test_no_collision_nor_visual_uses_the_box_of_the_inertia(tmp_path):
    path = edited_urdf(tmp_path, "car.urdf", URDF / "car.urdf", NO_COLLISION, (CAR_VISUALS, ""))
    pieces, notes = footprint_polygons(load(path, "car"))
    # mass 20, I = diag(0.25, 0.85, 1.0) at x = 0.25: the uniform box of those moments has
    # sides sqrt(6 (I_j + I_k - I_i) / m)
    a = math.sqrt(6 * (0.85 + 1.0 - 0.25) / 20)
    b = math.sqrt(6 * (0.25 + 1.0 - 0.85) / 20)
    np.testing.assert_allclose([a, b], [math.sqrt(0.48), math.sqrt(0.12)], rtol=1e-15)
    inertia_box = box(0.25 - a / 2, -b / 2, 0.25 + a / 2, b / 2)
    boxes = [p for p in pieces if ShapelyPolygon(p).symmetric_difference(inertia_box).area < 1e-12]
    assert len(boxes) == 1
    assert len(notes) == 1 and "box of the base's inertia" in notes[0]
    assert f"({a:.3g} x {b:.3g} m)" in notes[0] and "robot.footprint" in notes[0]


CAR_INERTIAL = """    <inertial>
      <origin xyz="0.25 0 0.05" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.25" ixy="0" ixz="0" iyy="0.85" iyz="0" izz="1.0"/>
    </inertial>
"""


def _bare_car(tmp_path):
    """car.urdf without collision, visual or the base's inertial: no footprint to be had."""
    edits = (NO_COLLISION, (CAR_VISUALS, ""), (CAR_INERTIAL, ""))
    return edited_urdf(tmp_path, "car.urdf", URDF / "car.urdf", *edits)


def test_a_base_with_nothing_is_refused_naming_robot_footprint(tmp_path):
    path = _bare_car(tmp_path)
    try:
        system = load(path, "car")
    except nhplan.NhplanError:
        pytest.skip("a massless base is refused at load already")
    with pytest.raises(GeometryError, match=r"^robot\.footprint: expected collision, visual"):
        footprint_polygons(system)


def test_a_footprint_much_smaller_than_the_base_gets_a_note(tmp_path):
    # only a 0.1 m bumper box at the front is left of the chassis' collision geometry
    bumper = CAR_COLLISION.replace('xyz="0.25 0 0.06"', 'xyz="0.6 0 0.06"')
    bumper = bumper.replace("0.78 0.32 0.1", "0.08 0.3 0.1")
    path = edited_urdf(tmp_path, "car.urdf", URDF / "car.urdf", (CAR_COLLISION, bumper))
    pieces, notes = footprint_polygons(load(path, "car"))
    assert len(pieces) == 5 and len(notes) == 1
    share = int(re.search(r"cover only (\d+)% of their hull", notes[0]).group(1))
    hull = MultiPoint(np.vstack(pieces)).convex_hull
    assert share < 50
    assert share == pytest.approx(100 * union(pieces).area / hull.area, abs=8)  # 21 x 21 grid


def test_a_mesh_that_does_not_load_drops_its_element_only(tmp_path):
    # the chassis gets a second collision element, a mesh that resolves but is an empty file:
    # its box stays in the footprint, the mesh is named in the one note
    (tmp_path / "bumper.stl").write_bytes(b"")
    bumper = CAR_COLLISION.replace(
        "    </collision>\n  </link>",
        '    </collision>\n    <collision>\n      <geometry><mesh filename="bumper.stl"/>'
        "</geometry>\n    </collision>\n  </link>",
        1,
    )
    path = edited_urdf(tmp_path, "car.urdf", URDF / "car.urdf", (CAR_COLLISION, bumper))
    pieces, notes = footprint_polygons(load(path, "car"))
    assert len(pieces) == 5  # the chassis box and the four wheels, as without the mesh
    assert holds(union(pieces), CHASSIS)
    chassis = [p for p in pieces if len(p) == 4 and np.ptp(p[:, 0]) > 0.7]
    assert ShapelyPolygon(chassis[0]).symmetric_difference(CHASSIS).area < 1e-12
    assert notes == ()  # the base link keeps usable collision geometry: nothing to say
    # a base whose only collision geometry does not load: the inertia box, and the note says so
    unreadable = bumper.replace(
        '<geometry><box size="0.78 0.32 0.1"/></geometry>',
        '<geometry><mesh filename="bumper.stl"/></geometry>',
    )
    edits = ((CAR_COLLISION, unreadable), (CAR_VISUALS, ""))
    only = edited_urdf(tmp_path, "car2.urdf", URDF / "car.urdf", *edits)
    pieces, notes = footprint_polygons(load(only, "car"))
    assert len(notes) == 1 and "meshes that do not load: bumper.stl" in notes[0]
    assert "box of the base's inertia" in notes[0] and notes[0].endswith(
        "robot.footprint: {polygon: [[x, y], ...]}"
    )


def test_fetch_base_without_meshes_says_it_in_one_note():
    system = load(PUBLISHED / "fetch.urdf", "differential_drive", wheel_radius=0.055325)
    pieces, notes = footprint_polygons(system)
    assert len(notes) == 1 and "\n" not in notes[0]
    note = notes[0]
    # every finding once, the fix once, at the end
    for said in ("box of the base's inertia", "'l_wheel_link', 'r_wheel_link' (moving with",
                 "links moved by torso_lift_joint"):  # fmt: skip
        assert note.count(said) == 1, said
    assert note.count("robot.footprint") == 1 and note.endswith("[[x, y], ...]}")
    assert "package://" not in note  # file names, not URIs (the mesh warning has the rest)


def test_mit_racecar_missing_chassis_mesh_note_and_inertia_box():
    system = load(PUBLISHED / "mit_racecar.urdf", "car")
    pieces, notes = footprint_polygons(system)
    chassis = [n for n in notes if "'chassis'" in n]
    assert len(chassis) == 1 and "chassis.STL" in chassis[0]
    # chassis_inertia: mass 4 at x = 0.1477, I = diag(0.010609, 0.050409, 0.05865)
    a = math.sqrt(6 * (0.050409 + 0.05865 - 0.010609) / 4)
    b = math.sqrt(6 * (0.010609 + 0.05865 - 0.050409) / 4)
    assert f"({a:.3g} x {b:.3g} m)" == "(0.384 x 0.168 m)"
    assert "(0.384 x 0.168 m)" in chassis[0]
    shape = union(pieces)
    assert holds(shape, box(0.1477 - a / 2, -b / 2, 0.1477 + a / 2, b / 2), tol=1e-6)
    # the rear wheels (cylinders r 0.05, length 0.045 from the joint at y = +-0.1 outwards)
    for rear in (box(-0.05, 0.1, 0.05, 0.145), box(-0.05, -0.145, 0.05, -0.1)):
        assert holds(shape, rear)


def test_mobile_manipulator_leaves_the_arm_out_with_a_note():
    from helpers import system

    tiago = system("tiago_mm")
    pieces, notes = footprint_polygons(tiago)
    assert any("torso_lift_joint" in n and "left out" in n for n in notes)
    allp = np.vstack(pieces)
    # the arm reaches far beyond the base; the base of TIAGo is a disc of radius ~0.27 m
    assert np.abs(allp).max() < 0.3


# -- the private hull and the sweep -----------------------------------------------------------
def test_sweep_contains_every_intermediate_rotation():
    rng = np.random.default_rng(4)
    P = rng.normal(size=(6, 3))
    point, axis = np.array([0.3, -0.2, 0.0]), np.array([0.0, 0.0, 1.0])
    S = fp_module.convex_hull(fp_module._swept(P, point, axis, -0.9, 1.3)[:, :2])
    shape = ShapelyPolygon(S)
    for a in np.linspace(-0.9, 1.3, 500):
        c, s = math.cos(a), math.sin(a)
        rel = P[:, :2] - point[:2]
        turned = rel @ np.array([[c, s], [-s, c]]) + point[:2]
        assert holds(shape, MultiPoint(turned).convex_hull, tol=1e-12), a


# -- nhplan inspect ----------------------------------------------------------------------------
def test_inspect_prints_the_footprint(capsys):
    assert main(["inspect", str(URDF / "car.urdf"), "--system", "car"]) == 0
    out = capsys.readouterr().out
    line = [x for x in out.splitlines() if x.startswith("  footprint (auto")]
    assert len(line) == 1
    m = re.fullmatch(
        r"  footprint \(auto, base frame\): 5 convex pieces, x from (\S+) to (\S+) m, "
        r"y from (\S+) to (\S+) m",
        line[0],
    )
    assert m and float(m.group(1)) == -0.14 and float(m.group(2)) == 0.64
    assert float(m.group(3)) == -float(m.group(4)) and 0.2707 < float(m.group(4)) < 0.2727
    outlines = re.findall(r"    outline \d+ \((\d+) vertices\) \[m\]: (.*)", out)
    assert len(outlines) == 3  # the rear wheels stand apart; chassis and front wheels touch
    assert "note:" not in out
    assert main(["inspect", str(PUBLISHED / "mit_racecar.urdf"), "--system", "car", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)["footprint"]
    assert len(info["pieces"]) == 6 and len(info["notes"]) == 1
    assert "chassis.STL" in info["notes"][0]
    assert main(["inspect", str(PUBLISHED / "mit_racecar.urdf"), "--system", "car"]) == 0
    text = capsys.readouterr().out
    assert "    note: footprint: base link 'chassis' has no usable collision geometry" in text


def test_inspect_has_no_footprint_without_a_base(capsys):
    assert main(["inspect", str(URDF / "planar_3r.urdf"), "--system", "manipulator",
                 "--frame", "ee", "--json"]) == 0  # fmt: skip
    assert "footprint" not in json.loads(capsys.readouterr().out)


# -- the published URDFs -----------------------------------------------------------------------
def _published():
    import yaml

    robots = yaml.safe_load((PUBLISHED / "manifest.yaml").read_text())["robots"]
    return [(r["file"], r["kind"], r["options"] or {}) for r in robots if r["expect"] == "load"]


@pytest.mark.parametrize(("file", "kind", "options"), _published(), ids=lambda v: str(v))
def test_published_footprints_are_convex_and_hold_every_wheel_centre(file, kind, options):
    system = load(PUBLISHED / file, kind, **options)
    pieces, notes = footprint_polygons(system)
    assert pieces and all(is_convex_ccw(p) and np.all(np.isfinite(p)) for p in pieces)
    assert all(isinstance(n, str) and "\n" not in n for n in notes)
    shape = union(pieces)
    # the centre of every rolling wheel the system found (its own numbers from the URDF) lies
    # in the footprint, on the ground under the wheel -- or a note says the wheel's collision
    # mesh is missing
    child = {j.name: j.child for j in system.robot.urdf.robot.joints}
    for wheel in system.axle.rolling:
        x, y = system.base.in_axle(np.array([wheel.centre[0], wheel.centre[1], 0.0]))
        if holds(shape, Point(x, y)):
            continue
        link = child[wheel.joint]
        assert any(f"'{link}'" in n and "collision meshes not found" in n for n in notes), (
            wheel.joint, x, y, notes)  # fmt: skip


def test_inspect_says_when_the_urdf_gives_no_footprint(tmp_path, capsys):
    path = _bare_car(tmp_path)
    code = main(["inspect", str(path), "--system", "car"])
    out = capsys.readouterr().out
    assert code == 0
    assert "  footprint (auto): none: robot.footprint: expected collision, visual" in out


def test_inspect_lists_the_pieces_without_shapely(car, monkeypatch):
    from nhplan.systems import inspect as inspect_module

    pieces, _ = footprint_polygons(car)
    for name in ("shapely", "shapely.geometry", "shapely.ops"):
        monkeypatch.setitem(__import__("sys").modules, name, None)
    outline = inspect_module._outline(pieces)
    assert len(outline) == len(pieces) == 5
    for a, b in zip(outline, pieces, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-9)
