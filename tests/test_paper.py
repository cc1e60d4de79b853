"""The paper's cases (sec. 5) on the URDF-based systems of ``urdf/``: immobilization drifts and
the ball's motion planning; plus a cross-check of those systems against the analytic ones of
``tests/reference.py``."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from reference import Ball, Planar3R, Unicycle  # noqa: E402

import nhplan  # noqa: E402
from nhplan.endogenous import EndogenousSpace, TrigonometricBasis, immobilize, plan_motion  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "urdf"

# the paper's numbers (issue 3, "The paper's cases")
ARM_Q0 = [0.0, math.pi / 3, 0.0]
ARM_F0 = -np.array([0.0, -9.81, 0.0]) / 100
PIONEER_Q0 = [1.0, 0.0, math.pi / 4]
PIONEER_LAM0 = np.array([1, 0, 0.5] + [0] * 6 + [0.5] + [0] * 8, dtype=float)
PIONEER_F0 = np.array([0, 0, 1] + [0] * 8 + [0.1, 0, 1] + [0] * 4, dtype=float)
BALL_Q0 = [0.0, 0.0, 0.0, math.pi / 4, math.pi / 2]
BALL_LAM0 = np.array([5] + [0] * 6 + [0.1] + [0] * 6, dtype=float)
BALL_GOAL = np.array([1.0, 0.0, -math.pi / 2])
# not in the paper: an internal force for the ball, scaled to its small metric (R ~ 0.014)
BALL_F0 = 0.01 * np.array([0, 0, 1, 0, 0, 0, 0, 0, 0.5, 0, -0.3, 0, 0, 0], dtype=float)

# tests integrate eq. (46) a little less tightly than the library default (speed)
FAST = dict(rtol=1e-8, atol=1e-10, samples=41)


def arm_system():
    return nhplan.load_system(URDF / "planar_3r.urdf", kind="manipulator", frame="ee")


def pioneer_space(system=None):
    system = system or nhplan.load_system(URDF / "pioneer2dx.urdf", kind="differential_drive")
    return EndogenousSpace(system, PIONEER_Q0, 5.0, TrigonometricBasis(4), steps=200)


def ball_space(system=None):
    system = system or nhplan.load_system(URDF / "rolling_ball.urdf", kind="rolling_ball")
    return EndogenousSpace(system, BALL_Q0, 5.0, TrigonometricBasis(3), steps=200)


@pytest.mark.parametrize("case", ["pioneer", "ball"])
def test_urdf_systems_agree_with_analytic_reference(case):
    """The Pinocchio-based spaces give the same K, J and R as the closed-form systems."""
    if case == "pioneer":
        real, ref, lam = pioneer_space(), pioneer_space(Unicycle()), PIONEER_LAM0
    else:
        real, ref, lam = ball_space(), ball_space(Ball()), BALL_LAM0
    rng = np.random.default_rng(7)
    for x in (lam, lam + 0.3 * rng.normal(size=lam.size)):
        a = real.evaluate(x, metric=True)
        b = ref.evaluate(x, metric=True)
        assert np.abs(a.y - b.y).max() < 1e-12
        assert np.abs(a.J - b.J).max() < 1e-10 * np.abs(b.J).max()
        assert np.abs(a.R - b.R).max() < 1e-12 * np.abs(b.R).max()


def test_urdf_arm_agrees_with_closed_form_3r():
    arm, ref = arm_system(), Planar3R()
    rng = np.random.default_rng(8)
    for _ in range(5):
        q, qd = rng.normal(size=3), rng.normal(size=3)
        assert np.abs(arm.M(q) - ref.M(q)).max() < 1e-12
        assert np.abs(arm.J(q) - ref.J(q)).max() < 1e-12
        assert np.abs(arm.k(q) - ref.k(q)).max() < 1e-12
        assert np.abs(np.asarray(arm.M_dot(q, qd)) - ref.M_dot(q, qd)).max() < 1e-12
        assert np.abs(arm.Jdot_qdot(q, qd) - ref.Jdot_qdot(q, qd)).max() < 1e-12


@pytest.fixture(scope="module")
def arm_runs():
    return {
        inv: immobilize(arm_system(), ARM_Q0, ARM_F0, inverse=inv, duration=10.0, samples=201)
        for inv in ("dc", "pinv")
    }


@pytest.fixture(scope="module")
def pioneer_runs():
    space = pioneer_space()
    return {
        inv: immobilize(space, PIONEER_LAM0, PIONEER_F0, inverse=inv, theta_end=2.0, **FAST)
        for inv in ("dc", "pinv")
    }


@pytest.fixture(scope="module")
def ball_imm_runs():
    space = ball_space()
    return {
        inv: immobilize(space, BALL_LAM0, BALL_F0, inverse=inv, theta_end=2.0, **FAST)
        for inv in ("dc", "pinv")
    }


@pytest.fixture(scope="module")
def ball_plans():
    space = ball_space()
    return {
        (mode, inv): plan_motion(
            space, BALL_LAM0, BALL_GOAL, inverse=inv, gamma=0.02, tol=1e-4, mode=mode
        )
        for mode in ("fixed", "adaptive")
        for inv in ("dc", "pinv")
    }


def test_arm_immobilization_dc_holds_the_end_effector(arm_runs):
    dc, pinv = arm_runs["dc"], arm_runs["pinv"]
    assert dc.theta[-1] == 10.0 and len(dc.theta) == 201
    assert dc.max_drift <= 1e-6
    assert pinv.max_drift >= 1e-2
    # the joints do move under f0 (it is not a trivial rest)
    assert np.abs(dc.lam[-1] - dc.lam[0]).max() > 0.1
    drift = np.linalg.norm(dc.y - dc.y[0], axis=1)
    assert drift.max() == pytest.approx(dc.max_drift)


def test_pioneer_immobilization_dc_keeps_the_endpoint(pioneer_runs):
    dc, pinv = pioneer_runs["dc"], pioneer_runs["pinv"]
    assert dc.theta[-1] == 2.0
    assert dc.max_drift <= 1e-6
    assert pinv.max_drift >= 1e-2
    assert np.linalg.norm(dc.lam[-1] - dc.lam[0]) > 0.1  # the controls do change
    # the controls move while the endpoint does not: paths differ at theta = 0 and 2
    first, last = dc.trajectories[0], dc.trajectories[-1]
    assert np.abs(first.q - last.q).max() > 0.05
    assert np.abs(first.q[-1] - last.q[-1]).max() < 1e-6


def test_ball_immobilization_dc_with_configuration_dependent_metric(ball_imm_runs):
    dc, pinv = ball_imm_runs["dc"], ball_imm_runs["pinv"]
    assert np.linalg.norm(dc.lam[-1] - dc.lam[0]) > 0.5
    assert dc.max_drift <= 1e-6
    assert pinv.max_drift >= 1e-2


def test_ball_planning_fixed_both_converge_and_dc_avoids_the_pole(ball_plans):
    dc, pinv = ball_plans[("fixed", "dc")], ball_plans[("fixed", "pinv")]
    for res in (dc, pinv):
        assert res.converged and res.error < 1e-4
        assert np.linalg.norm(res.y - BALL_GOAL) == pytest.approx(res.error)
        assert 300 < res.iterations < 1000  # the paper's slow exponential decay
        assert np.all(np.diff(res.error_history) < 0)
    min_q4_dc = dc.trajectory.q[:, 3].min()
    min_q4_pinv = pinv.trajectory.q[:, 3].min()
    assert min_q4_dc > min_q4_pinv


def test_ball_planning_adaptive_needs_ten_times_fewer_jacobians(ball_plans):
    for inv in ("dc", "pinv"):
        fixed, adaptive = ball_plans[("fixed", inv)], ball_plans[("adaptive", inv)]
        assert adaptive.converged and adaptive.error < 1e-4
        assert 10 * adaptive.jacobian_evaluations <= fixed.jacobian_evaluations


@pytest.mark.slow
def test_reproduce_paper_script_writes_summary(tmp_path):
    out = tmp_path / "paper"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "reproduce_paper.py"), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"planar_3r", "pioneer", "ball"}
    for case in ("planar_3r", "pioneer"):
        assert summary[case]["dc_max_drift"] <= 1e-6
        assert summary[case]["pinv_max_drift"] >= 1e-2
    dc, pinv = summary["ball"]["dc"], summary["ball"]["pinv"]
    for r in (dc, pinv):
        assert set(r) >= {"converged", "iterations", "error", "min_q4"}
        assert r["converged"] is True and r["error"] < 1e-4
    assert dc["min_q4"] > pinv["min_q4"]
    pngs = {p.name for p in out.glob("*.png")}
    assert {"fig2_planar_3r.png", "fig4_pioneer.png", "fig6_ball.png"} <= pngs
    assert "dc_max_drift" in proc.stdout
