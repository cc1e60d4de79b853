"""The compiled path (numba kernels + fused rollout) against the NumPy reference path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import nhplan
from nhplan.endogenous.backend import BatchMetric, NumpyRollout
from nhplan.systems import kernels

ROOT = Path(__file__).resolve().parents[1]

CASES = {
    "ball": ("urdf/rolling_ball.urdf", "rolling_ball", {}, [0, 0, 0, np.pi / 4, np.pi / 2]),
    "pioneer": ("urdf/pioneer2dx.urdf", "differential_drive", {}, [1, 0, np.pi / 4]),
    "car": ("urdf/car.urdf", "car", {}, [0, 0, 0.3, 0.1]),
    "arm": ("urdf/planar_3r.urdf", "manipulator", {"frame": "ee"}, [0, np.pi / 3, 0]),
}

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is not importable")


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    path, kind, opts, q0 = CASES[request.param]
    return request.param, nhplan.load_system(ROOT / path, kind=kind, **opts), np.array(q0, float)


def test_kernel_matches_the_numpy_methods(case):
    name, system, _ = case
    kind, prm = system.numba_kernel()
    rng = np.random.default_rng(7)
    n, m = system.n, system.m
    for _ in range(20):
        q = rng.uniform(-1.2, 1.2, n)
        u = rng.normal(size=m)
        f, A, G = np.full(n, np.nan), np.full((n, n), np.nan), np.full((n, m), np.nan)
        kernels.kinematics(kind, q, u, prm, f, A, G)
        np.testing.assert_allclose(G, system.G(q), rtol=0, atol=1e-14, err_msg=name)
        np.testing.assert_allclose(f, system.G(q) @ u, rtol=0, atol=1e-14, err_msg=name)
        np.testing.assert_allclose(A, system.dGu_dq(q, u), rtol=0, atol=1e-14, err_msg=name)


def test_mobile_manipulator_kernel_matches():
    system = nhplan.load_system(
        "erd:tiago_description/robots/tiago_no_hand.urdf",
        kind="mobile_manipulator",
        frame="arm_tool_link",
    )
    kind, prm = system.numba_kernel()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-1, 1, system.n)
        u = rng.normal(size=system.m)
        f, A, G = np.zeros(system.n), np.zeros((system.n, system.n)), np.zeros((system.n, system.m))
        kernels.kinematics(kind, q, u, prm, f, A, G)
        np.testing.assert_allclose(G, system.G(q), atol=1e-14)
        np.testing.assert_allclose(f, system.G(q) @ u, atol=1e-14)
        np.testing.assert_allclose(A, system.dGu_dq(q, u), atol=1e-14)


def test_compiled_rollout_equals_numpy_rollout(case):
    name, system, q0 = case
    basis = nhplan.TrigonometricBasis(harmonics=2)
    fast = nhplan.EndogenousSpace(system, q0, horizon=3.0, basis=basis, steps=60)
    assert fast.compiled, f"{name}: expected the compiled rollout"
    slow = nhplan.EndogenousSpace(system, q0, horizon=3.0, basis=basis, steps=60)
    slow.backend = slow.backend._replace(rollout=NumpyRollout(system))  # the NumPy path
    lam = np.random.default_rng(11).normal(scale=0.4, size=fast.s)
    a = fast.evaluate(lam, jacobian=True, metric=True, sensitivities=True)
    b = slow.evaluate(lam, jacobian=True, metric=True, sensitivities=True)
    scale = 1.0 + np.abs(b.S).max()
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.S, b.S, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(a.J, b.J, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(a.R, b.R, rtol=0, atol=1e-12)
    # and the final-sensitivity-only path gives the same Jacobian
    c = fast.evaluate(lam, jacobian=True)
    np.testing.assert_allclose(c.J, a.J, rtol=0, atol=1e-13 * scale)


@pytest.mark.parametrize("name", ["ball", "pioneer"])
def test_compiled_metric_kernel_equals_pinocchio_F(name):
    path, kind, opts, q0 = CASES[name]
    system = nhplan.load_system(ROOT / path, kind=kind, **opts)
    spec = system.numba_metric_kernel()
    assert spec is not None, "M is constant for this kind, so F has a compiled kernel"
    kind, prm = spec
    rng = np.random.default_rng(5)
    F, work = np.empty((system.m, system.m)), np.empty(64)
    for _ in range(20):
        q = rng.uniform(-2, 2, system.n)
        kernels.inertia(kind, q, prm, F, work)
        # the Pinocchio path: V^T crba(q_pin) V, not the cached M
        V = system.pin_velocity_map(q)
        F_pin = V.T @ system.robot.mass_matrix(system.pin_configuration(q)) @ V
        np.testing.assert_allclose(F, F_pin, rtol=0, atol=1e-12)


def test_compiled_metric_equals_numpy_metric():
    path, kind, opts, q0 = CASES["ball"]
    system = nhplan.load_system(ROOT / path, kind=kind, **opts)
    space = nhplan.EndogenousSpace(system, q0, 5.0, nhplan.TrigonometricBasis(3), steps=80)
    assert space.compiled.metric is not None
    lam = np.random.default_rng(2).normal(size=space.s)
    Q = space.evaluate(lam, jacobian=False).q
    R_fast = space.metric_from_states(Q)
    space.backend = space.backend._replace(metric=BatchMetric(system))  # the NumPy F_batch path
    R_np = space.metric_from_states(Q)
    np.testing.assert_allclose(R_fast, R_np, rtol=0, atol=1e-14)
