#!/usr/bin/env python
r"""Reproduce sec. 5 of the paper: figures in the spirit of Fig. 2, 4 and 6 and ``summary.json``.

Usage::

    python scripts/reproduce_paper.py --out DIR [--steps 200]

Cases (issue 3): the 3R arm immobilized (eq. (41), ``t in [0, 10]``), the Pioneer 2DX
immobilized (eq. (46), ``theta in [0, 2]``), and the rolling ball's motion planning
(eq. (23), ``gamma = 0.02``, tolerance 1e-4), each with the DC inverse and the pseudoinverse,
on the URDF-based systems of ``urdf/``. Writes ``DIR/fig2_planar_3r.png``,
``DIR/fig4_pioneer.png``, ``DIR/fig6_ball.png`` and ``DIR/summary.json``::

    {"planar_3r": {"dc_max_drift", "pinv_max_drift"},
     "pioneer": {"dc_max_drift", "pinv_max_drift"},
     "ball": {"dc": {"converged", "iterations", "error", "min_q4"}, "pinv": {...}}}

and prints the numbers.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import nhplan  # noqa: E402
from nhplan.endogenous import EndogenousSpace, TrigonometricBasis, immobilize, plan_motion  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "urdf"
COLORS = {"dc": "tab:blue", "pinv": "tab:red"}
LABELS = {"dc": "DC inverse", "pinv": "pseudoinverse"}

ARM_Q0 = [0.0, math.pi / 3, 0.0]
ARM_F0 = -np.array([0.0, -9.81, 0.0]) / 100
PIONEER_Q0 = [1.0, 0.0, math.pi / 4]
PIONEER_LAM0 = np.array([1, 0, 0.5] + [0] * 6 + [0.5] + [0] * 8, dtype=float)
PIONEER_F0 = np.array([0, 0, 1] + [0] * 8 + [0.1, 0, 1] + [0] * 4, dtype=float)
BALL_Q0 = [0.0, 0.0, 0.0, math.pi / 4, math.pi / 2]
BALL_LAM0 = np.array([5] + [0] * 6 + [0.1] + [0] * 6, dtype=float)
BALL_GOAL = np.array([1.0, 0.0, -math.pi / 2])


def arm_case(out: Path) -> dict:
    arm = nhplan.load_system(URDF / "planar_3r.urdf", kind="manipulator", frame="ee")
    runs = {
        inv: immobilize(arm, ARM_Q0, ARM_F0, inverse=inv, duration=10.0, samples=201)
        for inv in ("dc", "pinv")
    }
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    for col, inv in enumerate(("dc", "pinv")):
        res = runs[inv]
        ax = axes[0, col]
        for j in range(3):
            ax.plot(res.theta, res.lam[:, j], label=f"$q_{j + 1}$")
        ax.set(
            title=f"3R joints, {LABELS[inv]} (drift {res.max_drift:.1e} m)",
            xlabel="t [s]",
            ylabel="[rad]",
        )
        ax.legend()
        ax = axes[1, col]
        for i in np.linspace(0, len(res.theta) - 1, 11).round().astype(int):
            q = res.lam[i]
            a = np.cumsum(q)
            pts = np.vstack([[0, 0], np.cumsum(np.c_[np.cos(a), np.sin(a)], axis=0)])
            ax.plot(
                pts[:, 0], pts[:, 1], "-o", color=COLORS[inv], alpha=0.25 + 0.75 * i / 200, ms=3
            )
        ax.plot(res.y[:, 0], res.y[:, 1], "k.", ms=2, label="end effector")
        ax.set(title=f"postures, {LABELS[inv]}", xlabel="x [m]", ylabel="y [m]", aspect="equal")
        ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig2_planar_3r.png", dpi=110)
    plt.close(fig)
    return {"dc_max_drift": runs["dc"].max_drift, "pinv_max_drift": runs["pinv"].max_drift}


def pioneer_case(out: Path, steps: int) -> dict:
    system = nhplan.load_system(URDF / "pioneer2dx.urdf", kind="differential_drive")
    space = EndogenousSpace(system, PIONEER_Q0, 5.0, TrigonometricBasis(4), steps=steps)
    runs = {
        inv: immobilize(
            space,
            PIONEER_LAM0,
            PIONEER_F0,
            inverse=inv,
            theta_end=2.0,
            samples=41,
            n_trajectories=9,
        )
        for inv in ("dc", "pinv")
    }
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    cmap = plt.get_cmap("viridis")
    dc = runs["dc"]
    k = len(dc.trajectories)
    for i, (th, tr) in enumerate(zip(dc.theta_of_trajectories, dc.trajectories, strict=True)):
        c = cmap(i / max(1, k - 1))
        axes[0, 0].plot(tr.t, tr.u[:, 0], color=c, label=rf"$\theta$={th:.2f}")
        axes[0, 1].plot(tr.t, tr.u[:, 1], color=c)
        axes[1, 0].plot(tr.q[:, 0], tr.q[:, 1], color=c)
    pinv = runs["pinv"]
    for i, tr in enumerate(pinv.trajectories):
        axes[1, 1].plot(tr.q[:, 0], tr.q[:, 1], color=cmap(i / max(1, k - 1)))
    axes[0, 0].set(title=f"Pioneer $u_1$ (v), {LABELS['dc']}", xlabel="t [s]", ylabel="[m/s]")
    axes[0, 0].legend(fontsize=7)
    axes[0, 1].set(
        title=rf"Pioneer $u_2$ ($\omega$), {LABELS['dc']}", xlabel="t [s]", ylabel="[rad/s]"
    )
    axes[1, 0].set(
        title=f"XY paths, {LABELS['dc']} (drift {dc.max_drift:.1e})",
        xlabel="x [m]",
        ylabel="y [m]",
        aspect="equal",
    )
    axes[1, 1].set(
        title=f"XY paths, {LABELS['pinv']} (drift {pinv.max_drift:.1e})",
        xlabel="x [m]",
        ylabel="y [m]",
        aspect="equal",
    )
    fig.tight_layout()
    fig.savefig(out / "fig4_pioneer.png", dpi=110)
    plt.close(fig)
    return {"dc_max_drift": dc.max_drift, "pinv_max_drift": pinv.max_drift}


def ball_case(out: Path, steps: int) -> dict:
    system = nhplan.load_system(URDF / "rolling_ball.urdf", kind="rolling_ball")
    space = EndogenousSpace(system, BALL_Q0, 5.0, TrigonometricBasis(3), steps=steps)
    plans = {
        inv: plan_motion(
            space, BALL_LAM0, BALL_GOAL, inverse=inv, gamma=0.02, tol=1e-4, mode="fixed"
        )
        for inv in ("dc", "pinv")
    }
    fig, axes = plt.subplots(2, 3, figsize=(15, 8))
    for inv, res in plans.items():
        tr = res.trajectory
        qd = np.array([system.G(q) @ u for q, u in zip(tr.q, tr.u, strict=True)])
        kw = dict(color=COLORS[inv], label=LABELS[inv])
        axes[0, 0].plot(tr.q[:, 0], tr.q[:, 1], **kw)
        axes[0, 1].plot(tr.t, tr.q[:, 0], **kw)
        axes[0, 1].plot(tr.t, tr.q[:, 1], "--", color=COLORS[inv])
        axes[0, 2].plot(tr.t, tr.q[:, 3], **kw)
        axes[0, 2].plot(tr.t, tr.q[:, 4], "--", color=COLORS[inv])
        axes[1, 0].plot(tr.t, qd[:, 0], **kw)
        axes[1, 1].plot(tr.t, qd[:, 1], **kw)
        axes[1, 2].semilogy(res.error_history, **kw)
    axes[0, 0].plot(*BALL_GOAL[:2], "k*", ms=12)
    axes[0, 0].set(title="ball XY paths", xlabel="x [m]", ylabel="y [m]", aspect="equal")
    axes[0, 1].set(title="$q_1$ (solid), $q_2$ (dashed)", xlabel="t [s]", ylabel="[m]")
    axes[0, 2].axhline(0.0, color="k", lw=0.5)
    axes[0, 2].set(
        title=r"$q_4=\theta$ (solid), $q_5=\psi$ (dashed)", xlabel="t [s]", ylabel="[rad]"
    )
    axes[1, 0].set(title=r"$\dot q_1$", xlabel="t [s]", ylabel="[m/s]")
    axes[1, 1].set(title=r"$\dot q_2$", xlabel="t [s]", ylabel="[m/s]")
    axes[1, 2].set(title=r"$\|e\|$ per iteration ($\gamma$ = 0.02)", xlabel="iteration")
    for ax in axes.flat:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fig6_ball.png", dpi=110)
    plt.close(fig)
    return {
        inv: {
            "converged": bool(res.converged),
            "iterations": int(res.iterations),
            "error": float(res.error),
            "min_q4": float(res.trajectory.q[:, 3].min()),
        }
        for inv, res in plans.items()
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, type=Path, help="output directory")
    parser.add_argument("--steps", type=int, default=200, help="RK4 steps (default 200)")
    args = parser.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    summary = {}
    for name, fn in (
        ("planar_3r", lambda: arm_case(out)),
        ("pioneer", lambda: pioneer_case(out, args.steps)),
        ("ball", lambda: ball_case(out, args.steps)),
    ):
        t0 = time.perf_counter()
        summary[name] = fn()
        print(f"{name} ({time.perf_counter() - t0:.1f} s): {json.dumps(summary[name])}")
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    tmp.replace(out / "summary.json")
    print(f"wrote {out / 'summary.json'} and 3 figures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
