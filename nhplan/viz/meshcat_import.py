"""meshcat without its server: a quiet, fast import and a visualizer that records commands.

:func:`import_meshcat` imports meshcat without the DeprecationWarning of its zmq server module
and without loading IPython; :func:`pinocchio_meshcat_visualizer` gives Pinocchio's meshcat
converter without Pinocchio's other viewers; :func:`recording_viewer` returns a
:class:`meshcat.Visualizer` whose window records the lowered commands instead of sending them
(what the scene, :mod:`nhplan.viz.scene`, draws and the page, :mod:`nhplan.viz.page`, embeds).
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


def pinocchio_meshcat_visualizer():
    """``pinocchio.visualize.MeshcatVisualizer`` (its geometry converter draws the robot)
    without running ``pinocchio/visualize/__init__.py``, which imports every viewer Pinocchio
    has: its viser viewer imports trimesh, networkx and scipy.spatial, 1.2 s of a 3 s run.

    Only the two modules the converter needs are imported, under their real names; the
    package's own entry is removed again from ``sys.modules`` (and from ``pinocchio``), so a
    later ``import pinocchio.visualize`` in the same process runs the package as usual and
    finds those two modules loaded. Anything unexpected (another Pinocchio layout): the plain
    import."""
    import importlib
    import importlib.util
    import sys

    loaded = sys.modules.get("pinocchio.visualize")
    if loaded is not None and hasattr(loaded, "MeshcatVisualizer"):
        return loaded.MeshcatVisualizer
    import_meshcat()
    import pinocchio

    spec = importlib.util.find_spec("pinocchio.visualize")
    package = importlib.util.module_from_spec(spec) if spec is not None else None
    if package is None or not spec.submodule_search_locations:
        from pinocchio.visualize import MeshcatVisualizer

        return MeshcatVisualizer
    sys.modules["pinocchio.visualize"] = package
    try:
        base = importlib.import_module("pinocchio.visualize.base_visualizer")
        package.BaseVisualizer = base.BaseVisualizer  # meshcat_visualizer: from . import ...
        return importlib.import_module("pinocchio.visualize.meshcat_visualizer").MeshcatVisualizer
    except Exception:  # noqa: BLE001 -- an unknown layout: Pinocchio's own import path
        for name in [n for n in sys.modules if n.startswith("pinocchio.visualize.")]:
            del sys.modules[name]
        package = None
        sys.modules.pop("pinocchio.visualize", None)
        from pinocchio.visualize import MeshcatVisualizer

        return MeshcatVisualizer
    finally:
        if package is not None and sys.modules.get("pinocchio.visualize") is package:
            del sys.modules["pinocchio.visualize"]
            if getattr(pinocchio, "visualize", None) is package:
                delattr(pinocchio, "visualize")


def recording_viewer():
    """``(visualizer, window)``: a meshcat visualizer drawing into a :class:`RecordingWindow`."""
    meshcat = import_meshcat()

    window = RecordingWindow()
    return meshcat.Visualizer(window=window), window
