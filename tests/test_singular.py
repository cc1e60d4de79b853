"""Singular configurations and non-convergence: the planner and the immobilization end with a
reason and everything computed so far, never NaN, through the API and the CLI."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

sys.path.insert(0, str(Path(__file__).resolve().parent))
from helpers import BALL_GOAL, BALL_Q0, PIONEER_Q0, all_finite, space_of  # noqa: E402

import nhplan  # noqa: E402
from nhplan.cli import main  # noqa: E402
from nhplan.config import load_run  # noqa: E402

URDF = ROOT / "urdf"


@pytest.fixture(scope="module")
def ball():
    return nhplan.load_system(URDF / "rolling_ball.urdf", kind="rolling_ball")


@pytest.fixture(scope="module")
def pioneer():
    return nhplan.load_system(URDF / "pioneer2dx.urdf", kind="differential_drive")


# -- item 2: singular configurations -----------------------------------------------------------
@pytest.mark.parametrize("mode", ["fixed", "adaptive"])
@pytest.mark.parametrize("inverse", ["dc", "pinv"])
@pytest.mark.parametrize("which", ["ball", "pioneer", "ball on the pole"])
def test_zero_controls_stop_with_a_reason_or_damp(which, inverse, mode, ball, pioneer):
    if which == "pioneer":
        space, goal = space_of(pioneer, PIONEER_Q0), [1.5, 0.3, 1.0]
        lam = np.zeros(space.s)
    elif which == "ball":
        space, goal = space_of(ball, BALL_Q0, harmonics=3), BALL_GOAL
        lam = np.zeros(space.s)
    else:  # q4 = 0 and only u1: the ball rolls along the pole's meridian, F = diag(0, .)
        space, goal = space_of(ball, [0, 0, 0, 0, 0], harmonics=3), BALL_GOAL
        lam = np.zeros(space.s)
        lam[0] = 1.0
        assert np.abs(space.rollout(lam).q[:, 3]).max() == 0.0
    res = nhplan.plan_motion(space, lam, goal, inverse=inverse, mode=mode, gamma=0.5)
    assert not res.converged and res.iterations == 0
    assert "singular" in res.reason and all_finite(res)
    if which == "ball on the pole" and inverse == "dc":
        assert "singular metric" in res.reason
    else:
        assert "sigma_min" in res.reason
    np.testing.assert_array_equal(res.lam, lam)  # everything so far: the start
    damped = nhplan.plan_motion(space, lam, goal, inverse=inverse, mode=mode, gamma=0.5,
                                damping=1e-2, max_iterations=300, max_steps=3200)  # fmt: skip
    assert damped.converged and damped.error < 1e-4, damped.reason
    assert damped.damping[0] == 1e-2 and all_finite(damped)
    assert np.all(damped.damping[1:] >= 0.0)


def _no_null(obj) -> bool:
    if isinstance(obj, dict):
        return all(_no_null(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_no_null(v) for v in obj)
    return obj is not None


def _files_are_finite(folder: Path) -> dict:
    text = (folder / "result.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    rec = json.loads(text)
    assert _no_null(rec)
    with np.load(folder / "trajectory.npz") as z:
        for key in ("t", "q", "u"):
            assert np.all(np.isfinite(z[key])), key
    return rec


def test_zero_controls_through_the_cli(short_run, tmp_path, capsys):
    run = short_run("ball_planning", {"lambda0": [0.0] * 14, "output.animation": True})
    out = tmp_path / "o"
    assert main(["run", str(run), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "NOT converged (singular Jacobian (sigma_min" in err and "Traceback" not in err
    for inv in ("dc", "pinv"):
        rec = _files_are_finite(out / inv)
        assert rec["converged"] is False and rec["iterations"] == 0
        assert (out / inv / "path.png").stat().st_size > 5000
    assert (out / "animation.html").stat().st_size > 10000
    # with damping allowed the same run converges
    run = short_run(
        "ball_planning",
        {"lambda0": [0.0] * 14, "task.damping": 1e-2, "task.mode": "adaptive",
         "output.animation": False, "output.plots": False},
    )  # fmt: skip
    assert main(["run", str(run), "--out", str(tmp_path / "d"), "-q"]) == 0
    assert _files_are_finite(tmp_path / "d" / "dc")["error"] < 1e-4


# -- item 2: immobilization turning singular -------------------------------------------------
def _pioneer_imm(pioneer):
    space = space_of(pioneer, PIONEER_Q0, harmonics=4, steps=40)
    lam0 = np.zeros(18)
    lam0[0], lam0[2], lam0[9] = 1.0, 0.5, 0.5  # the paper's lambda0 (sec. 5.2)
    f0 = np.zeros(18)
    f0[2], f0[11], f0[13] = 1.0, 0.1, 1.0
    return space, lam0, f0


def test_immobilization_stops_where_the_configuration_turns_singular(pioneer):
    space, lam0, f0 = _pioneer_imm(pioneer)
    full = nhplan.immobilize(space, lam0, f0, inverse="dc", theta_end=1.0, samples=11)
    assert full.completed and full.reason == "completed" and len(full.theta) == 11
    # cond(D) grows along this run from 64 to 77: with a limit of 70 it turns "singular"
    # between theta = 0.7 and 0.8, and the samples up to there are kept
    part = nhplan.immobilize(space, lam0, f0, inverse="dc", theta_end=1.0, samples=11,
                             cond_limit=70.0)  # fmt: skip
    assert not part.completed
    assert "singular Jacobian" in part.reason and "at theta = 0.7" in part.reason
    k = len(part.theta)
    assert 2 <= k < 11 and part.theta[-1] == pytest.approx(0.1 * (k - 1))
    np.testing.assert_allclose(part.lam, full.lam[:k], rtol=0, atol=1e-12)
    np.testing.assert_allclose(part.y, full.y[:k], rtol=0, atol=1e-12)
    assert part.max_drift < 1e-9  # DC: the output did not move up to there
    assert all(np.all(np.isfinite(t.q)) for t in part.trajectories)


def test_zero_control_immobilization_and_singular_arm(pioneer, short_run, tmp_path, capsys):
    space, _, f0 = _pioneer_imm(pioneer)
    for inverse in ("dc", "pinv"):
        res = nhplan.immobilize(space, np.zeros(18), f0, inverse=inverse, theta_end=0.5)
        assert not res.completed and "singular Jacobian" in res.reason and "theta = 0" in res.reason
        assert res.theta.tolist() == [0.0] and res.max_drift == 0.0
        assert np.all(np.isfinite(res.y)) and np.all(np.isfinite(res.trajectories[-1].q))
    arm = nhplan.load_system(URDF / "planar_3r.urdf", kind="manipulator", frame="ee")
    res = nhplan.immobilize(arm, [0.0, 0.0, 0.0], [0.0, 0.1, 0.0], duration=1.0)  # straight arm
    assert not res.completed and "singular Jacobian" in res.reason and "t = 0" in res.reason
    assert np.all(np.isfinite(res.y)) and res.max_drift == 0.0
    # through the command line: exit 1, the files written and finite
    run = short_run("pioneer_immobilization", {"lambda0": [0.0] * 18})
    out = tmp_path / "o"
    assert main(["run", str(run), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "NOT completed (stopped: singular Jacobian" in err and "Traceback" not in err
    for inv in ("dc", "pinv"):
        rec = _files_are_finite(out / inv)
        assert rec["theta"] == [0.0] and rec["max_drift"] == 0.0
        assert (out / inv / "output.png").is_file()


# -- item 3: non-convergence through the command line -----------------------------------------
@pytest.mark.parametrize(
    ("stem", "overrides", "needle"),
    [
        ("pioneer_plan", {"task.max_iterations": 2, "task.mode": "fixed"}, "max_iterations (2)"),
        ("ball_planning", {"task.time_limit_s": 1e-6}, "time limit (1e-06 s)"),
        ("car_parallel_park", {"task.mode": "fixed", "task.gamma": 1.0}, "diverged"),
        ("car_parallel_park", {"task.max_iterations": 3}, "max_iterations (3)"),
    ],
    ids=["iteration limit", "time limit", "divergence", "adaptive iteration limit"],
)
def test_non_convergence_exits_1_with_everything_so_far(
    stem, overrides, needle, short_run, tmp_path, capsys
):
    run = short_run(stem, {**overrides, "output.animation": False})
    out = tmp_path / "o"
    assert main(["run", str(run), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and f"NOT converged ({needle}" in err
    cfg = load_run(run)
    for inv in cfg.task.inverse:
        rec = _files_are_finite(out / inv)
        assert rec["converged"] is False and rec["error"] > cfg.task.options.tol
        assert rec["iterations"] <= cfg.task.options.max_iterations
        assert len(rec["lambda"]) == len(cfg.lambda0) and len(rec["y_final"]) == 3
        assert (out / inv / "error.png").is_file()
    assert (out / "config.yaml").is_file()
