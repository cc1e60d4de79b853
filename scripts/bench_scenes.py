#!/usr/bin/env python
r"""Global routes (issue 22): random Pioneer disc/box scenes nobody tuned to, and the car's
parallel-parking slots, each solved from run dicts in-process and judged by an independent
dense check. Run ``python scripts/bench_scenes.py [--pioneer 20] [--boxes 10] [--slots]
[--no-seed] [--no-ipopt] [--out bench_scenes.json]`` from the repository root; a table on
stdout, progress on stderr, every row in the JSON.

Scenes (generator seed :data:`SEED` = 2026, fixed before any result was seen):

* Pioneer (``urdf/pioneer2dx.urdf``, differential drive), from ``(0, 0, 0)`` to
  ``(x_g, y_g, 0)``, ``x_g`` in ``[2.5, 4]``, ``y_g`` in ``[-0.3, 0.3]``; obstacles centred
  within +-0.3 m of the straight line (perpendicular offset), between 25 % and 75 % of the way:
  1-3 discs of radius ``[0.2, 0.5]`` (disc scenes) or 1-2 boxes of sides ``[0.3, 0.8]`` and a
  random yaw (box scenes). The footprint is ``robot.footprint: auto`` (the URDF's convex
  pieces); start and goal footprints keep the clearance 0.05 m from every obstacle (a scene
  that does not is drawn again). T = 8 s, 100 RK4 steps, H = 2, ``lambda0`` the straight line
  of ``bench_constraints`` (``lambda0[0] = x_g / sqrt(T)``).
* Car (``urdf/car.urdf``): parallel parking from ``(0, 0, 0, 0)`` to ``(0, 0.5, 0)`` between
  two parked cars (boxes of ``configs/car_parallel_park_limited.yaml``: 0.9 x 0.36 m at
  ``y = 0.55``) whose gap is the slot length (3.2, 2.7, 2.2, 2.0, 1.85, 1.7 m), centred on the
  parked car's footprint; clearance 0.02, T = 8 s, H = 3, 200 steps and ``lambda0`` of that
  config. Steering: the URDF's limits are +-0.7 rad on each front wheel; the runs use a copy
  of the URDF whose two steering joints are limited to +-``atan2(L sin 0.5, L cos 0.5 - y
  sin 0.5)`` (the inner wheel's Ackermann angle at ``delta = 0.5``), which is exactly
  ``|delta| <= 0.5`` on the bicycle's steering angle.

Solvers: (a) DC with nhplan's defaults (``task`` gives only kind, goal and constraints),
(b) DC with ``task.seed: auto`` (no ``lambda0``, no harmonics: the feature picks them; until
nhplan has the key, its rows say "no task.seed yet"), (c) CasADi + IPOPT from the same
``lambda0`` (``bench_constraints.ipopt_problem``, single shooting on nhplan's grid, the discs
of :func:`covering_discs`: a cover of the footprint polygons' bounding rectangle, as the
anchor's own ``footprint_from_system`` leaves the wheels out), disc scenes only: its builder
cannot express boxes.

Success of a run: converged, constraints satisfied (result.json) AND the independent check
(:func:`dense_check`): the controls ``u(t) = P(t) lambda`` re-integrated with scipy's DOP853
(rtol 1e-10) from ``q0``, the footprint polygons placed at samples no more than 1 cm of
footprint travel apart and measured against the obstacles with shapely (least distance >=
clearance - 1 mm), the end pose within 1e-3 of the goal (and for the car ``|delta| <= 0.5 +
1e-6``). IPOPT's row: ``ipopt_ok`` on its nodes (the anchor's criterion) and ``ipopt_dense_ok``
by the same independent check. Times: wall time of ``execute_run`` (kernels compiled by a
warm-up run first) and of IPOPT's solve.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import shapely
from scipy.integrate import solve_ivp
from shapely import affinity
from shapely.geometry import Point, Polygon

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_constraints import ROOT, _load, ipopt_problem  # noqa: E402

import nhplan  # noqa: E402
from nhplan.constraints.footprint import cover_rectangle, footprint_polygons  # noqa: E402
from nhplan.exceptions import ConfigError, NhplanError  # noqa: E402

SEED = 2026
T, STEPS, H = 8.0, 100, 2
CLEARANCE = 0.05
PIONEER = ROOT / "urdf" / "pioneer2dx.urdf"
CAR = ROOT / "urdf" / "car.urdf"
SLOTS = (3.2, 2.7, 2.2, 2.0, 1.85, 1.7)
DELTA_MAX = 0.5
CAR_CLEARANCE = 0.02
CAR_GOAL = (0.0, 0.5, 0.0)
CAR_LAMBDA0 = [0.1, 0, 0, 0, 0, 0, 0, 0, 0, 0.1, 0, 0, 0, 0]
PARKED = dict(size=(0.9, 0.36), y=0.55)  # the parked cars of car_parallel_park_limited.yaml
#: the independent check's tolerances: end pose, distance [m], sample spacing [m]
POSE_TOL, DIST_TOL, SPACING = 1e-3, 1e-3, 0.01
NO_SEED = "no task.seed yet"


# -- geometry ------------------------------------------------------------------------------


def obstacle_shape(ob: dict):
    """The shapely geometry of a ``world.obstacles`` entry (disc or box)."""
    if ob["kind"] == "disc":
        return Point(ob["center"]).buffer(ob["radius"], quad_segs=64)
    a, b = ob["size"][0] / 2.0, ob["size"][1] / 2.0
    box = Polygon([(-a, -b), (a, -b), (a, b), (-a, b)])
    box = affinity.rotate(box, ob.get("yaw", 0.0), origin=(0, 0), use_radians=True)
    return affinity.translate(box, *ob["center"])


def placed(pieces, q) -> list:
    """The footprint's convex pieces (base frame, ``(k, 2)`` each) placed at pose ``q``."""
    c, s = math.cos(q[2]), math.sin(q[2])
    R = np.array([[c, s], [-s, c]])
    return [Polygon(P @ R + np.asarray(q[:2], dtype=float)) for P in pieces]


def pose_distance(pieces, q, shapes) -> float:
    """Least distance of the footprint at ``q`` from the obstacles (0 when overlapping)."""
    fp = shapely.union_all(placed(pieces, q))
    return min((float(fp.distance(sh)) for sh in shapes), default=math.inf)


# -- scenes --------------------------------------------------------------------------------


def _obstacle(rng, kind: str, goal) -> dict:
    d = float(np.hypot(goal[0], goal[1]))
    along, across = np.array(goal[:2]) / d, np.array([-goal[1], goal[0]]) / d
    c = rng.uniform(0.25, 0.75) * d * along + rng.uniform(-0.3, 0.3) * across
    center = [float(c[0]), float(c[1])]
    if kind == "disc":
        return dict(kind="disc", center=center, radius=float(rng.uniform(0.2, 0.5)))
    size = [float(rng.uniform(0.3, 0.8)), float(rng.uniform(0.3, 0.8))]
    return dict(kind="box", center=center, size=size, yaw=float(rng.uniform(0.0, np.pi)))


def pioneer_scenes(n_discs=20, n_boxes=10, seed=SEED, pieces=None) -> list[dict]:
    """Seeded scenes ``{"kind", "goal", "obstacles"}`` (module doc): ``n_discs`` disc scenes
    then ``n_boxes`` box scenes; a draw whose start or goal footprint is within the clearance
    of an obstacle is drawn again (the same seed gives the same scenes)."""
    if pieces is None:
        pieces = footprint_polygons(_load("urdf/pioneer2dx.urdf", "differential_drive"))[0]
    rng = np.random.default_rng(seed)
    scenes = []
    for kind, count, most in (("disc", n_discs, 3), ("box", n_boxes, 2)):
        done = 0
        while done < count:
            goal = [float(rng.uniform(2.5, 4.0)), float(rng.uniform(-0.3, 0.3)), 0.0]
            obs = [_obstacle(rng, kind, goal) for _ in range(rng.integers(1, most + 1))]
            shapes = [obstacle_shape(o) for o in obs]
            ends = min(pose_distance(pieces, q, shapes) for q in ([0, 0, 0], goal))
            if ends >= CLEARANCE:
                scenes.append(dict(kind=kind, goal=goal, obstacles=obs))
                done += 1
    return scenes


def slot_obstacles(slot: float, pieces) -> list[dict]:
    """The two parked cars of a slot of length ``slot``: their gap centred on the parked
    footprint at :data:`CAR_GOAL`."""
    V = np.vstack(pieces)
    mid = CAR_GOAL[0] + 0.5 * (V[:, 0].min() + V[:, 0].max())
    half = 0.5 * slot + 0.5 * PARKED["size"][0]
    return [dict(kind="box", center=[mid + sg * half, PARKED["y"]], size=list(PARKED["size"]),
                 yaw=0.0) for sg in (1.0, -1.0)]  # fmt: skip


def limited_car_urdf(folder: Path, delta_max: float = DELTA_MAX) -> tuple[Path, float]:
    """A copy of ``urdf/car.urdf`` whose steering joints are limited so that ``|delta| <=
    delta_max`` exactly (module doc); returns its path and the wheel limit [rad]."""
    car = _load("urdf/car.urdf", "car")
    L = car.wheelbase
    y = max(abs(sw.y) for sw in car.steered)
    a = math.atan2(L * math.sin(delta_max), L * math.cos(delta_max) - y * math.sin(delta_max))
    text = CAR.read_text().replace('lower="-0.7" upper="0.7"', f'lower="{-a!r}" upper="{a!r}"')
    if text.count(f'upper="{a!r}"') != 2:
        raise RuntimeError("urdf/car.urdf: expected two steering joints limited to +-0.7")
    path = Path(folder) / "car_delta05.urdf"
    path.write_text(text)
    return path, a


# -- the independent check -----------------------------------------------------------------


def _controls(lam, m: int, horizon: float, t_nodes=None, u_nodes=None):
    """``u(t)`` of the trigonometric basis with coefficients ``lam`` (``m`` inputs), checked
    against the trajectory's controls at its nodes when given; a cubic spline of those
    controls when the coefficients do not reproduce them (another basis)."""
    lam = np.asarray(lam, dtype=float)
    harm = (lam.size // m - 1) // 2
    if lam.size == m * (2 * harm + 1):
        basis = nhplan.TrigonometricBasis(harm)
        Lm = lam.reshape(m, -1)

        def u(t):
            return basis.evaluate(np.atleast_1d(t), horizon) @ Lm.T

        if u_nodes is None or np.allclose(u(t_nodes), u_nodes, atol=1e-8, rtol=1e-6):
            return u, "basis"
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(t_nodes, u_nodes, axis=0)
    return (lambda t: spline(np.atleast_1d(t))), "spline"


def _rhs(kind: str, u, wheelbase: float):
    def f(t, q):
        v, w = u(t)[0]
        rate = math.tan(q[3]) / wheelbase * v if kind == "car" else w
        dq = [math.cos(q[2]) * v, math.sin(q[2]) * v, rate]
        return dq + [w] if kind == "car" else dq

    return f


def dense_check(kind, q0, goal, lam, horizon, pieces, obstacles, clearance, *,
                wheelbase=0.0, delta_max=None, t_nodes=None, u_nodes=None) -> dict:  # fmt: skip
    """The independent check of a plan (module doc): ``kind`` ``"unicycle"`` (``q = (x, y,
    theta)``, ``u = (v, omega)``) or ``"car"`` (``q = (x, y, theta, delta)``, ``u = (v,
    delta')``). Returns ``ok``, ``end_error``, ``min_distance``, ``samples``, ``controls``
    (``"basis"`` or ``"spline"``) and for the car ``max_delta``."""
    u, how = _controls(lam, 2, horizon, t_nodes, u_nodes)
    sol = solve_ivp(_rhs(kind, u, wheelbase), (0.0, horizon), np.asarray(q0, dtype=float),
                    method="DOP853", rtol=1e-10, atol=1e-12, dense_output=True)  # fmt: skip
    if not sol.success:
        return dict(ok=False, end_error=math.inf, min_distance=-math.inf, samples=0,
                    controls=how, failure=f"integration: {sol.message}")  # fmt: skip
    tg = np.linspace(0.0, horizon, 4001)
    U, Q = u(tg), sol.sol(tg).T
    reach = float(max(np.max(np.hypot(P[:, 0], P[:, 1])) for P in pieces))
    turn = np.tan(Q[:, 3]) / wheelbase * U[:, 0] if kind == "car" else U[:, 1]
    travel = np.trapezoid(np.abs(U[:, 0]) + np.abs(turn) * reach, tg)
    n = max(200, int(math.ceil(1.05 * travel / SPACING)) + 1)
    Qs = sol.sol(np.linspace(0.0, horizon, n)).T
    shapes = [obstacle_shape(o) for o in obstacles]
    dmin = min((pose_distance(pieces, q, shapes) for q in Qs), default=math.inf)
    end = Qs[-1, :3] - np.asarray(goal, dtype=float)
    end[2] = (end[2] + np.pi) % (2 * np.pi) - np.pi
    err = float(np.linalg.norm(end))
    out = dict(end_error=err, min_distance=dmin, samples=n, controls=how)
    why = [f"end {err:.2g} m off"] if err > POSE_TOL else []
    if dmin < clearance - DIST_TOL:
        why.append(f"distance {dmin:.3g} m")
    if kind == "car":
        out["max_delta"] = float(np.max(np.abs(Qs[:, 3])))
        if delta_max is not None and out["max_delta"] > delta_max + 1e-6:
            why.append(f"|delta| {out['max_delta']:.3g}")
    out["ok"] = not why
    out["failure"] = ", ".join(why)
    return out


# -- runs ----------------------------------------------------------------------------------


def run_dict(urdf, system, q0, goal, obstacles, clearance, *, seed=None, lambda0=None,
             harmonics=None, steps=STEPS, limits=False) -> dict:  # fmt: skip
    """A run of DC with nhplan's defaults (``task`` gives kind, goal, constraints and, when
    ``seed`` is given, ``task.seed``; ``lambda0``/``harmonics`` None: left out)."""
    task = dict(kind="plan", goal=list(goal), inverse="dc",
                constraints=dict(limits=limits, clearance=clearance))  # fmt: skip
    if seed is not None:
        task["seed"] = seed
    d = dict(name="scene", robot=dict(urdf=str(urdf), system=system), q0=list(q0),
             horizon=T, steps=steps, world=dict(obstacles=obstacles), task=task,
             output=dict(plots=False, animation=False))  # fmt: skip
    if harmonics is not None:
        d["basis"] = dict(kind="trigonometric", harmonics=harmonics)
    if lambda0 is not None:
        d["lambda0"] = [float(v) for v in lambda0]
    return d


def solve_run(d: dict, check: dict, out_dir: Path) -> dict:
    """Parse and execute the run dict ``d`` in-process; its row: ``ok`` (converged,
    constraints satisfied and :func:`dense_check` with the keywords ``check``), the record's
    numbers, the stop reason, wall time. A run nhplan refuses for ``task.seed`` says
    :data:`NO_SEED`."""
    from nhplan.config.schema import parse_run
    from nhplan.run import execute_run

    try:
        config = parse_run(d, "bench_scenes", ROOT)
    except ConfigError as exc:
        if "seed" in d["task"] and "seed" in str(exc):
            return dict(ok=None, status=NO_SEED)
        raise
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            (o,) = execute_run(config, out_dir)
    except NhplanError as exc:  # a refusal is a failed run, not the end of the bench
        return dict(ok=False, status=f"error: {exc}"[:200], time_s=time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    rec, tr = o.record, o.result.trajectory
    t = np.asarray(tr.t, dtype=float)
    cons = rec.get("constraints", {})
    dense = dense_check(q0=d["q0"], goal=d["task"]["goal"], lam=o.result.lam,
                        horizon=float(t[-1]), t_nodes=t, u_nodes=np.asarray(tr.u, float),
                        **check)  # fmt: skip
    row = dict(converged=bool(rec.get("converged")), satisfied=bool(cons.get("satisfied")),
               dense_ok=dense["ok"], reason=o.reason, time_s=wall,
               iterations=rec.get("iterations"), error=rec.get("error"),
               min_clearance=cons.get("min_clearance"),
               dense_min_distance=dense["min_distance"], dense_end_error=dense["end_error"],
               dense_controls=dense["controls"], dense_failure=dense["failure"],
               max_abs_u=np.abs(np.asarray(tr.u, float)).max(axis=0).tolist())  # fmt: skip
    for key in ("seed", "path_length_m", "cusps", "horizon"):
        if key in rec:
            row[key] = rec[key]
    if "max_delta" in dense:
        row["dense_max_delta"] = dense["max_delta"]
    row["ok"] = bool(row["converged"] and row["satisfied"] and row["dense_ok"])
    row["status"] = "ok" if row["ok"] else _why(row)
    return row


def _why(row: dict) -> str:
    if not row["converged"]:
        return row["reason"]
    if not row["satisfied"]:
        return "constraints not satisfied"
    return f"dense check failed ({row['dense_failure']})"


def straight_lambda0(goal, m=2, harmonics=H) -> np.ndarray:
    """``bench_constraints``' straight line: ``lambda0[0] = x_g / sqrt(T)``, zeros else."""
    lam0 = np.zeros(m * (2 * harmonics + 1))
    lam0[0] = goal[0] / np.sqrt(T)
    return lam0


def covering_discs(pieces) -> np.ndarray:
    """Discs ``(k, 3)`` covering the bounding rectangle of the footprint polygons: IPOPT's
    footprint (``footprint_from_system`` covers the base body only, not the wheels that
    ``robot.footprint: auto`` has)."""
    V = np.vstack(pieces)
    lo, hi = V.min(axis=0), V.max(axis=0)
    return cover_rectangle(0.5 * (lo + hi), 0.5 * (hi - lo), 0.0)


def _ipopt_row(scene, robot, fp, pieces, space) -> dict:
    """(c) IPOPT from the straight ``lambda0`` on a disc scene (bench_constraints' anchor)."""
    discs = [nhplan.Disc(o["center"], o["radius"]) for o in scene["obstacles"]]
    goal = np.asarray(scene["goal"], dtype=float)
    solve = ipopt_problem(space, robot, "pioneer", fp, discs, CLEARANCE)
    dt, lam, nodes_ok, status = solve(goal, straight_lambda0(goal))
    err = float(np.linalg.norm(space.evaluate(lam, jacobian=False).y - goal))
    dense = dense_check("unicycle", np.zeros(3), goal, lam, T, pieces, scene["obstacles"],
                        CLEARANCE)  # fmt: skip
    ok = bool(err < 1e-4 and nodes_ok)
    return dict(ok=ok, dense_ok=dense["ok"], status=status, time_s=dt, error=err,
                dense_min_distance=dense["min_distance"],
                dense_end_error=dense["end_error"], dense_failure=dense["failure"])  # fmt: skip


def run_pioneer(n_discs, n_boxes, log, seed_runs=True, ipopt=True, work=None) -> list[dict]:
    """Every Pioneer scene solved by (a), (b) and (c) (module doc); one row per scene."""
    robot = _load("urdf/pioneer2dx.urdf", "differential_drive")
    pieces = footprint_polygons(robot)[0]
    fp = covering_discs(pieces)
    space = nhplan.EndogenousSpace(robot, np.zeros(3), T, nhplan.TrigonometricBasis(H), STEPS)
    check = dict(kind="unicycle", pieces=pieces, clearance=CLEARANCE)
    work = Path(work or tempfile.mkdtemp(prefix="bench_scenes_"))
    rows = []
    for i, sc in enumerate(pioneer_scenes(n_discs, n_boxes, SEED, pieces)):
        common = (PIONEER, "differential_drive", [0.0, 0.0, 0.0], sc["goal"],
                  sc["obstacles"], CLEARANCE)  # fmt: skip
        chk = dict(check, obstacles=sc["obstacles"])
        if i == 0:  # compile the kernels outside the timing
            d = run_dict(*common, lambda0=straight_lambda0(sc["goal"]), harmonics=H)
            d["task"]["max_iterations"] = 1
            solve_run(d, chk, work / "warm")
        row = dict(scene=i, kind=sc["kind"], goal=sc["goal"], obstacles=sc["obstacles"])
        row["dc"] = solve_run(run_dict(*common, lambda0=straight_lambda0(sc["goal"]),
                                       harmonics=H), chk, work / f"{i}_dc")  # fmt: skip
        if seed_runs:
            row["seed"] = solve_run(run_dict(*common, seed="auto"), chk, work / f"{i}_seed")
        if ipopt and sc["kind"] == "disc":
            row["ipopt"] = _ipopt_row(sc, robot, fp, pieces, space)
        log(f"pioneer {i} ({sc['kind']}): " + _cells(row))
        rows.append(row)
    return rows


def run_slots(log, slots=SLOTS, seed_runs=True, work=None) -> list[dict]:
    """Every parking slot solved by DC defaults and by ``task.seed: auto``."""
    work = Path(work or tempfile.mkdtemp(prefix="bench_slots_"))
    urdf, wheel_limit = limited_car_urdf(work)
    car = _load(urdf, "car")
    pieces = footprint_polygons(car)[0]
    rows = []
    for i, slot in enumerate(slots):
        obs = slot_obstacles(slot, pieces)
        common = (urdf, "car", [0.0, 0.0, 0.0, 0.0], list(CAR_GOAL), obs, CAR_CLEARANCE)
        chk = dict(kind="car", pieces=pieces, obstacles=obs, clearance=CAR_CLEARANCE,
                   wheelbase=car.wheelbase, delta_max=DELTA_MAX)  # fmt: skip
        row = dict(slot_m=slot, wheel_limit_rad=wheel_limit, obstacles=obs)
        row["dc"] = solve_run(run_dict(*common, lambda0=CAR_LAMBDA0, harmonics=3, steps=200,
                                       limits=True), chk, work / f"{i}_dc")  # fmt: skip
        if seed_runs:
            row["seed"] = solve_run(run_dict(*common, seed="auto", steps=200, limits=True),
                                    chk, work / f"{i}_seed")  # fmt: skip
        log(f"slot {slot} m: " + _cells(row))
        rows.append(row)
    return rows


# -- summary -------------------------------------------------------------------------------

SOLVERS = ("dc", "seed", "ipopt")


def _cells(row: dict) -> str:
    out = []
    for s in SOLVERS:
        if s in row:
            r = row[s]
            t = f" {r['time_s']:.2f}s" if "time_s" in r else ""
            dense = f" dense {r['dense_ok']}" if s == "ipopt" else ""
            out.append(f"{s}: {r['status']}{t}{dense}")
    return " | ".join(out)


def summarise(rows: list[dict]) -> dict:
    """Per solver: runs, successes, median time (all runs and successes), and the stop
    reasons of the failures."""
    out = {}
    for s in SOLVERS:
        rs = [r[s] for r in rows if s in r and r[s].get("ok") is not None]
        if not rs:
            if any(s in r for r in rows):
                out[s] = dict(runs=0, status=NO_SEED)
            continue
        ok = [r for r in rs if r["ok"]]
        fails: dict[str, int] = {}
        for r in rs:
            if not r["ok"]:
                fails[r["status"]] = fails.get(r["status"], 0) + 1
        times = [r["time_s"] for r in rs]
        out[s] = dict(runs=len(rs), successes=len(ok), median_s=float(np.median(times)),
                      median_s_successes=float(np.median([r["time_s"] for r in ok]))
                      if ok else None, failures=fails)  # fmt: skip
        if s == "ipopt":
            out[s]["dense_successes"] = sum(r["dense_ok"] for r in rs)
        for key in ("path_length_m", "cusps"):  # wheeled bases with task.seed (issue 22)
            xs = [r[key] for r in ok if isinstance(r.get(key), (int, float))]
            if xs:
                out[s][f"median_{key}"] = float(np.median(xs))
    return out


def print_table(res: dict) -> None:
    for group in ("pioneer_disc", "pioneer_box", "car_slots"):
        if group not in res:
            continue
        print(f"\n{group}: {len(res[group]['rows'])} scenes")
        for s, v in res[group]["summary"].items():
            if v.get("runs", 0) == 0:
                print(f"  {s:6s} {v.get('status', '')}")
                continue
            med = v["median_s_successes"]
            extra = (f", {v['dense_successes']}/{v['runs']} on the independent check"
                     if "dense_successes" in v else "")  # fmt: skip
            print(f"  {s:6s} {v['successes']}/{v['runs']} ok{extra}, median "
                  f"{v['median_s']:.2f} s (successes {med:.2f} s)" if med is not None else
                  f"  {s:6s} 0/{v['runs']} ok, median {v['median_s']:.2f} s")  # fmt: skip
            for why, k in v["failures"].items():
                print(f"         {k} x {why}")
    if "car_slots" in res:
        print("\nslot [m]  " + "  ".join(f"{s:>28s}" for s in ("dc", "seed")))
        for r in res["car_slots"]["rows"]:
            cells = [r[s]["status"] if s in r else "-" for s in ("dc", "seed")]
            print(f"{r['slot_m']:8.2f}  " + "  ".join(f"{c:>28s}" for c in cells))


def _finite(x):
    """JSON without NaN/inf: non-finite numbers written as None."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def run(n_discs=20, n_boxes=10, slots=False, seed_runs=True, ipopt=True, log=print) -> dict:
    res = {}
    rows = run_pioneer(n_discs, n_boxes, log, seed_runs, ipopt)
    for kind in ("disc", "box"):
        rs = [r for r in rows if r["kind"] == kind]
        if rs:
            res[f"pioneer_{kind}"] = dict(summary=summarise(rs), rows=rs)
    if slots:
        rs = run_slots(log, seed_runs=seed_runs)
        res["car_slots"] = dict(summary=summarise(rs), rows=rs)
    return _finite(res)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pioneer", type=int, default=20, help="disc scenes")
    ap.add_argument("--boxes", type=int, default=10, help="box scenes")
    ap.add_argument("--slots", action="store_true", help="also the car's parking slots")
    ap.add_argument("--no-seed", action="store_true", help="skip (b), task.seed: auto")
    ap.add_argument("--no-ipopt", action="store_true", help="skip (c), IPOPT")
    ap.add_argument("--out", default="bench_scenes.json")
    args = ap.parse_args(argv)
    res = run(args.pioneer, args.boxes, args.slots, not args.no_seed, not args.no_ipopt,
              lambda m: print(m, file=sys.stderr, flush=True))  # fmt: skip
    print_table(res)
    Path(args.out).write_text(json.dumps(res, indent=2, allow_nan=False))


if __name__ == "__main__":
    main()
