r"""Plots of plans and immobilizations (matplotlib, Agg backend: no display is ever opened).

Each function returns a :class:`matplotlib.figure.Figure`; :func:`save` writes it atomically.
Only finite data are drawn (a non-finite sample is dropped, never plotted as NaN). What is
drawn in the plane is the system's to say (:meth:`~nhplan.systems.System.planar_path`,
:meth:`~nhplan.systems.System.output_path`).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..atomic import write_figure  # noqa: E402
from .names import COLORS, LABELS  # noqa: E402, F401 -- plots.COLORS / plots.LABELS


def _names(names, count: int, prefix: str) -> list[str]:
    names = list(names or ())
    return names if len(names) == count else [f"{prefix}{i + 1}" for i in range(count)]


def _finish(fig, ax, xlabel: str, ylabel: str, title: str, grid: str = "major") -> Figure:
    """Labels, title, grid and legend of a one-axes figure, laid out."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which=grid, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _finite_rows(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        return a[np.isfinite(a)]
    return a[np.all(np.isfinite(a), axis=1)]


def _draw_path(ax, system, traj, goal, label, color, start=True):
    p = _finite_rows(system.planar_path(traj.q))
    ax.plot(p[:, 0], p[:, 1], color=color, label=label, lw=1.6)
    e = system.output_path(traj.q)
    if e is not None:
        e = _finite_rows(e)
        ax.plot(e[:, 0], e[:, 1], color=color, ls="--", lw=1.0, label=f"{label}: output frame")
    if start and len(p):
        ax.plot(p[0, 0], p[0, 1], "o", color="k", ms=6, label="start")
    if goal is not None and len(goal) >= 2:
        ax.plot(goal[0], goal[1], "*", color="gold", mec="k", ms=14, label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)


def plan_path(system, result, title: str = "") -> Figure:
    """XY path of a plan, with its start and goal."""
    fig, ax = plt.subplots(figsize=(6, 5))
    inv = result.inverse
    _draw_path(ax, system, result.trajectory, result.goal, LABELS.get(inv, inv), COLORS.get(inv))
    ax.set_title(title or f"path ({inv})")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def controls(system, traj, title: str = "controls") -> Figure:
    """Controls ``u(t)``."""
    fig, ax = plt.subplots(figsize=(7, 4))
    u = np.asarray(traj.u, dtype=float)
    names = _names(system.control_names, u.shape[1], "u")
    for j in range(u.shape[1]):
        ok = np.isfinite(u[:, j])
        ax.plot(traj.t[ok], u[ok, j], label=names[j])
    return _finish(fig, ax, "t [s]", "u", title)


def state_panel(ax, system, t, q, j: int, color=None, label=None) -> None:
    """State ``j`` over time on its own axes: its line, its name and unit on the axis, and the
    values the system marks for it (:meth:`~nhplan.systems.System.state_markers`, e.g. the
    ball's north pole). Everything drawn about one state goes here (one panel per state)."""
    q = np.asarray(q, dtype=float)
    names = _names(system.state_names, q.shape[1], "q")
    ok = np.isfinite(q[:, j])
    ax.plot(np.asarray(t)[ok], q[ok, j], color=color, label=label)
    ax.set_ylabel(names[j], fontsize=8)
    marked = system.state_markers().get(j, ())
    for value, text in marked:
        ax.axhline(value, color="0.25", ls=":", lw=1.3, label=text)
    if marked:
        ax.legend(fontsize=7, loc="best")
    ax.grid(True, alpha=0.3)


def states(system, traj, title: str = "states") -> Figure:
    """States ``q(t)``, one panel per state (:func:`state_panel`), each with its own unit."""
    q = np.asarray(traj.q, dtype=float)
    n = q.shape[1]
    cols = 2 if n > 3 else 1
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(7 * cols / 1.4, 1.8 * rows + 0.8), squeeze=False)
    for j in range(rows * cols):
        ax = axes[j % rows][j // rows]
        if j >= n:
            ax.set_visible(False)
            continue
        state_panel(ax, system, traj.t, q, j)
    for c in range(cols):
        axes[rows - 1][c].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def error_history(
    results, title: str = "error per iteration", tolerance: float | None = None
) -> Figure:
    """``||K(lambda) - y_d||`` per iteration, log scale, one line per result, and the
    ``tolerance`` the plans stop below as a dashed line (when given)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for res in results:
        e = np.asarray(res.error_history, dtype=float)
        it = np.arange(len(e))
        ok = np.isfinite(e) & (e > 0)
        ax.semilogy(it[ok], e[ok], color=COLORS.get(res.inverse), label=LABELS.get(res.inverse))
    if tolerance is not None and np.isfinite(tolerance) and tolerance > 0:
        ax.axhline(tolerance, color="k", ls="--", lw=1.0, label=f"tolerance {tolerance:.3g}")
    return _finish(fig, ax, "iteration", r"$\|K(\lambda) - y_d\|$", title, grid="both")


def immobilization_output(system, result, title: str = "") -> Figure:
    r"""Output ``y(theta) - y(0)`` over ``theta`` (time for a holonomic system)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    y = np.asarray(result.y, dtype=float)
    names = _names(system.output_names, y.shape[1], "y")
    ok = np.all(np.isfinite(y), axis=1)
    for j in range(y.shape[1]):
        ax.plot(result.theta[ok], y[ok, j] - y[0, j], label=f"{names[j]} - {names[j]}(0)")
    xlabel = "t [s]" if system.holonomic else r"$\theta$"
    title = title or f"output, {result.inverse}: max drift {result.max_drift:.3g}"
    return _finish(fig, ax, xlabel, "output drift", title)


def immobilization_paths(system, result, title: str = "") -> Figure:
    r"""Paths of the motions kept at several ``theta`` (for an arm: postures over time)."""
    fig, ax = plt.subplots(figsize=(6, 5))
    _draw_immobilization_paths(ax, system, result)
    ax.set_title(title or f"paths over theta ({result.inverse})")
    fig.tight_layout()
    return fig


def _arm_points(system, q) -> np.ndarray:
    """Joint positions of a planar arm in the plane (from Pinocchio)."""
    import pinocchio as pin

    model = system.robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, system.pin_configuration(q))
    pts = [data.oMi[j].translation[:2].copy() for j in range(1, model.njoints)]
    pts.append(np.asarray(system.k(q), dtype=float)[:2])
    return np.array(pts)


def _draw_immobilization_paths(ax, system, result):
    holo = system.holonomic
    if holo and result.trajectories:
        traj = result.trajectories[0]
        idx = np.linspace(0, len(traj.t) - 1, 8).astype(int)
        cmap = plt.get_cmap("viridis")
        for k, i in enumerate(idx):
            pts = _arm_points(system, traj.q[i])
            c = cmap(k / max(len(idx) - 1, 1))
            ax.plot(pts[:, 0], pts[:, 1], "-o", color=c, ms=3, label=f"t = {traj.t[i]:.1f} s")
        p = _finite_rows(system.planar_path(traj.q))
        ax.plot(p[:, 0], p[:, 1], "k*", ms=10, label="end effector")
    else:
        cmap = plt.get_cmap("viridis")
        thetas = np.asarray(result.theta_of_trajectories, dtype=float)
        count = len(result.trajectories)
        for k, traj in enumerate(result.trajectories):
            p = _finite_rows(system.planar_path(traj.q))
            lab = f"theta = {thetas[k]:.2f}" if len(thetas) == count else f"#{k}"
            ax.plot(p[:, 0], p[:, 1], color=cmap(k / max(count - 1, 1)), label=lab)
            if k == 0 and len(p):
                ax.plot(p[0, 0], p[0, 1], "ko", ms=5)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)


def compare(system, results, task: str, title: str = "") -> Figure:
    """Side by side, as in the paper: one column per inverse.

    For plans: XY paths (top) and one panel per state below (:func:`_compare_plans`; for the
    ball the angle ``q4`` whose zero, marked, is the representation singularity). For
    immobilization: paths over theta (top) and the
    output drift (bottom).
    """
    if task == "plan":
        return _compare_plans(system, results, title)
    ncol = len(results)
    fig, axes = plt.subplots(2, ncol, figsize=(5.2 * ncol, 8.5), squeeze=False)
    for c, res in enumerate(results):
        inv = res.inverse
        top, bottom = axes[0][c], axes[1][c]
        _draw_immobilization_paths(top, system, res)
        top.set_title(f"{LABELS.get(inv, inv)}\nmax drift {res.max_drift:.2e}")
        y = np.asarray(res.y, dtype=float)
        drift = np.linalg.norm(y - y[0], axis=1)
        bottom.semilogy(res.theta, np.maximum(drift, 1e-17), color=COLORS.get(inv))
        holo = system.holonomic
        bottom.set_xlabel("t [s]" if holo else r"$\theta$")
        bottom.set_ylabel(r"$\|y - y(0)\|$")
        bottom.grid(True, which="both", alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def _compare_plans(system, results, title: str = "") -> Figure:
    """Plans side by side: the XY path on top, then one panel per state (:func:`state_panel`,
    its unit on its axis, the same scale across the inverses)."""
    ncol = len(results)
    n = np.asarray(results[0].trajectory.q).shape[1]
    fig = plt.figure(figsize=(5.2 * ncol, 4.8 + 1.25 * n), layout="constrained")
    grid = fig.add_gridspec(1 + n, ncol, height_ratios=[3.6] + [1.0] * n)
    first_row: list = []
    for c, res in enumerate(results):
        inv = res.inverse
        top = fig.add_subplot(grid[0, c])
        _draw_path(top, system, res.trajectory, res.goal, LABELS.get(inv, inv), COLORS.get(inv))
        top.set_title(f"{LABELS.get(inv, inv)}\nerror {res.error:.2e}, {res.iterations} it.")
        traj = res.trajectory
        above = None
        for j in range(n):
            share = first_row[j] if c > 0 else None
            ax = fig.add_subplot(grid[1 + j, c], sharex=above, sharey=share)
            state_panel(ax, system, traj.t, traj.q, j, color=COLORS.get(inv))
            if c == 0:
                first_row.append(ax)
            if j == 0:
                ax.set_title("states", fontsize=9)
            if j < n - 1:
                ax.tick_params(labelbottom=False)
            above = ax
        above.set_xlabel("t [s]")
    if title:
        fig.suptitle(title)
    return fig


def save(fig: Figure, path) -> None:
    """Write ``fig`` as PNG atomically and close it."""
    try:
        write_figure(path, fig, dpi=110)
    finally:
        plt.close(fig)


def write_plan_plots(out_dir, system, result, tolerance: float | None = None) -> list[str]:
    """``path.png``, ``controls.png``, ``states.png``, ``error.png`` of one plan (with the
    ``tolerance`` it stopped below, when given)."""
    from pathlib import Path

    out = Path(out_dir)
    inv = result.inverse
    files = {
        "path.png": plan_path(system, result),
        "controls.png": controls(system, result.trajectory, f"controls u(t) ({inv})"),
        "states.png": states(system, result.trajectory, f"states q(t) ({inv})"),
        "error.png": error_history([result], f"error per iteration ({inv})", tolerance),
    }
    for name, fig in files.items():
        save(fig, out / name)
    return sorted(files)


def write_immobilization_plots(out_dir, system, result) -> list[str]:
    """``output.png`` (y over theta), ``paths.png``, and controls/states of the last motion."""
    from pathlib import Path

    out = Path(out_dir)
    files = {
        "output.png": immobilization_output(system, result),
        "paths.png": immobilization_paths(system, result),
    }
    if result.trajectories:
        traj = result.trajectories[-1]
        files["controls.png"] = controls(system, traj, f"controls ({result.inverse})")
        files["states.png"] = states(system, traj, f"states ({result.inverse})")
    for name, fig in files.items():
        save(fig, out / name)
    return sorted(files)
