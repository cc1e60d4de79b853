"""How nhplan's figures are rendered: laid out once (:func:`freeze_layout`) and written as
PNG atomically (:func:`save`)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.layout_engine import PlaceHolderLayoutEngine  # noqa: E402

from ..atomic import write_figure  # noqa: E402

__all__ = ["freeze_layout", "save"]


def freeze_layout(fig: Figure) -> None:
    """Lay ``fig`` out once, for good: its layout engine runs now (``tight_layout`` already
    has) and is then removed, so that ``savefig`` draws the figure once. With an engine set,
    matplotlib draws a figure twice per save (a layout pass without rendering, then the
    render), each drawing every tick and text again: a third of the plots' time."""
    engine = fig.get_layout_engine()
    if engine is None:
        return
    if not isinstance(engine, PlaceHolderLayoutEngine):
        engine.execute(fig)
    fig.set_layout_engine(None)


def save(fig: Figure, path) -> None:
    """Write ``fig`` as PNG atomically (laid out once, :func:`freeze_layout`) and close it."""
    try:
        freeze_layout(fig)
        write_figure(path, fig, dpi=110)
    finally:
        plt.close(fig)
