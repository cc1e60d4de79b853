#!/usr/bin/env python
r"""nhplan benchmark: the paper's ball and a Pioneer point-to-point plan, side by side with
a plain-NumPy baseline and CasADi + IPOPT, plus scaling and batch throughput.

Everything is timed in this one process (ratios, never absolute thresholds), as the median of
several runs with ``time.perf_counter``. Compilation (numba) and CasADi's graph construction are
warmed up / reported apart, never mixed into solve times.

Usage::

    python scripts/bench.py [--out bench.json] [--repeats 5] [--quick]
                            [--no-casadi] [--no-batch] [--no-scaling]
    python scripts/bench.py --constraints [--out bench_constraints.json]   # issue 12
    python scripts/bench.py --worlds [--out bench_worlds.json] [--repeats 5]
    python scripts/bench.py --tpcap [--tpcap-cases 1-20] [--tpcap-time 10] [--no-scenes]
    python scripts/bench.py --first-hour [--suite] [--repeats 7] [--out bench_first_hour.json]
    python scripts/bench.py --trust [--repeats 5] [--out bench_trust.json]

What it measures:

* nhplan ``mode="fixed"`` (``gamma = 0.02``, the paper's iteration) and ``mode="adaptive"``,
  both inverses: wall time, Jacobian evaluations, final error;
* the plain baseline: the same discrete rollout and exact sensitivities written the obvious way
  (a Python loop of NumPy calls per RK4 stage, ``F`` point by point), one evaluation and one
  adaptive DC plan with it;
* CasADi + IPOPT: single shooting over the same coefficients on the same RK4 grid, minimising
  :math:`\int u^T F(q) u\,dt` (trapezoid on the nodes, as nhplan's metric) subject to
  ``k(q(T)) = y_d``, from the same ``lambda0``; setup (graph + NLP construction) and solve apart;
* scaling of one endpoint + Jacobian + metric evaluation in ``steps`` and in ``s``, with fitted
  exponents;
* batch throughput of ``nhplan batch configs/batch_ball_goals.yaml`` with 1 and 2 workers;
* the performance issue's table (issue 14), as CPU-time ratios of peers timed in this process:
  the metric against the Jacobian (TIAGo, car), car parking against the ball per evaluation,
  the fixed iteration (compiled and Python loop) against CasADi + IPOPT, and the first
  ``nhplan run configs/ball_planning.yaml`` with an empty compile cache against a warm one.
* ``--worlds`` (only that): the cost of many obstacles, TPCAP case 5 (53 polygons) against
  case 1 (3 polygons): CPU time of the planner's constrained evaluation (endpoint, Jacobian,
  metric, the constraints' augmented state), the two runs timed in alternation; target
  ``case5 / case1 <= 2`` (spatial culling). It needs polygon obstacles and polygon footprints.
* ``--tpcap`` (only that): the 20 TPCAP parking cases, nhplan (``task.seed: auto``, the
  competition's caps, ``horizon: auto``) against OMPL RRTConnect and BIT* on the same exact
  rectangle, every plan re-checked independently (scripts/bench_tpcap.py; its summary here);
  then (without ``--no-scenes``) 20 untuned Pioneer disc scenes and 10 box scenes, DC from the
  straight line and seeded against IPOPT, and the car's parking slots (scripts/bench_scenes.py).
* ``--first-hour`` (only that): README's main command with its outputs (plots, page) against
  the same run with every output off, and that against ``import numpy, pinocchio``; what the
  bare run imports; the CPU of each output in process; with ``--suite`` the test suite's CPU
  (scripts/bench_first_hour.py).
* ``--trust`` (only that): what the verdict costs on every shipped plan (the finer grid's
  rollout and checks) as a share of the plan's CPU time, and the refinement of ``steps: auto``
  against the plan kept on its first grid (scripts/bench_trust.py); target: median <= 2 %.
* the same batch with plots off on a Dask cluster (a ``dask scheduler`` and 1 or 2
  ``dask worker`` subprocesses on 127.0.0.1, ``--scheduler``) against the local pool with as
  many processes: cases/s of the whole command, the first batch on fresh workers (cold) and a
  second one on the same workers (warm).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import nhplan  # noqa: E402
from nhplan.endogenous.backend import TreeMetric, reference_backend  # noqa: E402
from nhplan.endogenous.endpoint import EndogenousSpace, Evaluation  # noqa: E402

PI = np.pi


# -- the cases ---------------------------------------------------------------------------------
def ball_case(steps=200, harmonics=3):
    system = nhplan.load_system(ROOT / "urdf/rolling_ball.urdf", kind="rolling_ball")
    q0 = [0, 0, 0, PI / 4, PI / 2]
    basis = nhplan.TrigonometricBasis(harmonics=harmonics)
    space = nhplan.EndogenousSpace(system, q0, horizon=5.0, basis=basis, steps=steps)
    lam0 = np.zeros(space.s)
    lam0[0] = 5.0
    lam0[space.s // 2] = 0.1
    return dict(name="ball", system=system, space=space, lam0=lam0, goal=[1.0, 0.0, -PI / 2])


def pioneer_case(steps=200):
    system = nhplan.load_system(ROOT / "urdf/pioneer2dx.urdf", kind="differential_drive")
    basis = nhplan.TrigonometricBasis(harmonics=2)
    space = nhplan.EndogenousSpace(system, [0, 0, 0], horizon=5.0, basis=basis, steps=steps)
    lam0 = np.zeros(space.s)
    lam0[0] = 0.2
    lam0[space.s // 2 + 1] = 0.1
    return dict(name="pioneer", system=system, space=space, lam0=lam0, goal=[1.0, 1.0, PI / 2])


# -- the plain baseline ------------------------------------------------------------------------
class PlainSpace(EndogenousSpace):
    """The same discrete endpoint map, Jacobian and metric, written the obvious way.

    A Python loop over the steps, and in it one NumPy call per RK4 stage for ``G``, ``A`` and
    the sensitivity; ``F`` point by point through the system. No batching, no compiled kernel.
    """

    def evaluate(self, lam, jacobian=True, metric=False, sensitivities=False):
        lam = self.check_lam(lam)
        sy, h, m = self.system, self.h, self.m
        sp = self.basis.s_per_input
        P_nodes = [np.kron(np.eye(m), p[None, :]) for p in self._p_nodes]  # (m, s) each
        P_mid = [np.kron(np.eye(m), p[None, :]) for p in self._p_mid]
        q = self.q0.copy()
        S = np.zeros((self.n, m * sp))
        Q = [q.copy()]
        for k in range(self.steps):
            Ps = (P_nodes[k], P_mid[k], P_mid[k], P_nodes[k + 1])
            cs = (0.0, 0.5 * h, 0.5 * h, h)
            ks, dks = [], []
            for i in range(4):
                qi = q if i == 0 else q + cs[i] * ks[-1]
                Si = S if i == 0 else S + cs[i] * dks[-1]
                ui = Ps[i] @ lam
                ks.append(sy.G(qi) @ ui)
                dks.append(sy.dGu_dq(qi, ui) @ Si + sy.G(qi) @ Ps[i])
            q = q + h / 6 * (ks[0] + 2 * ks[1] + 2 * ks[2] + ks[3])
            S = S + h / 6 * (dks[0] + 2 * dks[1] + 2 * dks[2] + dks[3])
            Q.append(q.copy())
        Q = np.array(Q)
        y = sy.k(Q[-1])
        J = sy.C(Q[-1]) @ S
        R = None
        if metric:
            R = np.zeros((m * sp, m * sp))
            for w, Pk, qk in zip(self.weights, P_nodes, Q, strict=True):
                R += w * Pk.T @ sy.F(qk) @ Pk
        u = np.array([Pk @ lam for Pk in P_nodes])
        return Evaluation(lam=lam, y=y, J=J, R=R, q=Q, u=u, S=None)


# -- CasADi + IPOPT ----------------------------------------------------------------------------
def casadi_solve(case):
    """Single shooting with IPOPT over the same coefficients and RK4 grid; returns timings."""
    import casadi as ca

    space, system = case["space"], case["system"]
    name = case["name"]
    t_setup = time.perf_counter()
    if name == "ball":
        Rr = float(system.radius)
        c = float(system.F(np.array([0, 0, 0, PI / 2, 0]))[1, 1])  # I + m R^2 from Pinocchio

        def f(q, u):
            s4, c4, s5, c5 = ca.sin(q[3]), ca.cos(q[3]), ca.sin(q[4]), ca.cos(q[4])
            return ca.vertcat(
                Rr * s4 * s5 * u[0] + Rr * c5 * u[1],
                -Rr * s4 * c5 * u[0] + Rr * s5 * u[1],
                u[0],
                u[1],
                -c4 * u[0],
            )

        def Fq(q):
            return c * ca.diag(ca.vertcat(ca.sin(q[3]) ** 2, 1))

        def k(q):
            return ca.vertcat(q[0], q[1], q[4])
    else:
        Fc = ca.DM(system.F(np.zeros(3)))  # constant for the Pioneer (checked below)

        def f(q, u):
            return ca.vertcat(ca.cos(q[2]) * u[0], ca.sin(q[2]) * u[0], u[1])

        def Fq(q):
            return Fc

        def k(q):
            return q

    # guard: the symbolic model is the system's own
    rng = np.random.default_rng(0)
    for _ in range(3):
        qq = rng.uniform(-1, 1, space.n)
        uu = rng.uniform(-1, 1, space.m)
        fx = np.array(ca.Function("f", [], [f(ca.DM(qq), ca.DM(uu))])()["o0"]).ravel()
        assert np.allclose(fx, system.G(qq) @ uu, atol=1e-12), "CasADi model differs"
        Fx = np.array(ca.Function("F", [], [Fq(ca.DM(qq))])()["o0"])
        assert np.allclose(Fx, system.F(qq), atol=1e-12), "CasADi metric differs"

    s, m, sp = space.s, space.m, space.basis.s_per_input
    lam = ca.SX.sym("lam", s)
    L = ca.reshape(lam, sp, m)  # column j = block of input j
    h = space.h
    Pn, Pm = space._p_nodes, space._p_mid

    def u_at(P, i):
        return ca.mtimes(L.T, ca.DM(P[i]))

    q = ca.DM(space.q0)
    w = space.weights
    cost = 0
    for i in range(space.steps):
        ua, um, ub = u_at(Pn, i), u_at(Pm, i), u_at(Pn, i + 1)
        cost += w[i] * ca.mtimes([ua.T, Fq(q), ua])
        k1 = f(q, ua)
        k2 = f(q + h / 2 * k1, um)
        k3 = f(q + h / 2 * k2, um)
        k4 = f(q + h * k3, ub)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    cost += w[-1] * ca.mtimes([ub.T, Fq(q), ub])
    g = k(q)
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes"}
    solver = ca.nlpsol("S", "ipopt", {"x": lam, "f": cost, "g": g}, opts)
    endpoint = ca.Function("K", [lam], [g])
    setup = time.perf_counter() - t_setup
    goal = np.asarray(case["goal"], float)

    def solve():
        t0 = time.perf_counter()
        sol = solver(x0=case["lam0"], lbg=goal, ubg=goal)
        dt = time.perf_counter() - t0
        return dt, sol

    return setup, solve, solver, endpoint, goal


# -- helpers -----------------------------------------------------------------------------------
def median_time(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def fit_exponent(xs, ts):
    slope, _ = np.polyfit(np.log(xs), np.log(ts), 1)
    return float(slope)


def eval_time(space, lam, repeats):
    space.evaluate(lam, jacobian=True, metric=True)  # warm-up (compiles kernels)
    n_inner = 5
    t, _ = median_time(
        lambda: [space.evaluate(lam, jacobian=True, metric=True) for _ in range(n_inner)], repeats
    )
    return t / n_inner


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": platform.platform(),
    }


# -- main --------------------------------------------------------------------------------------
def bench_case(case, repeats, casadi, log):
    space, lam0, goal = case["space"], case["lam0"], case["goal"]
    rows = []
    one_eval = eval_time(space, lam0, repeats)
    plain = PlainSpace(case["system"], space.q0, space.horizon, space.basis, space.steps)
    plain_eval = eval_time(plain, lam0, max(1, repeats // 2))
    log(
        f"[{case['name']}] one evaluation: nhplan {one_eval * 1e3:.3f} ms, "
        f"plain {plain_eval * 1e3:.3f} ms ({plain_eval / one_eval:.1f}x)"
    )
    for mode in ("fixed", "adaptive"):
        for inv in ("dc", "pinv"):
            reps = repeats if mode == "adaptive" else max(1, min(repeats, 3))
            t, res = median_time(
                lambda mode=mode, inv=inv: nhplan.plan_motion(
                    space, lam0, goal, inverse=inv, mode=mode, gamma=0.02, tol=1e-4
                ),
                reps,
            )
            rows.append(
                dict(
                    solver=f"nhplan {mode} {inv}",
                    time_s=t,
                    evaluations=res.jacobian_evaluations,
                    iterations=res.iterations,
                    error=res.error,
                    converged=res.converged,
                )
            )
            log(
                f"[{case['name']}] nhplan {mode:8s} {inv:4s}: {t * 1e3:9.2f} ms, "
                f"{res.jacobian_evaluations} Jacobians, error {res.error:.2e}"
            )
    t, res = median_time(
        lambda: nhplan.plan_motion(plain, lam0, goal, inverse="dc", mode="adaptive", tol=1e-4), 1
    )
    rows.append(
        dict(
            solver="plain baseline adaptive dc",
            time_s=t,
            evaluations=res.jacobian_evaluations,
            iterations=res.iterations,
            error=res.error,
            converged=res.converged,
        )
    )
    out = dict(
        one_evaluation_s=one_eval,
        plain_one_evaluation_s=plain_eval,
        plain_over_nhplan=plain_eval / one_eval,
        rows=rows,
    )
    if casadi:
        setup, solve, solver, endpoint, goal_v = casadi_solve(case)
        solve()  # warm-up
        runs = [solve() for _ in range(repeats)]  # IPOPT's own solve time, setup excluded
        t = float(np.median([dt for dt, _ in runs]))
        sol = runs[-1][1]
        err = float(np.linalg.norm(np.array(endpoint(sol["x"])).ravel() - goal_v))
        stats = solver.stats()
        rows.append(
            dict(
                solver="CasADi + IPOPT",
                time_s=t,
                setup_s=setup,
                evaluations=int(stats["iter_count"]),
                iterations=int(stats["iter_count"]),
                error=err,
                converged=bool(stats["success"]),
            )
        )
        log(
            f"[{case['name']}] CasADi+IPOPT: setup {setup:.2f} s, solve {t * 1e3:.2f} ms, "
            f"{stats['iter_count']} iterations, error {err:.2e}"
        )
        for row in rows:
            row["ratio_to_casadi_solve"] = row["time_s"] / t
        out["casadi_solve_s"] = t
        out["casadi_setup_s"] = setup
    return out


def bench_scaling(repeats, log, quick):
    steps_list = [100, 200, 400, 800] if quick else [100, 200, 400, 800, 1600]
    harmonics = [1, 3, 7, 15]  # s = 6, 14, 30, 62
    t_steps = []
    for N in steps_list:
        c = ball_case(steps=N)
        t_steps.append(eval_time(c["space"], c["lam0"], repeats))
        log(f"[scaling] steps {N:5d}: {t_steps[-1] * 1e3:.3f} ms")
    t_s, s_list = [], []
    for H in harmonics:
        c = ball_case(steps=200, harmonics=H)
        s_list.append(c["space"].s)
        t_s.append(eval_time(c["space"], c["lam0"], repeats))
        log(f"[scaling] s {s_list[-1]:3d}: {t_s[-1] * 1e3:.3f} ms")
    out = dict(
        steps=steps_list,
        time_vs_steps_s=t_steps,
        steps_exponent=fit_exponent(steps_list, t_steps),
        s=s_list,
        time_vs_s_s=t_s,
        s_exponent=fit_exponent(s_list, t_s),
    )
    log(f"[scaling] exponent in steps {out['steps_exponent']:.2f}, in s {out['s_exponent']:.2f}")
    return out


def bench_batch(log):
    exe = shutil.which("nhplan")
    cmd_base = [exe] if exe else [sys.executable, "-m", "nhplan.cli"]
    out = {}
    cfg = ROOT / "configs/batch_ball_goals.yaml"
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            proc = subprocess.run(
                [*cmd_base, "batch", str(cfg), "--out", d, "--workers", str(workers), "--quiet"],
                capture_output=True,
                text=True,
            )
            dt = time.perf_counter() - t0
            summary = json.loads((Path(d) / "summary.json").read_text())
            cases = summary["rows"] if isinstance(summary, dict) else summary
            ncases = len(cases)
        out[f"workers_{workers}"] = dict(
            cases=ncases, wall_s=dt, cases_per_s=ncases / dt, exit_code=proc.returncode
        )
        log(
            f"[batch] {workers} worker(s): {ncases} cases in {dt:.1f} s = {ncases / dt:.2f} cases/s"
        )
    out["speedup_2_over_1"] = out["workers_2"]["cases_per_s"] / out["workers_1"]["cases_per_s"]
    log(f"[batch] 2 workers / 1 worker throughput: {out['speedup_2_over_1']:.2f}x")
    return out


# -- the performance issue's table (issue 14): one run, the peers in the same process ----------
def config_space(stem):
    """System, space, lam0 and task options of a shipped config (as ``nhplan run`` builds them)."""
    from nhplan.run import build_space, load_run, load_system_for

    config = load_run(ROOT / "configs" / f"{stem}.yaml")
    system = load_system_for(config)
    space = build_space(config, system)
    return config, system, space, np.asarray(config.lambda0, dtype=float)


def cpu_time(fn, repeats, inner=1):
    """Median CPU time [s] of ``fn`` (process time: on a shared machine, the ratios of two
    single-threaded pieces of code are then not moved by the other processes)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        for _ in range(inner):
            fn()
        times.append((time.process_time() - t0) / inner)
    return float(np.median(times))


def paired_cpu_times(fns, repeats):
    """CPU times of each of ``fns`` (name -> callable), run in turn ``repeats`` times after one
    warm-up each: a slow spell of a shared machine then falls on every peer of a round alike,
    and the median of the per-round ratios is the figure to report."""
    for fn in fns.values():
        fn()
    times = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            t0 = time.process_time()
            fn()
            times[name].append(time.process_time() - t0)
    return {name: np.array(ts) for name, ts in times.items()}


def metric_vs_jacobian(stem, repeats, log):
    """Row: ``R`` from the node states against one endpoint + Jacobian evaluation, with the
    NumPy/Pinocchio path (``F_batch``, crba per node from Python) beside it."""
    _, system, space, lam = config_space(stem)
    ev = space.evaluate(lam, jacobian=True)
    inner = 20

    def jacobians():
        for _ in range(inner):
            space.evaluate(lam, jacobian=True)

    def metrics():
        for _ in range(inner):
            space.metric_from_states(ev.q)

    # in alternation, as the fixed row (paired_cpu_times): the median of the rounds' ratios
    times = paired_cpu_times({"jacobian": jacobians, "metric": metrics}, max(5, 2 * repeats))
    t_jac, t_R = (float(np.median(times[k])) / inner for k in ("jacobian", "metric"))
    ratio = float(np.median(times["metric"] / times["jacobian"]))
    R = space.metric_from_states(ev.q)
    # the reference path, for the "before" column and R agreement
    reference = reference_backend(space.system).metric
    t_ref = cpu_time(lambda: reference(ev.q, space.grid, space.m), max(1, repeats // 2), inner=5)
    R_ref = reference(ev.q, space.grid, space.m)
    agree = float(np.abs(R - R_ref).max() / np.abs(R_ref).max())
    log(
        f"[{stem}] metric {t_R * 1e3:.3f} ms, Jacobian {t_jac * 1e3:.3f} ms "
        f"({ratio:.2f}x; NumPy/crba path {t_ref * 1e3:.2f} ms = {t_ref / t_jac:.1f}x), "
        f"R agrees to {agree:.1e} relative"
    )
    return dict(
        steps=space.steps, s=space.s, metric_s=t_R, jacobian_s=t_jac, ratio=ratio,
        numpy_metric_s=t_ref, numpy_ratio=t_ref / t_jac, R_relative_difference=agree,
        compiled=isinstance(space.backend.metric, TreeMetric),
    )  # fmt: skip


def per_evaluation(space, lam0, goal, repeats, **kw):
    res = nhplan.plan_motion(space, lam0, goal, **kw)
    t = cpu_time(lambda: nhplan.plan_motion(space, lam0, goal, **kw), repeats)
    return t, res


def parking_vs_ball(repeats, log):
    """Row: car parallel parking, adaptive DC, time per evaluation against the ball's."""
    config, _, space, lam = config_space("car_parallel_park")
    t_car, r_car = per_evaluation(
        space, lam, config.task.goal, repeats, inverse="dc", mode="adaptive",
        tol=config.task.options.tol, max_iterations=config.task.options.max_iterations,
    )  # fmt: skip
    ball = ball_case()
    t_ball, r_ball = per_evaluation(
        ball["space"], ball["lam0"], ball["goal"], repeats, inverse="dc", mode="adaptive", tol=1e-4
    )
    car_e = t_car / r_car.jacobian_evaluations
    ball_e = t_ball / r_ball.jacobian_evaluations
    log(
        f"[parking] car adaptive dc {car_e * 1e3:.3f} ms/evaluation ({r_car.jacobian_evaluations}"
        f" evaluations), ball {ball_e * 1e3:.3f} ms/evaluation: {car_e / ball_e:.2f}x"
    )
    return dict(
        car_per_evaluation_s=car_e, car_evaluations=r_car.jacobian_evaluations,
        car_converged=r_car.converged, ball_per_evaluation_s=ball_e,
        ball_evaluations=r_ball.jacobian_evaluations, ratio=car_e / ball_e,
    )  # fmt: skip


def fixed_vs_casadi(repeats, log, casadi):
    """Row: the paper's fixed iteration (ball, gamma 0.02) against CasADi + IPOPT's solve,
    compiled loop and the Python loop (the reference) side by side, timed in alternation
    (:func:`paired_cpu_times`): the ratio is the median of the rounds' ratios."""
    case = ball_case()
    space, lam0, goal = case["space"], case["lam0"], case["goal"]
    fns, out = {}, {}
    for inv in ("dc", "pinv"):
        for compiled in (True, False):
            kw = dict(inverse=inv, mode="fixed", gamma=0.02, tol=1e-4, fixed_compiled=compiled)
            key = f"fixed_{inv}_{'compiled' if compiled else 'python'}"
            res = nhplan.plan_motion(space, lam0, goal, **kw)
            out[key] = dict(iterations=res.iterations, evaluations=res.jacobian_evaluations)
            fns[key] = lambda kw=kw: nhplan.plan_motion(space, lam0, goal, **kw)
    if casadi:
        _, solve, solver, _, _ = casadi_solve(case)
        fns["casadi"] = solve
    times = paired_cpu_times(fns, max(3, repeats))
    for key in out:
        out[key]["time_s"] = float(np.median(times[key]))
    if casadi:
        out["casadi_solve_s"] = float(np.median(times["casadi"]))
        out["casadi_iterations"] = int(solver.stats()["iter_count"])
        for key in [k for k in out if k.startswith("fixed_")]:
            ratios = times[key] / times["casadi"]
            out[key]["ratio_to_casadi"] = float(np.median(ratios))
            out[key]["ratio_range"] = [float(ratios.min()), float(ratios.max())]
    for key, row in ((k, v) for k, v in out.items() if k.startswith("fixed_")):
        ratio = ""
        if "ratio_to_casadi" in row:
            lo, hi = row["ratio_range"]
            ratio = f", {row['ratio_to_casadi']:.2f}x CasADi (rounds {lo:.2f}-{hi:.2f})"
        log(f"[fixed] {key}: {row['time_s'] * 1e3:.1f} ms, {row['iterations']} iterations{ratio}")
    return out


def _timed_runs(env, cwd, count, log, label):
    """Wall times of ``count`` runs of ``nhplan run configs/ball_planning.yaml`` (subprocesses);
    whether the first one printed the compile notice."""
    from nhplan.compile_cache import COMPILE_MESSAGE

    times, compiled = [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(count):
            t0 = time.perf_counter()
            proc = subprocess.run(
                [sys.executable, "-m", "nhplan.cli", "run",
                 str(ROOT / "configs/ball_planning.yaml"), "--out", out],
                capture_output=True, text=True, env=env, cwd=cwd,
            )  # fmt: skip
            times.append(time.perf_counter() - t0)
            compiled.append(COMPILE_MESSAGE in proc.stderr)
            if proc.returncode != 0:
                log(f"[start-up] {label}: nhplan run failed ({proc.returncode}): "
                    f"{proc.stderr[-300:]}")  # fmt: skip
    return times, compiled


def _installed_copy(folder: Path, log) -> tuple[Path, str]:
    """nhplan as ``pip install .`` installs it: the wheel pip builds from this checkout (build
    isolation, so the kernels are compiled by the build as for a user), unpacked into
    ``folder``. When pip cannot build (no index), the build step is run on a copy instead."""
    import zipfile

    wheels = folder / "wheels"
    site = folder / "site"
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(ROOT)],
        capture_output=True, text=True,
    )  # fmt: skip
    built = sorted(wheels.glob("nhplan-*.whl")) if proc.returncode == 0 else []
    shutil.rmtree(ROOT / "build", ignore_errors=True)  # pip's in-tree build folder
    if built:
        with zipfile.ZipFile(built[-1]) as zf:
            zf.extractall(site)
        how = f"pip wheel (build isolation), {time.perf_counter() - t0:.0f} s"
    else:
        from nhplan import _build_kernels

        shutil.copytree(ROOT / "nhplan", site / "nhplan",
                        ignore=shutil.ignore_patterns("__pycache__", "_compiled"))  # fmt: skip
        ok, message = _build_kernels.precompile_into(site)
        how = f"pip wheel failed ({proc.stderr.strip()[-200:]}); build step on a copy: {message}"
    log(f"[start-up] installed copy: {how}")
    return site, how


def cold_vs_warm(log):
    """Rows: README's main command run as a new user runs it.

    * **after install**: nhplan as ``pip install .`` installs it (:func:`_installed_copy`), a
      fresh user (``HOME``/``XDG_CACHE_HOME`` an empty folder): the first run against the
      second (warm);
    * **no precompiled kernels** (an editable install, or a build for another numba): this
      checkout with ``NHPLAN_CACHE_DIR``/``NUMBA_CACHE_DIR`` an empty folder, first run against
      second.

    Wall time of ``nhplan run configs/ball_planning.yaml`` in subprocesses, from another folder.
    """
    res = {}
    clean = {k: v for k, v in os.environ.items()
             if k not in ("NHPLAN_CACHE_DIR", "NUMBA_CACHE_DIR", "PYTHONPATH")}  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        site, how = _installed_copy(tmp / "install", log)
        home = tmp / "home"
        home.mkdir()
        env = dict(clean, HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"), PYTHONPATH=str(site))
        (cold, warm), compiled = _timed_runs(env, tmp, 2, log, "after install")
        res["installed"] = dict(cold_s=cold, warm_s=warm, ratio=cold / warm, how=how,
                                first_run_compiled=compiled[0])  # fmt: skip
        log(f"[start-up] after install: first {cold:.1f} s, warm {warm:.1f} s: "
            f"{cold / warm:.2f}x (first run compiled: {compiled[0]})")  # fmt: skip
        cache = tmp / "cache"
        env = dict(clean, NHPLAN_CACHE_DIR=str(cache), NUMBA_CACHE_DIR=str(cache),
                   PYTHONPATH=str(ROOT))  # fmt: skip
        (cold, warm), compiled = _timed_runs(env, tmp, 2, log, "no precompiled kernels")
        res["jit"] = dict(cold_s=cold, warm_s=warm, ratio=cold / warm,
                          first_run_compiled=compiled[0])  # fmt: skip
        log(f"[start-up] no precompiled kernels: first {cold:.1f} s, warm {warm:.1f} s: "
            f"{cold / warm:.2f}x")  # fmt: skip
    return res


def bench_issue14(repeats, log, casadi, startup):
    out = {
        "tiago_metric": metric_vs_jacobian("tiago_reach", repeats, log),
        "car_metric": metric_vs_jacobian("car_parallel_park", repeats, log),
        "parking": parking_vs_ball(repeats, log),
        "fixed": fixed_vs_casadi(repeats, log, casadi),
    }
    if startup:
        out["startup"] = cold_vs_warm(log)
    return out


def print_issue14(res):
    """The performance issue's table: what, measured, target, met."""
    rows = []
    for key, what in (
        ("tiago_metric", "TIAGo (100 steps, s = 21): metric R / Jacobian"),
        ("car_metric", "car (200 steps, s = 14): metric R / Jacobian"),
    ):
        r = res[key]
        rows.append((what, f"{r['ratio']:.2f}x (was {r['numpy_ratio']:.0f}x)", 2.0, r["ratio"]))
    r = res["parking"]
    rows.append(("car parking adaptive DC, per evaluation / ball's", f"{r['ratio']:.2f}x", 2.0,
                 r["ratio"]))  # fmt: skip
    f = res["fixed"]
    if "casadi_solve_s" in f:
        for inv in ("dc", "pinv"):
            c, p = f[f"fixed_{inv}_compiled"], f[f"fixed_{inv}_python"]
            rows.append((
                f"ball fixed {inv} (gamma 0.02, {c['iterations']} steps) / CasADi+IPOPT",
                f"{c['ratio_to_casadi']:.2f}x (Python loop {p['ratio_to_casadi']:.2f}x)", 1.0,
                c["ratio_to_casadi"],
            ))  # fmt: skip
    if "startup" in res:
        r = res["startup"]["installed"]
        rows.append(("nhplan run ball_planning: first run after `pip install .` / warm",
                     f"{r['ratio']:.2f}x ({r['cold_s']:.1f} s vs {r['warm_s']:.1f} s)", 1.5,
                     r["ratio"]))  # fmt: skip
        r = res["startup"]["jit"]
        rows.append(("the same without precompiled kernels (editable install) / warm",
                     f"{r['ratio']:.2f}x ({r['cold_s']:.1f} s vs {r['warm_s']:.1f} s)", None,
                     r["ratio"]))  # fmt: skip
    print("\n| what | measured | target | met |\n|---|---|---|---|")
    for what, measured, target, value in rows:
        if target is None:  # reported, no target
            print(f"| {what} | {measured} | - | - |")
            continue
        print(f"| {what} | {measured} | <= {target:g}x | {'yes' if value <= target else 'no'} |")


def _free_port():
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _start_cluster(workers, folder):
    """A scheduler and ``workers`` single-thread workers as subprocesses; (address, procs)."""
    from dask.distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    dask = [sys.executable, "-m", "dask"]
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=folder)
    procs = [
        subprocess.Popen(
            [*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            **quiet,
        )
    ]
    for i in range(workers):
        procs.append(
            subprocess.Popen(
                [*dask, "worker", address, "--host", "127.0.0.1", "--nthreads", "1"]
                + ["--no-nanny", "--no-dashboard", "--name", f"w{i}"]
                + ["--local-directory", str(Path(folder) / f"w{i}")],
                **quiet,
            )
        )
    with Client(address, timeout=60, set_as_default=False) as client:
        client.wait_for_workers(workers, timeout=120)
    return address, procs


def _stop_cluster(procs):
    for proc in reversed(procs):
        proc.terminate()
    for proc in procs:
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=15)


def bench_cluster(log):
    """cases/s of the ball batch (plots off): local pool vs 1 and 2 Dask workers."""
    exe = shutil.which("nhplan")
    cmd_base = [exe] if exe else [sys.executable, "-m", "nhplan.cli"]
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "batch_ball_goals_noplots.yaml"
        import yaml

        doc = yaml.safe_load((ROOT / "configs/batch_ball_goals.yaml").read_text())
        doc["base"] = str(ROOT / "configs" / doc["base"])
        doc["common"]["output.plots"] = False
        cfg.write_text(yaml.safe_dump(doc, sort_keys=False))

        def timed(extra, name):
            d = Path(tmp) / name
            t0 = time.perf_counter()
            proc = subprocess.run(
                [*cmd_base, "batch", str(cfg), "--out", str(d), "--quiet", *extra],
                capture_output=True,
                text=True,
            )
            dt = time.perf_counter() - t0
            rows = json.loads((d / "summary.json").read_text())["rows"]
            converged = sum(r["status"] == "converged" for r in rows)
            return dict(cases=len(rows), converged=converged, wall_s=dt,
                        cases_per_s=len(rows) / dt, exit_code=proc.returncode)  # fmt: skip

        for workers in (1, 2):
            res = {"local": timed(["--workers", str(workers)], f"local{workers}")}
            address, procs = _start_cluster(workers, tmp)
            try:
                res["cluster_cold"] = timed(["--scheduler", address], f"cold{workers}")
                res["cluster_warm"] = timed(["--scheduler", address], f"warm{workers}")
            finally:
                _stop_cluster(procs)
            out[f"workers_{workers}"] = res
            log(
                f"[cluster] {workers} worker(s), plots off: local pool "
                f"{res['local']['cases_per_s']:.2f} cases/s, Dask cold "
                f"{res['cluster_cold']['cases_per_s']:.2f}, warm "
                f"{res['cluster_warm']['cases_per_s']:.2f} cases/s"
            )
    return out


# -- worlds: the cost of many obstacles ----------------------------------------------------------
WORLD_CASES = (1, 5)  # TPCAP case 1: 3 obstacles, case 5: 53


def world_evaluation(n: int, folder: Path):
    """The constrained evaluation of TPCAP case ``n`` as the planner makes it every step
    (``Walk.evaluate`` of nhplan/endogenous/planner.py), from the run file scripts/tpcap.py
    writes (same horizon, basis and steps for every case: only the world differs).

    Raises:
        SystemExit: the run file is refused (before polygon obstacles exist), saying so.
    """
    sys.path.insert(0, str(ROOT / "scripts"))
    import tpcap

    from nhplan.exceptions import ConfigError
    from nhplan.run import build_space, load_run, load_system_for

    case = tpcap.load_case(tpcap.CASES / f"Case{n}.csv")
    path = folder / f"tpcap_case{n}.yaml"
    urdf = os.path.relpath(tpcap.CAR_URDF, folder)
    run = tpcap.run_yaml(case, urdf, horizon=20.0)  # the same T, basis and steps for both
    path.write_text(tpcap.yaml_text(run), encoding="utf-8")
    try:
        config = load_run(path)
        system = load_system_for(config)
        space = build_space(config, system)
        constraints, _ = config.task.constraints(config, system)
    except ConfigError as exc:
        raise SystemExit(
            "bench.py --worlds: needs polygon obstacles and polygon footprints in run files; "
            f"the TPCAP run was refused: {exc}"
        ) from None
    opts = config.task.options_for("dc")
    lam = np.asarray(config.lambda0, dtype=float)
    windows = min(opts.constraint_windows or space.steps, space.steps)

    def evaluate():
        return space.evaluate(
            lam, jacobian=True, metric=True, constraints=constraints,
            margin=opts.constraint_margin, windows=windows,
        )  # fmt: skip

    return case, evaluate


def bench_worlds(repeats, log):
    """TPCAP case 5 against case 1: CPU time per constrained evaluation, in alternation (the
    median of the rounds' ratios); target case5 / case1 <= 2."""
    inner = 5
    with tempfile.TemporaryDirectory() as tmp:
        built = {n: world_evaluation(n, Path(tmp)) for n in WORLD_CASES}

    def timed(fn):
        def run():
            for _ in range(inner):
                fn()

        return run

    fns = {f"case{n}": timed(ev) for n, (_, ev) in built.items()}
    times = paired_cpu_times(fns, max(5, 2 * repeats))
    per = {name: float(np.median(ts)) / inner for name, ts in times.items()}
    ratio = float(np.median(times["case5"] / times["case1"]))
    counts = {f"case{n}": len(case.obstacles) for n, (case, _) in built.items()}
    log(
        f"[worlds] TPCAP case 1 ({counts['case1']} obstacles) {per['case1'] * 1e3:.3f} ms, "
        f"case 5 ({counts['case5']} obstacles) {per['case5'] * 1e3:.3f} ms per constrained "
        f"evaluation: case5/case1 = {ratio:.2f} (target <= 2)"
    )
    return dict(
        obstacles=counts, per_evaluation_s=per, ratio_case5_over_case1=ratio, target=2.0,
        met=bool(ratio <= 2.0),
    )  # fmt: skip


# -- TPCAP: nhplan against OMPL's planners --------------------------------------------------------
def tpcap_section(cases: str, time_s: float) -> dict:
    """scripts/bench_tpcap.py on ``cases`` (``"1-20"``): its table printed, its summary (and
    settings) returned; every row stays in bench_tpcap.py's own JSON."""
    import bench_tpcap

    seeded = bench_tpcap.seed_ompl(1)
    rows = bench_tpcap.bench(bench_tpcap.parse_cases(cases), time_s,
                             lambda m: print(m, file=sys.stderr, flush=True))  # fmt: skip
    summary = bench_tpcap.summarize(rows)
    bench_tpcap.print_table(rows, summary)
    settings = {"cases": cases, "time_s": time_s, "seed": 1, "seeded": seeded,
                "resolution_m": bench_tpcap.RESOLUTION_M}  # fmt: skip
    return {"settings": settings, **summary}


def scenes_section(quick: bool) -> dict:
    """scripts/bench_scenes.py: 20 untuned Pioneer disc scenes and 10 box scenes (DC from the
    straight line, DC seeded, IPOPT) and the car's parking slots; its table printed, its
    summaries returned (``--quick``: 4 disc and 2 box scenes, no slots)."""
    import bench_scenes

    res = bench_scenes.run(4 if quick else 20, 2 if quick else 10, slots=not quick,
                           log=lambda m: print(m, file=sys.stderr, flush=True))  # fmt: skip
    bench_scenes.print_table(res)
    return {k: v["summary"] for k, v in res.items()}


def print_table(name, res):
    print(
        f"\n{name}: one endpoint+Jacobian+metric evaluation {res['one_evaluation_s'] * 1e3:.3f} ms "
        f"(plain baseline {res['plain_one_evaluation_s'] * 1e3:.2f} ms, "
        f"{res['plain_over_nhplan']:.0f}x slower)"
    )
    print(
        f"| {'solver':28s} | {'time [ms]':>10s} | {'Jacobians/iters':>15s} | {'error':>9s} | "
        f"{'/ CasADi solve':>14s} |"
    )
    print(f"|{'-' * 30}|{'-' * 12}|{'-' * 17}|{'-' * 11}|{'-' * 16}|")
    for row in res["rows"]:
        ratio = row.get("ratio_to_casadi_solve")
        ratio_txt = f"{ratio:.3f}" if ratio is not None else "-"
        print(
            f"| {row['solver']:28s} | {row['time_s'] * 1e3:10.2f} | {row['evaluations']:15d} | "
            f"{row['error']:9.2e} | {ratio_txt:>14s} |"
        )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="bench.json")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="fewer repeats and sizes")
    ap.add_argument("--no-casadi", action="store_true")
    ap.add_argument("--no-batch", action="store_true")
    ap.add_argument("--no-scaling", action="store_true")
    ap.add_argument("--no-startup", action="store_true", help="skip the cold/warm start row")
    ap.add_argument("--no-cluster", action="store_true", help="skip the Dask cluster batches")
    ap.add_argument("--only-cluster", action="store_true", help="only the Dask cluster batches")
    ap.add_argument(
        "--constraints",
        action="store_true",
        help="only the constrained scenes against IPOPT (scripts/bench_constraints.py)",
    )
    ap.add_argument(
        "--worlds",
        action="store_true",
        help="only TPCAP case 5 (53 polygons) against case 1 (3) per constrained evaluation",
    )
    ap.add_argument(
        "--tpcap",
        action="store_true",
        help="only the TPCAP cases: nhplan (task.seed: auto) against OMPL RRTConnect and BIT* "
        "(scripts/bench_tpcap.py; --quick: cases 1-3, 2 s)",
    )
    ap.add_argument(
        "--no-scenes",
        action="store_true",
        help="with --tpcap: skip the Pioneer scenes and car slots (bench_scenes.py)",
    )
    ap.add_argument("--tpcap-cases", default="1-20", help="with --tpcap (default: %(default)s)")
    ap.add_argument("--tpcap-time", type=float, default=10.0, help="with --tpcap: OMPL's limit [s]")
    ap.add_argument(
        "--first-hour",
        action="store_true",
        help="only the main command with and without outputs, against the imports "
        "(scripts/bench_first_hour.py)",
    )
    ap.add_argument("--suite", action="store_true", help="with --first-hour: the suite's CPU")
    ap.add_argument(
        "--trust",
        action="store_true",
        help="only the verdict's cost on the shipped plans: the integration estimate and the "
        "finer grid's check, and the refinement, as shares of the plan's time "
        "(scripts/bench_trust.py)",
    )
    args = ap.parse_args(argv)
    if args.trust:
        import bench_trust

        res = bench_trust.bench(2 if args.quick else args.repeats)
        bench_trust.print_section(res)
        out = "bench_trust.json" if args.out == "bench.json" else args.out
        Path(out).write_text(json.dumps({"machine": machine(), "trust": res}, indent=2))
        print(f"wrote {out}")
        return
    if args.first_hour:
        import bench_first_hour

        res = bench_first_hour.first_hour_section(7 if args.repeats == 5 else args.repeats,
                                                  args.suite)  # fmt: skip
        bench_first_hour.print_section(res)
        out = "bench_first_hour.json" if args.out == "bench.json" else args.out
        Path(out).write_text(json.dumps({"machine": machine(), "first_hour": res}, indent=2))
        print(f"wrote {out}")
        return
    if args.tpcap:
        res = tpcap_section(args.tpcap_cases if not args.quick else "1-3",
                            2.0 if args.quick else args.tpcap_time)  # fmt: skip
        out = {"machine": machine(), "tpcap": res}
        if not args.no_scenes:  # the untuned Pioneer scenes and the car's slots, with IPOPT
            out["scenes"] = scenes_section(args.quick)
        Path(args.out).write_text(json.dumps(out, indent=2))
        print(f"wrote {args.out}")
        return
    if args.worlds:
        res = bench_worlds(2 if args.quick else args.repeats, lambda m: print(m, file=sys.stderr))
        print(f"worlds: case5/case1 = {res['ratio_case5_over_case1']:.2f} per evaluation "
              f"(target <= 2: {'met' if res['met'] else 'NOT met'})")  # fmt: skip
        Path(args.out).write_text(json.dumps({"machine": machine(), "worlds": res}, indent=2))
        print(f"wrote {args.out}")
        return
    if args.constraints:  # issue 12: its own module, its own output
        import bench_constraints

        bench_constraints.main(["--out", args.out])
        return
    repeats = 2 if args.quick else args.repeats

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    result = {"machine": machine(), "date": time.strftime("%Y-%m-%d")}
    if args.only_cluster:
        result["cluster"] = bench_cluster(log)
        print(json.dumps(result["cluster"], indent=2))
        Path(args.out).write_text(json.dumps(result, indent=2))
        print(f"wrote {args.out}")
        return
    result["issue14"] = bench_issue14(repeats, log, not args.no_casadi, not args.no_startup)
    for case in (ball_case(), pioneer_case()):
        result[case["name"]] = bench_case(case, repeats, not args.no_casadi, log)
    if not args.no_scaling:
        result["scaling"] = bench_scaling(repeats, log, args.quick)
    if not args.no_batch:
        result["batch"] = bench_batch(log)
    if not args.no_cluster:
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            log("[cluster] skipped: dask.distributed is not installed (pip install '.[dask]')")
        else:
            result["cluster"] = bench_cluster(log)
    print(f"machine: {result['machine']['cpu']}, {result['machine']['cores']} cores")
    for name in ("ball", "pioneer"):
        print_table(name, result[name])
    print_issue14(result["issue14"])
    if "scaling" in result:
        sc = result["scaling"]
        print(f"\nscaling: time ~ steps^{sc['steps_exponent']:.2f}, ~ s^{sc['s_exponent']:.2f}")
    if "batch" in result:
        b = result["batch"]
        print(
            f"batch: {b['workers_1']['cases_per_s']:.2f} cases/s (1 worker), "
            f"{b['workers_2']['cases_per_s']:.2f} cases/s (2 workers), "
            f"{b['speedup_2_over_1']:.2f}x"
        )
    if "cluster" in result:
        for workers in (1, 2):
            c = result["cluster"][f"workers_{workers}"]
            print(
                f"cluster, plots off, {workers} worker(s): local pool "
                f"{c['local']['cases_per_s']:.2f} cases/s, Dask "
                f"{c['cluster_cold']['cases_per_s']:.2f} (fresh workers), "
                f"{c['cluster_warm']['cases_per_s']:.2f} (warm workers)"
            )
    Path(args.out).write_text(json.dumps(result, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
