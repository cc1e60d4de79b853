"""The ROS 2 message definitions nhplan ships (``nhplan/export/msg/<package>/<Name>.msg``).

:func:`definition` gives a type's text in the concatenated form of an MCAP ``ros2msg`` schema
(and of ``ros2 bag``): the type's own ``.msg`` text, then each type it uses, once, after a line
of ``=`` and a ``MSG: package/Name`` line.
"""

from __future__ import annotations

import re
from importlib import resources

__all__ = ["SEPARATOR", "definition", "msg_text"]

SEPARATOR = "=" * 80
_PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
}  # fmt: skip


def msg_text(name: str) -> str:
    """The shipped ``.msg`` text of ``package/Name`` (or ``package/msg/Name``)."""
    package, _, short = name.replace("/msg/", "/").partition("/")
    return resources.files("nhplan.export").joinpath("msg", package, f"{short}.msg").read_text()


def _used(text: str) -> list[str]:
    """The message types a ``.msg`` text's fields use, in order (``package/Name``)."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        base = re.sub(r"\[.*\]$", "", line.split()[0])
        base = re.sub(r"<=\d+$", "", base)
        if base not in _PRIMITIVES and "/" in base:
            out.append(base)
    return out


def definition(name: str) -> str:
    """``package/msg/Name``'s full definition: its text and its dependencies' (module doc)."""
    top = name.replace("/msg/", "/")
    parts = [msg_text(top).rstrip("\n")]
    seen = {top}
    queue = _used(parts[0])
    while queue:
        dep = queue.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        text = msg_text(dep).rstrip("\n")
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{text}")
        queue.extend(_used(text))
    return "\n".join(parts) + "\n"
