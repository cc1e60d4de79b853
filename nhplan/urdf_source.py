r"""URDFs as their makers publish them (docs/robots.md): what :mod:`nhplan.robot` tolerates and
what it refuses before Pinocchio sees the file.

* **xacro** left in a file (``xacro:`` elements, ``${...}``, ``$(...)`` in attributes) is
  refused (:class:`~nhplan.exceptions.UnexpandedXacro`), naming the elements; comments and a
  mere ``xmlns:xacro`` declaration are not xacro.
* **duplicate top-level materials** with the same colour and texture (pybullet's racecar) are
  harmless: the later copies are dropped (urdfdom would refuse the whole file); two different
  definitions under one name are refused, naming the material.
* **package dirs**: ``package://NAME/...`` is looked up in the user's ``package_dirs``, then in
  ``ROS_PACKAGE_PATH``, then next to the URDF (its ancestors) and in example-robot-data.
* **missing meshes** are not fatal: :func:`warn_missing_meshes` emits one
  :class:`~nhplan.exceptions.MeshWarning` line naming each link and file; the animation draws
  such a link from its collision shapes, the box of its inertia or a small marker
  (:mod:`nhplan.viz.stand_ins`).
* **mesh-only wheels**: :func:`mesh_radius` reads a wheel's radius from its mesh's bounding box.
"""

from __future__ import annotations

import os
import pathlib
import re
import warnings
import xml.etree.ElementTree as ET

import numpy as np

from .exceptions import ConfigError, MeshWarning, ModelError, UnexpandedXacro

_COMMENT = re.compile(r"<!--.*?-->", re.S)


# -- xacro ------------------------------------------------------------------------------------
def check_not_xacro(text: str, source: str) -> ET.Element:
    """Parse ``text`` as XML and refuse unexpanded xacro; returns the root element.

    Raises:
        UnexpandedXacro: naming the xacro elements and the attributes with substitutions.
        ModelError: malformed XML.
    """
    bare = _COMMENT.sub("", text)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        found = re.findall(r"<xacro:[A-Za-z_]+[^>]*?(?:name=\"[^\"]*\")?", bare)
        if found:
            raise UnexpandedXacro(source, [f"{f.strip()}>" for f in found]) from None
        raise ModelError(source, f"malformed XML: {exc}") from exc
    found: list[str] = []
    for element in root.iter():
        tag = element.tag if isinstance(element.tag, str) else ""
        if "xacro" in tag.split("}")[0] and tag.startswith("{"):
            tag_name = tag.split("}")[-1]
            name = element.get("name")
            found.append(f"<xacro:{tag_name}" + (f" name={name!r}>" if name else ">"))
            continue
        for key, value in element.attrib.items():
            if "${" in value or "$(" in value:
                tag_name = tag.split("}")[-1]
                found.append(f"<{tag_name} {key.split('}')[-1]}={value!r}>")
    if found:
        raise UnexpandedXacro(source, list(dict.fromkeys(found)))
    return root


# -- the kinematic tree -----------------------------------------------------------------------
def _check_unique(root: ET.Element, tag: str, source: str) -> None:
    counts: dict[str, int] = {}
    for element in root.findall(tag):
        name = element.get("name", "")
        counts[name] = counts.get(name, 0) + 1
    twice = [name for name, k in counts.items() if k > 1]
    if twice:
        raise ModelError(
            source,
            f"{tag} {twice[0]!r} is defined {counts[twice[0]]} times; expected each <{tag}> "
            "name once",
        )


def check_tree(root: ET.Element, source: str) -> None:
    """Refuse, before urdfdom prints its own words, links or joints defined twice and joints
    that do not form a tree (a link with two parents, a loop).

    Raises:
        ModelError: naming the link or joint.
    """
    _check_unique(root, "link", source)
    _check_unique(root, "joint", source)
    parent_of: dict[str, tuple[str, str]] = {}  # child link -> (joint, parent link)
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue  # urdfdom's own check names it
        name, link = joint.get("name", ""), child.get("link", "")
        if link in parent_of:
            raise ModelError(
                source,
                f"link {link!r} is the child of two joints ({parent_of[link][0]!r} and "
                f"{name!r}); expected a tree: one parent joint per link",
            )
        parent_of[link] = (name, parent.get("link", ""))
    for start in parent_of:
        seen, link = [start], start
        while link in parent_of:
            link = parent_of[link][1]
            if link == start:
                loop = " -> ".join(reversed(seen + [start]))
                raise ModelError(
                    source, f"the joints form a loop ({loop}); expected a tree of links"
                )
            if link in seen:
                break  # a loop further up: found from one of its own links
            seen.append(link)


def check_joint_limits(root: ET.Element, source: str) -> None:
    """Refuse a revolute or prismatic joint whose ``<limit>`` has ``lower > upper``.

    Raises:
        ModelError: naming the joint and both limits.
    """
    for joint in root.findall("joint"):
        limit = joint.find("limit")
        if joint.get("type") not in ("revolute", "prismatic") or limit is None:
            continue
        try:
            lower = float(limit.get("lower", "0"))
            upper = float(limit.get("upper", "0"))
        except ValueError:
            continue  # urdfdom's own check names it
        if lower > upper:
            raise ModelError(
                source,
                f"joint {joint.get('name', '')!r}: lower limit {lower:g} > upper limit "
                f"{upper:g}; expected lower <= upper",
            )


# -- materials --------------------------------------------------------------------------------
def _material_key(element: ET.Element) -> tuple:
    color = element.find("color")
    rgba = None
    if color is not None and color.get("rgba") is not None:
        try:
            rgba = tuple(float(x) for x in color.get("rgba").split())
        except ValueError:
            rgba = color.get("rgba")
    texture = element.find("texture")
    return (rgba, None if texture is None else texture.get("filename"))


def deduplicate_materials(root: ET.Element, source: str) -> str | None:
    """The URDF text without repeated identical top-level ``<material>`` definitions, or None
    when there is none to drop (the file is then used as it is).

    Raises:
        ModelError: one material name defined twice with different colours or textures.
    """
    seen: dict[str, tuple] = {}
    drop = []
    for element in root.findall("material"):
        name = element.get("name")
        key = _material_key(element)
        if name in seen:
            if seen[name] != key:
                raise ModelError(
                    source,
                    f"material {name!r} is defined twice at the top level with different "
                    f"colours or textures ({seen[name]} and {key}); expected one definition "
                    "per name",
                )
            drop.append(element)
        else:
            seen[name] = key
    if not drop:
        return None
    for element in drop:
        root.remove(element)
    return ET.tostring(root, encoding="unicode")


# -- package:// lookup ------------------------------------------------------------------------
def ros_package_path() -> list[str]:
    """The directories of ``ROS_PACKAGE_PATH`` (``os.pathsep``-separated), as given."""
    value = os.environ.get("ROS_PACKAGE_PATH", "")
    return [d for d in value.split(os.pathsep) if d.strip()]


def _find_package(root: pathlib.Path, name: str, depth: int = 3) -> pathlib.Path | None:
    """The directory that holds package ``name`` below ``root`` (``root/.../name``), or None."""
    if root.name == name:
        return root.parent
    if (root / name).is_dir():
        return root
    if depth == 0:
        return None
    try:
        subdirs = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
    except OSError:
        return None
    for sub in subdirs:
        found = _find_package(sub, name, depth - 1)
        if found is not None:
            return found
    return None


def search_dirs(user_dirs, names: set[str]) -> list[str]:
    """The directories, in order, in which ``package://NAME`` resolves to ``DIR/NAME``: for
    each of ``user_dirs`` then ``ROS_PACKAGE_PATH``, the directory itself (when it holds the
    package, or is it) or a folder a few levels below it that holds it."""
    out: list[str] = []
    for d in [*(user_dirs or ()), *ros_package_path()]:
        base = pathlib.Path(d).expanduser()
        if not base.is_dir():
            continue
        hits = [_find_package(base, name) for name in sorted(names)]
        for hit in [base, *(h for h in hits if h is not None)]:
            if str(hit) not in out:
                out.append(str(hit))
    return out


def check_package_dirs(dirs, source: str) -> list[str]:
    """The user's ``package_dirs`` as absolute paths; each must be an existing directory.

    Raises:
        ConfigError: naming ``robot.package_dirs`` (not a list, or a directory that does not
            exist).
    """
    if dirs is None:
        return []
    if isinstance(dirs, (str, os.PathLike)) or not isinstance(dirs, (list, tuple)):
        raise ConfigError("robot.package_dirs", "a list of directories", dirs, source)
    out = []
    for i, d in enumerate(dirs):
        p = pathlib.Path(str(d)).expanduser()
        if not p.is_dir():
            raise ConfigError(f"robot.package_dirs[{i}]", "an existing directory", str(d), source)
        out.append(str(p.resolve()))
    return out


# -- meshes -----------------------------------------------------------------------------------
#: the suffixes of the mesh files a URDF may name (what Pinocchio's loader and trimesh read)
MESH_SUFFIXES = frozenset(
    {".stl", ".dae", ".obj", ".ply", ".off", ".glb", ".gltf", ".3ds", ".fbx", ".mesh", ".wrl"}
)


def mesh_file(filename: str, urdf_file: pathlib.Path, package_dirs: list[str]):
    """``(path, "")`` of the file a URDF mesh name points to, or ``(None, where searched)``.

    A file that is not a mesh (its suffix is none of :data:`MESH_SUFFIXES`: ``/etc/passwd``)
    or a ``package://`` name that leaves its package (``..``) does not resolve either.
    """
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        package, _, sub = rest.partition("/")
        candidates = [(pathlib.Path(d) / package, sub) for d in package_dirs]
        where = f"package {package!r} searched in {package_dirs}"
    else:
        text = filename[len("file://") :] if filename.startswith("file://") else filename
        path = pathlib.Path(text)
        candidates = [(None, path if path.is_absolute() else urdf_file.parent / path)]
        where = f"looked for {candidates[0][1]}"
    for root, sub in candidates:
        c = pathlib.Path(sub) if root is None else root / sub
        if not c.is_file():
            continue
        if root is not None and not c.resolve().is_relative_to(root.resolve()):
            return None, f"{filename} leaves its package {package!r}"
        if c.suffix.lower() not in MESH_SUFFIXES:
            return None, f"{c} is not a mesh file (expected {', '.join(sorted(MESH_SUFFIXES))})"
        return c, ""
    return None, where


def missing_meshes(urdf, urdf_file: pathlib.Path, package_dirs: list[str]) -> list[tuple]:
    """``(link, kind, filename, where searched)`` of every mesh that does not resolve."""
    out = []
    for link in urdf.robot.links:
        for kind, group in (("visual", link.visuals), ("collision", link.collisions)):
            for element in group:
                mesh = getattr(element.geometry, "mesh", None)
                if mesh is None or mesh.filename is None:
                    continue
                found, where = mesh_file(str(mesh.filename), urdf_file, package_dirs)
                if found is None:
                    out.append((link.name, kind, str(mesh.filename), where))
    return out


#: links of the missing-mesh warning's full list (:attr:`MeshWarning.details`) shown with their
#: files; the rest by name only
SHOWN = 5

#: file names the short missing-mesh line shows
SHORT_FILES = 3


def warn_missing_meshes(missing: list[tuple], source: str, package_dirs: list[str]) -> None:
    """One short :class:`MeshWarning` line: the URDF's file name, how many links have meshes
    that do not resolve, the first :data:`SHORT_FILES` file names and the fix; the full list
    (every link, the first :data:`SHOWN` with their files) is its ``details``."""
    if not missing:
        return
    per_link: dict[str, list[str]] = {}
    for link, _kind, filename, _where in missing:
        files = per_link.setdefault(link, [])
        if filename not in files:
            files.append(filename)
    packages = sorted({f.split("/")[2] for *_x, f, _w in missing if f.startswith("package://")})
    warnings.warn(
        MeshWarning(
            _short_mesh_line(per_link, source, packages),
            _full_mesh_line(per_link, source, packages, package_dirs),
            tuple(missing),
        ),
        stacklevel=3,
    )


def mesh_file_name(filename: str) -> str:
    """``base_link.STL`` of ``package://fetch_description/meshes/base_link.STL`` (what the
    short lines about meshes show)."""
    return filename.replace("\\", "/").rsplit("/", 1)[-1] or filename


def _short_mesh_line(per_link: dict[str, list[str]], source: str, packages: list[str]) -> str:
    """The warning's one short line (under 200 characters for any robot)."""
    names = list(dict.fromkeys(mesh_file_name(f) for fs in per_link.values() for f in fs))
    shown = [names[0] if len(names[0]) <= 32 else names[0][:29] + "..."]
    for n in names[1:SHORT_FILES]:  # the first files while the list stays short
        if len(", ".join([*shown, n])) > 48:
            break
        shown.append(n)
    more = f", +{len(names) - len(shown)} more" if len(names) > len(shown) else ""
    fix = (
        "set robot.package_dirs / --package-dir / ROS_PACKAGE_PATH"
        if packages
        else "put the files where the URDF names them"
    )
    name = pathlib.PurePath(source).name or source
    name = name if len(name) <= 40 else name[:37] + "..."
    return (
        f"{name}: meshes of {len(per_link)} link(s) do not resolve "
        f"({', '.join(shown)}{more}); {fix}"
    )


def _full_mesh_line(per_link, source: str, packages: list[str], package_dirs) -> str:
    """Every link and (the first :data:`SHOWN`) their files, where packages were searched."""
    links = list(per_link)
    listed = "; ".join(f"link {link!r}: {', '.join(per_link[link])}" for link in links[:SHOWN])
    if len(links) > SHOWN:  # a robot with dozens of mesh links: their names only, not files
        listed += f"; and {len(links) - SHOWN} more link(s): {', '.join(map(repr, links[SHOWN:]))}"
    hint = (
        f" (package {', '.join(map(repr, packages))} not found in {package_dirs}; give "
        "robot.package_dirs / --package-dir or set ROS_PACKAGE_PATH)"
        if packages
        else ""
    )
    return (
        f"{source}: {len(per_link)} link(s) have meshes that do not resolve{hint}; planning, "
        f"inspect and plots go on without them, the animation draws them from their collision "
        f"geometry or as markers -- {listed}"
    )


def mesh_radius(path: pathlib.Path, origin: np.ndarray, scale, axis: np.ndarray) -> float:
    """Radius [m] of a wheel mesh: half its largest bounding-box extent across ``axis``.

    ``origin`` (4x4) places the mesh in the joint's frame, ``scale`` is the URDF's mesh scale.
    """
    import trimesh

    mesh = trimesh.load(str(path), force="mesh")
    v = np.asarray(mesh.vertices, dtype=float) * np.asarray(
        scale if scale is not None else 1.0, dtype=float
    )
    v = v @ origin[:3, :3].T + origin[:3, 3]
    a = axis / np.linalg.norm(axis)
    helper = np.eye(3)[int(np.argmin(np.abs(a)))]
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(a, e1)
    extents = [float(np.ptp(v @ e)) for e in (e1, e2)]
    return 0.5 * max(extents)
