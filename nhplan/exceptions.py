"""Errors a user can cause. Every one is a :class:`NhplanError`.

Each carries the data needed to fix the input: the source (file, key path, argument),
what was expected and what was found.
"""

from __future__ import annotations

#: characters of a found value that a message quotes at most (the rest is cut, "...")
SHOWN_CHARS = 200


def excerpt(value: object) -> str:
    """``repr(value)``, cut to :data:`SHOWN_CHARS` characters with ``...``: what a message
    quotes of the user's input."""
    text = repr(value)
    return text if len(text) <= SHOWN_CHARS else text[:SHOWN_CHARS] + "..."


class NhplanError(Exception):
    """Base class of every error that bad input to nhplan can cause."""


class ModelError(NhplanError):
    """A URDF or robot model is missing, malformed or physically invalid."""

    def __init__(self, source: str, message: str):
        self.source = str(source)
        super().__init__(f"{source}: {message}")


class ConstraintError(ModelError):
    """The constraint layer could not derive a system from a model (e.g. no wheel pair)."""


class UnexpandedXacro(ModelError):
    """The URDF still carries xacro (``xacro:`` elements, ``${...}`` or ``$(...)``): it must be
    expanded with ``xacro`` first. ``elements`` names what was found."""

    def __init__(self, source: str, elements: list[str]):
        self.elements = list(elements)
        shown = ", ".join(self.elements[:6]) + (" ..." if len(self.elements) > 6 else "")
        super().__init__(
            source,
            f"the file is xacro, not a plain URDF, and must be expanded first "
            f"(xacro FILE > FILE.urdf); found {shown}",
        )


class FrameNotFound(ModelError):
    """A named frame or joint does not exist; names the nearest valid ones (``hint``, e.g.
    ``"; did you mean 'ee_link'?"``) and lists the valid names."""

    def __init__(
        self, source: str, name: str, available: list[str], what: str = "frame", hint: str = ""
    ):
        self.name = name
        self.available = list(available)
        self.hint = hint
        shown = ", ".join(self.available[:40]) + (" ..." if len(self.available) > 40 else "")
        near = f" ({hint.removeprefix('; ')})" if hint else ""
        super().__init__(source, f"no {what} named {name!r}{near}; available: {shown}")


class ConfigError(NhplanError):
    """A run or batch configuration is invalid. ``path`` is the key path, e.g. ``task.goal``."""

    def __init__(
        self,
        path: str,
        expected: str,
        found: object = None,
        source: str | None = None,
        hint: str = "",
    ):
        self.path = path
        self.expected = expected
        self.found = found
        self.source = source
        self.hint = hint  # e.g. "; did you mean 'tolerance'?"
        where = f"{source}: " if source else ""
        found_txt = "" if found is None else f", found {excerpt(found)}"
        super().__init__(f"{where}{path}: expected {expected}{found_txt}{hint}")


class InputError(NhplanError):
    """An argument to the Python API is invalid (shape, range, non-finite values)."""


class OptionError(InputError):
    """An option of the solver is out of range or of the wrong type.

    ``owner`` is the function the option belongs to (``plan_motion``, ``immobilize``), ``name``
    the option's field (``gamma``, ``tol``, ...), ``expected`` the range in words and ``found``
    the value given. The YAML schema turns it into a :class:`ConfigError` naming the key path.
    """

    def __init__(self, owner: str, name: str, expected: str, found: object):
        self.owner = owner
        self.name = name
        self.expected = expected
        self.found = found
        super().__init__(f"{owner}: {name}: expected {expected}, found {excerpt(found)}")


class RolloutError(InputError):
    """The rollout from the starting coefficients is not finite (``argument`` names them)."""

    def __init__(self, owner: str, argument: str):
        self.owner = owner
        self.argument = argument
        super().__init__(f"{owner}: {argument}: the rollout from {argument} is not finite")


class GeometryError(InputError):
    """An obstacle, robot footprint or clearance is invalid.

    ``what`` is the offending argument relative to the object (``radius``, ``size[1]``,
    ``footprint[2][2]``), so that the configuration layer can prefix its key path
    (``world.obstacles[0].``); ``expected`` and ``found`` say what was wrong.
    """

    def __init__(self, what: str, expected: str, found: object = None):
        self.what = what
        self.expected = expected
        self.found = found
        found_txt = "" if found is None else f", found {excerpt(found)}"
        super().__init__(f"{what}: expected {expected}{found_txt}")


class NhplanWarning(UserWarning):
    """Something nhplan tolerated in the input and the user should know (one line)."""


class MeshWarning(NhplanWarning):
    """Meshes of the URDF do not resolve to files: planning goes on without them.

    Its text is one short line (the URDF's file name, how many links, the first files, the
    fix); :attr:`details` is the full line naming every link and file, :attr:`missing` the
    ``(link, kind, filename, where searched)`` tuples.
    """

    def __init__(self, message: str, details: str = "", missing: tuple = ()):
        super().__init__(message)
        self.details = details or message
        self.missing = tuple(missing)

    def __reduce__(self):
        return (type(self), (str(self), self.details, self.missing))


def os_error_text(exc: OSError) -> str:
    """An error of the OS (a folder that cannot be written, a full disk) in one line: the
    path, the OS's words and the errno name."""
    import errno

    name = errno.errorcode.get(exc.errno, "") if exc.errno is not None else ""
    words = exc.strerror or str(exc)
    where = f"{exc.filename}: " if exc.filename is not None else ""
    return " ".join(f"{where}{words}{f' ({name})' if name else ''}".split())
