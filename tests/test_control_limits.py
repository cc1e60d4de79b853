"""Caps on the controls and their rates (speed, acceleration limits) and the wheels' joint
velocity limits: rows in closed form and by finite differences, the rate term of the augmented
state against finite differences in the coefficients, plans whose resampled controls keep the
caps, and the run's refusals and its exit 1 naming a limit that cannot hold."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import yaml
from conftest import CONFIGS, ROOT, absolute_run

import nhplan
from nhplan.cli import main
from nhplan.constraints import AccelerationLimits, SpeedLimits, VelocityLimits
from nhplan.constraints.augment import RK4_WEIGHTS
from nhplan.constraints.controls import control_index
from nhplan.endogenous import EndogenousSpace, TrigonometricBasis, plan_motion
from nhplan.endogenous.task import dense_check
from nhplan.exceptions import InputError

PIONEER = ROOT / "urdf" / "pioneer2dx.urdf"
TB3 = ROOT / "tests" / "data" / "published" / "turtlebot3_burger.urdf"
TPCAP = ROOT / "urdf" / "tpcap_car.urdf"
LAM0 = np.array([0.2, 0, 0, 0, 0, 0, 0.1, 0, 0, 0])
GOAL = np.array([1.0, 1.0, np.pi / 2])


def _load(path, kind, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return nhplan.load_system(path, kind, **options)


def _quiet(make):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return make()


@pytest.fixture(scope="module")
def pioneer():
    return _load(PIONEER, "differential_drive")


def _resampled(space, lam, factor=10, derivative=False):
    """``u(t)`` (or ``u'(t)``) on a grid ``factor`` times finer than the space's, written out
    from the coefficients and the basis (not from the planner's arrays)."""
    t = np.linspace(0.0, space.horizon, factor * space.steps + 1)
    fn = space.basis.derivative if derivative else space.basis.evaluate
    p = fn(t, space.horizon)
    return p @ np.asarray(lam).reshape(space.m, -1).T


# -- the basis's time derivative -----------------------------------------------------------------
def test_trigonometric_derivative_matches_central_differences():
    basis, T = TrigonometricBasis(3), 4.0
    t = np.linspace(0.0, T, 37)
    eps = 1e-6
    fd = (basis.evaluate(t + eps, T) - basis.evaluate(t - eps, T)) / (2 * eps)
    d = basis.derivative(t, T)
    assert d.shape == (37, 7)
    np.testing.assert_allclose(d, fd, rtol=0, atol=1e-7)
    assert np.all(d[:, 0] == 0.0)  # the constant
    # closed form at t = 0: d/dt sqrt(2/T) sin(k w t) = sqrt(2/T) k w, the cosines' 0
    w = 2 * np.pi / T
    np.testing.assert_allclose(d[0, 1::2], np.sqrt(2 / T) * w * np.arange(1, 4), rtol=1e-15)
    np.testing.assert_allclose(d[0, 2::2], 0.0, atol=1e-15)


# -- rows of the caps ----------------------------------------------------------------------------
def test_speed_rows_closed_form_and_derivatives(pioneer):
    con = SpeedLimits(pioneer, {"omega": 1.0, "v": 0.3})
    assert con.names == (
        "+v <= 0.3 [m/s]",
        "-v <= 0.3 [m/s]",
        "+omega <= 1 [rad/s]",
        "-omega <= 1 [rad/s]",
    )
    np.testing.assert_array_equal(con.caps_array(), [0.3, 1.0])
    assert np.array_equal(SpeedLimits(pioneer, {"omega": 2.0}).caps_array(), [np.inf, 2.0])
    rng = np.random.default_rng(3)
    Q, U = rng.normal(size=(20, 3)), rng.normal(size=(20, 2))
    g = con.values(Q, U)
    v, om = U[:, 0], U[:, 1]
    np.testing.assert_array_equal(g, np.stack([v - 0.3, -v - 0.3, om - 1.0, -om - 1.0], 1))
    dq, du = con.jacobians(Q, U)
    assert np.all(dq == 0.0)
    eps = 1e-7
    for j in range(2):
        e = np.zeros(2)
        e[j] = eps
        fd = (con.values(Q, U + e) - con.values(Q, U - e)) / (2 * eps)
        np.testing.assert_allclose(du[:, :, j], fd, atol=1e-8)


def test_acceleration_rows_are_rate_rows_with_their_units(pioneer):
    con = AccelerationLimits(pioneer, {"v": 1.0, "omega": 2.5})
    assert con.rate and not SpeedLimits(pioneer, {"v": 1.0}).rate
    assert con.names[0] == "+v' <= 1 [m/s^2]" and con.names[3] == "-omega' <= 2.5 [rad/s^2]"
    Ud = np.array([[1.5, -3.0]])
    np.testing.assert_array_equal(con.values(np.zeros((1, 3)), Ud), [[0.5, -2.5, -5.5, 0.5]])


def test_control_names_per_kind_and_refusals(pioneer):
    car = _load(ROOT / "urdf" / "car.urdf", "car")
    assert control_index(car) == {"v": 0, "delta'": 1, "steering_rate": 1}  # delta: a state
    assert control_index(pioneer) == {"v": 0, "omega": 1}
    arm = _load(ROOT / "urdf" / "planar_3r.urdf", "manipulator", frame="ee")
    assert control_index(arm)["joint2'"] == control_index(arm)["joint2"] == 1
    np.testing.assert_array_equal(SpeedLimits(car, {"steering_rate": 0.5}).caps_array(),
                                  [np.inf, 0.5])  # fmt: skip
    with pytest.raises(InputError, match=r"\(v, omega\), found 'speed'"):
        SpeedLimits(pioneer, {"speed": 1.0})
    for bad in (0.0, -1.0, "fast", float("nan"), True):
        with pytest.raises(InputError, match=r"SpeedLimits\.v: expected"):
            SpeedLimits(pioneer, {"v": bad})
    with pytest.raises(InputError, match="one cap per control"):
        SpeedLimits(car, {"delta'": 1.0, "steering_rate": 2.0})


# -- the wheels' joint velocity limits ------------------------------------------------------------
def _with_wheel_limits(src, tmp_path, limits: dict):
    """A copy of the URDF ``src`` whose continuous joints ``limits`` get ``<limit velocity>``."""
    text = src.read_text()
    for joint, w in limits.items():
        head = f'<joint name="{joint}" type="continuous">'
        assert head in text
        text = text.replace(head, f'{head}<limit effort="1" velocity="{w}"/>')
    out = tmp_path / src.name
    out.write_text(text)
    return out


@pytest.mark.parametrize(
    ("src", "left", "right", "radius", "half_track"),
    [(TB3, "wheel_left_joint", "wheel_right_joint", 0.033, 0.08),
     (PIONEER, "left_wheel_joint", "right_wheel_joint", 0.0825, 0.163)],
)  # fmt: skip
def test_differential_drive_wheel_rows_closed_form(tmp_path, src, left, right, radius, half_track):
    """|v -+ omega b/2| / r <= w per wheel, from the URDF's wheel radius and track; the
    published URDFs set no wheel limit, so the rows exist only where the URDF has one."""
    plain = _quiet(lambda: VelocityLimits(_load(src, "differential_drive")))
    assert plain.size == 0 and set(plain.missing) == {left, right}
    system = _load(_with_wheel_limits(src, tmp_path, {left: 6.0, right: 5.0}), "differential_drive")
    con = VelocityLimits(system)
    assert con.joints == (left, right) and con.missing == ()
    rng = np.random.default_rng(5)
    Q, U = rng.normal(size=(10, 3)), rng.normal(size=(10, 2))
    v, om = U[:, 0], U[:, 1]
    spin_l, spin_r = (v - om * half_track) / radius, (v + om * half_track) / radius
    want = np.stack([spin_l - 6.0, -spin_l - 6.0, spin_r - 5.0, -spin_r - 5.0], 1)
    np.testing.assert_allclose(con.values(Q, U), want, rtol=1e-12, atol=1e-12)
    dq, du = con.jacobians(Q, U)
    assert np.all(dq == 0.0)
    row_l = np.array([1.0, -half_track]) / radius
    np.testing.assert_allclose(du[0, 0], row_l, rtol=1e-12)
    np.testing.assert_allclose(du[0, 3], -np.array([1.0, half_track]) / radius, rtol=1e-12)


def test_car_rear_wheels_front_wheels_and_steering_rate_closed_form():
    """tpcap_car: wheelbase 2.8 m, wheels at y = +-0.8 m, radius 0.33 m, wheel limits
    7.5758 rad/s, steering joints 0.5 rad/s."""
    car = _load(TPCAP, "car")
    con = VelocityLimits(car)
    L, r = 2.8, 0.33
    delta = np.array([-0.5, -0.1, 0.0, 0.2, 0.6])
    Q = np.zeros((5, 4))
    Q[:, 3] = delta
    U = np.stack([np.full(5, 1.3), np.full(5, -0.4)], 1)  # v, delta'
    rates = dict(zip(con.joints, np.einsum("nkm,nm->nk", con.rows(Q)[0], U).T, strict=True))
    rho = np.tan(delta) / L
    for joint, y in (("rear_left_wheel_joint", 0.8), ("rear_right_wheel_joint", -0.8)):
        np.testing.assert_allclose(rates[joint], 1.3 * (1 - y * rho) / r, rtol=1e-12)
    for joint, y in (("front_left_wheel_joint", 0.8), ("front_right_wheel_joint", -0.8)):
        speed = 1.3 * np.hypot(1 - y * rho, L * rho)  # the steered wheel's centre speed
        np.testing.assert_allclose(np.abs(rates[joint]), speed / r, rtol=1e-12)
    for joint, y in (("front_left_steering_joint", 0.8), ("front_right_steering_joint", -0.8)):
        s, c = np.sin(delta), np.cos(delta)
        d_angle = L**2 / ((L * s) ** 2 + (L * c - y * s) ** 2)
        np.testing.assert_allclose(np.abs(rates[joint]), 0.4 * d_angle, rtol=1e-12)
    w = dict(zip(con.joints, con.limits, strict=True))
    assert w["rear_left_wheel_joint"] == pytest.approx(2.5 / 0.33, rel=1e-12)
    assert w["front_left_steering_joint"] == 0.5
    # derivatives in delta by central differences
    dq, _ = con.jacobians(Q, U)
    eps = 1e-7
    e = np.zeros(4)
    e[3] = eps
    fd = (con.values(Q + e, U) - con.values(Q - e, U)) / (2 * eps)
    np.testing.assert_allclose(dq[:, :, 3], fd, atol=1e-6)


# -- the augmented state of a rate constraint ----------------------------------------------------
def test_rate_augmented_state_and_its_derivative(pioneer):
    space = EndogenousSpace(pioneer, np.zeros(3), 5.0, TrigonometricBasis(2), steps=40)
    lam = np.array([0.2, 0.3, -0.2, 0.1, 0.05, 0.0, 0.4, 0.1, -0.3, 0.2])
    con = AccelerationLimits(pioneer, {"v": 0.2, "omega": 0.5})
    ev = space.evaluate(lam, constraints=[con], windows=3)
    # z written out: sum over steps and stages of h w_i phi(+-u' - cap), phi = max(g, 0)^2 / 2
    h, tk = space.h, space.t[:-1]
    z = np.zeros(3)
    for i, off in enumerate((0.0, 0.5, 0.5, 1.0)):
        ud = space.basis.derivative(tk + off * h, 5.0) @ lam.reshape(2, -1).T
        g = np.concatenate([ud - [0.2, 0.5], -ud - [0.2, 0.5]], axis=1)
        zk = h * RK4_WEIGHTS[i] * (np.maximum(g, 0.0) ** 2 / 2).sum(axis=1)
        z += np.add.reduceat(zk, [0, 13, 26])
    assert ev.z.sum() > 1e-3  # the caps are violated
    np.testing.assert_allclose(ev.z, z, rtol=1e-12)
    eps = 1e-6
    fd = np.empty((3, lam.size))
    for j in range(lam.size):
        d = np.zeros(lam.size)
        d[j] = eps
        zp = space.evaluate(lam + d, constraints=[con], windows=3).z
        zm = space.evaluate(lam - d, constraints=[con], windows=3).z
        fd[:, j] = (zp - zm) / (2 * eps)
    np.testing.assert_allclose(ev.dz, fd, rtol=1e-6, atol=1e-9)
    report = dense_check([con], ev)
    assert not report.satisfied and report.max_limit_violation > 0.1
    assert any(name.startswith(("+omega'", "-omega'", "+v'", "-v'")) for name in report.violated)


def test_without_rate_constraints_the_evaluation_is_unchanged(pioneer):
    space = EndogenousSpace(pioneer, np.zeros(3), 5.0, TrigonometricBasis(2), steps=40)
    lam = np.array([0.2, 0.3, -0.2, 0.1, 0.05, 0.0, 0.4, 0.1, -0.3, 0.2])
    speed = SpeedLimits(pioneer, {"v": 0.2})
    ev = space.evaluate(lam, constraints=[speed], windows=2)
    assert ev.Ud_stage is None and ev.z.sum() > 0
    both = space.evaluate(
        lam, constraints=[speed, AccelerationLimits(pioneer, {"v": 100.0})], windows=2
    )
    np.testing.assert_array_equal(both.z, ev.z)  # a cap that holds adds exactly 0
    np.testing.assert_array_equal(both.dz, ev.dz)


# -- plans ---------------------------------------------------------------------------------------
def test_pioneer_plan_keeps_speed_limits_on_a_fine_resample(pioneer):
    space = EndogenousSpace(pioneer, np.zeros(3), 8.0, TrigonometricBasis(2), steps=200)
    free = plan_motion(space, LAM0, GOAL, inverse="pinv", mode="adaptive", tol=1e-4)
    assert np.abs(free.trajectory.u[:, 0]).max() > 0.4  # without the caps it is faster
    con = SpeedLimits(pioneer, {"v": 0.3, "omega": 1.0})
    res = plan_motion(space, LAM0, GOAL, constraints=[con], inverse="pinv", mode="adaptive",
                      tol=1e-4, max_iterations=300)  # fmt: skip
    assert res.converged and res.constraints.satisfied
    u = _resampled(space, res.lam)
    assert np.abs(u[:, 0]).max() <= 0.3 + 1e-6
    assert np.abs(u[:, 1]).max() <= 1.0 + 1e-6
    assert np.abs(u[:, 0]).max() > 0.25  # the cap is what bounds the plan
    np.testing.assert_allclose(space.endpoint(res.lam), GOAL, atol=1e-4)


def test_pioneer_plan_keeps_acceleration_limits_on_a_fine_resample(pioneer):
    space = EndogenousSpace(pioneer, np.zeros(3), 8.0, TrigonometricBasis(2), steps=200)
    caps = np.array([0.15, 0.3])
    free = plan_motion(space, LAM0, GOAL, inverse="pinv", mode="adaptive", tol=1e-4)
    assert np.any(np.abs(_resampled(space, free.lam, derivative=True)).max(axis=0) > caps)
    con = AccelerationLimits(pioneer, {"v": 0.15, "omega": 0.3})
    res = plan_motion(space, LAM0, GOAL, constraints=[con], inverse="pinv", mode="adaptive",
                      tol=1e-4, max_iterations=300)  # fmt: skip
    assert res.converged and res.constraints.satisfied, res.reason
    ud = _resampled(space, res.lam, derivative=True)
    assert np.all(np.abs(ud).max(axis=0) <= caps + 1e-6)
    np.testing.assert_allclose(space.endpoint(res.lam), GOAL, atol=1e-4)


# -- runs: refusals and a limit that cannot hold ----------------------------------------------
def _run_file(tmp_path, constraints: dict, **over):
    data = absolute_run(CONFIGS / "pioneer_plan.yaml", {"steps": 60, "output.animation": False,
                                                        "output.plots": False, **over})  # fmt: skip
    data["task"]["constraints"] = {"limits": False, **constraints}
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize(
    ("constraints", "key", "found"),
    [({"speed_limits": {"v": 0}}, "task.constraints.speed_limits.v", "0"),
     ({"speed_limits": {"v": -0.3}}, "task.constraints.speed_limits.v", "-0.3"),
     ({"speed_limits": {"omega": "fast"}}, "task.constraints.speed_limits.omega", "fast"),
     ({"acceleration_limits": {"v": 0.0}}, "task.constraints.acceleration_limits.v", "0"),
     ({"speed_limits": {"vv": 0.3}}, "task.constraints.speed_limits", "did you mean 'v'"),
     ({"speed_limits": {}}, "task.constraints.speed_limits", "{}")],
)  # fmt: skip
def test_refusals_exit_2_naming_the_key(tmp_path, capsys, constraints, key, found):
    out = tmp_path / "out"
    code = main(["run", str(_run_file(tmp_path, constraints)), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("nhplan run: error: ") and key in err[-1] and found in err[-1]
    assert "Traceback" not in "\n".join(err)
    if "vv" in str(constraints):
        assert "(v, omega); found 'vv'" in err[-1] or "(v, omega), found 'vv'" in err[-1]
    assert not out.exists() or not any(out.rglob("result.json"))


def test_a_limit_that_cannot_hold_exits_1_naming_it(tmp_path, capsys):
    """1 m at most 0.15 m/s in 5 s: not possible; the plan is written, the limit named."""
    over = {"task.goal": [1.0, 0.0, 0.0], "task.inverse": ["pinv"], "task.max_iterations": 40}
    run = _run_file(tmp_path, {"speed_limits": {"v": 0.15}}, **over)
    out = tmp_path / "out"
    code = main(["run", str(run), "--out", str(out)])
    err = capsys.readouterr()
    text = err.out + err.err
    assert code == 1, text
    rec = json.loads((out / "pinv" / "result.json").read_text())
    assert rec["converged"] is False and rec["constraints"]["satisfied"] is False
    assert any(n.startswith("+v <= 0.15 [m/s]") for n in rec["constraints"]["violated"])
    assert "violated: +v <= 0.15 [m/s]" in text
    assert (out / "pinv" / "trajectory.npz").exists()


def test_stop_reason_and_constraints_line_name_the_violated_limit():
    from nhplan.endogenous import reasons
    from nhplan.tasks.plan import constraints_line

    names = ("+v <= 0.15 [m/s] by 0.0694",)
    assert reasons.constraints_violated("stalled", names) == (
        "constraints violated (stalled): +v <= 0.15 [m/s] by 0.0694"
    )
    assert reasons.constraints_violated("stalled") == "constraints violated (stalled)"
    block = {"satisfied": False, "max_limit_violation": 0.0694, "min_clearance": None}
    plain = constraints_line("dc", block)
    assert plain.endswith("largest limit violation 0.0694")
    assert constraints_line("dc", {**block, "violated": list(names)}) == (
        plain + "; violated: +v <= 0.15 [m/s] by 0.0694"
    )


def test_a_walk_that_keeps_the_limits_short_of_the_goal_names_them(pioneer):
    """(1, 1, pi/2) in 5 s at most 0.15 m/s: DC keeps the cap and stops short, naming it."""
    space = EndogenousSpace(pioneer, np.zeros(3), 5.0, TrigonometricBasis(2), steps=60)
    con = SpeedLimits(pioneer, {"v": 0.15})
    res = plan_motion(space, LAM0, GOAL, constraints=[con], inverse="dc", mode="adaptive",
                      tol=1e-4, max_iterations=40)  # fmt: skip
    assert not res.converged and res.constraints.satisfied and res.error > 1e-4
    assert res.reason == "max_iterations (40); at their limits: +v <= 0.15 [m/s]"
    assert np.abs(_resampled(space, res.lam)[:, 0]).max() > 0.15 - 0.03  # it is at the cap


def test_a_run_with_caps_writes_them_and_keeps_them(tmp_path, capsys):
    """The YAML keys end to end: the resolved config.yaml has the caps as written, and the
    coefficients in result.json, resampled 10x, keep them."""
    caps = {
        "speed_limits": {"v": 0.3, "omega": 1.0},
        "acceleration_limits": {"v": 0.15, "omega": 0.3},
    }
    run = _run_file(tmp_path, caps, **{"horizon": 8.0, "steps": 200, "task.inverse": ["pinv"]})
    out = tmp_path / "out"
    code = main(["run", str(run), "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    written = yaml.safe_load((out / "config.yaml").read_text())["task"]["constraints"]
    assert written["speed_limits"] == {"v": 0.3, "omega": 1.0}
    assert written["acceleration_limits"] == {"v": 0.15, "omega": 0.3}
    rec = json.loads((out / "pinv" / "result.json").read_text())
    assert rec["converged"] and rec["constraints"] == {
        "satisfied": True, "max_limit_violation": 0.0, "min_clearance": None}  # fmt: skip
    basis = TrigonometricBasis(2)
    t = np.linspace(0.0, 8.0, 601)
    lam = np.asarray(rec["lambda"]).reshape(2, -1)
    u, ud = basis.evaluate(t, 8.0) @ lam.T, basis.derivative(t, 8.0) @ lam.T
    assert np.abs(u[:, 0]).max() == pytest.approx(0.28, abs=0.01)  # at the cap less the margin
    assert np.all(np.abs(u).max(axis=0) <= [0.3 + 1e-6, 1.0 + 1e-6])
    assert np.abs(ud[:, 0]).max() <= 0.15 + 1e-6
    with np.load(out / "pinv" / "trajectory.npz") as z:
        np.testing.assert_allclose(z["u"], basis.evaluate(z["t"], 8.0) @ lam.T, atol=1e-12)
