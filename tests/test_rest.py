"""``task.rest: true`` (the rest basis) and ``horizon: auto`` (time rescaling)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from cli_helpers import cli, one_line_error
from conftest import CONFIGS, absolute_run
from helpers import central_differences, system

from nhplan.config import load_run
from nhplan.constraints import VelocityLimits
from nhplan.endogenous import EndogenousSpace, RestBasis, TrigonometricBasis, plan_motion
from nhplan.endogenous.backend import reference_backend
from nhplan.endogenous.fixed_compiled import covers
from nhplan.endogenous.options import PlanOptions
from nhplan.endogenous.rescale import (
    nominal_horizon,
    resample_times,
    rescaled_coefficients,
    time_scale,
)
from nhplan.run import execute_run

RNG = np.random.default_rng(23)


# -- the basis --------------------------------------------------------------------------------
@pytest.mark.parametrize("harmonics", [1, 2, 5])
@pytest.mark.parametrize("T", [0.7, 5.0])
def test_rest_basis_is_orthonormal_and_vanishes_at_both_ends(harmonics, T):
    basis = RestBasis(TrigonometricBasis(harmonics))
    assert basis.s_per_input == 2 * harmonics
    # the periodic trapezoid rule on N > 2 * (2H) intervals integrates the products exactly
    N = 64
    t = np.linspace(0.0, T, N + 1)
    w = np.full(N + 1, T / N)
    w[0] = w[-1] = 0.5 * T / N
    p = basis.evaluate(t, T)
    gram = p.T @ (w[:, None] * p)
    np.testing.assert_allclose(gram, np.eye(basis.s_per_input), rtol=0, atol=1e-12)
    ends = basis.evaluate(np.array([0.0, T]), T)
    assert np.abs(ends).max() < 1e-12
    # N^T N = I, and the projection of a full-basis lam is N N^T lam (idempotent)
    np.testing.assert_allclose(basis.null.T @ basis.null, np.eye(2 * harmonics), atol=1e-14)
    lam = RNG.normal(size=2 * (2 * harmonics + 1))
    proj = basis.expand(basis.reduce(lam, 2), 2)
    np.testing.assert_allclose(basis.expand(basis.reduce(proj, 2), 2), proj, atol=1e-14)
    full = TrigonometricBasis(harmonics).evaluate(np.array([0.0]), T)
    assert abs((proj.reshape(2, -1) @ full[0]).max()) < 1e-12  # u(0) = 0 in the full basis


def test_basis_derivative_is_the_time_derivative():
    T = 3.0
    for basis in (TrigonometricBasis(3), RestBasis(TrigonometricBasis(3))):
        t = np.linspace(0.1, 2.9, 7)
        eps = 1e-6
        fd = (basis.evaluate(t + eps, T) - basis.evaluate(t - eps, T)) / (2 * eps)
        np.testing.assert_allclose(basis.derivative(t, T), fd, rtol=0, atol=1e-8)


def test_rest_basis_refuses_constant_controls():
    with pytest.raises(Exception, match="harmonics >= 1"):
        RestBasis(TrigonometricBasis(0))


# -- the space with the rest basis ------------------------------------------------------------
@pytest.mark.parametrize("name", ["pioneer", "ball"])
def test_rest_jacobian_equals_finite_differences_and_numpy_reference(name):
    sys_ = system(name)
    basis = RestBasis(TrigonometricBasis(2))
    space = EndogenousSpace(sys_, np.zeros(sys_.n), 4.0, basis, steps=80)
    assert space.compiled is not None  # the compiled rollout takes the rest basis as arrays
    mu = 0.3 * RNG.normal(size=space.s)
    y, J = space.jacobian(mu)
    fd = central_differences(space.endpoint, mu)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7)
    ref = EndogenousSpace(sys_, np.zeros(sys_.n), 4.0, basis, steps=80)
    ref.backend = reference_backend(sys_)
    y_ref, J_ref = ref.jacobian(mu)
    np.testing.assert_allclose(y, y_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(J, J_ref, rtol=0, atol=1e-11)
    u = space.controls(mu)
    assert abs(u[0]).max() < 1e-12 and abs(u[-1]).max() < 1e-12


def _run(tmp_path, stem, overrides, name="run.yaml"):
    import yaml

    data = absolute_run(CONFIGS / f"{stem}.yaml", overrides)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("stem", ["pioneer_plan", "ball_planning"])
def test_rest_plans_converge_at_rest(tmp_path, stem):
    path = _run(tmp_path, stem, {"task.rest": True, "task.inverse": "dc",
                                 "output": {"animation": False, "plots": False}})  # fmt: skip
    config = load_run(path)
    (outcome,) = execute_run(config, tmp_path / "out")
    rec = json.loads((tmp_path / "out" / "dc" / "result.json").read_text())
    assert rec["converged"] is True and rec["error"] < config.task.options.tol
    data = np.load(tmp_path / "out" / "dc" / "trajectory.npz")
    t, u = data["t"], data["u"]
    assert np.abs(u[0]).max() < 1e-12 and np.abs(u[-1]).max() < 1e-12
    assert np.abs(u).max() > 0.05  # it moves
    # lambda is in the full basis: s = m (2H + 1), and u = P(t) lambda on the written grid
    full = TrigonometricBasis(config.basis.harmonics)
    m = u.shape[1]
    lam = np.asarray(rec["lambda"])
    assert lam.size == full.size(m)
    np.testing.assert_allclose(full.controls(full.evaluate(t, t[-1]), lam, m), u, atol=1e-12)
    assert config.to_dict()["task"]["rest"] is True


def test_rest_refuses_zero_harmonics(tmp_path):
    path = _run(tmp_path, "ball_planning", {"task.rest": True, "basis.harmonics": 0,
                                            "lambda0": [0.1, 0.0]})  # fmt: skip
    line = one_line_error(cli("run", path, "--out", tmp_path / "out"), "run")
    assert "task.rest" in line and "harmonics" in line
    assert not (tmp_path / "out").exists()


# -- time rescaling ---------------------------------------------------------------------------
@pytest.mark.parametrize("c", [0.4, 1.7])
def test_rescaled_plan_has_the_same_states_at_the_rescaled_times(c):
    sys_ = system("pioneer")
    T, steps = 4.0, 120
    basis = RestBasis(TrigonometricBasis(2))
    space = EndogenousSpace(sys_, np.zeros(3), T, basis, steps=steps)
    lam = 0.4 * RNG.normal(size=space.s)
    q = space.rollout(lam).q
    scaled = EndogenousSpace(sys_, np.zeros(3), c * T, basis, steps=steps)
    lam_c = rescaled_coefficients(lam, c)
    traj = scaled.rollout(lam_c)
    np.testing.assert_allclose(traj.t, c * space.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.q, q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.u * c, space.rollout(lam).u, rtol=0, atol=1e-12)


def test_time_scale_puts_the_largest_speed_and_acceleration_on_the_cap():
    basis, T, steps, m = TrigonometricBasis(3), 5.0, 100, 2
    lam = RNG.normal(size=basis.size(m))
    A = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.3]])
    b = np.array([0.3, 1.0, 0.4])
    for speed, accel in [([(A, b)], []), ([], [(A, b)]), ([(A, b)], [(A[:1], b[:1] / 5)])]:
        c = time_scale(basis, T, steps, lam, m, speed, accel)
        Tc, lam_c = c * T, rescaled_coefficients(lam, c)
        t = resample_times(Tc, steps)
        u = basis.controls(basis.evaluate(t, Tc), lam_c, m)
        du = basis.controls(basis.derivative(t, Tc), lam_c, m)
        ratios = [np.max(np.abs(u @ A_.T) / b_) for A_, b_ in speed]
        ratios += [np.max(np.abs(du @ A_.T) / b_) for A_, b_ in accel]
        # on the cap to within what the controls can reach between two samples
        assert 1.0 - 1e-3 < max(ratios) <= 1.0 + 1e-12
    # a much finer resample than the grid the scale is computed on stays within the caps
    for speed, accel in [([(A, b)], []), ([], [(A, b)])]:
        c = time_scale(basis, T, steps, lam, m, speed, accel)
        fine = np.linspace(0.0, c * T, 200001)
        lam_c = rescaled_coefficients(lam, c)
        p = basis.derivative(fine, c * T) if accel else basis.evaluate(fine, c * T)
        assert np.max(np.abs(basis.controls(p, lam_c, m) @ A.T) / b) <= 1.0 + 1e-12


def test_derivative_bound_bounds_the_controls_derivatives():
    basis, T, m = TrigonometricBasis(4), 3.0, 2
    lam = RNG.normal(size=basis.size(m))
    t = np.linspace(0.0, T, 40001)
    du = basis.controls(basis.derivative(t, T), lam, m)
    d2 = np.gradient(du, t, axis=0)
    bound = basis.derivative_bound(lam, m, T, 2)
    assert np.all(np.abs(d2).max(axis=0) <= bound)
    assert np.all(np.abs(du).max(axis=0) <= basis.derivative_bound(lam, m, T, 1) + 1e-12)
    rest = RestBasis(basis)
    mu = RNG.normal(size=rest.size(m))
    np.testing.assert_array_equal(rest.derivative_bound(mu, m, T, 2),
                                  basis.derivative_bound(rest.expand(mu, m), m, T, 2))  # fmt: skip


def test_nominal_horizon():
    A = np.array([[1.0, 0.0]])
    assert nominal_horizon(2.0, [(A, np.array([0.5]))]) == pytest.approx(8.0)
    assert nominal_horizon(2.0, (), [(A, np.array([0.5]))]) == pytest.approx(8.0)
    assert nominal_horizon(0.0, [(A, np.array([0.5]))]) == 1.0


CAR_AUTO = {
    "horizon": "auto",
    "task.rest": True,
    "task.inverse": "dc",
    "task.goal": [1.0, 0.3, 0.0],
    "task.constraints": {"limits": True, "velocity_limits": True},
    "task.max_iterations": 100,
    "output": {"animation": False, "plots": False},
}


def test_auto_horizon_puts_the_steering_rate_on_its_limit(tmp_path):
    import yaml

    data = absolute_run(CONFIGS / "car_parallel_park_limited.yaml", CAR_AUTO)
    data.pop("world")
    path = tmp_path / "car.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    config = load_run(path)
    execute_run(config, tmp_path / "out", notify=lambda line: None)
    rec = json.loads((tmp_path / "out" / "dc" / "result.json").read_text())
    npz = np.load(tmp_path / "out" / "dc" / "trajectory.npz")
    assert rec["converged"] is True and rec["constraints"]["satisfied"] is True
    T = rec["horizon"]
    assert T == npz["t"][-1] and T > 0
    assert np.abs(npz["u"][0]).max() < 1e-12 and np.abs(npz["u"][-1]).max() < 1e-12
    # the re-evaluated plan (full basis, the reported horizon) has its largest joint speed
    # on the limit at the dense check's points: the shortest horizon
    sys_ = system("car")
    space = EndogenousSpace(sys_, np.zeros(4), T, TrigonometricBasis(3), steps=config.steps)
    with warnings.catch_warnings():  # the car's wheels set no velocity limit
        warnings.simplefilter("ignore")
        vel = VelocityLimits(sys_)
    ev = space.evaluate(np.asarray(rec["lambda"]), jacobian=False, constraints=[vel])
    np.testing.assert_allclose(ev.q, npz["q"], rtol=0, atol=1e-9)
    Q = np.vstack([ev.Q_stage.reshape(-1, 4), ev.q[-1:]])
    U = np.vstack([ev.U_stage.reshape(-1, 2), ev.u[-1:]])
    g = vel.values(Q, U)
    assert np.max(g) == pytest.approx(0.0, abs=1e-9)
    assert config.to_dict()["horizon"] == "auto"


def test_auto_horizon_without_a_velocity_limit_is_refused(tmp_path):
    path = _run(tmp_path, "pioneer_plan", {"horizon": "auto"})
    line = one_line_error(cli("run", path, "--out", tmp_path / "out"), "run")
    assert "horizon" in line and "auto needs a speed, velocity or acceleration limit" in line
    assert not (tmp_path / "out").exists()


def test_auto_horizon_refused_for_an_immobilization(tmp_path):
    path = _run(tmp_path, "pioneer_immobilization", {"horizon": "auto"})
    line = one_line_error(cli("run", path, "--out", tmp_path / "out"), "run")
    assert "horizon" in line


# -- without the new keys ---------------------------------------------------------------------
def test_run_without_the_new_keys_is_the_plain_solver(tmp_path):
    quiet = {"animation": False, "plots": False}
    overrides = {"steps": 60, "task.max_iterations": 40, "task.inverse": "dc", "output": quiet}
    path = _run(tmp_path, "ball_planning", overrides)
    config = load_run(path)
    assert config.rest is False and config.to_dict()["task"]["rest"] is False
    execute_run(config, tmp_path / "out")
    rec = json.loads((tmp_path / "out" / "dc" / "result.json").read_text())
    sys_ = system("ball")
    space = EndogenousSpace(sys_, np.asarray(config.q0), config.horizon,
                            TrigonometricBasis(config.basis.harmonics), steps=60)  # fmt: skip
    res = plan_motion(space, np.asarray(config.lambda0), np.asarray(config.task.goal),
                      options=config.task.options_for("dc"))  # fmt: skip
    assert rec["lambda"] == [float(v) for v in res.lam]
    assert rec["error"] == float(res.error) and "horizon" not in rec


def test_rest_fixed_mode_compiled_loop_equals_the_python_walk():
    sys_ = system("ball")
    basis = RestBasis(TrigonometricBasis(3))
    space = EndogenousSpace(sys_, np.zeros(sys_.n), 5.0, basis, steps=60)
    lam0 = 0.2 * np.ones(space.s)
    goal = np.asarray(space.endpoint(0.1 * np.arange(space.s) / space.s + lam0)[:])
    opts = {"mode": "fixed", "gamma": 0.05, "max_iterations": 60, "tol": 1e-12}
    assert covers(space, PlanOptions(**opts))  # the compiled loop takes the rest basis
    fast = plan_motion(space, lam0, goal, fixed_compiled=True, **opts)
    slow = plan_motion(space, lam0, goal, fixed_compiled=False, **opts)
    assert fast.iterations == slow.iterations == 60
    np.testing.assert_allclose(fast.lam, slow.lam, rtol=0, atol=1e-10)
    assert fast.error < 0.5 * slow.error_history[0]


def test_rescaling_is_checked_again_and_says_what_failed():
    from types import SimpleNamespace

    from nhplan.constraints import JointLimits
    from nhplan.tasks.base import build_space
    from nhplan.tasks.timing import rescale

    sys_ = system("car")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        vel, pos = VelocityLimits(sys_), JointLimits(sys_)
    cfg = SimpleNamespace(q0=(0.0, 0.0, 0.0, 0.0), horizon="auto", rest=False, steps=60,
                          basis=SimpleNamespace(harmonics=2))  # fmt: skip
    space = build_space(cfg, sys_, horizon=4.0)
    lam0 = np.zeros(space.s)
    lam0[0], lam0[6] = 0.3, 0.3
    goal = np.array([1.0, 0.8, 0.0])
    walked = plan_motion(space, lam0, goal, mode="adaptive", tol=1e-6, max_iterations=200,
                         max_steps=3200)  # fmt: skip
    assert walked.converged
    steer = np.abs(walked.trajectory.q[:, 3]).max()
    ok = rescale(cfg, sys_, walked, space, goal, [vel], tol=1e-6)
    assert ok.converged and ok.constraints.satisfied and ok.error < 1e-6
    T = ok.trajectory.t[-1]
    np.testing.assert_allclose(ok.trajectory.q, walked.trajectory.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ok.lam, walked.lam / np.sqrt(T / 4.0), rtol=0, atol=1e-14)
    tight = rescale(cfg, sys_, walked, space, goal, [vel], tol=0.5 * walked.error)
    assert not tight.converged and "above the tolerance after rescaling to T =" in tight.reason
    assert steer > 0.7  # the walk did not see the steering limit: the re-check finds it
    bad = rescale(cfg, sys_, walked, space, goal, [vel, pos], tol=1e-6)
    assert not bad.converged and not bad.constraints.satisfied
    assert bad.reason.startswith("constraints violated after rescaling")


def test_auto_horizon_puts_the_largest_speed_on_its_cap(tmp_path):
    from nhplan.constraints.controls import SpeedLimits

    quiet = {"animation": False, "plots": False}
    path = _run(tmp_path, "pioneer_plan", {"horizon": "auto", "task.rest": True, "output": quiet})
    config = load_run(path, check_system=False)
    sys_ = system("pioneer")
    caps = SpeedLimits(sys_, {"v": 0.3, "omega": 1.0})
    result = config.task.solve(config, sys_, "dc", None, [caps])
    fields = config.task.record_fields(config, result)
    T = fields["horizon"]
    assert result.converged and result.constraints.satisfied and T == result.trajectory.t[-1]
    full = TrigonometricBasis(config.basis.harmonics)
    t = resample_times(T, config.steps)
    u = full.controls(full.evaluate(t, T), result.lam, 2)
    ratio = np.abs(u).max(axis=0) / caps.caps_array()
    assert 1.0 - 1e-3 < ratio.max() <= 1.0 + 1e-12
    np.testing.assert_allclose(u[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(result.y, config.task.goal, atol=config.task.options.tol)


def test_a_plan_that_does_not_move_is_not_rescaled_and_says_so():
    from types import SimpleNamespace

    from nhplan.constraints.controls import SpeedLimits
    from nhplan.tasks.base import build_space
    from nhplan.tasks.timing import rescale

    sys_ = system("pioneer")
    cfg = SimpleNamespace(q0=(0.0, 0.0, 0.0), horizon="auto", rest=False, steps=40,
                          basis=SimpleNamespace(harmonics=1))  # fmt: skip
    space = build_space(cfg, sys_, horizon=2.0)
    goal = np.zeros(3)
    walked = plan_motion(space, np.zeros(space.s), goal, mode="adaptive", tol=1e-6)
    caps = SpeedLimits(sys_, {"v": 0.3, "omega": 1.0})
    out = rescale(cfg, sys_, walked, space, goal, [caps], tol=1e-6)
    assert not out.converged and out.reason.startswith("not rescaled (")
    assert out.constraints.satisfied  # checked as it is: zero controls keep the caps
    assert out.trajectory.t[-1] == 2.0
