"""Prototype of the state augmentation in the planner (issue 12), NOT the solver: a plain
Python RK4 with stage arrays, the extended task (K, sigma) with sigma = sqrt(2 z(T)), the
active-set rule of docs/constraints.md and a backtracking Newton step with nhplan's inverses.

It measures, on the car's parallel parking (configs/car_parallel_park.yaml, shorter grid), how
the extended task behaves with the z row versus the sigma row, for DC and the pseudoinverse.

    PYTHONPATH=. python scripts/augmentation_prototype.py
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

import nhplan
from nhplan.constraints import Constraint, JointLimits, augmented_state, check, violation_norm
from nhplan.endogenous import EndogenousSpace, TrigonometricBasis
from nhplan.endogenous.inverses import right_inverse

ROOT = Path(__file__).resolve().parents[1]


def stage_rollout(system, q0, h, un, um, pn, pm):
    """RK4 as the planner does it, keeping stage states, controls, basis values, sensitivities."""
    N, m = um.shape[0], system.m
    sp = pn.shape[1]
    n, s = system.n, m * sp
    q, S = np.array(q0, float), np.zeros((n, s))
    Qs, Us, Ps = (np.empty((N, 4, d)) for d in (n, m, sp))
    Ss = np.empty((N, 4, n, s))
    eye = np.eye(m)
    for k in range(N):
        us = (un[k], um[k], um[k], un[k + 1])
        ps = (pn[k], pm[k], pm[k], pn[k + 1])
        kq = dk = None
        f, d = [], []
        for i, c in enumerate((0.0, 0.5, 0.5, 1.0)):
            qs = q + c * h * kq if i else q
            Sst = S + c * h * dk if i else S
            G = system.G(qs)
            kq = G @ us[i]
            dk = system.dGu_dq(qs, us[i]) @ Sst + G @ np.kron(eye, ps[i][None, :])
            Qs[k, i], Us[k, i], Ps[k, i], Ss[k, i] = qs, us[i], ps[i], Sst
            f.append(kq)
            d.append(dk)
        q = q + h / 6 * (f[0] + 2 * f[1] + 2 * f[2] + f[3])
        S = S + h / 6 * (d[0] + 2 * d[1] + 2 * d[2] + d[3])
    return q, S, Qs, Us, Ps, Ss


class Tightened(Constraint):
    """``g + margin <= 0``: the penalised set lies ``margin`` inside the true one."""

    def __init__(self, con, margin):
        self.con, self.margin, self.kind, self.names = con, margin, con.kind, con.names

    def values(self, Q, U):
        return self.con.values(Q, U) + self.margin

    def jacobians(self, Q, U):
        return self.con.jacobians(Q, U)


def prioritarian_step(J, e, js, o, R):
    """``J^#R e`` plus the R-least-norm null-space motion that corrects ``sigma`` (second)."""
    Rinv_JT = J.T if R is None else np.linalg.solve(R, J.T)
    D = J @ Rinv_JT
    d1 = Rinv_JT @ np.linalg.solve(D, e)
    if js is None:
        return d1
    N = np.eye(J.shape[1]) - Rinv_JT @ np.linalg.solve(D, J)  # R-orthogonal projector on ker J
    jn = js @ N
    Rinv_jn = jn if R is None else np.linalg.solve(R, jn)
    den = float(jn @ Rinv_jn)
    if not den > 1e-14 * max(1.0, float(js @ js)):
        return d1
    return d1 + N @ Rinv_jn * ((o - js @ d1) / den)


def plan(
    system, space, lam, goal, cons, inverse, row, tol=1e-4, max_iter=300, margin=0.0, form="egal"
):
    true_cons = cons
    cons = [Tightened(c, margin) for c in cons] if margin else cons
    basis, T, h = space.basis, space.horizon, space.h
    t = space.t
    pn, pm = basis.evaluate(t, T), basis.evaluate(t[:-1] + h / 2, T)

    def evaluate(lam):
        un, um = basis.controls(pn, lam, system.m), basis.controls(pm, lam, system.m)
        qT, ST, Qs, Us, Ps, Ss = stage_rollout(system, space.q0, h, un, um, pn, pm)
        z, dz = augmented_state(cons, Qs, Us, h, Ps, Ss)
        o, do = violation_norm(z, dz) if row == "sigma" else (z, dz)
        y, J = system.k(qT), system.C(qT) @ ST
        return y - goal, J, o, do, (Qs, Us, qT, un[-1])

    def feasible(st):
        Qs, Us, qT, uT = st
        Qd = np.vstack([Qs.reshape(-1, system.n), qT])
        Ud = np.vstack([Us.reshape(-1, system.m), uT])
        return check(true_cons, Qd, Ud).satisfied(1e-6)

    e, J, o, do, st = evaluate(lam)
    radius = max(1.0, float(np.linalg.norm(lam)))
    it = 0
    while it < max_iter:
        merit = np.hypot(np.linalg.norm(e), o)
        if np.linalg.norm(e) < tol and feasible(st):
            break
        active = o > 0.0
        Jb = np.vstack([J, do]) if active else J
        eb = np.append(e, o) if active else e
        R = space.metric(lam) if inverse == "dc" else None
        if form == "prio":
            d = prioritarian_step(J, e, do if active else None, o, R)
        else:
            inv = right_inverse(Jb, inverse, R)
            if inv.diagnostics.singular:
                inv = right_inverse(Jb, inverse, R, damping=1e-6)
            d = inv.apply(eb)
        nd = float(np.linalg.norm(d))
        alpha = 1.0 if nd <= radius else radius / nd
        first = alpha
        while alpha > 1e-6:
            trial = evaluate(lam - alpha * d)
            if (
                np.all(np.isfinite(trial[0]))
                and np.hypot(np.linalg.norm(trial[0]), trial[2]) < (1 - 1e-4 * alpha) * merit
            ):
                break
            alpha *= 0.5
        else:
            return lam, it, False, f"line search failed (|e| {np.linalg.norm(e):.1e})", st
        # the planner's trust region on ||dlam||: shrink to an accepted backtracked step,
        # widen when the full radius was accepted
        radius = alpha * nd if alpha < first else (2 * radius if first < 1.0 else radius)
        lam = lam - alpha * d
        e, J, o, do, st = evaluate(lam)
        it += 1
    ok = np.linalg.norm(e) < tol and feasible(st)
    return lam, it, ok, "converged" if ok else f"max iterations (|e| {np.linalg.norm(e):.1e})", st


def main():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        car = nhplan.load_system(ROOT / "urdf" / "car.urdf", "car")
    lam0 = np.array([0.1, 0, 0, 0, 0, 0, 0, 0, 0, 0.1, 0, 0, 0, 0], dtype=float)
    space = EndogenousSpace(car, np.zeros(4), 8.0, TrigonometricBasis(3), steps=100)
    goal = np.array([0.0, 0.5, 0.0])
    cons = [JointLimits(car)]
    import sys

    rows = sys.argv[1].split(",") if len(sys.argv) > 1 else ["none", "z", "sigma"]
    margin = float(sys.argv[2]) if len(sys.argv) > 2 else 0.0
    inverses = sys.argv[3].split(",") if len(sys.argv) > 3 else ["dc", "pinv"]
    max_iter = int(sys.argv[4]) if len(sys.argv) > 4 else 300
    form = sys.argv[5] if len(sys.argv) > 5 else "egal"
    for inverse in inverses:
        for row in rows:
            t0 = time.perf_counter()
            lam, it, ok, why, (Qs, Us, qT, uT) = plan(
                car, space, lam0.copy(), goal, cons if row != "none" else [], inverse,
                "sigma" if row == "none" else row, margin=margin, max_iter=max_iter, form=form,
            )  # fmt: skip
            Qd = np.vstack([Qs.reshape(-1, 4), qT])
            Ud = np.vstack([Us.reshape(-1, 2), uT])
            res = check(cons, Qd, Ud)
            print(
                f"{inverse:4s} {form} row={row:5s} margin={margin:g} {why:32s} iterations={it:3d} "
                f"max|delta|={np.abs(Qd[:, 3]).max():.4f} rad "
                f"max steering-joint violation={res.max_violation:.2e} rad "
                f"({time.perf_counter() - t0:.1f} s)"
            )


if __name__ == "__main__":
    main()
