"""``controls.png``: the controls over time, with the run's limits on them as lines.

Without limits on any control the figure is one axes with every control (as it always was).
With limits, each control has its own panel, its name and unit on the axis, and its caps as
dashed horizontal lines at ``+-cap``: a speed cap (a constraint with ``caps_array()``, the
per-control speed limits) and a joint velocity limit that acts on that control alone with a
constant factor (:class:`~nhplan.constraints.VelocityLimits` of a joint ``j`` with
``v_j = c u_i``: the cap ``w_j / |c|``). An acceleration cap (``AccelerationLimits``) adds a
panel of the control's rate ``u_i'`` (central differences of the nodes) with its cap.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

__all__ = ["control_caps", "controls"]

_CAP_STYLE = {"color": "tab:red", "ls": "--", "lw": 1.0}


def _names(names, count: int) -> list[str]:
    names = list(names or ())
    return names if len(names) == count else [f"u{i + 1}" for i in range(count)]


def _acceleration_class():
    try:
        from ..constraints import controls as per_control
    except ImportError:  # a build without the per-control limits
        return None
    return getattr(per_control, "AccelerationLimits", None)


def _joint_caps(con, Q: np.ndarray, m: int) -> list[tuple[int, float, str]]:
    """The joint velocity limits of ``con`` that cap one control alone (module doc)."""
    out = []
    V = np.asarray(con.rows(Q)[0], dtype=float)  # (N, k, m)
    for j, (joint, w) in enumerate(zip(con.joints, con.limits, strict=True)):
        rows = V[:, j, :]
        used = np.flatnonzero(np.any(rows != 0.0, axis=0))
        if len(used) != 1 or np.ptp(rows[:, used[0]]) != 0.0:
            continue
        out.append((int(used[0]), float(w) / abs(float(rows[0, used[0]])),
                    f"{joint} velocity limit"))  # fmt: skip
    return out


def control_caps(constraints, Q, m: int) -> tuple[list, list]:
    """``(speed caps, acceleration caps)`` of a run's constraints, each a list of
    ``(control index, cap, label)``."""
    from ..constraints import VelocityLimits

    accel_cls = _acceleration_class()
    speed, accel = [], []
    for con in constraints or ():
        if isinstance(con, VelocityLimits):
            speed += _joint_caps(con, Q, m)
        elif hasattr(con, "caps_array"):
            caps = np.asarray(con.caps_array(), dtype=float)
            is_accel = accel_cls is not None and isinstance(con, accel_cls)
            found = [(i, float(c), "acceleration limit" if is_accel else "speed limit")
                     for i, c in enumerate(caps) if np.isfinite(c)]  # fmt: skip
            (accel if is_accel else speed).extend(found)
    return speed, accel


def _one_axes(names, t, u, title: str) -> Figure:
    fig, ax = plt.subplots(figsize=(7, 4))
    for j in range(u.shape[1]):
        ok = np.isfinite(u[:, j])
        ax.plot(t[ok], u[ok, j], label=names[j])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("u")
    ax.set_title(title)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _panel(ax, t, x, name: str, caps) -> None:
    ok = np.isfinite(x)
    ax.plot(t[ok], x[ok], color="tab:blue")
    for k, (cap, label) in enumerate(caps):
        ax.axhline(cap, label=f"\u00b1{cap:.4g} ({label})", alpha=1.0 - 0.3 * k, **_CAP_STYLE)
        ax.axhline(-cap, alpha=1.0 - 0.3 * k, **_CAP_STYLE)
    ax.set_ylabel(name)
    ax.grid(True, alpha=0.3)
    if caps:
        ax.legend(fontsize=7, loc="best")


def _rate_name(name: str) -> str:
    """``"v [m/s]"`` -> ``"v' [m/s^2]"``."""
    bare, _, unit = name.partition(" [")
    unit = unit.rstrip("]")
    unit = f"{unit[:-2]}/s^2" if unit.endswith("/s") else f"{unit}/s"
    return f"{bare}' [{unit}]" if name.count(" [") else f"{bare}'"


def controls(system, traj, title: str = "controls", constraints=None) -> Figure:
    """Controls ``u(t)``: one axes without limits; with limits, a panel per control with its
    caps, and a panel of ``u_i'`` per acceleration cap (module doc)."""
    u = np.asarray(traj.u, dtype=float)
    t = np.asarray(traj.t, dtype=float)
    m = u.shape[1]
    names = _names(system.control_names, m)
    speed, accel = control_caps(constraints, np.asarray(traj.q, dtype=float), m) if (
        constraints) else ([], [])  # fmt: skip
    if not speed and not accel:
        return _one_axes(names, t, u, title)
    rates = sorted({i for i, _, _ in accel})
    rows = m + len(rates)
    fig, axes = plt.subplots(rows, 1, figsize=(7, 1.9 * rows + 0.6), sharex=True, squeeze=False)
    for i in range(m):
        _panel(axes[i, 0], t, u[:, i], names[i], [(c, lab) for j, c, lab in speed if j == i])
    du = np.gradient(u, t, axis=0) if len(t) > 1 else np.zeros_like(u)
    for r, i in enumerate(rates):
        caps = [(c, lab) for j, c, lab in accel if j == i]
        _panel(axes[m + r, 0], t, du[:, i], _rate_name(names[i]), caps)
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(title)
    fig.tight_layout()
    return fig
