r"""A robot's files as bytes with relative names, for workers that do not see the client's disk.

:func:`pack_robot` reads a URDF and every file it references -- ``<mesh filename=...>`` and
``<texture filename=...>`` of visuals and collisions, written as a path relative to the URDF,
an absolute path or ``file://`` URL, or ``package://NAME/...`` -- into a :class:`RobotBundle`.
The names are laid out so that the unpacked URDF resolves every reference the same way
:func:`nhplan.robot.load_robot` resolves it on the client:

* a relative reference keeps its path relative to the URDF (the URDF sits under as many
  ``up/`` folders as its references climb with ``..``);
* ``package://NAME/SUB`` (found where ``load_robot`` finds it: the run's
  ``robot.package_dirs``, ``ROS_PACKAGE_PATH``, the URDF's ancestors, example-robot-data)
  becomes ``NAME/SUB`` next to the URDF; the worker's run mapping names the URDF's folder as
  its only ``robot.package_dirs``, so its lookup finds these copies first;
* an absolute reference is rewritten, in the URDF text only, to ``abs/K/BASENAME``;
* a reference that does not resolve at the client is not sent and stays as written: the
  worker's load gives the same :class:`~nhplan.exceptions.MeshWarning` (not an error);
* the images a COLLADA (``.dae``) mesh names as textures travel next to it, at the same
  relative path (:func:`dae_images`), so that a worker's animation inlines them as a local one
  does (an image above the bundle's root, absolute or absent is not sent).

:func:`unpack` writes a bundle into a folder and returns the URDF's path there;
:func:`pack_folder` / :func:`unpack_files` do the same for a finished case folder (the files a
worker sends back). Names are POSIX, relative, without ``..``; unpacking refuses others.
"""

from __future__ import annotations

import hashlib
import os
import posixpath
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from .exceptions import ModelError


@dataclass(frozen=True)
class RobotBundle:
    """A URDF and the files it references: ``files[name] = bytes``, ``urdf`` among the names."""

    urdf: str
    files: dict[str, bytes]
    digest: str
    missing: tuple[str, ...] = ()  # references that did not resolve at the client (not sent)

    @property
    def urdf_text(self) -> str:
        """The URDF as sent (absolute mesh paths rewritten)."""
        return self.files[self.urdf].decode("utf-8")

    @property
    def size(self) -> int:
        """Total bytes of the files."""
        return sum(len(b) for b in self.files.values())


def digest_files(files: dict[str, bytes]) -> str:
    """SHA-256 over the sorted names and contents (the identity of a bundle)."""
    h = hashlib.sha256()
    for name in sorted(files):
        data = files[name]
        h.update(name.encode("utf-8") + b"\0" + str(len(data)).encode() + b"\0")
        h.update(data)
    return h.hexdigest()


def referenced_files(text: str) -> list[str]:
    """The ``filename`` of every ``<mesh>`` and ``<texture>`` element, in document order."""
    root = ET.fromstring(text)
    names: list[str] = []
    for tag in ("mesh", "texture"):
        for el in root.iter(tag):
            name = el.get("filename")
            if name and name not in names:
                names.append(name)
    return names


def dae_images(data: bytes) -> list[str]:
    """The relative image paths a COLLADA file names (``<image><init_from>``, 1.4's text or
    1.5's ``<ref>``), URL-decoded; absolute paths and URLs other than ``file:`` relative ones
    are left out (they cannot travel). An unreadable file names none."""
    from urllib.parse import unquote

    try:
        root = ET.fromstring(data)
    except ET.ParseError:
        return []
    out: list[str] = []
    for el in root.iter():
        if not el.tag.endswith("}init_from") and el.tag != "init_from":
            continue
        ref = next((c for c in el if c.tag.endswith("ref")), None)
        text = unquote(((ref.text if ref is not None else el.text) or "").strip())
        if text.startswith("file://"):
            text = text[len("file://") :]
        if not text or text.startswith("/") or "://" in text or text in out:
            continue
        out.append(text.replace("\\", "/"))
    return out


def _climb(rel: str) -> int:
    """How many folders above its start the relative path ``rel`` reaches."""
    depth = low = 0
    for part in rel.split("/"):
        if part == "..":
            depth -= 1
            low = min(low, depth)
        elif part not in ("", "."):
            depth += 1
    return -low


def pack_robot(urdf_path: str | os.PathLike, package_dirs=None) -> RobotBundle:
    """Read the URDF at ``urdf_path`` and every file it references that resolves.

    A reference is looked up as :func:`nhplan.robot.load_robot` looks it up (the same
    function, :func:`nhplan.robot.package_search_dirs`): ``package://`` in ``package_dirs``
    (the run's ``robot.package_dirs``), then ``ROS_PACKAGE_PATH``, then the URDF's ancestors
    and example-robot-data. A reference that does not resolve is not sent (it is listed in
    :attr:`RobotBundle.missing`): the worker's load then warns about it
    (:class:`~nhplan.exceptions.MeshWarning`) as the client's would.

    Raises:
        ModelError: the URDF cannot be read or parsed, or two references would be sent under
            one name.
        ConfigError: one of ``package_dirs`` is not a directory.
    """
    from .robot import package_search_dirs
    from .urdf_source import check_package_dirs, mesh_file

    urdf = Path(urdf_path).resolve()
    source = str(urdf)
    try:
        text = urdf.read_text(encoding="utf-8")
        refs = referenced_files(text)
    except (OSError, UnicodeDecodeError, ET.ParseError) as exc:
        raise ModelError(source, f"cannot read the URDF to send it to the workers: {exc}") from exc
    user_dirs = check_package_dirs(package_dirs, source)
    has_packages = any(r.startswith("package://") for r in refs)
    pkg_dirs = package_search_dirs(urdf, text, user_dirs) if has_packages else []

    relative: dict[str, Path] = {}  # reference -> file, for references kept as written
    absolute: dict[str, Path] = {}  # reference -> file, for references rewritten
    missing: list[str] = []  # references that do not resolve: not sent, the worker warns
    for ref in refs:
        found, _where = mesh_file(ref, urdf, pkg_dirs)
        if found is None:
            missing.append(ref)
        elif ref.startswith("package://"):
            relative[ref] = found
        else:
            p = Path(ref[len("file://") :] if ref.startswith("file://") else ref)
            (absolute if p.is_absolute() else relative)[ref] = found

    climb = max((_climb(r) for r in relative if not r.startswith("package://")), default=0)
    prefix = "/".join(["up"] * climb)
    urdf_name = posixpath.join(prefix, urdf.name) if prefix else urdf.name

    files: dict[str, bytes] = {}
    sent: dict[str, Path] = {}  # bundle name -> file, of every reference sent

    def add(name: str, path: Path) -> None:
        data = path.read_bytes()
        if name in files and files[name] != data:
            raise ModelError(source, f"two referenced files would both be sent as {name!r}")
        files[name] = data

    for ref, path in relative.items():
        if ref.startswith("package://"):
            name = posixpath.join(prefix, ref[len("package://") :])
        else:
            name = posixpath.normpath(posixpath.join(prefix, ref))
        add(name, path)
        sent[name] = path
    for k, (ref, path) in enumerate(absolute.items()):
        name = f"abs/{k}/{path.name}"
        add(name, path)
        sent[name] = path
        target = posixpath.relpath(name, posixpath.dirname(urdf_name) or ".")
        replaced = text.replace(f'"{ref}"', f'"{target}"').replace(f"'{ref}'", f"'{target}'")
        if replaced == text:
            raise ModelError(source, f"cannot rewrite the absolute mesh path {ref!r} to send it")
        text = replaced
    # the images a COLLADA mesh names (its textures, which the animation inlines), next to it
    # (one that climbs above the bundle or is absent is not sent: the worker's page, like a local
    # one without it, draws the mesh untextured; absolute image paths are not followed)
    for name, path in sent.items():
        if not name.lower().endswith(".dae"):
            continue
        for image in dae_images(files[name]):
            target = posixpath.normpath(posixpath.join(posixpath.dirname(name), image))
            found = (path.parent / image).resolve()
            if not target.startswith("../") and found.is_file():
                add(target, found)
    files[urdf_name] = text.encode("utf-8")
    return RobotBundle(urdf_name, files, digest_files(files), tuple(missing))


def _safe_name(name: str) -> str:
    parts = name.split("/")
    if not name or name.startswith("/") or "\\" in name or any(p in ("", ".", "..") for p in parts):
        raise ValueError(f"refusing the file name {name!r} (expected a relative POSIX path)")
    return name


def unpack_files(files: dict[str, bytes], folder: str | os.PathLike) -> None:
    """Write ``files`` (relative names) under ``folder``."""
    folder = Path(folder)
    for name, data in files.items():
        path = folder / _safe_name(name)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)


def unpack(bundle: RobotBundle, folder: str | os.PathLike) -> Path:
    """Write ``bundle`` under ``folder``; returns the path of its URDF there."""
    unpack_files(bundle.files, folder)
    return Path(folder) / bundle.urdf


def pack_folder(folder: str | os.PathLike) -> dict[str, bytes]:
    """Every file under ``folder`` as ``{relative POSIX name: bytes}``."""
    folder = Path(folder)
    files = {}
    for path in sorted(folder.rglob("*")):
        if path.is_file():
            files[path.relative_to(folder).as_posix()] = path.read_bytes()
    return files
