r"""What the page draws for a link whose visual mesh does not resolve (docs/robots.md).

In order of preference, for each such link:

1. ``"collision geometry"`` -- every collision shape of the link that is not itself a missing
   mesh (box, cylinder, sphere, or a collision mesh that resolves), at its own origin;
2. ``"inertial box"`` -- else the uniform box with the link's mass ``m`` and principal moments
   ``I1, I2, I3`` (:func:`inertial_box`), centred at the inertial origin and turned to the
   principal axes;
3. ``"marker"`` -- else a small sphere at the visual's origin
   (:data:`MARKER_RADIUS`).

Stand-ins are drawn in :data:`STAND_IN_RGBA`, a muted slate, so that they read as "not the
robot's own look" against the URDF's colours.
"""

from __future__ import annotations

import copy
import logging
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

#: colour (RGBA) of every stand-in geometry
STAND_IN_RGBA = (0.42, 0.47, 0.55, 1.0)
#: radius [m] of the marker drawn for a link with neither a collision shape nor an inertia
MARKER_RADIUS = 0.02
#: the smallest side [m] of an inertial box (an inertia on the triangle inequality's edge)
MIN_SIDE = 0.005


def inertial_box(mass: float, inertia) -> tuple[np.ndarray, np.ndarray] | None:
    r"""The uniform box of ``mass`` [kg] with the principal moments of ``inertia`` (3x3, about
    the centre of mass [kg m^2]).

    A box of sides ``a1, a2, a3`` has ``I1 = m (a2^2 + a3^2) / 12`` (and cyclic), so
    ``a1 = sqrt(6 (I2 + I3 - I1) / m)``; a side whose radicand is below ``MIN_SIDE^2`` is
    :data:`MIN_SIDE`.

    Returns:
        ``(sides (3,), axes (3, 3))``: the sides [m] and the principal axes as the columns of a
        rotation (determinant +1), or None without a positive mass and positive moments.
    """
    inertia = np.asarray(inertia, dtype=float)
    if not (math.isfinite(mass) and mass > 0) or not np.all(np.isfinite(inertia)):
        return None
    moments, axes = np.linalg.eigh(0.5 * (inertia + inertia.T))
    if moments.min() <= 0:
        return None
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    radicand = 6.0 * (moments.sum() - 2.0 * moments) / mass
    sides = np.sqrt(np.maximum(radicand, MIN_SIDE**2))
    return sides, axes


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF's ``rpy``: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), \
        math.sin(y)  # fmt: skip
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])  # fmt: skip


def _matrix_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """The ``rpy`` of a rotation (the inverse of :func:`_rpy_matrix`, pitch in [-pi/2, pi/2])."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) < 1e-12:  # gimbal lock: put all the yaw into roll
        return math.atan2(-R[1, 2], R[1, 1]), pitch, 0.0
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _numbers(text: str | None, default: str) -> list[float]:
    return [float(v) for v in (text or default).split()]


def inertial_of(link: ET.Element):
    """``(mass, inertia 3x3, xyz, R)`` of a link's ``<inertial>`` (``R`` from its ``rpy``),
    or None when it has none or no mass."""
    inertial = link.find("inertial")
    if inertial is None or inertial.find("mass") is None:
        return None
    mass = float(inertial.find("mass").get("value", "0"))
    el = inertial.find("inertia")
    get = (lambda k: float(el.get(k, "0"))) if el is not None else (lambda k: 0.0)
    inertia = np.array([
        [get("ixx"), get("ixy"), get("ixz")],
        [get("ixy"), get("iyy"), get("iyz")],
        [get("ixz"), get("iyz"), get("izz")],
    ])  # fmt: skip
    origin = inertial.find("origin")
    xyz = _numbers(origin.get("xyz") if origin is not None else None, "0 0 0")
    rpy = _numbers(origin.get("rpy") if origin is not None else None, "0 0 0")
    return mass, inertia, np.array(xyz), _rpy_matrix(rpy)


def _box_visual(link: ET.Element) -> ET.Element | None:
    """A ``<visual>`` of the link's inertial box, or None (no usable inertia)."""
    inertial = inertial_of(link)
    if inertial is None:
        return None
    mass, inertia, xyz, R = inertial
    box = inertial_box(mass, inertia)
    if box is None:
        return None
    sides, axes = box
    visual = ET.Element("visual")
    rpy = _matrix_rpy(R @ axes)
    ET.SubElement(visual, "origin", xyz=" ".join(f"{v:.17g}" for v in xyz),
                  rpy=" ".join(f"{v:.17g}" for v in rpy))  # fmt: skip
    geometry = ET.SubElement(visual, "geometry")
    ET.SubElement(geometry, "box", size=" ".join(f"{v:.17g}" for v in sides))
    return visual


def _usable_collisions(link: ET.Element, lost: set) -> list[ET.Element]:
    """The link's collision elements whose shape is not a missing mesh."""
    name = link.get("name")
    out = []
    for col in link.findall("collision"):
        geom = col.find("geometry")
        if geom is None or len(geom) == 0:
            continue
        shape = geom[0]
        if shape.tag == "mesh" and (name, shape.get("filename")) in lost:
            continue
        out.append(col)
    return out


def _as_visual(collision: ET.Element) -> ET.Element:
    visual = ET.Element("visual")
    if collision.find("origin") is not None:
        visual.append(copy.deepcopy(collision.find("origin")))
    visual.append(copy.deepcopy(collision.find("geometry")))
    return visual


def viewer_xml(text: str, missing: list[tuple]) -> tuple[str, dict[str, str]]:
    """The URDF text with each link's unresolved visual meshes replaced by its stand-ins.

    Args:
        text: the URDF.
        missing: ``(link, kind, filename, ...)`` of every mesh that does not resolve.

    Returns:
        ``(xml, substitutes)``; ``substitutes`` maps each such link to ``"collision
        geometry"``, ``"inertial box"`` or ``"marker"``.
    """
    root = ET.fromstring(text)
    lost = {(link, filename) for link, _kind, filename, *_ in missing}
    subs: dict[str, str] = {}
    for link in root.findall("link"):
        name = link.get("name")
        gone = []
        for vis in link.findall("visual"):
            mesh = vis.find("geometry/mesh")
            if mesh is not None and (name, mesh.get("filename")) in lost:
                gone.append(vis)
                link.remove(vis)
        if not gone:
            continue
        collisions = _usable_collisions(link, lost)
        box = None if collisions else _box_visual(link)
        if collisions:
            link.extend(_as_visual(col) for col in collisions)
            subs[name] = "collision geometry"
        elif box is not None:
            link.append(box)
            subs[name] = "inertial box"
        else:
            for vis in gone:
                new = ET.SubElement(link, "visual")
                if vis.find("origin") is not None:
                    new.append(copy.deepcopy(vis.find("origin")))
                ET.SubElement(ET.SubElement(new, "geometry"), "sphere", radius=str(MARKER_RADIUS))
            subs[name] = "marker"
    return ET.tostring(root, encoding="unicode"), subs


def every_mesh(text: str) -> list[tuple]:
    """``(link, kind, filename, "")`` of every mesh of the URDF ``text``, in the form of
    ``robot.missing_meshes`` (the viewer's last resort: draw no mesh at all)."""
    out = []
    for link in ET.fromstring(text).findall("link"):
        for kind in ("visual", "collision"):
            for el in link.findall(f"{kind}/geometry/mesh"):
                out.append((link.get("name"), kind, el.get("filename"), ""))
    return out


def visual_model(robot):
    """Pinocchio's visual model and ``{link: substitute}`` for links whose meshes do not
    resolve (README, "Missing meshes"): those are drawn from their collision shapes, a box of
    their inertial extent or a small marker (:mod:`nhplan.viz.stand_ins`), in
    :data:`~nhplan.viz.stand_ins.STAND_IN_RGBA`, and a log line says so. A mesh file that
    resolves but does not load (empty, not a mesh) makes every link drawn so."""
    import pinocchio as pin

    from ..exceptions import ModelError

    missing = list(getattr(robot, "missing_meshes", None) or ())
    if not missing:
        try:
            return robot.visual_model, {}
        except ModelError:
            missing = None
    text = robot.xml if robot.xml is not None else Path(robot.path).read_text()
    vmodel = None
    if missing:
        xml, substituted = viewer_xml(text, missing)
        try:
            vmodel = pin.buildGeomFromUrdfString(
                robot.model, xml, pin.GeometryType.VISUAL, package_dirs=robot.package_dirs
            )
        except (ValueError, RuntimeError, OSError):
            vmodel = None
    if vmodel is None:
        xml, substituted = viewer_xml(text, every_mesh(text))
        vmodel = pin.buildGeomFromUrdfString(
            robot.model, xml, pin.GeometryType.VISUAL, package_dirs=robot.package_dirs
        )
    frames = robot.model.frames
    for g in vmodel.geometryObjects:
        if frames[g.parentFrame].name in substituted:
            g.meshColor = np.array(STAND_IN_RGBA)
    if substituted:
        by_how: dict[str, list[str]] = {}
        for link, how in substituted.items():
            by_how.setdefault(how, []).append(repr(link))
        listed = "; ".join(f"from {how}: {', '.join(links)}" if how != "marker"
                           else f"as markers: {', '.join(links)}"
                           for how, links in by_how.items())  # fmt: skip
        log.warning("animation: meshes not found, drawn instead %s", listed)
    return vmodel, substituted
