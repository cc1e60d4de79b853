"""The plots, from synthetic results: PNGs that open, non-finite values dropped, one column
per inverse in the comparison."""

from __future__ import annotations

import types

import numpy as np
from helpers import unicycle_trajectory
from PIL import Image

from nhplan.endogenous.results import ImmobilizationResult, PlanResult
from nhplan.viz import plots

FAKE = types.SimpleNamespace(
    kind="differential_drive",
    state_names=("x [m]", "y [m]", "theta [rad]"),
    control_names=("v [m/s]", "omega [rad/s]"),
    output_names=("x [m]", "y [m]", "theta [rad]"),
    holonomic=False,
    planar_path=lambda Q: np.atleast_2d(Q)[:, :2],  # the System hooks plots ask
    output_path=lambda Q: None,
    state_markers=lambda: {},
)


def plan(inverse="dc"):
    traj = unicycle_trajectory()
    hist = np.array([1.0, 0.3, np.nan, 0.01, 1e-5])  # a NaN must not reach the plot
    return PlanResult(
        converged=True, iterations=4, jacobian_evaluations=5, error=1e-5, lam=np.zeros(6),
        y=traj.q[-1], goal=traj.q[-1] + 1e-5, error_history=hist, trajectory=traj,
        inverse=inverse, mode="fixed", reason="converged",
    )  # fmt: skip


def test_plan_plots_are_pngs(tmp_path):
    files = plots.write_plan_plots(tmp_path, FAKE, plan())
    assert files == ["controls.png", "error.png", "path.png", "states.png"]
    for f in files:
        with Image.open(tmp_path / f) as im:
            assert im.format == "PNG" and im.size[0] > 400 and im.size[1] > 300
            # not a blank image: many distinct colours
            assert len(im.convert("RGB").getcolors(1 << 20)) > 50
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_error_plot_drops_non_finite():
    fig = plots.error_history([plan()])
    line = fig.axes[0].get_lines()[0]
    y = np.asarray(line.get_ydata(), dtype=float)
    assert np.all(np.isfinite(y)) and len(y) == 4
    np.testing.assert_array_equal(line.get_xdata(), [0, 1, 3, 4])


def test_comparison_has_one_column_per_inverse(tmp_path):
    fig = plots.compare_plans(FAKE, [plan("dc"), plan("pinv")], title="t")
    assert len(fig.axes) == 2 * (1 + 3)  # per inverse: the path, then one panel per state
    path = fig.axes[0].get_lines()[0]
    np.testing.assert_allclose(path.get_xdata(), unicycle_trajectory().q[:, 0])
    plots.save(fig, tmp_path / "c.png")
    assert (tmp_path / "c.png").stat().st_size > 10000


def test_immobilization_plots(tmp_path):
    trajs = tuple(unicycle_trajectory(w=w) for w in (0.2, 0.3, 0.4))
    theta = np.linspace(0, 2, 11)
    y = np.tile([1.0, 2.0, 0.5], (11, 1)) + 1e-3 * theta[:, None]
    res = ImmobilizationResult(
        theta=theta, y=y, max_drift=float(np.linalg.norm(y[-1] - y[0])), lam=np.zeros((11, 6)),
        trajectories=trajs, inverse="pinv", theta_of_trajectories=np.array([0.0, 1.0, 2.0]),
    )  # fmt: skip
    files = plots.write_immobilization_plots(tmp_path, FAKE, res)
    assert set(files) == {"output.png", "paths.png", "controls.png", "states.png"}
    fig = plots.immobilization_output(FAKE, res)
    drift = fig.axes[0].get_lines()[0].get_ydata()
    np.testing.assert_allclose(drift, 1e-3 * theta)
