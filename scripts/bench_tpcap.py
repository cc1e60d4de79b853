#!/usr/bin/env python
r"""The TPCAP parking cases: nhplan (``task.seed: auto``) against OMPL's RRTConnect and BIT*.

What it measures, in ONE run, on the same cases (``tests/data/tpcap/``, scripts/tpcap.py) and
the same exact vehicle rectangle (4.689 m x 1.942 m, from 0.929 m behind the rear axle):

* OMPL RRTConnect: ``ReedsSheppStateSpace`` with turning radius ``L / tan(0.75)`` (3.006 m), a
  shapely validity checker of the rectangle against the case's polygons (an ``STRtree``),
  bounds the obstacles and both poses padded by 5 m, a state validity resolution of
  ``RESOLUTION_M`` (8.7 mm of Reeds-Shepp distance, i.e. of rear-axle travel, so that no corner
  moves more than the check's 2 cm between validity checks; as a fraction of the space's
  extent about 0.02 % here, far finer than 0.5 %), ``--time`` s (10), then ``simplifySolution``.
  Start and goal yaw wrapped to ``[-pi, pi]`` (OMPL's SE2 bounds).
* OMPL BIT* with a path-length objective, the same space and checker, for the whole ``--time``
  (an anytime planner: its time is the limit).
* nhplan: ``run_yaml(case, urdf, seed="auto", caps=True, horizon="auto")`` in-process with the
  outputs off; success = converged, constraints satisfied AND the independent check passing.
* The independent check (:func:`check_controls`, no nhplan solver code): the kinematic bicycle
  ``x' = v cos th, y' = v sin th, th' = v tan(delta) / L, delta' = w`` re-integrated from ``q0``
  (scipy ``solve_ivp``, RK45, rtol 1e-9) with ``u(t)`` rebuilt from the record's ``lambda`` in
  the orthonormal trigonometric basis, coefficients per input in the order of
  nhplan/endogenous/basis.py: ``[1/sqrt(T), sqrt(2/T) sin(w t), sqrt(2/T) cos(w t), sin(2 w t),
  ...]`` (sine before cosine); the end pose within 1e-3 of the goal (angle modulo 2 pi), the
  rectangle clear of every polygon (shapely ``intersects``: touching fails) at poses no more
  than 2 cm apart in the travel of any corner of the car, ``|delta| <= 0.75``, ``|v| <= 2.5``,
  ``|delta'| <= 0.5`` (each + 1e-6). OMPL's paths get the same collision test on the path
  interpolated as finely, and the end-pose test; cusps are sign changes of the driving
  direction along the interpolated path (:func:`count_cusps`).

Everything is computed relative to an offset near the start (the start rounded to km), for
cases 13-15 at ~5e9 m. OMPL's RNG is seeded (``--seed``, ``ompl.util.RNG.setSeed``) once
before the first planner, so a whole run repeats.

Usage::

    python scripts/bench_tpcap.py [--cases 1-20] [--time 10] [--out bench_tpcap.json]

A table on standard output, progress on standard error, every row in the JSON. Importable:
``World``, ``count_cusps``, ``check_controls``, ``check_poses``, ``ompl_plan``,
``nhplan_plan``, ``bench``, ``summarize``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
from scipy.integrate import solve_ivp
from shapely.strtree import STRtree

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT))

import tpcap  # noqa: E402

VEHICLE = tpcap.VEHICLE
TURNING_RADIUS = VEHICLE.wheelbase / math.tan(VEHICLE.max_steering)  # 3.0056 m
SPACING_M = 0.02  #: the check's largest travel of any corner of the car between poses [m]
PAD_M = 5.0
TOL_POSE = 1e-3
TOL_LIMIT = 1e-6
#: the anchors with the shapely checker (``rrtconnect``, ``bitstar``) and RRTConnect with
#: nhplan's compiled one (``rrtconnect_c``), then nhplan. ``bitstar_c`` can be asked for by
#: ``--methods``; it is not a default because with the fast checker BIT* did not return from
#: TPCAP case 20 within 9 minutes of its 10 s limit (OMPL 2.0.1, seed 1)
METHODS = ("rrtconnect", "bitstar", "rrtconnect_c", "nhplan")


# -- the world ----------------------------------------------------------------------------------
def case_origin(case) -> np.ndarray:
    """The offset everything is computed from: the start rounded to km."""
    return np.round(np.asarray(case.start[:2], dtype=float) / 1000.0) * 1000.0


def rectangles(poses, vehicle=VEHICLE) -> np.ndarray:
    """The vehicle rectangles at rear-axle poses ``(N, 3)``: ``(N, 4, 2)`` corners."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    local = tpcap.vehicle_rectangle((0.0, 0.0, 0.0), vehicle)  # (4, 2)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    x = poses[:, None, 0] + c[:, None] * local[None, :, 0] - s[:, None] * local[None, :, 1]
    y = poses[:, None, 1] + s[:, None] * local[None, :, 0] + c[:, None] * local[None, :, 1]
    return np.stack([x, y], axis=-1)


def corner_factor(vehicle=VEHICLE) -> float:
    """The largest travel of a corner per metre of rear-axle travel: ``1 + kappa_max r``, ``r``
    the farthest corner's distance from the axle midpoint, ``kappa_max = tan(0.75) / L``."""
    r = float(np.hypot(*tpcap.vehicle_rectangle((0, 0, 0), vehicle).T).max())
    return 1.0 + math.tan(vehicle.max_steering) / vehicle.wheelbase * r


#: OMPL's validity checking step [m of Reeds-Shepp distance = rear-axle travel]: the check's
#: spacing, 2 cm of any corner's travel (8.7 mm of the axle's); 5 cm let a graze through (case 13)
RESOLUTION_M = SPACING_M / corner_factor()


class World:
    """A case's polygons in the frame at ``origin`` and the exact rectangle's collision test."""

    def __init__(self, polygons, origin=(0.0, 0.0), vehicle=VEHICLE):
        self.origin = np.asarray(origin, dtype=float)
        self.vehicle = vehicle
        self.polygons = [np.asarray(p, dtype=float) - self.origin for p in polygons]
        self.shapes = [shapely.Polygon(p) for p in self.polygons]
        self.tree = STRtree(self.shapes)

    @classmethod
    def of(cls, case) -> World:
        return cls(case.polygons(), case_origin(case), case.vehicle)

    def local(self, pose) -> np.ndarray:
        """A user-frame pose ``(x, y, yaw)`` in this frame."""
        return np.array([pose[0] - self.origin[0], pose[1] - self.origin[1], pose[2]])

    def collides(self, poses) -> np.ndarray:
        """For each local pose ``(N, 3)``: does its rectangle intersect (or touch) a polygon."""
        geoms = shapely.polygons(rectangles(poses, self.vehicle))
        hits = self.tree.query(geoms, predicate="intersects")
        out = np.zeros(len(geoms), dtype=bool)
        out[hits[0]] = True
        return out

    def free(self, x: float, y: float, yaw: float) -> bool:
        """One pose: the rectangle clear of every polygon (OMPL's validity checker)."""
        geom = shapely.Polygon(tpcap.vehicle_rectangle((x, y, yaw), self.vehicle))
        return len(self.tree.query(geom, predicate="intersects")) == 0

    def compiled_free(self):
        """``free`` by nhplan's compiled separating-axis test (the same exact rectangle and
        polygons, touching counts as a collision): the anchor without the cost of a Python
        geometry library per state. Its paths get the same shapely check as the others."""
        from nhplan.constraints import Footprint, Polygon
        from nhplan.routes.search import Checker

        rect = Footprint([tpcap.vehicle_rectangle((0.0, 0.0, 0.0), self.vehicle)])
        return Checker([Polygon(p) for p in self.polygons], rect, pad=0.0).clear

    def bounds(self, poses, pad=PAD_M) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the obstacles and ``poses`` (local), padded."""
        pts = np.vstack([*self.polygons, np.asarray(poses, dtype=float)[:, :2]])
        return pts.min(axis=0) - pad, pts.max(axis=0) + pad


# -- cusps and the checks -----------------------------------------------------------------------
def count_cusps(poses, eps: float = 1e-7) -> int:
    """Sign changes of the driving direction along a path of poses ``(N, 3)``: the sign of each
    step's displacement along the mean heading of its two ends (steps shorter than ``eps`` m
    along it are skipped)."""
    p = np.asarray(poses, dtype=float)
    if len(p) < 3:
        return 0
    d = np.diff(p[:, :2], axis=0)
    th = p[:-1, 2] + 0.5 * np.diff(p[:, 2])
    along = d[:, 0] * np.cos(th) + d[:, 1] * np.sin(th)
    signs = np.sign(along[np.abs(along) > eps])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def angle_error(a: float, b: float) -> float:
    """``|a - b|`` modulo ``2 pi``, in ``[0, pi]``."""
    return abs(math.remainder(a - b, 2.0 * math.pi))


def check_poses(world: World, poses, goal_local) -> dict:
    """The geometric part of the check on poses (local frame) no more than 2 cm of any
    corner's travel apart (the caller's job; the largest step is reported): collisions, the
    end pose against ``goal_local``, path length (rear axle) and cusps."""
    poses = np.asarray(poses, dtype=float)
    hit = world.collides(poses)
    steps = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    end = poses[-1]
    pos_err = float(math.hypot(end[0] - goal_local[0], end[1] - goal_local[1]))
    yaw_err = angle_error(float(end[2]), float(goal_local[2]))
    return {
        "collision_free": bool(not hit.any()),
        "colliding_poses": int(hit.sum()),
        "poses": int(len(poses)),
        "max_step_m": float(steps.max()) if len(steps) else 0.0,
        "end_position_error_m": pos_err,
        "end_yaw_error_rad": yaw_err,
        "end_ok": bool(pos_err <= TOL_POSE and yaw_err <= TOL_POSE),
        "path_length_m": float(steps.sum()),
        "cusps": count_cusps(poses),
    }


def trig_controls(lam, horizon: float, m: int = 2):
    """``u(t)`` ``(len(t), m)`` from coefficients ``lam`` in the orthonormal trigonometric
    basis, per input ``[1/sqrt(T), sqrt(2/T) sin(k w t), sqrt(2/T) cos(k w t), k = 1..H]``
    (the order of nhplan/endogenous/basis.py, checked in tests/test_bench_tpcap.py)."""
    lam = np.asarray(lam, dtype=float).reshape(m, -1)
    H = (lam.shape[1] - 1) // 2
    T = float(horizon)
    w = 2.0 * math.pi / T * np.arange(1, H + 1)

    def u(t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        P = np.empty((len(t), 2 * H + 1))
        P[:, 0] = 1.0 / math.sqrt(T)
        P[:, 1::2] = math.sqrt(2.0 / T) * np.sin(np.outer(t, w))
        P[:, 2::2] = math.sqrt(2.0 / T) * np.cos(np.outer(t, w))
        return P @ lam.T

    return u


def sampled_controls(t, u):
    """``u(t)`` linear between the samples ``t`` ``(N,)``, ``u`` ``(N, m)``."""
    t, u = np.asarray(t, dtype=float), np.asarray(u, dtype=float)
    return lambda s: np.stack(
        [np.interp(np.atleast_1d(s), t, u[:, j]) for j in range(u.shape[1])], axis=1
    )


def check_controls(world: World, q0, goal, controls, horizon: float, vehicle=VEHICLE) -> dict:
    """The independent check of a plan given as controls ``controls(t) -> (len(t), 2)`` = (v,
    delta') on ``[0, horizon]`` from ``q0 = (x, y, th, delta)`` (user frame) to ``goal = (x, y,
    th)``: re-integrated kinematic bicycle, then :func:`check_poses` and the limits."""
    L = vehicle.wheelbase
    T = float(horizon)
    q0 = np.array([*world.local(q0[:3]), q0[3]], dtype=float)

    def f(_t, q):
        v, w = controls(_t)[0]
        return [v * math.cos(q[2]), v * math.sin(q[2]), v * math.tan(q[3]) / L, w]

    sol = solve_ivp(f, (0.0, T), q0, method="RK45", rtol=1e-9, atol=1e-9, dense_output=True,
                    max_step=T / 200.0)  # fmt: skip
    probe = np.linspace(0.0, T, 4001)
    vmax = float(np.abs(controls(probe)[:, 0]).max())
    n = max(2, int(math.ceil(vmax * T * corner_factor(vehicle) / SPACING_M * 1.05)) + 1)
    t = np.linspace(0.0, T, max(n, 4001))
    q = sol.sol(t).T
    q[-1] = sol.y[:, -1]
    u = controls(t)
    out = check_poses(world, q[:, :3], world.local(goal))
    out["max_step_m"] *= corner_factor(vehicle)  # reported as the corners' bound
    out["max_steering"] = float(np.abs(q[:, 3]).max())
    out["max_speed"] = float(np.abs(u[:, 0]).max())
    out["max_steering_rate"] = float(np.abs(u[:, 1]).max())
    out["limits_ok"] = bool(
        out["max_steering"] <= vehicle.max_steering + TOL_LIMIT
        and out["max_speed"] <= vehicle.max_speed + TOL_LIMIT
        and out["max_steering_rate"] <= vehicle.max_steering_rate + TOL_LIMIT
    )
    out["integrator_ok"] = bool(sol.success)
    out["ok"] = bool(sol.success and out["collision_free"] and out["end_ok"] and out["limits_ok"])
    return out


# -- OMPL ---------------------------------------------------------------------------------------
def _ompl():
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as exc:  # pragma: no cover - the venv has it
        msg = f"bench_tpcap.py: needs OMPL's Python bindings (pip install ompl): {exc}"
        raise SystemExit(msg) from None
    ou.setLogLevel(ou.LOG_WARN)
    return ob, og, ou


def seed_ompl(seed: int) -> bool:
    """``ompl.util.RNG.setSeed(seed)`` (before the first planner); False if unavailable."""
    _, _, ou = _ompl()
    if hasattr(ou, "RNG") and hasattr(ou.RNG, "setSeed"):
        ou.RNG.setSeed(int(seed))
        return True
    return False


def _state(space, pose):
    s = space.allocState()
    s.setX(float(pose[0]))
    s.setY(float(pose[1]))
    s.setYaw(float(pose[2]))
    return s


def _path_poses(space, path, spacing: float) -> np.ndarray:
    """The geometric path interpolated so that no step moves a corner more than ``spacing``."""
    count = int(math.ceil(path.length() * corner_factor() / spacing * 1.2)) + path.getStateCount()
    path.interpolate(count)
    states = [path.getState(i) for i in range(path.getStateCount())]
    return np.array([[s.getX(), s.getY(), s.getYaw()] for s in states])


def ompl_plan(case, planner: str = "rrtconnect", time_s: float = 10.0) -> dict:
    """One OMPL plan of ``case`` (``planner`` ``rrtconnect`` or ``bitstar``; with ``_c`` the
    validity checker is the compiled one, :meth:`World.compiled_free`) and its check."""
    ob, og, _ = _ompl()
    method = planner
    fast = planner.endswith("_c")
    planner = planner.removesuffix("_c")
    world = World.of(case)
    free = world.compiled_free() if fast else world.free
    start, goal = world.local(case.start), world.local(case.goal)
    for pose in (start, goal):  # OMPL's SE2 yaw is in [-pi, pi] (cases 10-12, 20 are not)
        pose[2] = math.remainder(pose[2], 2.0 * math.pi)
    space = ob.ReedsSheppStateSpace(TURNING_RADIUS)
    lo, hi = world.bounds(np.array([start, goal]))
    bounds = ob.RealVectorBounds(2)
    for i in range(2):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: free(s.getX(), s.getY(), s.getYaw()))
    si = ss.getSpaceInformation()
    fraction = RESOLUTION_M / space.getMaximumExtent()
    si.setStateValidityCheckingResolution(fraction)
    ss.setStartAndGoalStates(_state(space, start), _state(space, goal))
    if planner == "bitstar":
        ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        ss.setPlanner(og.BITstar(si))
    else:
        ss.setPlanner(og.RRTConnect(si))
    t0 = time.perf_counter()
    status = ss.solve(float(time_s))
    found = bool(status) and ss.haveExactSolutionPath()
    if found and planner == "rrtconnect":
        ss.simplifySolution()
    wall = time.perf_counter() - t0
    row = {"method": method, "found": found, "time_s": wall, "status": str(status),
           "resolution_fraction": fraction, "resolution_m": RESOLUTION_M,
           "space_extent_m": float(space.getMaximumExtent())}  # fmt: skip
    if not found:
        return {**row, "success": False}
    path = ss.getSolutionPath()
    row["ompl_length_m"] = float(path.length())
    chk = check_poses(world, _path_poses(space, path, SPACING_M), goal)
    chk["max_step_m"] *= corner_factor()
    row.update(path_length_m=row["ompl_length_m"], cusps=chk["cusps"], check=chk)
    row["success"] = bool(chk["collision_free"] and chk["end_ok"])
    return row


# -- nhplan -------------------------------------------------------------------------------------
def nhplan_config(case, seed="auto", harmonics=None):
    """The run mapping of ``case`` for the benchmark (outputs off)."""
    run = tpcap.run_yaml(case, str(tpcap.CAR_URDF), seed=seed, caps=True, horizon="auto",
                         harmonics=harmonics)  # fmt: skip
    run["output"] = {"plots": False, "animation": False, "csv": False, "mcap": False}
    return run


def nhplan_plan(case, seed="auto", harmonics=None) -> dict:
    """The nhplan run of ``case`` in-process and the independent check of its plan."""
    from nhplan.config.schema import parse_run
    from nhplan.exceptions import ConfigError, NhplanError
    from nhplan.run import execute_run

    row = {"method": "nhplan", "found": False, "success": False}
    run = nhplan_config(case, seed, harmonics)
    try:
        config = parse_run(run, f"<bench_tpcap {case.name}>", ROOT)
    except ConfigError as exc:
        if "seed" in str(exc):
            return {**row, "time_s": None, "note": "nhplan has no task.seed yet", "error": str(exc)}
        raise
    t0 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory() as out:
            outcome = execute_run(config, out)[0]
    except NhplanError as exc:
        return {**row, "time_s": time.perf_counter() - t0, "note": f"error: {exc}"}
    row["time_s"] = time.perf_counter() - t0
    rec = outcome.record
    cons = rec.get("constraints") or {}
    row.update(
        converged=bool(rec.get("converged")),
        error=rec.get("error"),
        constraints_satisfied=bool(cons.get("satisfied")),
        min_clearance=cons.get("min_clearance"),
        seed=rec.get("seed"),
        record_path_length_m=rec.get("path_length_m"),
        record_cusps=rec.get("cusps"),
    )
    row["found"] = row["converged"] and row["constraints_satisfied"]
    T = float(rec.get("horizon", outcome.result.trajectory.t[-1]))
    traj = outcome.result.trajectory
    controls = trig_controls(rec["lambda"], T)
    row["lambda_vs_trajectory_u"] = float(np.abs(controls(traj.t) - np.asarray(traj.u)).max())
    u_nodes = np.abs(np.asarray(traj.u, dtype=float))  # the solver's nodes, for comparison
    row["nodes"] = {"count": int(len(traj.t)), "max_speed": float(u_nodes[:, 0].max()),
                    "max_steering_rate": float(u_nodes[:, 1].max()),
                    "max_steering": float(np.abs(np.asarray(traj.q)[:, 3]).max())}  # fmt: skip
    chk = check_controls(World.of(case), [*case.start, 0.0], run["task"]["goal"], controls, T)
    row.update(path_length_m=chk["path_length_m"], cusps=chk["cusps"], check=chk)
    row["success"] = bool(row["found"] and chk["ok"])
    return row


# -- the benchmark ------------------------------------------------------------------------------
def parse_cases(text: str) -> list[int]:
    """``"1-20"``, ``"1,3,5-7"`` -> case numbers."""
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out.extend(range(int(a), int(b or a) + 1))
    return out


def bench(cases, time_s=10.0, log=None, methods=METHODS) -> list[dict]:
    """Every method on every case number: one row per case, ``row[method]`` its result."""
    log = log or (lambda m: None)
    rows = []
    for n in cases:
        case = tpcap.load_case(tpcap.CASES / f"Case{n}.csv")
        row = {"case": case.name}
        for method in methods:
            if method == "nhplan":
                # the seed's planner gets the anchors' time limit
                r = nhplan_plan(case, seed={"planner": "rrtconnect", "time_limit_s": time_s})
            else:
                r = ompl_plan(case, method, time_s)
            row[method] = r
            t = "-" if r.get("time_s") is None else f"{r['time_s']:.2f} s"
            log(f"[tpcap] {case.name} {method}: {'ok' if r['success'] else 'FAIL'} {t} "
                f"{r.get('note', '')}")  # fmt: skip
        rows.append(row)
    return rows


def _median(xs):
    xs = [x for x in xs if x is not None]
    return float(np.median(xs)) if xs else None


def summarize(rows, methods=METHODS) -> dict:
    """Success counts, median wall times (of every attempt, a failure at its time limit, and of
    the solved cases; nhplan / RRTConnect of the former), median length and cusps over the
    cases every method with a success solved."""
    out = {"cases": len(rows), "methods": {}}
    for m in methods:
        out["methods"][m] = {
            "success": sum(bool(r[m]["success"]) for r in rows if m in r),
            "median_time_s": _median([r[m].get("time_s") for r in rows if m in r]),
            "median_time_s_solved": _median(
                [r[m].get("time_s") for r in rows if m in r and r[m]["success"]]
            ),
        }
    solving = [m for m in methods if out["methods"][m]["success"]]
    common = [r for r in rows if solving and all(r[m]["success"] for m in solving)]
    out["common"] = {"methods": solving, "cases": [r["case"] for r in common]}
    for m in solving:
        out["methods"][m]["median_length_m_common"] = _median(
            [r[m]["path_length_m"] for r in common]
        )
        out["methods"][m]["median_cusps_common"] = _median([r[m]["cusps"] for r in common])
    a = out["methods"].get("nhplan", {}).get("median_time_s")
    b = out["methods"].get("rrtconnect", {}).get("median_time_s")
    out["time_ratio_nhplan_over_rrtconnect"] = a / b if a is not None and b else None
    out["pairs"] = {m: _pair(rows, m) for m in methods if m != "nhplan" and "nhplan" in methods}
    return out


def _pair(rows, anchor: str) -> dict:
    """nhplan against one anchor on the cases both solved: medians of length, cusps and wall
    time (and the ratio of the medians of every attempt's time)."""
    both = [r for r in rows if anchor in r and "nhplan" in r and r[anchor]["success"]
            and r["nhplan"]["success"]]  # fmt: skip
    out = {"cases": len(both)}
    for who in ("nhplan", anchor):
        key = "nhplan" if who == "nhplan" else "anchor"
        out[f"{key}_length_m"] = _median([r[who]["path_length_m"] for r in both])
        out[f"{key}_cusps"] = _median([r[who]["cusps"] for r in both])
        out[f"{key}_time_s"] = _median([r[who]["time_s"] for r in both])
    a = _median([r["nhplan"].get("time_s") for r in rows if "nhplan" in r])
    b = _median([r[anchor].get("time_s") for r in rows if anchor in r])
    out["time_ratio_all_attempts"] = a / b if a is not None and b else None
    return out


def _cell(r) -> str:
    if r.get("time_s") is None:
        return f"{r.get('note', '-')[:28]:28s}"
    ok = "ok  " if r["success"] else ("FAIL" if not r.get("found") else "CHK!")
    length = "-" if r.get("path_length_m") is None else f"{r['path_length_m']:6.1f}"
    cusps = "-" if r.get("cusps") is None else f"{r['cusps']:2d}"
    return f"{ok} {r['time_s']:6.2f}s {length:>6}m {cusps:>2}c"


def print_table(rows, summary, methods=METHODS, file=None) -> None:
    """The table (success, time, length, cusps per method) and the medians."""
    file = file or sys.stdout
    print(f"{'case':7} " + " ".join(f"{m:28s}" for m in methods), file=file)
    for r in rows:
        print(f"{r['case']:7} " + " ".join(_cell(r[m]) for m in methods if m in r), file=file)
    for m in methods:
        s = summary["methods"][m]
        t = "-" if s["median_time_s"] is None else f"{s['median_time_s']:.2f} s"
        extra = ""
        if "median_length_m_common" in s:
            extra = (f", common cases: median length {s['median_length_m_common']:.2f} m, "
                     f"median cusps {s['median_cusps_common']:.1f}")  # fmt: skip
        print(f"{m}: {s['success']}/{summary['cases']} solved, median time {t}{extra}", file=file)
    for m, pr in summary.get("pairs", {}).items():
        if pr["cases"]:
            print(
                f"nhplan vs {m} on the {pr['cases']} cases both solved: median length "
                f"{pr['nhplan_length_m']:.2f} vs {pr['anchor_length_m']:.2f} m, cusps "
                f"{pr['nhplan_cusps']:.1f} vs {pr['anchor_cusps']:.1f}, time "
                f"{pr['nhplan_time_s']:.2f} vs {pr['anchor_time_s']:.2f} s; median time of "
                f"every attempt, ratio {pr['time_ratio_all_attempts']:.2f}",
                file=file,
            )
    ratio = summary["time_ratio_nhplan_over_rrtconnect"]
    print(f"common cases ({', '.join(summary['common']['methods'])}): "
          f"{len(summary['common']['cases'])}; nhplan / RRTConnect median time: "
          f"{'-' if ratio is None else f'{ratio:.2f}'}", file=file)  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", default="1-20", help="case numbers (default: %(default)s)")
    ap.add_argument("--time", type=float, default=10.0, help="OMPL time limit [s] per plan")
    ap.add_argument("--seed", type=int, default=1, help="OMPL's RNG seed")
    ap.add_argument("--methods", default=",".join(METHODS), help="default: %(default)s")
    ap.add_argument("--out", default="bench_tpcap.json")
    args = ap.parse_args(argv)
    methods = tuple(m for m in args.methods.split(",") if m)
    seeded = seed_ompl(args.seed)
    rows = bench(parse_cases(args.cases), args.time, lambda m: print(m, file=sys.stderr,
                 flush=True), methods)  # fmt: skip
    summary = summarize(rows, methods)
    print_table(rows, summary, methods)
    settings = {"time_s": args.time, "seed": args.seed, "seeded": seeded,
                "turning_radius_m": TURNING_RADIUS, "resolution_m": RESOLUTION_M,
                "check_spacing_m": SPACING_M, "pad_m": PAD_M}  # fmt: skip
    Path(args.out).write_text(json.dumps({"settings": settings, "summary": summary,
                                          "rows": rows}, indent=2))  # fmt: skip
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
