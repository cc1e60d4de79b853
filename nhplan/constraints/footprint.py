r"""The robot's footprint on the ground, from the collision geometry of its URDF.

Two forms, both in the base frame of the state ``q[0:3] = (x, y, theta)`` (the axle frame of
:mod:`nhplan.systems`):

- covering discs ``(k, 3)`` of the base body (:func:`footprint_from_robot`,
  :func:`footprint_from_system`), the footprint of :class:`~nhplan.constraints.Obstacles`;
- convex polygons (:func:`footprint_polygons`), one per collision geometry of every link that
  moves with the base, projected on the ground: ``robot.footprint: auto``.

What moves with the base. A link counts when every joint between it and the base is fixed, a
*wheel* (revolute or continuous about a horizontal axis, with no moving joint below it) or a
*swivel* (revolute or continuous about a vertical axis -- a car's steering, a caster's fork --
with only wheels below it). A wheel's spin leaves the ground projection of a cylinder on its
axis unchanged; every other geometry is swept over the joint's range (a full turn for a
continuous joint, the URDF limits otherwise). Other moving joints (an arm, a lift) leave their
links out, and a note says so.

Containment. Every piece contains the projection of its geometry at every joint value: boxes
and meshes by the hull of their projected vertices, circles (cylinder ends, spheres) by their
circumscribed 16-gon, and a sweep over ``[lo, hi]`` in ``n`` steps of ``delta`` by the hull of
every vertex at the ``n + 1`` angles, both as it is and pushed away from the axis by the factor
:math:`1 / \cos(\delta / 2)`: a point on the circle between two steps lies in the quadrilateral
of those four points (between the chord and the chord of the pushed points, which touches the
circle).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..exceptions import GeometryError
from ..geometry import convex_hull, disc_polygon

#: sides of the circumscribed polygons of circles
SIDES = 16
#: largest angle step [rad] of a swept joint
SWEEP_STEP = math.pi / 16
#: a joint axis whose vertical component is within this of 0 (of 1) is a wheel's (a swivel's):
#: URDFs write pi/2 as 1.57, a tilt of 8e-4
AXIS_SLACK = 0.01
#: a geometry within this [m, rad] of a wheel's axis spins in place
AXIS_TOL = 1e-6
#: pieces covering less than this share of their hull get a note (a missing chassis)
COVER_SHARE = 0.5
_FIX = "robot.footprint: {polygon: [[x, y], ...]}"
#: the ``why`` of a mesh that resolves but does not load (beside the missing ones' "where")
UNLOADABLE = "does not load"


def cover_rectangle(center, half, yaw: float) -> np.ndarray:
    r"""Discs ``(k, 3)`` covering a rectangle of half sizes ``half = (a, b)`` [m], centre and
    yaw: ``k = ceil(a_max / a_min)`` discs along the long side, each covering a
    ``(2 a_max / k) x (2 a_min)`` cell from its centre, radius
    :math:`\sqrt{(a_{max}/k)^2 + a_{min}^2} \le \sqrt 2\, a_{min}`."""
    a, b = float(half[0]), float(half[1])
    long_x = a >= b
    big, small = (a, b) if long_x else (b, a)
    k = max(1, math.ceil(big / small - 1e-9)) if small > 0.0 else 1
    r = math.hypot(big / k, small)
    offsets = (2.0 * np.arange(k) + 1.0) * big / k - big
    local = (
        np.stack([offsets, np.zeros(k)], axis=1)
        if long_x
        else np.stack([np.zeros(k), offsets], axis=1)
    )
    c, s = math.cos(yaw), math.sin(yaw)
    world = local @ np.array([[c, s], [-s, c]]) + np.asarray(center, dtype=float)[:2]
    return np.column_stack([world, np.full(k, r)])


def _geometry_outline(geometry, M: np.ndarray):
    """A planar outline of a collision geometry placed at ``M`` (4x4) in the root frame:
    ``("disc", centre, r)`` or ``("rect", centre, half, yaw)`` covering its projection, or None."""
    R, t = M[:3, :3], M[:3, 3]
    name = type(geometry).__name__
    if name == "Sphere":
        return ("disc", t[:2], float(geometry.radius))
    if name == "Cylinder" and abs(abs(R[2, 2]) - 1.0) < 1e-9:
        return ("disc", t[:2], float(geometry.radius))
    if name == "Box":
        h = np.asarray(geometry.halfSide, dtype=float)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts = (corners * h) @ R.T + t
    elif name == "Cylinder":
        r, hl = float(geometry.radius), float(geometry.halfLength)
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        pts = (corners * [r, r, hl]) @ R.T + t
    elif hasattr(geometry, "vertices"):
        pts = np.asarray(geometry.vertices(), dtype=float) @ R.T + t
        if pts.size == 0:
            return None
    else:
        return None
    yaw = math.atan2(R[1, 0], R[0, 0]) if math.hypot(R[0, 0], R[1, 0]) > 1e-9 else 0.0
    c, s = math.cos(yaw), math.sin(yaw)
    local = pts[:, :2] @ np.array([[c, -s], [s, c]])  # coordinates along the yawed axes
    lo, hi = local.min(axis=0), local.max(axis=0)
    mid = 0.5 * (lo + hi)
    centre = np.array([c * mid[0] - s * mid[1], s * mid[0] + c * mid[1]])
    return ("rect", centre, 0.5 * (hi - lo), yaw)


def footprint_from_robot(robot, base_link: str | None = None) -> np.ndarray:
    r"""Covering discs ``(k, 3)`` [m] of the base from the URDF's collision geometry, in the
    frame of the URDF root link at the ground (Pinocchio's root joint frame).

    Every collision geometry attached to the base body (the root joint; with ``base_link`` only
    the link of that name) is projected onto the ground plane: spheres and vertical cylinders
    give their disc, boxes, other cylinders and meshes their bounding rectangle along the
    geometry's own yaw, covered by :func:`cover_rectangle`. To express the discs in the base
    frame of the state (the axle frame), use :func:`footprint_from_system`.

    Raises:
        GeometryError: no usable collision geometry on the base.
    """
    model = robot.model
    root_joint = 0 if robot.root == "fixed" else 1
    discs = []
    for geom in robot.collision_model.geometryObjects:
        if geom.parentJoint != root_joint:
            continue
        if base_link is not None and model.frames[geom.parentFrame].name != base_link:
            continue
        outline = _geometry_outline(geom.geometry, np.asarray(geom.placement.homogeneous))
        if outline is None:
            continue
        if outline[0] == "disc":
            discs.append(np.array([[*outline[1], outline[2]]]))
        else:
            discs.append(cover_rectangle(outline[1], outline[2], outline[3]))
    if not discs:
        where = f"link {base_link!r}" if base_link else "the base body"
        raise GeometryError(
            "robot.footprint",
            f"collision geometry (box, cylinder, sphere or mesh) on {where} of {robot.source}, "
            "or an explicit robot.footprint",
            "none",
        )
    return np.concatenate(discs, axis=0)


def footprint_from_system(system, base_link: str | None = None) -> np.ndarray:
    """:func:`footprint_from_robot` expressed in the base frame of the state ``q[0:3]`` (the
    axle frame of a wheeled system, ``system.base``)."""
    F = footprint_from_robot(system.robot, base_link)
    base = getattr(system, "base", None)
    if base is None:
        return F
    pts = np.column_stack([F[:, :2], np.zeros(len(F))])
    local = np.array([base.in_axle(p) for p in pts])
    return np.column_stack([local, F[:, 2]])


# -- convex pieces: ``robot.footprint: auto`` --------------------------------------------------
def _circle(r: float, sides: int = SIDES) -> np.ndarray:
    """The regular polygon circumscribed about a circle of radius ``r`` at the origin (it
    contains the circle); the origin alone for ``r = 0``."""
    if not r > 0.0:
        return np.zeros((1, 2))
    return disc_polygon((0.0, 0.0), float(r), sides)


def _solid(geometry, M: np.ndarray):
    """``(points (p, 3), dilation r)``: the geometry placed at ``M`` (4x4, root frame) lies in
    the hull of the points grown by a ball of radius ``r``; None for an unknown shape."""
    R, t = M[:3, :3], M[:3, 3]
    name = type(geometry).__name__
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    if name == "Sphere":
        return t[None, :], float(geometry.radius)
    if name == "Capsule":
        ends = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]) * float(geometry.halfLength)
        return ends @ R.T + t, float(geometry.radius)
    if name == "Box":
        local = signs * np.asarray(geometry.halfSide, dtype=float)
    elif name == "Cylinder":
        ring = _circle(float(geometry.radius))
        hl = float(geometry.halfLength)
        local = np.vstack([np.column_stack([ring, np.full(SIDES, z)]) for z in (-hl, hl)])
    elif hasattr(geometry, "vertices"):
        local = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
        if local.size == 0:
            return None
    else:
        return None
    return local @ R.T + t, 0.0


def _swept(P: np.ndarray, point: np.ndarray, axis: np.ndarray, lo: float, hi: float):
    """Points whose hull contains ``P`` ``(p, 3)`` rotated about the line through ``point``
    along the unit ``axis`` by every angle in ``[lo, hi]`` (module doc, "Containment")."""
    span = hi - lo
    if span <= 0.0:
        return P
    n = max(1, math.ceil(span / SWEEP_STEP - 1e-9))
    step = span / n
    rel = P - point
    along = np.outer(rel @ axis, axis)
    perp = rel - along
    cross = np.cross(axis, perp)
    out = []
    for a in lo + step * np.arange(n + 1):
        turned = math.cos(a) * perp + math.sin(a) * cross
        out += [point + along + turned, point + along + turned / math.cos(0.5 * step)]
    return np.vstack(out)


def _on_axis(geometry, M: np.ndarray, point: np.ndarray, axis: np.ndarray) -> bool:
    """True if spinning about the line (``point``, ``axis``) leaves the geometry in place: a
    sphere centred on it, a cylinder or capsule along it."""
    name = type(geometry).__name__
    rel = M[:3, 3] - point
    centred = np.linalg.norm(rel - (rel @ axis) * axis) < AXIS_TOL
    if name == "Sphere":
        return bool(centred)
    if name in ("Cylinder", "Capsule"):
        return bool(centred and np.linalg.norm(np.cross(M[:3, 2], axis)) < AXIS_TOL)
    return False


def _joint_motions(system, model, data, root: int) -> tuple[dict, list[str]]:
    """``{joint: (kind, point, axis, lo, hi)}`` of the moving joints below ``root`` that keep
    their links in the footprint (kind ``"fixed"`` for a zero range, ``"wheel"``,
    ``"swivel"``; module doc), and the names of the joints that leave their links out."""
    import pinocchio as pin

    pin.computeJointJacobians(model, data, pin.neutral(model))
    arm = {getattr(j, "name", j) for j in getattr(system, "joints", None) or ()}
    kinds: dict[int, tuple] = {}
    for j in range(root + 1, model.njoints):
        iq, nv = model.idx_qs[j], model.nvs[j]
        J = pin.getJointJacobian(model, data, j, pin.LOCAL)[:, model.idx_vs[j]]
        lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
        if model.nqs[j] == 2 or not (math.isfinite(lo) and math.isfinite(hi)):
            lo, hi = 0.0, 2.0 * math.pi
        elif hi - lo >= 2.0 * math.pi:
            lo, hi = 0.0, 2.0 * math.pi
        if nv != 1 or model.names[j] in arm or np.linalg.norm(J[:3]) > AXIS_TOL:
            kind = "other"
        elif hi <= lo:
            kind = "fixed"
        else:
            axis = data.oMi[j].rotation @ J[3:]
            axis = axis / np.linalg.norm(axis)
            kind = "wheel" if abs(axis[2]) < AXIS_SLACK else "swivel"
            kind = kind if abs(axis[2]) < AXIS_SLACK or abs(axis[2]) > 1 - AXIS_SLACK else "other"
        point = np.array(data.oMi[j].translation)
        kinds[j] = (kind, point, axis if kind in ("wheel", "swivel") else None, lo, hi)
    below: dict[int, list[int]] = {j: [] for j in kinds}
    for j in kinds:
        p = model.parents[j]
        while p > root:
            below[p].append(j)
            p = model.parents[p]
    moving = {j for j, k in kinds.items() if k[0] != "fixed"}
    keep, left_out = {}, []
    for j, k in kinds.items():
        under = [i for i in below[j] if i in moving]
        ok = (
            k[0] == "fixed"
            or (k[0] == "wheel" and not under)
            or (k[0] == "swivel" and under and all(
                kinds[i][0] == "wheel" and not [c for c in below[i] if c in moving]
                for i in under))
        )  # fmt: skip
        if ok:
            keep[j] = k
        elif model.parents[j] not in kinds or model.parents[j] in keep:
            left_out.append(model.names[j])
    return keep, left_out


def _chain(model, j: int, root: int, keep: dict):
    """The kept joints from ``j`` up to the base, innermost first, or None if one of them is
    left out."""
    out = []
    while j > root:
        if j not in keep:
            return None
        if keep[j][0] != "fixed":
            out.append(keep[j])
        j = model.parents[j]
    return out


def _piece(gobj, oMi, chain) -> np.ndarray | None:
    """The convex piece ``(k, 2)`` (root frame) containing the ground projection of one
    geometry object over every value of the joints of ``chain``; None for an unknown shape."""
    M = np.asarray((oMi[gobj.parentJoint] * gobj.placement).homogeneous)
    solid = _solid(gobj.geometry, M)
    if solid is None:
        return None
    P, grow = solid
    for kind, point, axis, lo, hi in chain:
        if kind == "wheel" and _on_axis(gobj.geometry, M, point, axis):
            continue
        P = _swept(P, point, axis, lo, hi)
        flat = convex_hull(P[:, :2])  # the rest of the chain turns about vertical axes: prune
        P = np.column_stack([flat, np.zeros(len(flat))])
    flat = P[:, :2]
    if grow > 0.0:
        flat = (flat[:, None, :] + _circle(grow)[None, :, :]).reshape(-1, 2)
    hull = convex_hull(flat)
    return hull if len(hull) >= 3 else None


def _geometry_without_missing(robot, kind: str, lost_meshes: list):
    """Pinocchio's ``kind`` (``"visual"`` or ``"collision"``) geometry model of the robot,
    every element whose mesh is in ``lost_meshes`` (``(link, kind, filename, why)``) left
    out, and so is every element whose mesh resolves but does not load (an empty file, not
    a mesh): Pinocchio names the file it could not load, that element goes, the model is
    built again. Returns ``(model or None, the meshes that did not load)``, those as
    ``(link, kind, filename, why)`` too."""
    import pinocchio as pin

    lost = {(link, name) for link, k, name, _ in lost_meshes if k == kind}
    text = robot.xml if robot.xml is not None else robot.path.read_text()
    root = ET.fromstring(text)
    for link in root.findall("link"):
        for el in link.findall(kind):
            mesh = el.find("geometry/mesh")
            if mesh is not None and (link.get("name"), mesh.get("filename")) in lost:
                link.remove(el)
    gtype = pin.GeometryType.VISUAL if kind == "visual" else pin.GeometryType.COLLISION
    broken: list[tuple] = []
    for _ in range(len(root.findall(f"link/{kind}/geometry/mesh")) + 1):
        try:
            model = pin.buildGeomFromUrdfString(
                robot.model, ET.tostring(root, encoding="unicode"), gtype,
                package_dirs=robot.package_dirs,
            )  # fmt: skip
            return model, broken
        except (ValueError, RuntimeError, OSError) as exc:
            dropped = _drop_unloadable(robot, root, kind, str(exc))
            if not dropped:
                return None, broken
            broken += dropped
    return None, broken


def _drop_unloadable(robot, root, kind: str, message: str) -> list[tuple]:
    """Remove from ``root`` the ``kind`` elements whose mesh is the file Pinocchio's
    ``message`` says it could not load; ``(link, kind, filename, why)`` of each."""
    import re

    from ..urdf_source import mesh_file

    found = re.search(r"Could not load resource (.+?)\n(.*)", message)
    if found is None:
        return []
    bad, why = Path(found.group(1).strip()), found.group(2).strip() or "cannot be read"
    out = []
    for link in root.findall("link"):
        for el in link.findall(kind):
            mesh = el.find("geometry/mesh")
            name = None if mesh is None else mesh.get("filename")
            path = None if name is None else mesh_file(name, robot.path, robot.package_dirs)[0]
            if path is not None and Path(path).resolve() == bad.resolve():
                link.remove(el)
                out.append((link.get("name"), kind, name, f"{UNLOADABLE} ({why})"))
    return out


def _inertia_box(model, root: int) -> np.ndarray | None:
    r"""Ground projection ``(k, 2)`` (root frame) of the uniform box with the base body's mass
    and principal moments :math:`I_i`: side :math:`a_i = \sqrt{6 (I_j + I_k - I_i) / m}`,
    along the principal axes, centred on the centre of mass; None without a mass."""
    inertia = model.inertias[root]
    m = float(inertia.mass)
    if not m > 0.0:
        return None
    moments, axes = np.linalg.eigh(np.asarray(inertia.inertia, dtype=float))
    sides = np.sqrt(np.maximum(6.0 * (moments.sum() - 2.0 * moments) / m, 0.0))
    if not np.count_nonzero(sides > 1e-9) >= 2:
        return None
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    corners = (0.5 * signs * sides) @ axes.T + np.asarray(inertia.lever, dtype=float)
    hull = convex_hull(corners[:, :2])
    return hull if len(hull) >= 3 else None


def _covered_share(pieces, region: np.ndarray, n: int = 21) -> float:
    """Share of an ``n x n`` grid over the bounding box of ``region`` (inside ``region``) that
    lies in some piece."""
    lo, hi = region.min(axis=0), region.max(axis=0)
    xs, ys = np.linspace(lo[0], hi[0], n), np.linspace(lo[1], hi[1], n)
    g = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)

    def inside(P, poly):
        e = np.roll(poly, -1, axis=0) - poly
        rel = P[:, None, :] - poly[None, :, :]
        return np.all(e[None, :, 0] * rel[..., 1] - e[None, :, 1] * rel[..., 0] >= -1e-12, 1)

    g = g[inside(g, region)]
    if not len(g):
        return 1.0
    hit = np.zeros(len(g), dtype=bool)
    for p in pieces:
        hit |= inside(g, p)
    return float(hit.mean())


def _listed(names, most: int = 4, quote: bool = True) -> str:
    """``'a', 'b', 'c'`` or ``'a', 'b', 'c', 'd' and 3 more`` (unquoted: ``a, b, c``)."""
    names = list(names)
    text = ", ".join(map(repr if quote else str, names[:most]))
    return text + (f" and {len(names) - most} more" if len(names) > most else "")


def _lacking(robot, base_links: set, have: set, root: int, lost_meshes: list) -> list[str]:
    """The base links whose outline must come from elsewhere: those whose collision mesh is
    missing and, when the base body (the links on the root joint) has no usable collision
    geometry, its links with any geometry (or the root link)."""
    lost = {link for link, kind, _, _ in lost_meshes if kind == "collision"}
    out = {link for link in base_links & lost if link not in have}
    on_root = {f.name for f in robot.model.frames if f.parentJoint == root} & base_links
    if not have & on_root:
        links = {link.name: link for link in robot.urdf.robot.links}
        out |= {n for n in on_root & set(links) if links[n].visuals or links[n].collisions}
        if not out:
            out = {robot.root_link}
    return sorted(out)


def _base_fallback(robot, data, root: int, keep: dict, lacking: list[str], lost_meshes: list):
    """Pieces (root frame) for the base links in ``lacking`` (no usable collision geometry):
    their visual geometry, else the box of the base body's inertia; and the note that says
    which."""
    vis, broken = _geometry_without_missing(robot, "visual", lost_meshes)
    lost_meshes = lost_meshes + broken
    pieces, used = [], set()
    for g in vis.geometryObjects if vis is not None else ():
        link = robot.model.frames[g.parentFrame].name
        if link in lacking and _chain(robot.model, g.parentJoint, root, keep) == []:
            piece = _piece(g, data.oMi, [])
            if piece is not None:
                pieces.append(piece)
                used.add(link)
    rest = [link for link in lacking if link not in used]
    how = []
    if used:
        how.append(f"the visual geometry of {_listed(sorted(used))}")
    if rest:
        box = _inertia_box(robot.model, root)
        if box is not None:
            pieces.append(box)
            lo, hi = box.min(axis=0), box.max(axis=0)
            how.append(f"a box of the base's inertia ({hi[0] - lo[0]:.3g} x {hi[1] - lo[1]:.3g} m)")
    from ..urdf_source import mesh_file_name

    mine = [(f, why) for link, _, f, why in lost_meshes if link in lacking]
    unread = sorted({mesh_file_name(f) for f, why in mine if why.startswith(UNLOADABLE)})
    absent = sorted({mesh_file_name(f) for f, _ in mine} - set(unread))
    said = ([f"meshes not found: {_listed(absent, quote=False)}"] if absent else []) + (
        [f"meshes that do not load: {_listed(unread, quote=False)}"] if unread else []
    )
    missing = f" ({'; '.join(said)})" if said else ""
    which = f"link {lacking[0]!r} has" if len(lacking) == 1 else f"links {_listed(lacking)} have"
    note = (
        f"base {which} no usable collision geometry{missing}; "
        f"used {' and '.join(how) or 'nothing'} instead"
    )
    return pieces, note


def footprint_polygons(system) -> tuple[tuple[np.ndarray, ...], tuple[str, ...]]:
    """Convex pieces of the robot's footprint (``robot.footprint: auto``; module doc).

    Args:
        system: a loaded system (its ``robot``; ``base`` for the axle frame, ``joints`` for the
            arm joints of a mobile manipulator).

    Returns:
        ``(pieces, notes)``: counter-clockwise ``(k, 2)`` arrays [m] in the base frame of
        ``q[0:3]``, one per collision geometry (or fallback), and at most one note for the
        user, one line: what was found (a fallback, links left out, a footprint much
        smaller than the base) and, where it helps, the fix.

    Raises:
        GeometryError: ``robot.footprint``: the base has no collision, visual or inertial
            extent.
    """
    robot = system.robot
    model = robot.model
    data = model.createData()
    root = 0 if robot.root == "fixed" else 1
    keep, left_out = _joint_motions(system, model, data, root)
    base_links = {f.name for f in model.frames if _chain(model, f.parentJoint, root, keep) == []}
    pieces, have = [], set()
    col, broken = _geometry_without_missing(robot, "collision", list(robot.missing_meshes))
    lost_meshes = list(robot.missing_meshes) + broken  # not found, or found but unreadable
    for g in col.geometryObjects if col is not None else ():
        chain = _chain(model, g.parentJoint, root, keep)
        piece = None if chain is None else _piece(g, data.oMi, chain)
        if piece is not None:
            pieces.append(piece)
            have.add(model.frames[g.parentFrame].name)
    lacking = _lacking(robot, base_links, have, root, lost_meshes)
    found = []  # what the one note says, each with whether robot.footprint is its fix
    if lacking:
        extra, fallback = _base_fallback(robot, data, root, keep, lacking, lost_meshes)
        if not extra and not have & base_links - set(lacking):
            raise GeometryError(
                "robot.footprint",
                f"collision, visual or inertial geometry on the base of {robot.source}, or "
                f"an explicit {_FIX}",
                "none",
            )
        pieces += extra
        found.append((fallback, True))
    share = _covered_share(pieces, convex_hull(np.vstack(pieces)))
    if share < COVER_SHARE:
        found.append((f"its pieces cover only {100 * share:.0f}% of their hull (the base's "
                      "extent): a collision mesh may be missing", True))  # fmt: skip
    lost = {link for link, kind, _, _ in lost_meshes if kind == "collision"} - have
    moving = {f.name for f in model.frames if _chain(model, f.parentJoint, root, keep)}
    if lost & moving:
        found.append((f"{_listed(sorted(lost & moving))} (moving with the base) left out: "
                      "collision meshes not found", True))  # fmt: skip
    if left_out:
        found.append((f"links moved by {', '.join(left_out)} (not a wheel or a steering "
                      "joint) are left out", False))  # fmt: skip
    notes = (_one_note(found),) if found else ()
    base = getattr(system, "base", None)
    if base is not None:
        pieces = [convex_hull(np.array([base.in_axle([x, y, 0.0]) for x, y in p])) for p in pieces]
    return tuple(pieces), notes


def _one_note(found: list[tuple[str, bool]]) -> str:
    """The footprint's findings as one line: ``footprint: A; B; for the true outline give
    robot.footprint: ...`` (the fix once, when a finding has it)."""
    text = "; ".join(f for f, _ in found)
    fix = f"; for the true outline give {_FIX}" if any(has_fix for _, has_fix in found) else ""
    return f"footprint: {text}{fix}"
