"""meshcat without its server: a quiet, fast import and a visualizer that records commands.

:func:`import_meshcat` imports meshcat without the DeprecationWarning of its zmq server module
and without loading IPython; :func:`recording_viewer` returns a :class:`meshcat.Visualizer`
whose window records the lowered commands instead of sending them (what the scene,
:mod:`nhplan.viz.scene`, draws and the page, :mod:`nhplan.viz.page`, embeds).
"""

from __future__ import annotations

import contextlib
import warnings


class RecordingWindow:
    """Stands in for meshcat's ViewerWindow: records the lowered commands instead of sending."""

    def __init__(self):
        self.commands: list[dict] = []

    def send(self, command):
        self.commands.append(command.lower())


def import_meshcat():
    """``import meshcat`` without the DeprecationWarning its zmq server module emits, and
    without IPython (see :func:`_without_ipython`)."""
    with warnings.catch_warnings(), _without_ipython():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
    return meshcat


class _LazyHTML:
    """``IPython.display.HTML``, imported when first called (meshcat's notebook helpers)."""

    def __new__(cls, *args, **kwargs):
        from IPython.display import HTML

        return HTML(*args, **kwargs)


@contextlib.contextmanager
def _without_ipython():
    """meshcat's visualizer module imports ``IPython.display.HTML`` at import time for its
    notebook helpers, which the page never uses: about 0.4 s of CPU per run. While meshcat is
    first imported (and IPython is not loaded already), ``IPython.display`` is a stand-in whose
    ``HTML`` imports the real one when called; the stand-in is removed right after."""
    import sys
    import types

    if "meshcat.visualizer" in sys.modules or "IPython" in sys.modules:
        yield
        return
    pkg, disp = types.ModuleType("IPython"), types.ModuleType("IPython.display")
    disp.HTML = _LazyHTML
    pkg.display = disp
    sys.modules["IPython"], sys.modules["IPython.display"] = pkg, disp
    try:
        yield
    finally:
        for name, mod in (("IPython", pkg), ("IPython.display", disp)):
            if sys.modules.get(name) is mod:
                del sys.modules[name]


def recording_viewer():
    """``(visualizer, window)``: a meshcat visualizer drawing into a :class:`RecordingWindow`."""
    meshcat = import_meshcat()

    window = RecordingWindow()
    return meshcat.Visualizer(window=window), window
