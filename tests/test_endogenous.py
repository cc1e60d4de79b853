"""Unit tests of the endogenous-space solver against closed forms, finite differences and the
plain-loop reference implementation of ``tests/reference.py``."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from reference import Ball, Planar3R, Unicycle, slow_metric, slow_rollout  # noqa: E402

from nhplan import InputError, NhplanError  # noqa: E402
from nhplan.endogenous import (  # noqa: E402
    EndogenousSpace,
    TrigonometricBasis,
    plan_motion,
    right_inverse,
)
from nhplan.endogenous.immobilization import directional_derivatives  # noqa: E402
from nhplan.endogenous.inverses import holonomic_dc_inverse, pseudoinverse  # noqa: E402

BALL_Q0 = [0.0, 0.0, 0.0, math.pi / 4, math.pi / 2]
PIONEER_Q0 = [1.0, 0.0, math.pi / 4]


def ball_lam0():
    lam = np.zeros(14)
    lam[0], lam[7] = 5.0, 0.1
    return lam


def pioneer_lam0():
    lam = np.zeros(18)
    lam[0], lam[2], lam[9] = 1.0, 0.5, 0.5
    return lam


@pytest.fixture(scope="module")
def ball_space():
    return EndogenousSpace(Ball(), BALL_Q0, 5.0, TrigonometricBasis(3), steps=200)


@pytest.fixture(scope="module")
def pioneer_space():
    return EndogenousSpace(Unicycle(), PIONEER_Q0, 5.0, TrigonometricBasis(4), steps=200)


# -- basis --------------------------------------------------------------------------------
@pytest.mark.parametrize("harmonics", [0, 1, 3, 4, 7])
@pytest.mark.parametrize("steps", [17, 60, 200])
def test_basis_orthonormal_on_grid_quadrature(harmonics, steps):
    T = 5.0
    space = EndogenousSpace(Unicycle(), PIONEER_Q0, T, TrigonometricBasis(harmonics), steps)
    p = space._p_nodes
    gram = p.T @ (space.weights[:, None] * p)
    assert np.abs(gram - np.eye(2 * harmonics + 1)).max() < 1e-12


def test_basis_quadrature_is_not_exact_when_grid_too_coarse():
    # N = 2H puts sin(H w t) to zero on every node: the Gram matrix loses a unit diagonal.
    H = 4
    space = EndogenousSpace(Unicycle(), PIONEER_Q0, 5.0, TrigonometricBasis(H), steps=2 * H)
    p = space._p_nodes
    gram = p.T @ (space.weights[:, None] * p)
    assert np.abs(gram - np.eye(2 * H + 1)).max() > 0.5


def test_basis_coefficient_order_matches_spec():
    T, H = 5.0, 3
    t = np.array([0.0, 0.3, 1.7, 4.2])
    p = TrigonometricBasis(H).evaluate(t, T)
    w = 2 * math.pi / T
    for row, tt in zip(p, t, strict=True):
        assert row[0] == pytest.approx(1 / math.sqrt(T), abs=1e-15)
        for k in range(1, H + 1):
            assert row[2 * k - 1] == pytest.approx(
                math.sqrt(2 / T) * math.sin(k * w * tt), abs=1e-14
            )
            assert row[2 * k] == pytest.approx(math.sqrt(2 / T) * math.cos(k * w * tt), abs=1e-14)


def test_basis_matrix_is_block_diagonal_and_gives_controls():
    rng = np.random.default_rng(1)
    basis = TrigonometricBasis(2)
    lam = rng.normal(size=10)
    t = np.linspace(0, 3, 7)
    P = basis.matrix(t, 3.0, 2)
    assert P.shape == (7, 2, 10)
    assert np.all(P[:, 0, 5:] == 0) and np.all(P[:, 1, :5] == 0)
    u = np.einsum("kis,s->ki", P, lam)
    assert np.abs(u - basis.controls(basis.evaluate(t, 3.0), lam, 2)).max() < 1e-14


def test_basis_rejects_negative_harmonics():
    with pytest.raises(InputError, match="harmonics"):
        TrigonometricBasis(-1)
    with pytest.raises(InputError, match="harmonics"):
        TrigonometricBasis(1.5)


# -- rollout, metric, Jacobian ------------------------------------------------------------
@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_fast_rollout_agrees_with_slow_reference(which, ball_space, pioneer_space):
    space = ball_space if which == "ball" else pioneer_space
    H = space.basis.harmonics
    rng = np.random.default_rng(2)
    for lam in (ball_lam0() if which == "ball" else pioneer_lam0(), rng.normal(size=space.s)):
        Q_ref = slow_rollout(space.system, space.q0, space.horizon, H, space.steps, lam)
        ev = space.evaluate(lam, jacobian=True, metric=True)
        assert np.abs(ev.q - Q_ref).max() < 1e-12
        assert np.abs(space.rollout(lam).q - Q_ref).max() < 1e-12
        assert np.abs(ev.y - space.system.k(Q_ref[-1])).max() < 1e-12


@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_metric_matches_direct_slow_quadrature(which, ball_space, pioneer_space):
    space = ball_space if which == "ball" else pioneer_space
    lam = ball_lam0() if which == "ball" else pioneer_lam0()
    ev = space.evaluate(lam, jacobian=False, metric=True)
    R_ref = slow_metric(space.system, ev.q, space.horizon, space.basis.harmonics)
    assert np.abs(ev.R - R_ref).max() < 1e-12 * max(1.0, np.abs(R_ref).max())
    assert np.allclose(ev.R, ev.R.T, atol=0)
    assert np.linalg.eigvalsh(ev.R).min() > 0


def test_metric_of_constant_inertia_is_exactly_blockdiagonal(pioneer_space):
    R = pioneer_space.metric(pioneer_lam0())
    expected = np.diag([8.67] * 9 + [0.256] * 9)
    assert np.abs(R - expected).max() < 1e-12


def test_ball_metric_depends_on_lambda(ball_space):
    R0 = ball_space.metric(ball_lam0())
    R1 = ball_space.metric(ball_lam0() + 0.5)
    assert np.abs(R1 - R0).max() > 1e-4


@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_jacobian_matches_central_differences(which, ball_space, pioneer_space):
    space = ball_space if which == "ball" else pioneer_space
    rng = np.random.default_rng(3)
    lams = [ball_lam0() if which == "ball" else pioneer_lam0(), 0.5 * rng.normal(size=space.s)]
    for lam in lams:
        y, J = space.jacobian(lam)
        eps = 1e-6
        J_fd = np.empty_like(J)
        for i in range(space.s):
            d = np.zeros(space.s)
            d[i] = eps
            J_fd[:, i] = (space.endpoint(lam + d) - space.endpoint(lam - d)) / (2 * eps)
        rel = np.abs(J - J_fd).max() / np.abs(J).max()
        assert rel < 1e-6, rel
        assert np.abs(y - space.endpoint(lam)).max() == 0.0


def test_exact_discrete_jacobian_even_on_a_coarse_grid():
    # With 7 RK4 steps the discrete map is far from the continuous one, but J is its derivative.
    space = EndogenousSpace(Ball(), BALL_Q0, 5.0, TrigonometricBasis(3), steps=7)
    lam = ball_lam0()
    _, J = space.jacobian(lam)
    eps = 1e-6
    J_fd = np.stack(
        [
            (space.endpoint(lam + eps * e) - space.endpoint(lam - eps * e)) / (2 * eps)
            for e in np.eye(14)
        ],
        axis=1,
    )
    assert np.abs(J - J_fd).max() / np.abs(J).max() < 1e-7


def test_sensitivities_on_every_node_match_finite_differences(ball_space):
    lam = ball_lam0()
    ev = ball_space.evaluate(lam, sensitivities=True)
    assert ev.S.shape == (201, 5, 14)
    assert np.abs(ev.S[-1][[0, 1, 4]] - ev.J).max() < 1e-14
    eps = 1e-6
    d = np.zeros(14)
    d[3] = eps
    dq = (ball_space.rollout(lam + d).q - ball_space.rollout(lam - d).q) / (2 * eps)
    assert np.abs(ev.S[:, :, 3] - dq).max() < 1e-7


@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_directional_derivatives_of_J_and_R_error_measured(which, ball_space, pioneer_space):
    """J' and R' along v by central differences (fd_step 1e-5): compared with a Richardson
    extrapolation of wider central differences (error O(delta^4) ~ 1e-11)."""
    space = ball_space if which == "ball" else pioneer_space
    lam = ball_lam0() if which == "ball" else pioneer_lam0()
    v = np.random.default_rng(4).normal(size=space.s)
    scale = max(1.0, np.linalg.norm(lam))
    Ja, Ra = directional_derivatives(space, lam, v, 2e-3 / scale)
    Jb, Rb = directional_derivatives(space, lam, v, 1e-3 / scale)
    J_ref, R_ref = (4 * Jb - Ja) / 3, (4 * Rb - Ra) / 3
    J1, R1 = directional_derivatives(space, lam, v)  # the step immobilize uses
    J_err = np.abs(J1 - J_ref).max() / np.abs(J_ref).max()
    assert J_err < 1e-8, J_err
    # second order: ten times the step, about a hundred times the error
    J2, _ = directional_derivatives(space, lam, v, 1e-4)
    J3, _ = directional_derivatives(space, lam, v, 1e-3)
    e2 = np.abs(J2 - J_ref).max()
    e3 = np.abs(J3 - J_ref).max()
    assert 50 < e3 / e2 < 200
    if which == "ball":
        R_err = np.abs(R1 - R_ref).max() / np.abs(R_ref).max()
        assert R_err < 1e-8, R_err
    else:  # constant F: R' = 0 up to rounding
        assert np.abs(R1).max() < 1e-6
    zJ, zR = directional_derivatives(space, lam, np.zeros(space.s))
    assert not zJ.any() and not zR.any()


# -- inverses -----------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["ball", "pioneer"])
def test_dc_is_right_inverse_and_annihilates_internal_forces(which, ball_space, pioneer_space):
    space = ball_space if which == "ball" else pioneer_space
    lam = ball_lam0() if which == "ball" else pioneer_lam0()
    ev = space.evaluate(lam, metric=True)
    J, R = ev.J, ev.R
    Rinv_JT = np.linalg.solve(R, np.eye(space.s))
    results = {}
    for name in ("dc", "pinv"):
        inv = right_inverse(J, name, R)
        assert not inv.diagnostics.singular
        Jsharp = inv.matrix()
        assert np.abs(J @ Jsharp - np.eye(space.r)).max() < 1e-10
        leak = J @ Rinv_JT @ (np.eye(space.s) - J.T @ Jsharp.T)
        results[name] = np.abs(leak).max() / np.abs(J @ Rinv_JT).max()
        v = inv.apply(np.array([1.0, -2.0, 0.5]))
        assert np.abs(v - Jsharp @ [1.0, -2.0, 0.5]).max() < 1e-12
    assert results["dc"] < 1e-10
    assert results["pinv"] > 1e-3
    # the DC inverse is the R-weighted minimum-norm solution (eq. 43's optimisation)
    w = np.array([0.3, -0.1, 0.2])
    v_dc = right_inverse(J, "dc", R).apply(w)
    null = np.linalg.svd(J)[2][space.r :].T
    rng = np.random.default_rng(5)
    for _ in range(5):
        other = v_dc + null @ rng.normal(size=null.shape[1])
        assert other @ R @ other > v_dc @ R @ v_dc
    assert np.abs(right_inverse(J, "pinv").matrix() - np.linalg.pinv(J)).max() < 1e-10


def test_holonomic_dc_inverse_eq17():
    arm = Planar3R()
    q = np.array([0.2, 1.0, -0.4])
    J, M = arm.J(q), arm.M(q)
    Jdc = holonomic_dc_inverse(J, M)
    Minv = np.linalg.inv(M)
    expected = Minv @ J.T @ np.linalg.inv(J @ Minv @ J.T)
    assert np.abs(Jdc - expected).max() < 1e-12
    assert np.abs(J @ Minv @ (np.eye(3) - J.T @ Jdc.T)).max() < 1e-12
    Jp = pseudoinverse(J)
    assert np.abs(J @ Minv @ (np.eye(3) - J.T @ Jp.T)).max() > 1e-2


def test_damped_inverse_and_diagnostics():
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1e-9, 0.0]])
    inv = right_inverse(J, "pinv")
    assert inv.diagnostics.singular and "singular Jacobian" in inv.diagnostics.reason
    assert inv.diagnostics.sigma_min == pytest.approx(1e-9, rel=1e-6)
    damped = right_inverse(J, "pinv", damping=1e-3)
    v = damped.apply(np.array([1.0, 1.0]))
    assert np.all(np.isfinite(v)) and np.abs(v).max() < 1e3
    assert damped.diagnostics.damping == 1e-3
    good = right_inverse(np.array([[2.0, 0.0], [0.0, 1.0]]), "dc", np.diag([1.0, 4.0]))
    assert good.diagnostics.condition == pytest.approx(16.0)  # D = diag(4, 1/4)
    sing_R = right_inverse(np.eye(2), "dc", np.diag([1.0, -1.0]))
    assert sing_R.diagnostics.singular and not sing_R.usable
    with pytest.raises(InputError):
        right_inverse(J, "dc")
    with pytest.raises(InputError, match="inverse"):
        right_inverse(J, "transpose")


# -- planner behaviour --------------------------------------------------------------------
def test_plan_callback_history_and_record(pioneer_space):
    seen = []
    goal = pioneer_space.endpoint(pioneer_lam0()) + np.array([0.1, -0.1, 0.2])
    res = plan_motion(
        pioneer_space,
        pioneer_lam0(),
        goal,
        gamma=0.5,
        record_lam=True,
        callback=lambda i, e: seen.append((i, e)),
    )
    assert res.converged and res.reason == "converged" and res.error < 1e-4
    assert [i for i, _ in seen] == list(range(1, res.iterations + 1))
    assert np.allclose([e for _, e in seen], res.error_history[1:])
    assert res.lam_history.shape == (res.iterations + 1, 18)
    assert np.abs(pioneer_space.endpoint(res.lam) - goal).max() < 1e-4
    assert res.jacobian_evaluations == res.iterations + 1
    # with gamma = 0.5 the error halves per step, up to the non-linearity
    ratios = res.error_history[1:] / res.error_history[:-1]
    assert np.all(ratios < 0.6)
    assert np.abs(res.trajectory.q - pioneer_space.rollout(res.lam).q).max() == 0


def test_plan_stops_on_max_iterations_and_time_limit(ball_space):
    goal = [1.0, 0.0, -math.pi / 2]
    res = plan_motion(ball_space, ball_lam0(), goal, max_iterations=3)
    assert not res.converged and res.iterations == 3 and "max_iterations" in res.reason
    assert len(res.error_history) == 4 and np.all(np.isfinite(res.error_history))
    res = plan_motion(ball_space, ball_lam0(), goal, time_limit_s=1e-9)
    assert not res.converged and "time limit" in res.reason and res.iterations <= 1


def test_plan_zero_controls_singular_stops_or_damps(pioneer_space):
    goal = [1.5, 0.3, 1.0]
    res = plan_motion(pioneer_space, np.zeros(18), goal)
    assert not res.converged and "singular Jacobian" in res.reason and "sigma_min" in res.reason
    assert res.iterations == 0 and np.all(np.isfinite(res.lam))
    res = plan_motion(
        pioneer_space, np.zeros(18), goal, damping=1e-2, gamma=0.5, mode="fixed", max_iterations=200
    )
    assert res.damping[0] == 1e-2 and np.all(np.isfinite(res.condition_history))
    assert np.all(np.isfinite(res.error_history)) and np.all(np.isfinite(res.lam))
    assert res.converged


class _WrongJacobian(Ball):
    """A ball whose reported output Jacobian has the wrong sign: the iteration walks uphill."""

    def C(self, q):
        return -super().C(q)


class _Exploding(Unicycle):
    def G(self, q):
        G = super().G(q)
        return G * np.nan if abs(q[0]) > 1.3 else G


def test_plan_divergence_and_non_finite_are_reported():
    space = EndogenousSpace(_WrongJacobian(), BALL_Q0, 5.0, TrigonometricBasis(3), 50)
    res = plan_motion(
        space,
        ball_lam0(),
        [1.0, 0.0, -math.pi / 2],
        gamma=0.5,
        divergence_factor=3.0,
        max_iterations=200,
    )
    assert not res.converged and res.reason.startswith("diverged")
    assert np.all(np.isfinite(res.lam)) and np.isfinite(res.error)
    space = EndogenousSpace(_Exploding(), PIONEER_Q0, 5.0, TrigonometricBasis(1), 50)
    lam = np.zeros(6)
    lam[0], lam[3] = 0.1, 0.01
    res = plan_motion(space, lam, [3.0, 1.0, 0.5], gamma=1.0, max_iterations=50)
    assert not res.converged and "non-finite" in res.reason
    assert np.all(np.isfinite(res.lam)) and np.all(np.isfinite(res.trajectory.q))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(goal=[1.0, 0.0]), "goal"),
        (dict(goal=[1.0, np.nan, 0.0]), "goal"),
        (dict(inverse="transpose"), "inverse"),
        (dict(mode="newton"), "mode"),
        (dict(gamma=0.0), "gamma"),
        (dict(gamma=1.5), "gamma"),
        (dict(tol=-1.0), "tol"),
        (dict(max_iterations=-1), "max_iterations"),
        (dict(damping=-0.1), "damping"),
        (dict(time_limit_s=0.0), "time_limit_s"),
        (dict(lam0=np.ones(13)), "lam0"),
        (dict(lam0=np.full(14, np.inf)), "lam0"),
    ],
)
def test_plan_rejects_bad_input(ball_space, kwargs, match):
    args = dict(lam0=ball_lam0(), goal=[1.0, 0.0, -math.pi / 2])
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        plan_motion(ball_space, **args)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(q0=[0.0, 0.0]), "q0"),
        (dict(q0=[0.0, np.nan, 0.0]), "q0"),
        (dict(horizon=0.0), "horizon"),
        (dict(horizon=-1.0), "horizon"),
        (dict(horizon="long"), "horizon"),
        (dict(steps=0), "steps"),
        (dict(steps=2.5), "steps"),
        (dict(basis="trig"), "basis"),
    ],
)
def test_space_rejects_bad_input(kwargs, match):
    args = dict(q0=PIONEER_Q0, horizon=5.0, basis=TrigonometricBasis(2), steps=20)
    args.update(kwargs)
    with pytest.raises(InputError, match=match):
        EndogenousSpace(Unicycle(), **args)


def test_space_rejects_bad_lambda(pioneer_space):
    for bad in (np.ones(17), np.full(18, np.nan), "abc", np.ones((18, 1))):
        with pytest.raises(NhplanError):
            pioneer_space.endpoint(bad)


def test_ball_on_the_pole_singular_metric_stops_or_damps():
    # q4 = 0 and u2 = 0: the ball stays on the north pole, F = diag(0, .) and R is singular
    space = EndogenousSpace(Ball(), [0, 0, 0, 0, 0], 5.0, TrigonometricBasis(3), 200)
    lam = np.zeros(14)
    lam[0] = 1.0
    goal = [1.0, 0.0, -math.pi / 2]
    assert np.abs(space.rollout(lam).q[:, 3]).max() == 0.0
    res = plan_motion(space, lam, goal, inverse="dc")
    assert not res.converged and "singular metric" in res.reason and res.iterations == 0
    res = plan_motion(space, lam, goal, inverse="pinv")  # R unused, but J loses rank too
    assert not res.converged and "singular Jacobian" in res.reason
    for inverse in ("dc", "pinv"):
        res = plan_motion(space, lam, goal, inverse=inverse, mode="adaptive", damping=1e-3)
        assert res.converged and res.error < 1e-4 and res.damping[0] == 1e-3
        assert np.all(np.isfinite(res.lam)) and np.all(np.isfinite(res.condition_history))


# -- the solver's options: one object, checked once -----------------------------------------
def test_plan_options_object_and_keywords_give_the_same_walk(ball_space):
    from nhplan.endogenous import PlanOptions

    goal = [1.0, 0.0, -math.pi / 2]
    by_kw = plan_motion(ball_space, ball_lam0(), goal, mode="adaptive", tol=1e-6)
    opts = PlanOptions(mode="adaptive", tol=1e-6)
    by_obj = plan_motion(ball_space, ball_lam0(), goal, options=opts)
    assert by_kw.converged and by_kw.error < 1e-6
    assert np.array_equal(by_kw.lam, by_obj.lam) and by_kw.iterations == by_obj.iterations
    # keywords replace the fields of the object: a tolerance 100x looser stops earlier
    loose = plan_motion(ball_space, ball_lam0(), goal, options=opts, tol=1e-4)
    assert loose.error < 1e-4 and loose.iterations <= by_obj.iterations
    assert opts.tol == 1e-6  # frozen: the object given is not changed


def test_plan_options_validated_once_with_fields():
    from nhplan import OptionError
    from nhplan.endogenous import PlanOptions

    assert PlanOptions().gamma == 0.02 and PlanOptions().tol == 1e-4
    assert PlanOptions(mode="adaptive", gamma=1.5).gamma == 1.5  # > 1 only refused in fixed
    for kw, name, expected in [
        ({"gamma": 1.5}, "gamma", "a number in (0, 1] in fixed mode"),
        ({"gamma": 0.0, "mode": "adaptive"}, "gamma", "a number > 0"),
        ({"tol": -1.0}, "tol", "a number > 0"),
        ({"tol": math.nan}, "tol", "a finite number > 0"),
        ({"damping": -0.1}, "damping", "a number >= 0"),
        ({"max_iterations": 2.5}, "max_iterations", "an integer >= 0"),
        ({"mode": "newton"}, "mode", "one of ['fixed', 'adaptive']"),
    ]:
        with pytest.raises(OptionError) as info:
            PlanOptions(**kw)
        assert isinstance(info.value, InputError)
        assert (info.value.name, info.value.expected) == (name, expected)
        assert str(info.value).startswith(f"plan_motion: {name}: expected {expected}")


def test_plan_motion_refuses_unknown_keywords_and_non_options(ball_space):
    with pytest.raises(TypeError, match="tolerance"):
        plan_motion(ball_space, ball_lam0(), [1.0, 0.0, 0.0], tolerance=1e-4)
    with pytest.raises(InputError, match="PlanOptions"):
        plan_motion(ball_space, ball_lam0(), [1.0, 0.0, 0.0], options={"tol": 1e-4})


def test_non_finite_start_is_a_rollout_error_naming_lam0(ball_space):
    from nhplan import RolloutError

    lam = ball_lam0()
    lam[0] = 1e300  # finite coefficients whose rollout overflows
    with pytest.raises(RolloutError) as info, np.errstate(all="ignore"):
        plan_motion(ball_space, lam, [1.0, 0.0, 0.0])
    assert info.value.argument == "lam0" and isinstance(info.value, InputError)


def test_immobilize_dispatches_to_the_endogenous_and_holonomic_functions(pioneer_space):
    import nhplan
    from nhplan.endogenous import ImmobilizeOptions, immobilize_endogenous

    f0 = np.zeros(18)
    f0[1] = 0.3
    kw = dict(theta_end=0.2, samples=5, rtol=1e-8, atol=1e-10)
    a = nhplan.immobilize(pioneer_space, pioneer_lam0(), f0, **kw)
    b = immobilize_endogenous(pioneer_space, pioneer_lam0(), f0, options=ImmobilizeOptions(**kw))
    assert np.array_equal(a.lam, b.lam) and a.completed and a.max_drift < 1e-8
    arm = nhplan.load_system(
        Path(__file__).parent.parent / "urdf" / "planar_3r.urdf", kind="manipulator", frame="ee"
    )
    q0, f = [0.0, math.pi / 3, 0.0], [0.0, 0.0981, 0.0]
    h1 = nhplan.immobilize(arm, q0, f, duration=0.5, samples=5)
    h2 = nhplan.immobilize_holonomic(arm, q0, f, options=ImmobilizeOptions(duration=0.5, samples=5))
    assert np.array_equal(h1.lam, h2.lam) and h1.theta[-1] == 0.5 and h1.max_drift < 1e-6
    with pytest.raises(InputError, match="duration"):
        nhplan.immobilize_holonomic(arm, q0, f)
    with pytest.raises(InputError, match="EndogenousSpace or a holonomic system"):
        nhplan.immobilize(Unicycle(), [0.0, 0.0, 0.0], f)
