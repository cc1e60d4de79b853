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

from . import floor  # noqa: E402
from .controls_plot import controls  # noqa: E402, F401 -- plots.controls (controls.png)
from .log_axis import log_y  # noqa: E402
from .names import COLORS, LABELS  # noqa: E402, F401 -- plots.COLORS / plots.LABELS
from .render import freeze_layout, save  # noqa: E402, F401 -- plots.save, plots.freeze_layout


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


def _draw_seed(ax, result) -> None:
    """The route the walk was seeded with (``task.seed``), faint and dashed."""
    seed = getattr(result, "seed", None)
    if seed is None or not seed.found:
        return
    P = seed.poses
    ax.plot(P[:, 0], P[:, 1], color="0.45", ls="--", lw=1.0, alpha=0.7,
            label=f"seed route ({seed.planner})")  # fmt: skip


def plan_path(
    system, result, title: str = "", constraints=None, world_map=None, frame_offset=None
) -> Figure:
    """XY path of a plan, with its start and goal (and the obstacles of ``constraints`` over
    the image of ``world_map``, see :func:`draw_world`)."""
    fig, ax = plt.subplots(figsize=(6, 5))
    inv = result.inverse
    _draw_path(ax, system, result.trajectory, result.goal, LABELS.get(inv, inv), COLORS.get(inv))
    _draw_seed(ax, result)
    if constraints or world_map is not None:
        draw_world(ax, constraints, result.trajectory.q, COLORS.get(inv), world_map, frame_offset)
    ax.set_title(title or f"path ({inv})")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def state_panel(ax, system, t, q, j: int, color=None, label=None, limits=None) -> None:
    """State ``j`` over time on its own axes: its line, its name and unit on the axis, the
    values the system marks for it (:meth:`~nhplan.systems.System.state_markers`, e.g. the
    ball's north pole) and, with ``limits`` ``(lower, upper)``, the limit bands
    (:func:`draw_limit_bands`). Everything drawn about one state goes here."""
    q = np.asarray(q, dtype=float)
    names = _names(system.state_names, q.shape[1], "q")
    ok = np.isfinite(q[:, j])
    ax.plot(np.asarray(t)[ok], q[ok, j], color=color, label=label)
    if limits is not None:
        draw_limit_bands(ax, limits[0], limits[1])
    ax.set_ylabel(names[j], fontsize=8)
    marked = system.state_markers().get(j, ())
    for value, text in marked:
        ax.axhline(value, color="0.25", ls=":", lw=1.3, label=text)
    if marked:
        ax.legend(fontsize=7, loc="best")
    ax.grid(True, alpha=0.3)


def states(system, traj, title: str = "states", limits=None) -> Figure:
    """States ``q(t)``, one panel per state (:func:`state_panel`), each with its own unit;
    ``limits`` ``(lower, upper)`` per state (``+-inf`` where none) are drawn as shaded bands."""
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
        state_panel(ax, system, traj.t, q, j, limits=_limits_of(limits, j))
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
        ax.plot(it[ok], e[ok], color=COLORS.get(res.inverse), label=LABELS.get(res.inverse))
    log_y(ax)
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


def compare_immobilizations(system, results, title: str = "") -> Figure:
    """Immobilizations side by side, as in the paper: one column per inverse, the paths over
    theta (top) and the output drift (bottom)."""
    ncol = len(results)
    fig, axes = plt.subplots(2, ncol, figsize=(5.2 * ncol, 8.5), squeeze=False)
    for c, res in enumerate(results):
        inv = res.inverse
        top, bottom = axes[0][c], axes[1][c]
        _draw_immobilization_paths(top, system, res)
        top.set_title(f"{LABELS.get(inv, inv)}\nmax drift {res.max_drift:.2e}")
        y = np.asarray(res.y, dtype=float)
        drift = np.linalg.norm(y - y[0], axis=1)
        bottom.plot(res.theta, np.maximum(drift, 1e-17), color=COLORS.get(inv))
        log_y(bottom)
        holo = system.holonomic
        bottom.set_xlabel("t [s]" if holo else r"$\theta$")
        bottom.set_ylabel(r"$\|y - y(0)\|$")
        bottom.grid(True, which="both", alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def compare_plans(
    system, results, title: str = "", constraints=None, world_map=None, frame_offset=None
) -> Figure:
    """Plans side by side, as in the paper (one column per inverse): the XY path on top, then
    one panel per state (:func:`state_panel`,
    its unit on its axis, the same scale across the inverses); with ``constraints``, the
    obstacles in the paths (over ``world_map``, see :func:`draw_world`) and the limits as
    bands."""
    limits = state_limit_bands(system, constraints) if constraints else None
    ncol = len(results)
    n = np.asarray(results[0].trajectory.q).shape[1]
    fig = plt.figure(figsize=(5.2 * ncol, 4.8 + 1.25 * n), layout="constrained")
    grid = fig.add_gridspec(1 + n, ncol, height_ratios=[3.6] + [1.0] * n)
    for c, res in enumerate(results):  # the paths first: fig.axes[:ncol] are the paths
        inv = res.inverse
        top = fig.add_subplot(grid[0, c])
        _draw_path(top, system, res.trajectory, res.goal, LABELS.get(inv, inv), COLORS.get(inv))
        _draw_seed(top, res)
        if constraints or world_map is not None:
            draw_world(top, constraints, res.trajectory.q, COLORS.get(inv), world_map,
                       frame_offset)  # fmt: skip
        top.set_title(f"{LABELS.get(inv, inv)}\nerror {res.error:.2e}, {res.iterations} it.")
    first_row: list = []
    for c, res in enumerate(results):
        inv = res.inverse
        traj = res.trajectory
        above = None
        for j in range(n):
            share = first_row[j] if c > 0 else None
            ax = fig.add_subplot(grid[1 + j, c], sharex=above, sharey=share)
            state_panel(
                ax, system, traj.t, traj.q, j, color=COLORS.get(inv), limits=_limits_of(limits, j)
            )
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


def _limits_of(limits, j: int):
    """``(lower, upper)`` of state ``j`` from per-state ``limits``, or None."""
    return None if limits is None else (limits[0][j], limits[1][j])


# -- constraints (docs/constraints.md): obstacles in the plane, limits as bands --------------------
OBSTACLE_STYLE = {"facecolor": "0.55", "edgecolor": "0.15", "alpha": 0.65, "lw": 1.0, "zorder": 1}
BAND_STYLE = {"color": "tab:red", "alpha": 0.12, "lw": 0, "zorder": 0}


def box_corners(box) -> np.ndarray:
    """The four corners ``(4, 2)`` [m] of a :class:`~nhplan.constraints.Box`, counter-clockwise."""
    return floor.outline(box)


def draw_obstacles(ax, obstacles, only=None) -> list:
    """Filled patches of :class:`~nhplan.constraints.Disc` / ``Box`` / ``Polygon`` obstacles on
    ``ax`` (a polygon: its CCW ``vertices``); each patch has the gid ``obstacle<i>`` (its index
    in ``world.obstacles``). With ``only`` (indices), just those (the ones in view). Returns
    the patches."""
    from matplotlib.patches import Circle, Polygon

    patches = []
    chosen = range(len(obstacles)) if only is None else only
    for i in chosen:
        ob = obstacles[i]
        label = "obstacle" if not patches else None
        if ob.kind == "disc":
            patch = Circle(tuple(ob.center), ob.radius, label=label, **OBSTACLE_STYLE)
        else:
            patch = Polygon(floor.outline(ob), closed=True, label=label, **OBSTACLE_STYLE)
        patch.set_gid(f"obstacle{i}")
        ax.add_patch(patch)
        patches.append(patch)
    return patches


def draw_map(ax, world_map, max_side: int = 2048):
    """A map's image on the floor, under the obstacles and paths (gid ``map``): ``imshow`` at
    its extent (:func:`nhplan.viz.floor.map_extent`), turned by its yaw about its origin, the
    image reduced to at most ``max_side`` pixels a side (darkest pixel per block kept)."""
    import matplotlib.transforms as mtransforms

    rgba = np.asarray(world_map.image_rgba(), dtype=np.uint8)
    extent = floor.map_extent(world_map, rgba.shape[:2])
    image = ax.imshow(floor.reduced_image(rgba, max_side), extent=extent, origin="upper",
                      interpolation="nearest", zorder=0, alpha=0.9)  # fmt: skip
    yaw = floor.map_yaw(world_map)
    if yaw:
        turn = mtransforms.Affine2D().rotate_around(extent[0], extent[2], yaw)
        image.set_transform(turn + ax.transData)
    image.set_gid("map")
    return image


def draw_footprints(ax, obstacles, Q, color=None, count: int = 5) -> list:
    """The footprint at ``count`` poses evenly spread along the states ``Q`` (outlines, gid
    ``footprint``): the discs of an :class:`~nhplan.constraints.Obstacles`, the polygons of
    an exact footprint (a constraint whose ``footprint`` has ``pieces``: its ``outline()``, or
    its pieces, placed at ``R(theta) v + (x, y)``)."""
    from matplotlib.patches import Circle

    Q = _finite_rows(np.atleast_2d(np.asarray(Q, dtype=float)))
    if not len(Q):
        return []
    idx = np.unique(np.linspace(0, len(Q) - 1, count).round().astype(int))
    if hasattr(obstacles.footprint, "pieces"):
        return _draw_footprint_polygons(ax, obstacles.footprint, Q[idx], color)
    centres = obstacles.centres(Q[idx])
    patches = []
    for k, row in enumerate(centres):
        for j, (x, y) in enumerate(row):
            label = "footprint" if k == 0 and j == 0 else None
            patch = Circle((x, y), obstacles.footprint[j, 2], fill=False, ec=color or "0.3",
                           lw=0.7, alpha=0.7, label=label, zorder=2)  # fmt: skip
            patch.set_gid("footprint")
            ax.add_patch(patch)
            patches.append(patch)
    return patches


def _draw_footprint_polygons(ax, footprint, Q, color) -> list:
    from matplotlib.patches import Polygon

    rings = footprint.outline() if hasattr(footprint, "outline") else footprint.pieces
    patches = []
    for k, q in enumerate(Q):
        c, s = np.cos(q[2]), np.sin(q[2])
        for j, ring in enumerate(rings):
            world = np.asarray(ring, dtype=float) @ np.array([[c, s], [-s, c]]) + q[:2]
            label = "footprint" if k == 0 and j == 0 else None
            patch = Polygon(world, closed=True, fill=False, ec=color or "0.3", lw=0.7,
                            alpha=0.7, label=label, zorder=2)  # fmt: skip
            patch.set_gid("footprint")
            ax.add_patch(patch)
            patches.append(patch)
    return patches


def _reach(con) -> float:
    """The footprint's largest distance [m] from the base frame's origin."""
    fp = con.footprint
    if hasattr(fp, "radius"):
        return float(fp.radius)
    fp = np.asarray(fp, dtype=float)
    return float(np.max(np.hypot(fp[:, 0], fp[:, 1]) + fp[:, 2])) if fp.size else 0.0


def _bounds(ob) -> tuple:
    if hasattr(ob, "bounds"):
        return tuple(ob.bounds())
    if ob.kind == "disc":
        (x, y), r = ob.center, ob.radius
        return x - r, y - r, x + r, y + r
    p = floor.outline(ob)
    return (*p.min(axis=0), *p.max(axis=0))


def draw_world(ax, constraints, Q, color=None, world_map=None, frame_offset=None) -> None:
    """The obstacles of every obstacle constraint in ``constraints`` and the footprint at a
    few poses of ``Q``, over ``world_map``'s image when given (:func:`draw_map`).

    The view: everything, unless the world is much larger than what is already on ``ax`` (the
    paths) and ``Q``; then the paths plus a margin of a few footprint widths and the obstacles
    near them (:func:`nhplan.viz.floor.view_limits`). With ``frame_offset`` ``(x0, y0)``
    non-zero (the plan's frame is the world's shifted by it), the axes say ``x - x0 [m]``.
    """
    drawn = np.array(ax.dataLim.get_points(), dtype=float)  # a copy: the paths drawn so far
    drawn = drawn if np.all(np.isfinite(drawn)) else np.empty((0, 2))
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    cons = [c for c in constraints or () if c.kind == "obstacle" and hasattr(c, "obstacles")]
    boxes = [[_bounds(ob) for ob in con.obstacles] for con in cons]
    reach = max((_reach(con) for con in cons), default=0.0)
    map_box = None
    if world_map is not None:
        draw_map(ax, world_map)
        corners = floor.map_corners(world_map)
        map_box = (*corners.min(axis=0), *corners.max(axis=0))
    path = np.vstack([drawn.reshape(-1, 2), Q[:, :2]]) if Q.shape[1] >= 2 else drawn
    view = floor.view_limits(path, [b for bs in boxes for b in bs], map_box, reach)
    for con, bs in zip(cons, boxes, strict=True):
        seen = None if view is None else [i for i, b in enumerate(bs) if floor.in_view(b, view)]
        draw_obstacles(ax, con.obstacles, seen)
        draw_footprints(ax, con, Q, color)
    if view is None:
        ax.autoscale_view()
    else:  # the axes' box takes the aspect (a "datalim" aspect would widen to the whole map)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(view[0], view[1])
        ax.set_ylim(view[2], view[3])
    _offset_labels(ax, frame_offset)


def _offset_labels(ax, frame_offset) -> None:
    """``x - x0 [m]``, ``y - y0 [m]`` on the axes for a non-zero ``frame_offset``."""
    if frame_offset is None:
        return
    x0, y0 = (float(v) for v in frame_offset)
    if x0:
        ax.set_xlabel(f"x - {x0:.12g} [m]")
    if y0:
        ax.set_ylabel(f"y - {y0:.12g} [m]")


def draw_limit_bands(ax, lower: float, upper: float) -> list:
    """Shade what lies outside ``[lower, upper]`` on ``ax`` (one state's panel) and mark the
    limits with dashed lines; an infinite bound draws nothing. The y range is widened to show
    both limits. Returns the band patches (gid ``limit``)."""
    finite = [b for b in (lower, upper) if np.isfinite(b)]
    if not finite:
        return []
    ax.relim()
    ax.autoscale_view()
    y0, y1 = ax.get_ylim()
    lo, hi = min([y0, *finite]), max([y1, *finite])
    pad = 0.08 * max(hi - lo, 1e-3)
    lo, hi = lo - pad, hi + pad
    bands = []
    if np.isfinite(upper):
        bands.append(ax.axhspan(upper, hi, **BAND_STYLE))
        ax.axhline(upper, color="tab:red", ls="--", lw=0.8)
    if np.isfinite(lower):
        bands.append(ax.axhspan(lo, lower, **BAND_STYLE))
        ax.axhline(lower, color="tab:red", ls="--", lw=0.8)
    for band in bands:
        band.set_gid("limit")
    ax.set_ylim(lo, hi)
    return bands


def state_limit_bands(system, constraints) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lower, upper)`` per state of the position limits in force (a
    :class:`~nhplan.constraints.JointLimits` among ``constraints``), None without one.

    The URDF's state limits where it sets them; a state the limits bound only indirectly (the
    car's virtual steering angle through the front wheels' Ackermann angles) gets the interval
    around 0 where every joint limit holds, found on a grid and refined by bisection.
    """
    lims = [c for c in constraints or () if type(c).__name__ == "JointLimits" and c.size]
    if not lims:
        return None
    lo, hi = (np.array(a, dtype=float) for a in system.state_limits())
    n, m = system.n, system.m
    for i in range(n):
        if np.isfinite(lo[i]) or np.isfinite(hi[i]):
            continue
        lo[i], hi[i] = _feasible_interval(lims, n, m, i)
    return lo, hi


def _feasible_interval(lims, n: int, m: int, i: int) -> tuple[float, float]:
    """The interval of ``q_i`` around 0 (other states 0) where every limit holds, within
    ``(-pi/2, pi/2)``; ``(-inf, inf)`` when the limits do not depend on ``q_i``."""

    def worst(x):
        Q = np.zeros((np.size(x), n))
        Q[:, i] = x
        U = np.zeros((len(Q), m))
        return np.max(np.concatenate([c.values(Q, U) for c in lims], axis=1), axis=1)

    grid = np.linspace(-np.pi / 2 + 1e-6, np.pi / 2 - 1e-6, 2001)
    g = worst(grid)
    if np.ptp(g) < 1e-12 or worst(np.zeros(1))[0] > 0.0:
        return -np.inf, np.inf
    mid = len(grid) // 2
    out = []
    for step in (1, -1):  # upper, then lower
        k = mid
        while 0 <= k + step < len(grid) and g[k + step] <= 0.0:
            k += step
        if not 0 <= k + step < len(grid):
            out.append(np.inf * step)
            continue
        a, b = grid[k], grid[k + step]  # feasible, infeasible
        for _ in range(60):
            c = 0.5 * (a + b)
            a, b = (c, b) if worst(np.array([c]))[0] <= 0.0 else (a, c)
        out.append(a)
    return out[1], out[0]


def write_plan_plots(
    out_dir,
    system,
    result,
    constraints=None,
    tolerance: float | None = None,
    world_map=None,
    frame_offset=None,
) -> list[str]:
    """``path.png``, ``controls.png``, ``states.png``, ``error.png`` of one plan (with
    ``constraints``: the obstacles in the path, the limits as bands in the states; with
    ``world_map``: its image under the path; with ``tolerance``: the error it stopped below
    as a line)."""
    from pathlib import Path

    out = Path(out_dir)
    inv = result.inverse
    limits = state_limit_bands(system, constraints) if constraints else None
    world = {"world_map": world_map, "frame_offset": frame_offset}
    files = {
        "path.png": plan_path(system, result, constraints=constraints, **world),
        "controls.png": controls(
            system, result.trajectory, f"controls u(t) ({inv})", constraints=constraints
        ),
        "states.png": states(system, result.trajectory, f"states q(t) ({inv})", limits=limits),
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
