"""Live progress of ``nhplan run`` on stderr: one ``tqdm`` bar per plan (iteration and error).

Shown only when stderr is a terminal and ``--quiet`` is not given; piped or redirected output
stays free of progress (the result lines are printed by the command either way). The bar of
a plan is closed (and erased) when the plan ends, before its result line is printed.
"""

from __future__ import annotations

import sys


def stderr_is_terminal(stream=None) -> bool:
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def _width(stream) -> dict:
    """Follow the terminal's width; a terminal that reports none (a bare pty says 0 x 0,
    on which tqdm draws nothing) gets 100 columns."""
    import os

    try:
        size = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):
        size = os.terminal_size((0, 0))
    if size.columns > 0 and size.lines > 0:
        return {"dynamic_ncols": True}
    return {"ncols": 100, "nrows": 20}


class PlanProgress:
    """``progress(inverse, iteration, error)`` for :func:`nhplan.run.execute_run`."""

    def __init__(self, total: int | None = None, stream=None, enabled: bool | None = None):
        self.stream = sys.stderr if stream is None else stream
        self.total = total
        self.enabled = stderr_is_terminal(self.stream) if enabled is None else enabled
        self._bar = None
        self._inverse: str | None = None

    def __call__(self, inverse: str, iteration: int, error: float) -> None:
        if not self.enabled:
            return
        if self._bar is None or inverse != self._inverse:
            self.close()
            from tqdm import tqdm

            self._inverse = inverse
            self._bar = tqdm(
                total=self.total or None,
                desc=f"[{inverse}]",
                unit="it",
                file=self.stream,
                leave=False,
                mininterval=0.2,
                **_width(self.stream),
            )
        bar = self._bar
        bar.set_postfix_str(f"error {error:.3e}", refresh=False)
        bar.update(max(0, int(iteration) - bar.n))

    def close(self) -> None:
        """End the current bar (erased from the terminal)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
            self._inverse = None
