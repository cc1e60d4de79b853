#!/usr/bin/env python
r"""Constrained planning (issue 12): nhplan (DC, adaptive) against CasADi + IPOPT on seeded
random scenes, success rate and median time. Run by ``python scripts/bench.py --constraints``
or directly (``python scripts/bench_constraints.py [--pioneer 30] [--car 10]``).

Scenes:

* Pioneer (``urdf/pioneer2dx.urdf``): from ``(0, 0, 0)`` to ``(3, y_g, 0)``, ``y_g`` in
  ``[-0.3, 0.3]``, one or two discs (radius in ``[0.2, 0.45]``) near the straight line
  (centre ``x`` in ``[1, 2]``, ``y`` in ``[-0.25, 0.25]``), clearance 0.05 m, the footprint
  from the URDF's collision geometry; start and goal clear of the discs. T = 8 s, H = 2,
  100 RK4 steps; ``lambda0`` the straight line through them.
* Car (``urdf/car.urdf``): parallel parking from ``(0, 0, 0, 0)`` to ``(x_g, y_g, 0)``,
  ``x_g`` in ``[-0.3, 0.3]``, ``y_g`` in ``[0.3, 0.6]``, with the URDF's steering limits
  (the two front wheels' Ackermann angles within +-0.7 rad); T = 8 s, H = 3, 100 steps;
  ``lambda0`` of ``configs/car_parallel_park.yaml``.

Both solvers work on the same coefficients and the same RK4 grid, from the same ``lambda0``.
IPOPT: single shooting, minimise :math:`\int u^T F u\,dt` (trapezoid; the Pioneer's constant
``F``, the car's ``F(q_0)``) subject to ``k(q(T)) = y_d``, the limits at every node (bounds
on the node states, here the Ackermann angles) and the obstacle distances at every node
(``|p_i(q_k) - c| - R - r_i >= clearance``). nhplan: ``plan_motion`` with
``JointLimits``/``Obstacles``, ``inverse="dc"``, ``mode="adaptive"``, defaults otherwise.

Success: ``||K(lambda) - y_d|| < 1e-4`` and the constraints hold to 1e-6 -- for nhplan on its
dense check (every RK4 stage point plus the final node, what ``converged`` means), for IPOPT
on the nodes (the problem it was given). The dense check of IPOPT's solution is reported
apart (``ipopt_dense_success``, ``ipopt_dense_violation``): IPOPT's solutions lie on the
constraint boundary at the nodes and cross it between them. Times: wall time of
``plan_motion`` (numba compiled beforehand) and of IPOPT's solve (graph construction apart).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import nhplan  # noqa: E402
from nhplan.constraints import check, footprint_from_system  # noqa: E402

TOL = 1e-4


def _load(path, kind):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return nhplan.load_system(ROOT / path, kind)


def pioneer_scenes(count, seed=12):
    robot = _load("urdf/pioneer2dx.urdf", "differential_drive")
    fp = footprint_from_system(robot)
    reach = float(np.max(np.abs(fp[:, 0]) + fp[:, 2]))
    rng = np.random.default_rng(seed)
    scenes = []
    while len(scenes) < count:
        goal = np.array([3.0, rng.uniform(-0.3, 0.3), 0.0])
        discs = []
        for _ in range(rng.integers(1, 3)):
            c = np.array([rng.uniform(1.0, 2.0), rng.uniform(-0.25, 0.25)])
            r = rng.uniform(0.2, 0.45)
            if min(np.linalg.norm(c), np.linalg.norm(c - goal[:2])) > r + reach + 0.1:
                discs.append(nhplan.Disc(c, r))
        if discs:
            scenes.append(dict(goal=goal, discs=discs))
    return robot, fp, scenes


def car_scenes(count, seed=13):
    rng = np.random.default_rng(seed)
    return [
        dict(goal=np.array([rng.uniform(-0.3, 0.3), rng.uniform(0.3, 0.6), 0.0]))
        for _ in range(count)
    ]


def _dense_ok(space, lam, goal, cons):
    """``(success on the dense check, task error, largest dense violation)``."""
    ev = space.evaluate(lam, jacobian=False, constraints=cons)
    Q = np.vstack([ev.Q_stage.reshape(-1, space.n), ev.q[-1:]])
    U = np.vstack([ev.U_stage.reshape(-1, space.m), ev.u[-1:]])
    err = float(np.linalg.norm(ev.y - goal))
    res = check(cons, Q, U)
    worst = max(res.max_violation, res.max_obstacle_violation)
    return bool(err < TOL and res.satisfied(1e-6)), err, float(worst)


def ipopt_problem(space, system, kind, fp=None, discs=(), clearance=0.0):
    """The single-shooting NLP on nhplan's grid: ``solve(goal, lam0) -> (time, lam, nodes_ok)``."""
    import casadi as ca

    s, m, sp = space.s, space.m, space.basis.s_per_input
    lam = ca.SX.sym("lam", s)
    L = ca.reshape(lam, sp, m)
    h, Pn, Pm, w = space.h, space._p_nodes, space._p_mid, space.weights
    F = ca.DM(system.F(np.zeros(space.n)))
    if kind == "car":
        Lw = system.wheelbase
        ys = [sw.y for sw in system.steered]
        signs = [sw.sign for sw in system.steered]

        def f(q, u):
            return ca.vertcat(
                ca.cos(q[2]) * u[0], ca.sin(q[2]) * u[0], ca.tan(q[3]) / Lw * u[0], u[1]
            )

        lims = []
        model = system.robot.model
        for sw in system.steered:
            lims.append(
                (
                    float(model.lowerPositionLimit[sw.steer.idx_q]),
                    float(model.upperPositionLimit[sw.steer.idx_q]),
                )
            )
    else:

        def f(q, u):
            return ca.vertcat(ca.cos(q[2]) * u[0], ca.sin(q[2]) * u[0], u[1])

    def u_at(P, i):
        return ca.mtimes(L.T, ca.DM(P[i]))

    q = ca.DM(space.q0)
    cost = 0
    g, lbg, ubg = [], [], []

    def node_constraints(q):
        if kind == "car":
            for y, sg, (a, b) in zip(ys, signs, lims, strict=True):
                ang = sg * ca.atan2(Lw * ca.sin(q[3]), Lw * ca.cos(q[3]) - y * ca.sin(q[3]))
                g.append(ang)
                lbg.append(a)
                ubg.append(b)
        for d in discs:
            for x, y, r in fp:
                px = q[0] + ca.cos(q[2]) * x - ca.sin(q[2]) * y
                py = q[1] + ca.sin(q[2]) * x + ca.cos(q[2]) * y
                dist = ca.sqrt((px - d.center[0]) ** 2 + (py - d.center[1]) ** 2)
                g.append(dist - d.radius - r)
                lbg.append(clearance)
                ubg.append(np.inf)

    for i in range(space.steps):
        ua, um, ub = u_at(Pn, i), u_at(Pm, i), u_at(Pn, i + 1)
        cost += w[i] * ca.mtimes([ua.T, F, ua])
        k1 = f(q, ua)
        k2 = f(q + h / 2 * k1, um)
        k3 = f(q + h / 2 * k2, um)
        k4 = f(q + h * k3, ub)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        node_constraints(q)
    cost += w[-1] * ca.mtimes([ub.T, F, ub])
    n_path = len(g)
    g = ca.vertcat(q[0], q[1], q[2], *g)
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": 1000}
    solver = ca.nlpsol("S", "ipopt", {"x": lam, "f": cost, "g": g}, opts)

    def solve(goal, lam0):
        lo = np.concatenate([goal, lbg])
        hi = np.concatenate([goal, ubg])
        t0 = time.perf_counter()
        sol = solver(x0=lam0, lbg=lo, ubg=hi)
        dt = time.perf_counter() - t0
        gv = np.array(sol["g"]).ravel()
        nodes_ok = bool(
            np.all(gv[3 : 3 + n_path] >= np.asarray(lbg) - 1e-6)
            and np.all(gv[3 : 3 + n_path] <= np.asarray(ubg) + 1e-6)
        )
        return dt, np.array(sol["x"]).ravel(), nodes_ok, solver.stats()["return_status"]

    return solve


def run(n_pioneer=30, n_car=10, log=print, pioneer_seed=12):
    out = {}
    # -- Pioneer, random discs
    robot, fp, scenes = pioneer_scenes(n_pioneer, pioneer_seed)
    space = nhplan.EndogenousSpace(robot, np.zeros(3), 8.0, nhplan.TrigonometricBasis(2), 100)
    rows = []
    for i, sc in enumerate(scenes):
        lam0 = np.zeros(space.s)
        lam0[0] = sc["goal"][0] / np.sqrt(8.0)
        cons = [nhplan.Obstacles(sc["discs"], footprint=fp, clearance=0.05)]
        if i == 0:  # compile the kernels outside the timing
            nhplan.plan_motion(space, lam0, sc["goal"], max_iterations=1, constraints=cons)
        solve = ipopt_problem(space, robot, "pioneer", fp, sc["discs"], 0.05)
        rows.append(_compare(space, lam0, sc["goal"], cons, solve, log, f"pioneer {i}"))
    if rows:
        out["pioneer"] = summarise(rows)
    # -- car, parking with steering limits
    car = _load("urdf/car.urdf", "car")
    space = nhplan.EndogenousSpace(car, np.zeros(4), 8.0, nhplan.TrigonometricBasis(3), 100)
    lam0 = np.array([0.1, 0, 0, 0, 0, 0, 0, 0, 0, 0.1, 0, 0, 0, 0], dtype=float)
    cons = [nhplan.JointLimits(car)]
    solve = ipopt_problem(space, car, "car")
    rows = []
    for i, sc in enumerate(car_scenes(n_car)):
        rows.append(_compare(space, lam0, sc["goal"], cons, solve, log, f"car {i}"))
    if rows:
        out["car"] = summarise(rows)
    return out


def _compare(space, lam0, goal, cons, solve, log, label):
    """One scene: nhplan (DC, adaptive) and IPOPT from the same ``lam0``, both judged by
    the dense check; the summary row."""
    t0 = time.perf_counter()
    res = nhplan.plan_motion(
        space, lam0, goal, inverse="dc", mode="adaptive", max_iterations=300, constraints=cons
    )
    t_nh = time.perf_counter() - t0
    ok_nh = _dense_ok(space, res.lam, goal, cons)[0]
    t_ip, lam_ip, nodes_ok, status = solve(goal, lam0)
    dense_ip, err_ip, viol_ip = _dense_ok(space, lam_ip, goal, cons)
    ok_ip = bool(err_ip < TOL and nodes_ok)
    log(f"{label}: nhplan {ok_nh} {t_nh:.3f}s | ipopt {ok_ip} ({status}) {t_ip:.3f}s")
    return dict(
        nhplan_ok=ok_nh, nhplan_converged=res.converged, nhplan_s=t_nh,
        nhplan_reason=res.reason,
        nhplan_iterations=res.iterations, ipopt_ok=ok_ip, ipopt_dense_ok=dense_ip,
        ipopt_dense_violation=viol_ip, ipopt_status=status, ipopt_s=t_ip,
        ipopt_error=err_ip,
    )  # fmt: skip


def summarise(rows):
    def med(key, ok_key=None):
        xs = [r[key] for r in rows if ok_key is None or r[ok_key]]
        return float(np.median(xs)) if xs else None

    n = len(rows)
    return dict(
        scenes=n,
        nhplan_success=sum(r["nhplan_ok"] for r in rows) / n,
        ipopt_success=sum(r["ipopt_ok"] for r in rows) / n,
        ipopt_dense_success=sum(r["ipopt_dense_ok"] for r in rows) / n,
        ipopt_dense_violation_median=float(np.median([r["ipopt_dense_violation"] for r in rows])),
        nhplan_median_s=med("nhplan_s"),
        ipopt_median_s=med("ipopt_s"),
        nhplan_median_s_successes=med("nhplan_s", "nhplan_ok"),
        ipopt_median_s_successes=med("ipopt_s", "ipopt_ok"),
        rows=rows,
    )


def print_summary(res):
    for name, r in res.items():
        print(
            f"{name}: {r['scenes']} scenes | nhplan DC adaptive: success "
            f"{r['nhplan_success']:.0%}, median {r['nhplan_median_s']:.3f} s | IPOPT: success "
            f"{r['ipopt_success']:.0%} on the nodes ({r['ipopt_dense_success']:.0%} on the dense "
            f"check, median dense violation {r['ipopt_dense_violation_median']:.2g}), "
            f"median solve {r['ipopt_median_s']:.3f} s"
        )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pioneer", type=int, default=30)
    ap.add_argument("--car", type=int, default=10)
    ap.add_argument("--seed", type=int, default=12, help="seed of the Pioneer scenes")
    ap.add_argument("--out", default="bench_constraints.json")
    args = ap.parse_args(argv)
    res = run(args.pioneer, args.car, lambda m: print(m, file=sys.stderr, flush=True), args.seed)
    print_summary(res)
    Path(args.out).write_text(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
