"""A success is trusted only when its grid tells the truth (docs/trust.md): the integration
estimate against closed forms, the verdict and the refinement, and a generated campaign of
plans whose every reported success is checked on the exact motion (tests/exact.py: scipy's
DOP853 at rtol 1e-10, shapely on samples 1 cm apart), independently of nhplan's RK4 grid."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from cli_helpers import cli
from exact import exact_motion, least_clearance
from helpers import system

import nhplan
from nhplan.constraints import footprint_from_system
from nhplan.endogenous import EndogenousSpace, TrigonometricBasis
from nhplan.endogenous.integration import clearance_grid, estimate, verify

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-3
CLEARANCE = 0.05


def _load(name: str):
    """A system of tests/helpers.py, loaded once, its load warnings (limits) kept quiet."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return system(name)


@pytest.fixture(scope="module")
def systems():
    return {"differential_drive": _load("pioneer"), "car": _load("car"),
            "rolling_ball": _load("ball")}  # fmt: skip


# -- the estimate against closed forms ------------------------------------------------------
def _arc(v, w, T):
    """The unicycle's exact endpoint under constant (v, omega) from the origin."""
    return np.array([v / w * math.sin(w * T), v / w * (1.0 - math.cos(w * T)), w * T])


@pytest.mark.parametrize("steps", [8, 16, 40])
def test_richardson_estimate_is_the_error_of_the_grid_on_a_circular_arc(systems, steps):
    """Constant controls (H = 0) drive the unicycle on a circle: the estimate is within 5 % of
    the RK4 endpoint's true error, which falls as N^-4."""
    pioneer = systems["differential_drive"]
    T, v, w = 4.0, 0.8, 1.5
    space = EndogenousSpace(pioneer, np.zeros(3), T, TrigonometricBasis(0), steps=steps)
    lam = np.array([v, w]) * math.sqrt(T)  # the constant basis function is 1/sqrt(T)
    est = estimate(space, lam)[0]
    true = float(np.linalg.norm(space.rollout(lam).q[-1] - _arc(v, w, T)))
    assert est.steps == steps and est.factor == 2
    assert est.error_estimate == pytest.approx(true, rel=0.05)
    # the node shift is the nodes' own error (largest mid-arc, where the end's may cancel)
    q = space.rollout(lam).q
    t = np.linspace(0.0, T, steps + 1)
    exact = np.array([_arc(v, w, tk) if tk > 0 else np.zeros(3) for tk in t])
    node_error = float(np.max(np.hypot(q[:, 0] - exact[:, 0], q[:, 1] - exact[:, 1])))
    assert est.node_shift_m == pytest.approx(node_error, rel=0.1)


def test_the_error_falls_as_the_fourth_power_of_the_steps(systems):
    pioneer = systems["differential_drive"]
    T, v, w = 4.0, 0.8, 1.5
    lam = np.array([v, w]) * math.sqrt(T)
    spaces = [EndogenousSpace(pioneer, np.zeros(3), T, TrigonometricBasis(0), steps=n)
              for n in (20, 40)]  # fmt: skip
    errors = [estimate(sp, lam)[0].error_estimate for sp in spaces]
    assert errors[0] / errors[1] == pytest.approx(16.0, rel=0.05)


def test_the_finer_grid_for_the_dense_check_keeps_footprint_points_within_a_centimetre(
    systems,
):
    """With obstacles the finer grid's factor is raised until no footprint point moves more
    than min(1 cm, clearance / 2) from one node to the next."""
    pioneer = systems["differential_drive"]
    fp = footprint_from_system(pioneer)
    # a disc inside the circle the base drives on (radius v / omega = 0.53 m): every step is
    # near it (clearance about 0.1 m)
    cons = [nhplan.Obstacles([nhplan.Disc([0.0, 0.533], 0.2)], footprint=fp, clearance=0.02)]
    space = EndogenousSpace(pioneer, np.zeros(3), 4.0, TrigonometricBasis(0), steps=20)
    lam = np.array([0.8, 1.5]) * 2.0
    q = space.rollout(lam).q
    c, spaced, fq = clearance_grid(space, lam, q, cons)
    d = np.diff(fq, axis=0)
    reach = float(np.max(np.hypot(fp[:, 0], fp[:, 1])))
    travel = np.hypot(d[:, 0], d[:, 1]) + reach * np.abs(d[:, 2])
    assert spaced and c > 2 and len(fq) == 20 * c + 1
    assert float(np.max(travel)) <= 0.01 + 1e-12
    np.testing.assert_allclose(fq[::c], q, atol=1e-3)  # the same motion, finer
    est = estimate(space, lam, constraints=cons)[0]
    assert est.factor == 2 and est.steps == 20  # the error on twice the steps
    assert verify(space, lam, q[-1], 1.0, 0.0, cons).estimate.factor == c


def test_verdict_adds_the_estimate_to_the_error(systems):
    pioneer = systems["differential_drive"]
    T, v, w = 4.0, 0.8, 1.5
    space = EndogenousSpace(pioneer, np.zeros(3), T, TrigonometricBasis(0), steps=10)
    lam = np.array([v, w]) * math.sqrt(T)
    y = space.rollout(lam).q[-1]  # the goal the grid reaches exactly: error 0 on the grid
    est = estimate(space, lam)[0]
    assert verify(space, lam, y, 1.01 * est.error_estimate, 0.0).trusted
    assert not verify(space, lam, y, 0.99 * est.error_estimate, 0.0).trusted


# -- the verdict and the refinement in plan_motion ------------------------------------------
#: a car's sharp turn on 30 steps: the walk converges on its grid while the exact motion ends
#: about 0.5 m off (the campaign's case 18)
CAR_TURN = dict(goal=[0.12886351, -0.26713415, -1.04204315], T=2.1141718600737174, steps=30,
                H=2)  # fmt: skip


def _car_turn(car, max_steps):
    c = CAR_TURN
    space = EndogenousSpace(car, np.zeros(4), c["T"], TrigonometricBasis(c["H"]), steps=c["steps"])
    lam0 = np.zeros(space.s)
    lam0[0], lam0[2 * c["H"] + 1] = 0.1, 0.05
    return nhplan.plan_motion(space, lam0, np.array(c["goal"]), mode="adaptive", tol=TOL,
                              max_iterations=300, max_steps=max_steps)  # fmt: skip


def _exact_error(system, result, T, H, q0):
    return exact_motion(system, TrigonometricBasis(H), T, result.lam, q0).miss(result.goal)


def test_a_grid_that_cannot_resolve_the_motion_is_not_converged_and_says_so(systems):
    car = systems["car"]
    r = _car_turn(car, None)
    assert not r.converged
    assert r.reason.startswith("the RK4 grid cannot resolve this motion (error estimate ")
    assert r.reason.endswith(" at 30 steps)")
    assert r.error < TOL  # converged on its grid ...
    assert _exact_error(car, r, CAR_TURN["T"], 2, np.zeros(4)) > 0.1  # ... which lied
    assert r.integration.steps == 30 and r.integration.error_estimate > 0.1


def test_steps_auto_refines_the_grid_until_the_exact_motion_reaches_the_goal(systems):
    car = systems["car"]
    r = _car_turn(car, 3200)
    assert r.converged, r.reason
    n = r.integration.steps
    assert n > 30 and n % 30 == 0 and (n // 30) & (n // 30 - 1) == 0  # doubled grids
    assert len(r.trajectory.t) == n + 1
    assert r.error + r.integration.error_estimate <= TOL
    assert _exact_error(car, r, CAR_TURN["T"], 2, np.zeros(4)) <= TOL


def test_max_steps_bounds_the_refinement(systems):
    r = _car_turn(systems["car"], 60)
    assert not r.converged and r.integration.steps == 60
    assert "at 60 steps" in r.reason


# -- the campaign -----------------------------------------------------------------------------
def _cases(count=40):
    """Coarse grids (20-100 steps), fast turns, cars near the steering singularity, the ball on
    25 steps, fixed and adaptive continuation, Pioneers around a disc."""
    rng = np.random.default_rng(7)
    out = []
    for i in range(count):
        kind = ["differential_drive", "differential_drive", "car", "rolling_ball"][i % 4]
        steps = int(rng.choice([20, 25, 30, 50, 100]))
        mode = ["fixed", "adaptive", "adaptive"][(i // 4) % 3]
        H = int(rng.integers(1, 4))
        obstacle = False
        if kind == "differential_drive":
            goal = [rng.uniform(-4, 4), rng.uniform(-4, 4), rng.uniform(-3, 3)]
            T, q0 = rng.uniform(2, 8), np.zeros(3)
            obstacle = i % 3 == 0
        elif kind == "car":
            goal = [rng.uniform(-1, 2), rng.uniform(-1.5, 1.5), rng.uniform(-2, 2)]
            T, q0 = rng.uniform(2, 5), np.zeros(4)
        else:
            steps = 25
            goal = [rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)]
            T, q0 = 1.0, np.array([0.0, 0.0, 0.0, np.pi / 4, np.pi / 2])
        out.append(dict(kind=kind, steps=steps, mode=mode, H=H, goal=np.array(goal), T=T,
                        q0=q0, obstacle=obstacle))  # fmt: skip
    return out


def _campaign_run(systems, c, max_steps):
    system = systems[c["kind"]]
    basis = TrigonometricBasis(c["H"])
    space = EndogenousSpace(system, c["q0"], c["T"], basis, steps=c["steps"])
    lam0 = np.zeros(space.s)
    lam0[0], lam0[2 * c["H"] + 1] = 0.1, 0.05
    kw, obstacles = {}, ()
    if c["obstacle"]:
        obstacles = (nhplan.Disc(0.5 * c["goal"][:2] + [0.3, -0.2], 0.4),)
        fp = footprint_from_system(system)
        kw["constraints"] = [nhplan.Obstacles(obstacles, footprint=fp, clearance=CLEARANCE)]
    r = nhplan.plan_motion(space, lam0, c["goal"], mode=c["mode"], inverse="dc", tol=TOL,
                           max_iterations=300, max_steps=max_steps, **kw)  # fmt: skip
    ex = exact_motion(system, basis, c["T"], r.lam, c["q0"], reach=0.4)
    true = ex.miss(c["goal"]) <= TOL
    if true and obstacles:
        fp = kw["constraints"][0].footprint
        true = least_clearance(fp, obstacles, ex.q) >= CLEARANCE - 1e-3
    walked = r.converged or r.reason.startswith(("the RK4 grid", "constraints hold on"))
    return r, true, walked


def test_no_reported_success_of_the_campaign_is_false_on_the_exact_motion(systems):
    """Each case planned on its grid kept (the verdict only) and with steps: auto: no success
    of either is false on the exact motion; of the walks that converged on their grid while
    the exact motion misses (the successes before the verdict that were false), at least
    half become true successes on a refined grid."""
    false, once_false, now_true, successes = [], 0, 0, 0
    for i, c in enumerate(_cases()):
        kept, kept_true, walked = _campaign_run(systems, c, None)
        auto, auto_true, _ = _campaign_run(systems, c, 3200)
        for r, true in ((kept, kept_true), (auto, auto_true)):
            successes += bool(r.converged)
            if r.converged and not true:
                false.append((i, c["kind"], c["steps"], r.integration.steps))
        if walked and not kept_true:
            once_false += 1
            now_true += bool(auto.converged and auto_true)
    assert not false, f"false successes (case, kind, steps, steps used): {false}"
    assert successes >= 30  # the campaign plans, it does not only refuse
    assert once_false >= 4  # and it has lies for the verdict to catch
    assert now_true >= once_false / 2, (now_true, once_false)


# -- a run: what it says is what was run -----------------------------------------------------
def _parking(tmp_path, name, steps=None, max_steps=None, output=None):
    """configs/car_parallel_park.yaml, DC only: on 200 steps the walk converges on a grid
    whose exact motion ends 1.5 cm off (near the steering singularity, |delta| up to 1.566)."""
    data = yaml.safe_load((ROOT / "configs" / "car_parallel_park.yaml").read_text())
    data["robot"]["urdf"] = str(ROOT / "urdf" / "car.urdf")
    data["task"]["inverse"] = "dc"
    data["output"] = output or {"animation": False, "plots": False}
    data.pop("steps", None)
    if steps is not None:
        data["steps"] = steps
    if max_steps is not None:
        data["max_steps"] = max_steps
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path, data


def _exact_parking_error(rec):
    car = _load("car")
    ex = exact_motion(car, TrigonometricBasis(rec["basis"]["harmonics"]), 8.0, rec["lambda"],
                      np.zeros(4))  # fmt: skip
    return ex.miss(rec["goal"])


def test_a_run_naming_steps_keeps_them_and_gets_the_verdict(tmp_path):
    path, _ = _parking(tmp_path, "named", steps=200)
    res = cli("run", str(path), "--out", str(tmp_path / "o"))
    assert res.returncode == 1, res.stderr
    assert "the RK4 grid cannot resolve this motion (error estimate" in res.stdout + res.stderr
    rec = json.loads((tmp_path / "o" / "dc" / "result.json").read_text())
    assert not rec["converged"] and rec["steps"] == 200 and rec["error"] < 1e-4
    assert rec["integration"]["steps"] == 200 and rec["integration"]["error_estimate"] > 1e-3
    assert rec["basis"] == {"kind": "trigonometric", "harmonics": 3, "rest": False}
    assert _exact_parking_error(rec) > 1e-2  # the grid lied
    npz = np.load(tmp_path / "o" / "dc" / "trajectory.npz")
    assert npz["q"].shape == (201, 4)  # the plan is kept


def test_a_run_without_steps_refines_and_every_output_uses_the_grid(tmp_path):
    out = tmp_path / "o"
    path, _ = _parking(tmp_path, "auto", output={"animation": False, "plots": True,
                                                 "csv": True, "mcap": True})  # fmt: skip
    res = cli("run", str(path), "--out", str(out))
    assert res.returncode == 0, res.stdout + res.stderr
    rec = json.loads((out / "dc" / "result.json").read_text())
    n = rec["steps"]
    assert rec["converged"] and n in (400, 800, 1600, 3200) and rec["integration"]["steps"] == n
    assert rec["error"] + rec["integration"]["error_estimate"] <= 1e-4
    assert _exact_parking_error(rec) <= 1e-4  # true on the exact motion
    npz = np.load(out / "dc" / "trajectory.npz")
    assert npz["q"].shape == (n + 1, 4)
    for name in ("trajectory.csv", "trajectory.mcap", "path.png"):
        assert (out / "dc" / name).stat().st_size > 0
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    assert resolved["steps"] == "auto" and resolved["max_steps"] == 3200
    again = cli("run", str(out / "config.yaml"), "--out", str(tmp_path / "again"))
    assert again.returncode == 0, again.stderr
    rec2 = json.loads((tmp_path / "again" / "dc" / "result.json").read_text())
    for key in ("lambda", "error", "steps", "integration", "iterations", "y_final", "basis"):
        assert rec2[key] == rec[key], key


def test_max_steps_bounds_the_refinement_of_a_run(tmp_path):
    path, _ = _parking(tmp_path, "bounded", max_steps=400)
    res = cli("run", str(path), "--out", str(tmp_path / "o"))
    rec = json.loads((tmp_path / "o" / "dc" / "result.json").read_text())
    assert res.returncode == 1 and rec["steps"] == 400, res.stderr
    assert "at 400 steps" in res.stdout + res.stderr


def test_max_steps_beside_named_steps_is_refused_naming_the_key(tmp_path):
    path, _ = _parking(tmp_path, "both", steps=30, max_steps=100)
    res = cli("run", str(path), "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and "max_steps" in res.stderr, res.stderr


#: the Pioneer in a pocket open behind it (tests/test_routes.py): a seed backs it out
POCKET = """    - {kind: box, center: [0.65, 0], size: [0.2, 1.6]}
    - {kind: box, center: [0.0, 0.7], size: [1.5, 0.2]}
    - {kind: box, center: [0.0, -0.7], size: [1.5, 0.2]}"""


@pytest.mark.slow
def test_a_seeded_run_without_lambda0_writes_every_output_and_runs_again_the_same(tmp_path):
    """The route's basis (its harmonics, its steps) is the result's: the CSV and MCAP
    resampling, the plots and the page use it, and DIR/config.yaml runs again to the same
    numbers."""
    path = tmp_path / "seeded.yaml"
    path.write_text(f"""name: seeded
robot: {{urdf: {ROOT / "urdf" / "pioneer2dx.urdf"}, system: differential_drive}}
q0: [0, 0, 0]
horizon: 12.0
world:
  obstacles:
{POCKET}
task:
  kind: plan
  seed: auto
  goal: [2.0, 0, 0]
  mode: adaptive
  inverse: [dc, pinv]
  constraints: {{limits: false, clearance: 0.05}}
output: {{animation: true, plots: true, csv: true, mcap: true}}
""")
    out = tmp_path / "a"
    res = cli("run", str(path), "--out", str(out))
    assert res.returncode == 0, res.stdout + res.stderr
    assert not (out / "INCOMPLETE").exists() and (out / "animation.html").stat().st_size > 0
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    assert "lambda0" not in resolved  # the seed gives it, run again
    for inv in ("dc", "pinv"):
        rec = json.loads((out / inv / "result.json").read_text())
        H = rec["basis"]["harmonics"]
        assert H > 3 and len(rec["lambda"]) == 2 * (2 * H + 1)  # the route's basis
        assert resolved["basis"]["harmonics"] == H
        assert rec["constraints"]["satisfied"]
        for name in ("trajectory.csv", "trajectory.mcap", "path.png", "controls.png"):
            assert (out / inv / name).stat().st_size > 0
        # the exact motion keeps the clearance the result reports
        pioneer = _load("pioneer")
        ex = exact_motion(pioneer, TrigonometricBasis(H), 12.0, rec["lambda"], np.zeros(3),
                          reach=0.4)  # fmt: skip
        assert ex.miss(rec["goal"]) <= 1e-4
        boxes = [nhplan.Box([0.65, 0], [0.2, 1.6]), nhplan.Box([0.0, 0.7], [1.5, 0.2]),
                 nhplan.Box([0.0, -0.7], [1.5, 0.2])]  # fmt: skip
        fp = footprint_from_system(pioneer)
        assert least_clearance(fp, boxes, ex.q) >= 0.05 - 1e-3
    again = cli("run", str(out / "config.yaml"), "--out", str(tmp_path / "b"))
    assert again.returncode == 0, again.stderr
    for inv in ("dc", "pinv"):
        a = json.loads((out / inv / "result.json").read_text())
        b = json.loads((tmp_path / "b" / inv / "result.json").read_text())
        for key in ("lambda", "error", "steps", "basis", "integration", "iterations"):
            assert a[key] == b[key], (inv, key)


def test_one_inverse_s_failing_output_loses_none_of_the_others(tmp_path, monkeypatch):
    """The first inverse's plots fail: its result.json, trajectory files and the second
    inverse's files are all written, the run exits 3 naming what failed, INCOMPLETE stays."""
    from nhplan.viz import plots

    calls = []
    real = plots.write_plan_plots

    def flaky(folder, *args, **kwargs):
        calls.append(folder)
        if len(calls) == 1:
            raise RuntimeError("the plot backend fell over")
        return real(folder, *args, **kwargs)

    monkeypatch.setattr(plots, "write_plan_plots", flaky)
    data = yaml.safe_load((ROOT / "configs" / "pioneer_plan.yaml").read_text())
    data["robot"]["urdf"] = str(ROOT / "urdf" / "pioneer2dx.urdf")
    data["task"]["inverse"] = ["dc", "pinv"]
    data["output"] = {"animation": True, "plots": True, "csv": True, "mcap": False}
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "o"
    res = cli("run", str(path), "--out", str(out))
    assert res.returncode == 3, res.stderr
    assert "dc/plots" in res.stderr and "the plot backend fell over" in res.stderr
    assert (out / "INCOMPLETE").exists()
    for inv in ("dc", "pinv"):
        assert json.loads((out / inv / "result.json").read_text())["converged"]
        assert (out / inv / "trajectory.csv").stat().st_size > 0
    assert (out / "pinv" / "path.png").stat().st_size > 0 and not (out / "dc" / "path.png").exists()
    assert (out / "animation.html").stat().st_size > 0 and (out / "config.yaml").exists()


BAD_STEPS = [("fine", "'fine'"), ("atuo", "'atuo'; did you mean 'auto'?"), (0, "0"), (2.5, "2.5")]


@pytest.mark.parametrize(("value", "found"), BAD_STEPS)
def test_a_bad_steps_value_is_refused_naming_what_is_expected(tmp_path, value, found):
    path, _ = _parking(tmp_path, "bad", steps=value)
    res = cli("run", str(path), "--out", str(tmp_path / "o"))
    assert res.returncode == 2, res.stderr
    assert "steps: expected an integer" in res.stderr and found in res.stderr, res.stderr
