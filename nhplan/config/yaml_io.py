"""Strict YAML reading and the scalar checks every key of a run or batch file goes through.

* :func:`read_yaml` / :func:`parse_yaml_text`: a safe loader that also refuses duplicate keys;
  every failure is a :class:`~nhplan.exceptions.ConfigError`.
* :class:`Checker`: type checks (mapping, known keys, number, integer, vector, string, choice,
  boolean) raising :class:`~nhplan.exceptions.ConfigError` with the key path and the file.
  Numbers may be written ``"pi/2"``, ``"-2*pi/3"`` or ``"1e-4"`` (which YAML 1.1 reads as a
  string).
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import yaml

from ..exceptions import ConfigError

#: values (scalars, lists, mappings) that aliases may add to one document: each ``*alias``
#: counts every value of its anchor's tree, so an alias bomb is refused while it is read
MAX_ALIAS_VALUES = 10_000


class _StrictLoader(yaml.SafeLoader):
    """A safe loader that refuses duplicate keys in a mapping, recursive aliases and aliases
    that expand to more than :data:`MAX_ALIAS_VALUES` values."""

    def __init__(self, stream):
        super().__init__(stream)
        self._alias_values = 0
        self._sizes: dict[int, int] = {}  # id(node) -> values in its tree (nodes stay alive)
        self._open: list[str | None] = []  # anchors of the nodes being composed

    def compose_node(self, parent, index):
        if not self.check_event(yaml.AliasEvent):
            self._open.append(self.peek_event().anchor)
            try:
                return super().compose_node(parent, index)
            finally:
                self._open.pop()
        event = self.peek_event()
        if event.anchor in self._open:
            raise yaml.composer.ComposerError(
                None, None, f"alias *{event.anchor} refers to its own anchor", event.start_mark
            )
        node = super().compose_node(parent, index)
        self._alias_values += self._size(node)
        if self._alias_values > MAX_ALIAS_VALUES:
            raise yaml.composer.ComposerError(
                None,
                None,
                f"aliases expand to more than {MAX_ALIAS_VALUES} values (write them out)",
                event.start_mark,
            )
        return node

    def _size(self, node: yaml.Node) -> int:
        size = self._sizes.get(id(node))
        if size is None:
            if isinstance(node, yaml.SequenceNode):
                size = 1 + sum(self._size(child) for child in node.value)
            elif isinstance(node, yaml.MappingNode):
                size = 1 + sum(self._size(k) + self._size(v) for k, v in node.value)
            else:
                size = 1
            self._sizes[id(node)] = size
        return size


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False):
    loader.flatten_mapping(node)
    seen: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError as exc:
            raise yaml.constructor.ConstructorError(
                None, None, f"unhashable key {key!r}", key_node.start_mark
            ) from exc
        if key in seen:
            line = key_node.start_mark.line + 1
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (line {line})", key_node.start_mark
            )
        seen[key] = loader.construct_object(value_node, deep=deep)
    return seen


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file safely (no object construction, duplicate keys refused).

    Raises:
        ConfigError: the file is missing, unreadable, or not valid YAML.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("<file>", "an existing YAML file", str(path), source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError("<file>", "a readable UTF-8 file", str(exc), source=str(path)) from None
    return parse_yaml_text(text, source=str(path))


def parse_yaml_text(text: str, source: str = "<string>") -> Any:
    """Parse YAML text with the strict safe loader; errors become :class:`ConfigError`."""
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 -- a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError("<yaml>", "valid YAML", f"{problem}{where}", source=source) from None
    except RecursionError:  # the parser recurses once per level of [ ] or { }
        raise ConfigError(
            "<yaml>",
            "YAML nested at most about 400 levels deep",
            "nested too deeply",
            source=source,
        ) from None


# ---------------------------------------------------------------------------------------------
# Scalar checks
# ---------------------------------------------------------------------------------------------
_FLOAT_RE = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")
_PI_RE = re.compile(r"^([-+]?)(?:(\d+\.?\d*|\.\d+)\s*\*\s*)?pi(?:\s*/\s*(\d+\.?\d*|\.\d+))?$")


class Checker:
    """Value checks that raise :class:`ConfigError` with the key path and the file."""

    def __init__(self, source: str | None):
        self.source = source

    def fail(self, path: str, expected: str, found: object = None, hint: str = "") -> ConfigError:
        """The :class:`ConfigError`; ``hint`` (e.g. :func:`did_you_mean`) ends the message."""
        return ConfigError(path, expected, found, source=self.source, hint=hint)

    def mapping(self, value: Any, path: str) -> dict:
        if not isinstance(value, dict):
            raise self.fail(path, "a mapping", value)
        for key in value:
            if not isinstance(key, str):
                raise self.fail(path, "string keys", key)
        return value

    def keys(self, value: dict, path: str, allowed: set[str], why: str = "") -> None:
        unknown = sorted(set(value) - allowed)
        if unknown:
            prefix = f"{path}." if path else ""
            raise self.fail(
                f"{prefix}{unknown[0]}",
                f"one of the keys {sorted(allowed)}{why}",
                f"unknown key {unknown[0]!r}",
                did_you_mean(unknown[0], allowed),
            )

    def number(self, value: Any, path: str) -> float:
        if isinstance(value, bool):
            raise self.fail(path, "a number", value)
        if isinstance(value, int | float):
            x = float(value)
        elif isinstance(value, str):
            x = parse_number_text(value.strip())
            if x is None:
                raise self.fail(path, "a number", value)
        else:
            raise self.fail(path, "a number", value)
        if not math.isfinite(x):
            raise self.fail(path, "a finite number", value)
        return x

    def integer(self, value: Any, path: str, minimum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise self.fail(path, "an integer", value)
        if minimum is not None and value < minimum:
            raise self.fail(path, f"an integer >= {minimum}", value)
        return int(value)

    def positive(self, value: Any, path: str) -> float:
        x = self.number(value, path)
        if x <= 0:
            raise self.fail(path, "a number > 0", value)
        return x

    def caps(self, value: Any, path: str) -> tuple[tuple[str, float], ...]:
        """A mapping name -> number > 0 (``task.constraints.speed_limits``), as pairs in the
        file's order; each cap named ``path.name`` when refused."""
        if not self.mapping(value, path):
            raise self.fail(path, "a mapping control name -> number > 0", value)
        return tuple((k, self.positive(v, f"{path}.{k}")) for k, v in value.items())

    def vector(self, value: Any, path: str) -> tuple[float, ...]:
        if not isinstance(value, list | tuple):
            raise self.fail(path, "a list of numbers", value)
        if len(value) == 0:
            raise self.fail(path, "a non-empty list of numbers", value)
        return tuple(self.number(v, f"{path}[{i}]") for i, v in enumerate(value))

    def string(self, value: Any, path: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(path, "a non-empty string", value)
        return value.strip()

    def out_name(self, value: Any, path: str) -> str:
        """A name that is also the folder ``out/<name>``: relative, no ``.`` or ``..`` part."""
        name = self.string(value, path)
        parts = name.replace("\\", "/").split("/")
        if name.startswith(("/", "\\")) or "\0" in name or any(p in (".", "..") for p in parts):
            raise self.fail(
                path, "a name for the folder out/<name> (relative, no '.' or '..' parts; "
                "--out writes elsewhere)", value,
            )  # fmt: skip
        return name

    def choice(self, value: Any, path: str, choices: tuple[str, ...]) -> str:
        if not isinstance(value, str) or value not in choices:
            hint = did_you_mean(value, choices) if isinstance(value, str) else ""
            raise self.fail(path, f"one of {list(choices)}", value, hint)
        return value

    def boolean(self, value: Any, path: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(path, "true or false", value)
        return value


def did_you_mean(word: str, valid, n: int = 1) -> str:
    """``"; did you mean 'horizon'?"`` for the valid name nearest ``word`` (:mod:`difflib`),
    or ``""`` when none is near; with ``n > 1`` up to ``n`` of them, nearest first
    (``"; did you mean 'a', 'b' or 'c'?"``)."""
    import difflib

    near = difflib.get_close_matches(word, sorted(valid), n=n, cutoff=0.6)
    if len(near) < 2:
        return f"; did you mean {near[0]!r}?" if near else ""
    return f"; did you mean {', '.join(map(repr, near[:-1]))} or {near[-1]!r}?"


def parse_number_text(text: str) -> float | None:
    """``"1e-4"`` (YAML 1.1 reads it as a string), ``"pi/2"``, ``"-2*pi/3"``; else None."""
    if _FLOAT_RE.match(text):
        return float(text)
    m = _PI_RE.match(text.replace(" ", ""))
    if m:
        sign = -1.0 if m.group(1) == "-" else 1.0
        factor = float(m.group(2)) if m.group(2) else 1.0
        divisor = float(m.group(3)) if m.group(3) else 1.0
        if divisor == 0:
            return None
        return sign * factor * math.pi / divisor
    return None
