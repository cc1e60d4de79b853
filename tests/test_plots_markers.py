"""Issue 15 item 6, read from the figure objects: the tolerance is a line in the error plot, the
ball's north pole (``q4 = 0``, asked of the system via ``state_markers``) a line in its state
panel, and every state has its own panel with its own name and unit."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import CONFIGS, ROOT, absolute_run

import nhplan
from nhplan.endogenous.results import PlanResult, Trajectory
from nhplan.viz import plots


@pytest.fixture(scope="module")
def ball():
    return nhplan.load_system(ROOT / "urdf" / "rolling_ball.urdf", kind="rolling_ball")


@pytest.fixture(scope="module")
def pioneer():
    return nhplan.load_system(ROOT / "urdf" / "pioneer2dx.urdf", kind="differential_drive")


def _plan(system, inverse="dc", scale=1.0) -> PlanResult:
    t = np.linspace(0.0, 5.0, 51)
    q = np.column_stack([scale * np.sin(t + k) + k for k in range(system.n)])
    u = np.column_stack([np.cos(t)] * system.m)
    hist = np.geomspace(1.0, 5e-5, 30)
    return PlanResult(
        converged=True, iterations=29, jacobian_evaluations=30, error=5e-5, lam=np.zeros(3),
        y=q[-1, : system.r], goal=q[-1, : system.r], error_history=hist,
        trajectory=Trajectory(t, q, u), inverse=inverse, mode="fixed", reason="converged",
    )  # fmt: skip


def _horizontal(ax, label_part: str):
    return [
        ln
        for ln in ax.get_lines()
        if label_part in str(ln.get_label()) and len(set(np.asarray(ln.get_ydata()))) == 1
    ]


def test_error_plot_draws_the_tolerance(ball):
    fig = plots.error_history([_plan(ball)], tolerance=1e-4)
    (line,) = _horizontal(fig.axes[0], "tolerance")
    assert np.asarray(line.get_ydata(), dtype=float).tolist() == [1e-4, 1e-4]
    assert line.get_linestyle() == "--"
    lo, hi = fig.axes[0].get_ylim()
    assert lo < 1e-4 < hi  # inside the view
    assert _horizontal(plots.error_history([_plan(ball)]).axes[0], "tolerance") == []


def test_state_markers_hook(ball, pioneer):
    assert ball.state_markers() == {3: [(0.0, "north pole (q4 = 0), singular")]}
    assert ball.state_names[3].startswith("theta")
    assert pioneer.state_markers() == {}


def _state_axes(fig, system):
    by_label = {ax.get_ylabel(): ax for ax in fig.axes if ax.get_visible() and ax.get_ylabel()}
    assert len(by_label) == system.n
    return [by_label[name] for name in system.state_names]


def test_states_one_panel_per_state_with_its_unit_and_the_north_pole(ball):
    res = _plan(ball)
    fig = plots.states(ball, res.trajectory)
    axes = _state_axes(fig, ball)
    assert len({id(a) for a in axes}) == ball.n  # one panel each, labelled with name and unit
    assert all("[" in a.get_ylabel() for a in axes)
    for j, ax in enumerate(axes):
        data = ax.get_lines()[0]
        np.testing.assert_array_equal(data.get_ydata(), res.trajectory.q[:, j])
        poles = _horizontal(ax, "north pole")
        if j == 3:
            (pole,) = poles
            assert np.asarray(pole.get_ydata(), dtype=float).tolist() == [0.0, 0.0]
            lo, hi = ax.get_ylim()
            assert lo <= 0.0 <= hi  # q4 stays > 0 here; the line is still in view
        else:
            assert poles == []


def test_no_marker_for_a_system_without_any(pioneer):
    fig = plots.states(pioneer, _plan(pioneer).trajectory)
    for ax in _state_axes(fig, pioneer):
        assert len(ax.get_lines()) == 1


def test_comparison_has_a_panel_per_state_on_a_shared_scale(ball):
    fig = plots.compare_plans(ball, [_plan(ball, "dc"), _plan(ball, "pinv", 2.0)], title="b")
    assert len(fig.axes) == 2 * (1 + ball.n)
    panels = [ax for ax in fig.axes if ax.get_xlabel() != "x [m]"]  # not the XY paths
    for name in ball.state_names:
        pair = [ax for ax in panels if ax.get_ylabel() == name]
        assert len(pair) == 2
        assert pair[0].get_ylim() == pair[1].get_ylim()  # the inverses compare on one scale
    theta = [ax for ax in panels if ax.get_ylabel() == ball.state_names[3]]
    assert all(len(_horizontal(ax, "north pole")) == 1 for ax in theta)


def test_a_run_writes_its_tolerance_into_error_png(tmp_path, monkeypatch, write_run):
    data = absolute_run(
        CONFIGS / "ball_planning.yaml",
        {"steps": 40, "task.max_iterations": 5, "task.tolerance": 0.25, "output.animation": False},
    )
    figures = {}

    def keep(fig, path):
        figures[str(path)] = fig

    monkeypatch.setattr(plots, "save", keep)
    from nhplan.run import execute_run, load_run

    config = load_run(write_run(data))
    execute_run(config, tmp_path / "out")
    fig = figures[str(tmp_path / "out" / "dc" / "error.png")]
    (line,) = _horizontal(fig.axes[0], "tolerance")
    assert np.asarray(line.get_ydata(), dtype=float)[0] == 0.25
