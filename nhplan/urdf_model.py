r"""The URDF as nhplan reads it: small dataclasses parsed from the XML tree, and their checks.

:func:`parse_urdf` turns the ``<robot>`` element that :mod:`nhplan.urdf_source` has already
parsed (and checked for xacro, duplicate names and loops) into a :class:`UrdfModel`:
``robot.links`` / ``robot.joints`` / ``robot.materials``, ``link_map`` and ``joint_map``, with
the attribute names and value types of ``yourdfpy`` (which nhplan used before; the tests
check this reader against it field by field): every ``origin`` a 4x4 ``ndarray`` built as
``yourdfpy`` builds it (translation, then the fixed-axis roll-pitch-yaw rotation, with the
same NumPy arithmetic, so bit for bit the same), ``inertia`` 3x3, ``axis`` a 3-vector
(``[1, 0, 0]`` when absent), ``box.size`` a 3-vector, ``mesh.scale`` None, a float or a
vector. Reading it imports nothing beyond the standard library and NumPy (``yourdfpy`` pulls
in trimesh, networkx, shapely, ..., about a second of every run).

It refuses what ``yourdfpy``'s parser and ``validate()`` refused, each message naming the
element: a missing ``name``; a joint type that is none of :data:`JOINT_TYPES`; a joint without
``<parent link>`` / ``<child link>``; a revolute or prismatic joint without a ``<limit>`` with
``lower`` and ``upper``; a ``<limit>`` without ``effort`` or ``velocity``; a ``<visual>`` or
``<collision>`` whose ``<geometry>`` is missing, empty, of an unknown shape or holds more than
one shape (``yourdfpy`` silently took the first); a number that is not one; a vector with the
wrong count (an ``origin``'s ``xyz`` or ``rpy``, an ``axis``, a ``box`` size).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import numpy as np

from .exceptions import ModelError

#: the joint types of the URDF specification
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")

#: the shapes a ``<geometry>`` may hold (exactly one)
SHAPES = ("box", "cylinder", "sphere", "mesh")


# -- the model --------------------------------------------------------------------------------
@dataclass
class Box:
    size: np.ndarray


@dataclass
class Cylinder:
    radius: float
    length: float


@dataclass
class Sphere:
    radius: float


@dataclass
class Mesh:
    filename: str
    scale: float | np.ndarray | None = None


@dataclass
class Geometry:
    """Exactly one of the four shapes is set."""

    box: Box | None = None
    cylinder: Cylinder | None = None
    sphere: Sphere | None = None
    mesh: Mesh | None = None


@dataclass
class Color:
    rgba: np.ndarray


@dataclass
class Texture:
    filename: str | None


@dataclass
class Material:
    name: str | None = None
    color: Color | None = None
    texture: Texture | None = None


@dataclass
class Visual:
    name: str | None = None
    origin: np.ndarray | None = None
    geometry: Geometry | None = None
    material: Material | None = None


@dataclass
class Collision:
    name: str | None = None
    origin: np.ndarray | None = None
    geometry: Geometry | None = None


@dataclass
class Inertial:
    origin: np.ndarray | None = None
    mass: float | None = None
    inertia: np.ndarray | None = None


@dataclass
class Link:
    name: str
    inertial: Inertial | None = None
    visuals: list[Visual] = field(default_factory=list)
    collisions: list[Collision] = field(default_factory=list)


@dataclass
class Limit:
    effort: float | None = None
    velocity: float | None = None
    lower: float | None = None
    upper: float | None = None


@dataclass
class Dynamics:
    """``damping`` and ``friction`` as written (strings, as ``yourdfpy`` keeps them)."""

    damping: str | None = None
    friction: str | None = None


@dataclass
class Mimic:
    joint: str | None
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass
class Calibration:
    rising: float | None = None
    falling: float | None = None


@dataclass
class SafetyController:
    soft_lower_limit: float | None = None
    soft_upper_limit: float | None = None
    k_position: float | None = None
    k_velocity: float | None = None


@dataclass
class Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray | None = None
    axis: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0]))
    dynamics: Dynamics | None = None
    limit: Limit | None = None
    mimic: Mimic | None = None
    calibration: Calibration | None = None
    safety_controller: SafetyController | None = None


@dataclass
class RobotDescription:
    """The ``<robot>`` element: its links, joints and top-level materials, in file order."""

    name: str
    links: list[Link] = field(default_factory=list)
    joints: list[Joint] = field(default_factory=list)
    materials: list[Material] = field(default_factory=list)


class UrdfModel:
    """A parsed URDF: ``robot`` (:class:`RobotDescription`) and name maps of its links,
    joints and materials (a later definition of a name wins, as in ``yourdfpy``)."""

    def __init__(self, robot: RobotDescription):
        self.robot = robot
        self.link_map: dict[str, Link] = {link.name: link for link in robot.links}
        self.joint_map: dict[str, Joint] = {joint.name: joint for joint in robot.joints}
        self.material_map = {m.name: m for m in robot.materials}

    def __repr__(self) -> str:
        r = self.robot
        return f"UrdfModel({r.name!r}, links={len(r.links)}, joints={len(r.joints)})"


# -- the transform of an <origin> ---------------------------------------------------------------
def euler_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """4x4 rotation about the fixed x, y, z axes (``sxyz``: ``Rz(yaw) Ry(pitch) Rx(roll)``),
    the same operations as ``trimesh.transformations.euler_matrix`` (NumPy's sin and cos)."""
    si, sj, sk = np.sin(roll), np.sin(pitch), np.sin(yaw)
    ci, cj, ck = np.cos(roll), np.cos(pitch), np.cos(yaw)
    cc, cs = ci * ck, ci * sk
    sc, ss = si * ck, si * sk
    M = np.eye(4)
    M[0, 0] = cj * ck
    M[0, 1] = sj * sc - cs
    M[0, 2] = sj * cc + ss
    M[1, 0] = cj * sk
    M[1, 1] = sj * ss + cc
    M[1, 2] = sj * cs - sc
    M[2, 0] = -sj
    M[2, 1] = cj * si
    M[2, 2] = cj * ci
    return M


def origin_matrix(xyz: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """The 4x4 transform of ``<origin xyz rpy>``: ``T(xyz) R(rpy)``, composed as
    ``trimesh.transformations.compose_matrix(translate=xyz, angles=rpy)`` composes it
    (identity times T times R, normalised by ``M[3, 3]``), so bit for bit the same matrix."""
    M = np.identity(4)
    T = np.identity(4)
    T[:3, 3] = xyz[:3]
    M = np.dot(M, T)
    M = np.dot(M, euler_matrix(rpy[0], rpy[1], rpy[2]))
    M /= M[3, 3]
    return M


# -- reading ----------------------------------------------------------------------------------
class _Reader:
    """Reads the elements of one URDF; every refusal is a :class:`ModelError` naming the file
    and the element (``invalid URDF: link 'base', <visual> 1: ...``)."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, what: str) -> ModelError:
        return ModelError(self.source, f"invalid URDF: {where}: {what}")

    def name(self, element: ET.Element, where: str) -> str:
        name = element.get("name")
        if not name:
            raise self.fail(where, f"<{element.tag}> has no 'name' attribute; expected one")
        return name

    def number(self, element: ET.Element, attr: str, where: str, default=None) -> float | None:
        value = element.get(attr, default)
        if value is None:
            return None
        try:
            return float(value)
        except (TypeError, ValueError):
            raise self.fail(
                where, f"<{element.tag} {attr}={value!r}> is not a number; expected one"
            ) from None

    def required(self, element: ET.Element, attr: str, where: str) -> float:
        if element.get(attr) is None:
            raise self.fail(where, f"<{element.tag}> has no '{attr}' attribute; expected one")
        return self.number(element, attr, where)

    def floats(self, element: ET.Element, attr: str, where: str, default: str, count=None):
        """The numbers of a whitespace-separated attribute (``default`` when absent)."""
        text = element.get(attr, default)
        try:
            values = list(map(float, text.split()))
        except ValueError:
            raise self.fail(
                where, f"<{element.tag} {attr}={text!r}> is not a list of numbers"
            ) from None
        if count is not None and len(values) != count:
            raise self.fail(
                where,
                f"<{element.tag} {attr}={text!r}> has {len(values)} numbers; expected {count}",
            )
        return np.array(values)

    def origin(self, element: ET.Element | None, where: str) -> np.ndarray | None:
        if element is None:
            return None
        xyz = self.floats(element, "xyz", where, "0 0 0", count=3)
        rpy = self.floats(element, "rpy", where, "0 0 0", count=3)
        return origin_matrix(xyz, rpy)

    # -- links ----------------------------------------------------------------------------
    def inertia(self, element: ET.Element | None, where: str) -> np.ndarray | None:
        if element is None:
            return None
        x = element
        for attr in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            self.number(x, attr, where)  # a clear message for a value that is not a number
        # yourdfpy's defaults for an absent entry (Pinocchio's parser requires every one)
        rows = [
            [x.get("ixx", 1.0), x.get("ixy", 0.0), x.get("ixz", 0.0)],
            [x.get("ixy", 0.0), x.get("iyy", 1.0), x.get("iyz", 0.0)],
            [x.get("ixz", 0.0), x.get("iyz", 0.0), x.get("izz", 1.0)],
        ]
        return np.array(rows, dtype=np.float64)

    def inertial(self, element: ET.Element | None, where: str) -> Inertial | None:
        if element is None:
            return None
        where = f"{where}, <inertial>"
        mass = element.find("mass")
        return Inertial(
            origin=self.origin(element.find("origin"), where),
            mass=None if mass is None else self.number(mass, "value", where, default=0.0),
            inertia=self.inertia(element.find("inertia"), where),
        )

    def shape(self, element: ET.Element, where: str) -> Geometry:
        tag = element.tag
        where = f"{where}, <{tag}>"
        if tag == "box":
            if element.get("size") is None:
                raise self.fail(where, "<box> has no 'size' attribute; expected one")
            size = element.get("size").replace(",", " ").split()  # comma-separated too
            try:
                box = np.array(size, dtype=np.float64)
            except ValueError:
                box = None
            if box is None or box.shape != (3,):
                raise self.fail(where, f"<box size={element.get('size')!r}> is not 3 numbers")
            return Geometry(box=Box(size=box))
        if tag == "cylinder":
            radius = self.required(element, "radius", where)
            return Geometry(cylinder=Cylinder(radius, self.required(element, "length", where)))
        if tag == "sphere":
            return Geometry(sphere=Sphere(radius=self.required(element, "radius", where)))
        if tag == "mesh":
            return Geometry(mesh=Mesh(element.get("filename"), self.scale(element, where)))
        raise self.fail(where, f"unknown shape <{tag}>; expected one of <{'>, <'.join(SHAPES)}>")

    def scale(self, element: ET.Element, where: str):
        if "scale" not in element.attrib:
            return None
        text = element.get("scale")
        try:
            s = list(map(float, text.replace(",", " ").split()))
        except ValueError:
            raise self.fail(where, f"<mesh scale={text!r}> is not a list of numbers") from None
        if not s:
            return None
        return s[0] if len(s) == 1 else np.array(s)

    def geometry(self, element: ET.Element, where: str) -> Geometry:
        geometry = element.find("geometry")
        if geometry is None:
            raise self.fail(where, f"<{element.tag}> has no <geometry>; expected one")
        children = list(geometry)
        shapes = [c for c in children if c.tag in SHAPES]
        if len(shapes) > 1 or not children:
            found = ", ".join(f"<{c.tag}>" for c in shapes) or "nothing"
            raise self.fail(
                where,
                f"<geometry> holds {found}; expected exactly one of <{'>, <'.join(SHAPES)}>",
            )
        return self.shape(children[0], where)  # the first child (another tag: refused)

    def material(self, element: ET.Element | None, where: str) -> Material | None:
        if element is None:
            return None
        color, texture = element.find("color"), element.find("texture")
        return Material(
            name=element.get("name"),
            color=None if color is None else Color(self.floats(color, "rgba", where, "1 1 1 1")),
            texture=None if texture is None else Texture(texture.get("filename")),
        )

    def link(self, element: ET.Element, index: int) -> Link:
        name = self.name(element, f"<link> {index + 1}")
        link = Link(name=name)
        link.inertial = self.inertial(element.find("inertial"), f"link {name!r}")
        for i, v in enumerate(element.findall("visual")):
            where = f"link {name!r}, <visual> {i + 1}"
            geometry = self.geometry(v, where)
            visual = Visual(v.get("name"), self.origin(v.find("origin"), where), geometry)
            visual.material = self.material(v.find("material"), where)
            link.visuals.append(visual)
        for i, c in enumerate(element.findall("collision")):
            where = f"link {name!r}, <collision> {i + 1}"
            geometry = self.geometry(c, where)
            link.collisions.append(
                Collision(c.get("name"), self.origin(c.find("origin"), where), geometry)
            )
        return link

    # -- joints ---------------------------------------------------------------------------
    def limit(self, element: ET.Element | None, kind: str, where: str) -> Limit | None:
        if element is None:
            if kind in ("revolute", "prismatic"):
                raise self.fail(where, f"a {kind} joint has no <limit>; expected one")
            return None
        limit = Limit(*(self.number(element, a, where) for a in ("effort", "velocity")))
        limit.lower = self.number(element, "lower", where)
        limit.upper = self.number(element, "upper", where)
        bounds = ("lower", "upper") if kind in ("revolute", "prismatic") else ()
        for attr in ("effort", "velocity", *bounds):
            if getattr(limit, attr) is None:
                raise self.fail(where, f"<limit> has no '{attr}' attribute; expected one")
        return limit

    def link_of(self, element: ET.Element, tag: str, where: str) -> str:
        sub = element.find(tag)
        link = None if sub is None else sub.get("link")
        if not link:
            raise self.fail(where, f"no <{tag} link=...>; expected the {tag} link's name")
        return link

    def extras(self, joint: Joint, element: ET.Element, where: str) -> None:
        """The optional ``<dynamics>``, ``<mimic>``, ``<calibration>``, ``<safety_controller>``."""
        e = element.find("dynamics")
        if e is not None:
            joint.dynamics = Dynamics(e.get("damping"), e.get("friction"))
        e = element.find("mimic")
        if e is not None:
            number = self.number
            joint.mimic = Mimic(
                e.get("joint"), number(e, "multiplier", where, 1.0), number(e, "offset", where, 0.0)
            )
        e = element.find("calibration")
        if e is not None:
            joint.calibration = Calibration(
                self.number(e, "rising", where), self.number(e, "falling", where)
            )
        e = element.find("safety_controller")
        if e is not None:
            keys = ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity")
            joint.safety_controller = SafetyController(*(self.number(e, k, where) for k in keys))

    def joint(self, element: ET.Element, index: int) -> Joint:
        name = self.name(element, f"<joint> {index + 1}")
        where = f"joint {name!r}"
        kind = element.get("type")
        if kind not in JOINT_TYPES:
            found = "no 'type' attribute" if kind is None else f"type {kind!r}"
            raise self.fail(where, f"{found}; expected one of {', '.join(JOINT_TYPES)}")
        parent = self.link_of(element, "parent", where)
        joint = Joint(name, kind, parent, self.link_of(element, "child", where))
        joint.origin = self.origin(element.find("origin"), where)
        axis = element.find("axis")
        if axis is not None:
            joint.axis = self.floats(axis, "xyz", where, "1 0 0", count=3)
        joint.limit = self.limit(element.find("limit"), kind, where)
        self.extras(joint, element, where)
        return joint


def parse_urdf(root: ET.Element, source: str) -> UrdfModel:
    """The :class:`UrdfModel` of a ``<robot>`` element (as parsed by
    :func:`nhplan.urdf_source.check_not_xacro`; comments are not elements).

    Raises:
        ModelError: ``invalid URDF: ...`` naming the file and the element at fault.
    """
    reader = _Reader(source)
    if root.tag != "robot":
        raise reader.fail(f"<{root.tag}>", "expected a <robot> root element")
    name = reader.name(root, "<robot>")
    links = [reader.link(e, i) for i, e in enumerate(root.findall("link"))]
    if not links:
        raise reader.fail(f"robot {name!r}", "no <link>; expected at least one")
    joints = [reader.joint(e, i) for i, e in enumerate(root.findall("joint"))]
    materials = [reader.material(e, f"<material> {i + 1}") for i, e in
                 enumerate(root.findall("material"))]  # fmt: skip
    return UrdfModel(RobotDescription(name, links, joints, materials))
