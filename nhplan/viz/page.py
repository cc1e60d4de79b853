r"""The self-contained offline page: meshcat's viewer, the scene's commands and the player.

Meshcat's :class:`meshcat.Visualizer` talks to a server; here no server is started. The
commands of the scene (:mod:`nhplan.viz.scene`) are msgpack-encoded exactly as the server would
send them, then embedded -- with the viewer's ``main.min.js`` (three.js included) -- in one HTML
file that replays them at load time. This is what meshcat's ``static_html()`` does on the
server side, without the server and without any ``fetch``: the page makes no request at all.

The HTML, CSS and JavaScript of the page are the package file ``templates/page.html``, with
the fields ``{{ title }}``, ``{{ grid }}`` (:func:`grid_note`), ``{{ mainjs }}``,
``{{ meta }}``, ``{{ commands }}`` and ``{{ blobs }}`` filled in by :func:`render_html`.

On the page, over the scene: a legend (which motion is which inverse, its colours, the run's
name and how each ended: ``Motion.name`` and ``Motion.summary``; the grid's cell size), a
play/pause button and a time slider (driving Meshcat's animator). The floor grid is Meshcat's
``/Grid`` scaled and moved under the motion (``meta["grid"]``,
:func:`nhplan.viz.scene.floor_grid`); the floor is Meshcat's ``/Background`` in the light
colours of ``meta["floor"]``.

The page exposes ``window.nhplan`` with ``meta`` (duration, labels, node paths, legend,
grid), ``seek(t)``, ``time()``, ``playing()`` and ``worldPosition(path)`` so that tests and
users can drive it.
"""

from __future__ import annotations

import base64
import functools
import html
import json
import re
from importlib import resources
from pathlib import Path

from .meshcat_import import import_meshcat

#: values (mesh files, textures, vertex buffers) at least this long [bytes] are inlined once
_BLOB_MIN = 1024
_PLACEHOLDER = "\x00nhplan-blob:{:08d}\x00"  # packs to a fixed width (msgpack fixstr)
#: a field of the page template, ``{{ name }}``
_FIELD = re.compile(r"\{\{ (\w+) \}\}")


@functools.cache
def page_template() -> str:
    """The page's HTML/CSS/JavaScript with its ``{{ name }}`` fields (package data)."""
    source = resources.files(__package__).joinpath("templates", "page.html")
    return source.read_text(encoding="utf-8")


def fill(template: str, fields: dict[str, str]) -> str:
    """``template`` with every ``{{ name }}`` replaced by ``fields[name]``, in one pass (a
    field's value is not searched for fields again).

    Raises:
        KeyError: a field of the template missing from ``fields``.
    """
    return _FIELD.sub(lambda m: fields[m.group(1)], template)


def _main_js() -> str:
    meshcat = import_meshcat()

    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


def encode_commands(commands: list[dict]) -> tuple[list[str], dict]:
    """msgpack+base64 the commands, with every large value (a mesh file, a texture, a vertex
    buffer) packed once however many commands use it.

    Each large value is replaced in its command by a fixed-width placeholder string; the page
    splices the value's msgpack bytes back in at the placeholder's byte offset, so the viewer
    decodes exactly the bytes of the command packed whole (msgpack is concatenative: a value's
    encoding does not depend on where it sits). A robot drawn once per motion (``dc``,
    ``pinv``) carries its meshes once.

    Returns:
        ``(encoded, shared)``: base64 per command; ``shared`` = ``{"blobs": [base64, ...],
        "refs": {command index: [[byte offset, blob index], ...]}, "width": placeholder bytes}``.
    """
    import hashlib

    import umsgpack

    index: dict[bytes, int] = {}
    blobs: list[str] = []

    def swap(value):
        if isinstance(value, dict):
            return {k: swap(v) for k, v in value.items()}
        if isinstance(value, list | tuple):
            if all(type(v) is float for v in value):  # a key's value: nothing to swap
                return value
            return type(value)(swap(v) for v in value)
        size = len(value.data) if isinstance(value, umsgpack.Ext) else None
        if isinstance(value, bytes | str):
            size = len(value)
        if size is None or size < _BLOB_MIN:
            return value
        packed = umsgpack.packb(value)
        digest = hashlib.sha256(packed).digest()
        if digest not in index:
            index[digest] = len(blobs)
            blobs.append(base64.b64encode(packed).decode("ascii"))
        return _PLACEHOLDER.format(index[digest])

    width = len(umsgpack.packb(_PLACEHOLDER.format(0)))  # header byte + 22 characters
    head = width - len(_PLACEHOLDER.format(0))
    marker = b"\x00nhplan-blob:"
    encoded: list[str] = []
    refs: dict[str, list[list[int]]] = {}
    for i, cmd in enumerate(commands):
        packed = umsgpack.packb(swap(cmd))
        found = []
        pos = packed.find(marker) if blobs else -1
        while pos >= 0:
            digits = packed[pos + len(marker) : pos + len(marker) + 8]
            found.append([pos - head, int(digits)])
            pos = packed.find(marker, pos + width - head)
        if found:
            refs[str(i)] = found
        encoded.append(base64.b64encode(packed).decode("ascii"))
    return encoded, {"blobs": blobs, "refs": refs, "width": width}


def grid_note(meta: dict) -> str:
    """The legend's line on the floor grid, e.g. ``"grid 0.5 m"`` (its cell size), or ``""``
    without a grid in ``meta``."""
    grid = meta.get("grid")
    return f"grid {grid['cell']:g} m" if grid else ""


def render_html(commands: list[dict], meta: dict, title: str = "nhplan") -> str:
    """The page: viewer script, metadata and the msgpack+base64 commands, all inline (each
    mesh once, see :func:`encode_commands`)."""
    encoded, shared = encode_commands(commands)
    # JSON inside <script type=application/json>: escape '<' so no '</script>' can appear.
    meta_txt = json.dumps(meta).replace("<", "\\u003c")
    cmd_txt = json.dumps(encoded)
    fields = {
        "title": html.escape(title),
        "grid": html.escape(grid_note(meta)),
        "mainjs": _main_js(),
        "meta": meta_txt,
        "commands": cmd_txt,
        "blobs": json.dumps(shared),
    }
    return fill(page_template(), fields)
