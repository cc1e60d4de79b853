"""How nhplan's figures are rendered: laid out once (:func:`freeze_layout`), written as PNG
atomically (:func:`save`), and matplotlib warmed up before plot writers are forked
(:func:`warm_up`, :mod:`nhplan.viz.jobs`)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.layout_engine import PlaceHolderLayoutEngine  # noqa: E402

from ..atomic import write_figure  # noqa: E402

__all__ = ["freeze_layout", "save", "warm_up"]


def warm_up() -> None:
    """Draw a small figure with a title, labels and ticks once: matplotlib loads its font and
    fills its text caches at the first draw of a process (see :mod:`nhplan.viz.jobs`)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=(2, 1.5))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0.0, 1.0], [0.0, 1.0], label="a")
    ax.set_title("w")
    ax.legend(fontsize=8)
    FigureCanvasAgg(fig).draw()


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
