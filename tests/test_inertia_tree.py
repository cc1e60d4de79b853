"""The compiled F of posture-dependent systems (nhplan.systems.inertia_tree): the same F and R
as the NumPy path through Pinocchio's crba, and the kinetic energy Pinocchio computes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import nhplan
from nhplan.endogenous.backend import TreeMetric, reference_backend
from nhplan.systems import kernels

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba not importable")

ROOT = Path(__file__).resolve().parents[1]
TIAGO = "erd:tiago_description/robots/tiago_no_hand.urdf"
ARM = ["torso_lift_joint", "arm_1_joint", "arm_2_joint", "arm_3_joint", "arm_4_joint"]


@pytest.fixture(scope="module", params=["tiago", "tiago_fixed_wrist", "car"])
def system(request):
    if request.param == "car":
        return nhplan.load_system(ROOT / "urdf/car.urdf", kind="car")
    fixed = {"arm_5_joint": -1.57, "arm_6_joint": 1.37} if request.param.endswith("wrist") else None
    return nhplan.load_system(
        TIAGO, kind="mobile_manipulator", frame="arm_tool_link", joints=ARM, fixed=fixed
    )


def states(system, count=8, seed=3):
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-1.2, 1.2, size=(count, system.n))
    Q[:, :2] *= 5.0  # the base far from the origin: its pose must not matter
    return Q


def test_the_compiled_form_is_used(system):
    tm = system.numba_tree_metric()
    assert tm is not None
    if tm.tree is not None:  # TIAGo: head, wrist, casters welded to their parents
        assert len(tm.tree.parent) < system.robot.model.njoints - 1
        assert tm.tree.joint_names[0] == "root_joint"


def test_F_equals_the_crba_path(system):
    tm = system.numba_tree_metric()
    for q in states(system):
        ref = system.F(q)
        got = tm.F(q)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
        np.testing.assert_array_equal(got, got.T)


def test_kinetic_energy_is_pinocchios(system):
    # independent of crba: 1/2 u^T F u against Pinocchio's computeKineticEnergy at v = V u
    tm = system.numba_tree_metric()
    model, data = system.robot.model, system.robot.model.createData()
    rng = np.random.default_rng(11)
    for q in states(system):
        u = rng.standard_normal(system.m)
        v = system.pin_velocity_map(q) @ u
        ke = pin.computeKineticEnergy(model, data, system.pin_configuration(q), v)
        assert 0.5 * u @ tm.F(q) @ u == pytest.approx(ke, rel=1e-12)


def test_metric_equals_the_numpy_path(system):
    steps = 40
    space = nhplan.EndogenousSpace(
        system, states(system, 1)[0] * 0.3, 5.0, nhplan.TrigonometricBasis(1), steps=steps
    )
    assert isinstance(space.backend.metric, TreeMetric)
    rng = np.random.default_rng(5)
    lam = 0.1 * rng.standard_normal(space.s)
    ev = space.evaluate(lam, jacobian=False)
    R = space.metric_from_states(ev.q)
    R_ref = reference_backend(system).metric(ev.q, space.grid, space.m)
    assert np.abs(R - R_ref).max() <= 1e-13 * np.abs(R_ref).max()
    np.testing.assert_array_equal(R, R.T)


def test_a_wrong_tree_is_refused(system):
    # the load-time check compares with the crba path: a corrupted inertia fails it
    tm = system.tree_metric_kernel()
    assert tm.agrees_with(system)
    if tm.tree is not None:
        tm.tree.inertia[-1, 0, 0] *= 1.5
    else:  # constant M (the car): the map's V(delta) with a wrong M
        M = np.array(tm._arrays[1])
        M[0, 0] *= 1.5
        tm._arrays = (tm._arrays[0], M)
    assert not tm.agrees_with(system)
