"""Log-scale axes whose labels are plain text (``10\u207b\u00b3``), not mathtext.

matplotlib labels a log axis with mathtext (``$10^{-3}$``), which it lays out anew at every
draw: half the time of a figure with one log axis (error per iteration). The same labels in the
font's superscript digits cost what any tick label costs.
"""

from __future__ import annotations

import numpy as np

__all__ = ["log_y", "power_label"]

_SUPERSCRIPT = str.maketrans(
    "-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079"
)


def power_label(value: float, _pos=None) -> str:
    """``10\u207b\u00b3`` for 1e-3 (the decades of a log axis), ``2\u00d710\u207b\u00b3`` otherwise:
    plain text in the font's superscript digits. matplotlib's default labels are mathtext,
    laid out anew at every draw: half the time of a log-scale figure."""
    if not np.isfinite(value) or value <= 0.0:
        return ""
    exponent = int(np.floor(np.log10(value) + 1e-9))
    mantissa = value / 10.0**exponent
    power = f"10{str(exponent).translate(_SUPERSCRIPT)}"
    return power if abs(mantissa - 1.0) < 1e-6 else f"{mantissa:.3g}\u00d7{power}"


def log_y(ax) -> None:
    """A log-scale y axis of ``ax`` labelled with :func:`power_label`."""
    from matplotlib.ticker import FuncFormatter

    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FuncFormatter(power_label))
