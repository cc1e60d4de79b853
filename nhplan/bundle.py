r"""A robot's files as bytes with relative names, for workers that do not see the client's disk.

:func:`pack_robot` reads a URDF and every file it references -- ``<mesh filename=...>`` and
``<texture filename=...>`` of visuals and collisions, written as a path relative to the URDF,
an absolute path or ``file://`` URL, or ``package://NAME/...`` -- into a :class:`RobotBundle`.
The names are laid out so that the unpacked URDF resolves every reference the same way
:func:`nhplan.robot.load_robot` resolves it on the client:

* a relative reference keeps its path relative to the URDF (the URDF sits under as many
  ``up/`` folders as its references climb with ``..``);
* ``package://NAME/SUB`` becomes ``NAME/SUB`` next to the URDF (``load_robot`` looks for a
  folder ``NAME`` in the URDF's directory before any installed package);
* an absolute reference is rewritten, in the URDF text only, to ``abs/K/BASENAME``.

:func:`unpack` writes a bundle into a folder and returns the URDF's path there;
:func:`pack_folder` / :func:`unpack_files` do the same for a finished case folder (the files a
worker sends back). Names are POSIX, relative, without ``..``; unpacking refuses others.
"""

from __future__ import annotations

import hashlib
import os
import posixpath
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from .exceptions import ModelError

_PACKAGE_RE = re.compile(r"package://([^/\"'\s]+)/")


@dataclass(frozen=True)
class RobotBundle:
    """A URDF and the files it references: ``files[name] = bytes``, ``urdf`` among the names."""

    urdf: str
    files: dict[str, bytes]
    digest: str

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


def _erd_share_dir() -> Path | None:
    try:
        from example_robot_data.robots_loader import getModelPath

        robots = Path(getModelPath("tiago_description")).resolve()
    except Exception:  # noqa: BLE001 -- example-robot-data absent or broken: no extra dir
        return None
    return robots.parent.parent


def package_dirs(urdf: Path, text: str) -> list[Path]:
    """Where ``package://NAME/...`` is looked for, in ``load_robot``'s order."""
    dirs: list[Path] = []
    ancestors = [urdf.parent, *urdf.parent.parents]
    for name in sorted(set(_PACKAGE_RE.findall(text))):
        for anc in ancestors:
            if anc.name == name and anc.parent not in dirs:
                dirs.append(anc.parent)
                break
            if (anc / name).is_dir() and anc not in dirs:
                dirs.append(anc)
                break
    share = _erd_share_dir()
    if share is not None and share not in dirs:
        dirs.append(share)
    if urdf.parent not in dirs:
        dirs.append(urdf.parent)
    return dirs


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


def pack_robot(urdf_path: str | os.PathLike) -> RobotBundle:
    """Read the URDF at ``urdf_path`` and every file it references.

    Raises:
        ModelError: the URDF cannot be read or parsed, or a reference does not resolve to a
            file (naming the reference and where it was looked for).
    """
    urdf = Path(urdf_path).resolve()
    source = str(urdf)
    try:
        text = urdf.read_text(encoding="utf-8")
        refs = referenced_files(text)
    except (OSError, UnicodeDecodeError, ET.ParseError) as exc:
        raise ModelError(source, f"cannot read the URDF to send it to the workers: {exc}") from exc
    pkg_dirs = package_dirs(urdf, text) if any(r.startswith("package://") for r in refs) else []

    relative: dict[str, Path] = {}  # reference -> file, for references kept as written
    absolute: dict[str, Path] = {}  # reference -> file, for references rewritten
    for ref in refs:
        if ref.startswith("package://"):
            package, _, sub = ref[len("package://") :].partition("/")
            hits = [d / package / sub for d in pkg_dirs if (d / package / sub).is_file()]
            found = hits[0] if hits else None
            where = f"package {package!r} searched in {[str(d) for d in pkg_dirs]}"
            if found is None:
                raise ModelError(source, f"mesh {ref!r} does not resolve to a file ({where})")
            relative[ref] = found
            continue
        path_text = ref[len("file://") :] if ref.startswith("file://") else ref
        p = Path(path_text)
        found = p if p.is_absolute() else urdf.parent / p
        if not found.is_file():
            raise ModelError(source, f"mesh {ref!r} does not resolve to a file ({found})")
        (absolute if p.is_absolute() else relative)[ref] = found

    climb = max((_climb(r) for r in relative if not r.startswith("package://")), default=0)
    prefix = "/".join(["up"] * climb)
    urdf_name = posixpath.join(prefix, urdf.name) if prefix else urdf.name

    files: dict[str, bytes] = {}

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
    for k, (ref, path) in enumerate(absolute.items()):
        name = f"abs/{k}/{path.name}"
        add(name, path)
        target = posixpath.relpath(name, posixpath.dirname(urdf_name) or ".")
        replaced = text.replace(f'"{ref}"', f'"{target}"').replace(f"'{ref}'", f"'{target}'")
        if replaced == text:
            raise ModelError(source, f"cannot rewrite the absolute mesh path {ref!r} to send it")
        text = replaced
    files[urdf_name] = text.encode("utf-8")
    return RobotBundle(urdf_name, files, digest_files(files))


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
