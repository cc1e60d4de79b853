"""The detour escape of the constrained planner (nhplan/endogenous/escape.py): a walk stalled
against obstacles restarts from a path through a clear waypoint beside them. Checked against
geometry written here (distances by hand) and an independent integration (scipy's adaptive
solver on the continuous controls), not against the constraint layer."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import nhplan
from nhplan.constraints import footprint_from_system
from nhplan.endogenous import EndogenousSpace, TrigonometricBasis
from nhplan.endogenous.escape import detour_targets, via_point
from nhplan.exceptions import OptionError

ROOT = Path(__file__).resolve().parents[1]
GOAL = np.array([3.0, 0.0, 0.0])
CLEARANCE = 0.05


def _load(urdf: str, kind: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return nhplan.load_system(ROOT / "urdf" / urdf, kind)


@pytest.fixture(scope="module")
def pioneer():
    robot = _load("pioneer2dx.urdf", "differential_drive")
    space = EndogenousSpace(robot, np.zeros(3), 8.0, TrigonometricBasis(2), steps=100)
    lam0 = np.zeros(space.s)
    lam0[0] = GOAL[0] / np.sqrt(space.horizon)  # v constant: the straight line to x = 3
    return space, footprint_from_system(robot), lam0


def _least_distance(fp, discs, Q):
    """Least signed distance [m] between the footprint discs and the obstacle discs, by hand."""
    c, s = np.cos(Q[:, 2]), np.sin(Q[:, 2])
    d = []
    for x, y, r in fp:
        p = np.stack([Q[:, 0] + c * x - s * y, Q[:, 1] + s * x + c * y], axis=1)
        d += [np.linalg.norm(p - disc.center, axis=1) - disc.radius - r for disc in discs]
    return float(np.min(d))


def _independent(space, lam, samples=4001):
    """The unicycle integrated by scipy (RK45, tight tolerances) on the basis controls,
    sampled at ``samples`` times."""
    basis, T, m = space.basis, space.horizon, space.m

    def f(t, q):
        u = basis.controls(basis.evaluate(np.atleast_1d(t), T), lam, m)[0]
        return [np.cos(q[2]) * u[0], np.sin(q[2]) * u[0], u[1]]

    t = np.linspace(0.0, T, samples)
    sol = solve_ivp(f, (0.0, T), space.q0, t_eval=t, rtol=1e-11, atol=1e-12)
    return sol.y.T


#: two discs either side of the straight line; the gap between them (0.2 m) is narrower than
#: the footprint (0.36 m plus twice the clearance): the penalty gradients cancel on the line
GAP = [nhplan.Disc([1.5, 0.3], 0.2), nhplan.Disc([1.5, -0.3], 0.2)]
#: one disc centred exactly on the straight line (a symmetric penalty)
CENTRED = [nhplan.Disc([1.5, 0.0], 0.4)]


@pytest.mark.parametrize(
    ("discs", "inverse"),
    [(GAP, "dc"), (GAP, "pinv"), (CENTRED, "pinv")],
    ids=["gap-dc", "gap-pinv", "centred-pinv"],
)
def test_a_stalled_walk_escapes_around_the_obstacles(pioneer, discs, inverse):
    space, fp, lam0 = pioneer
    cons = [nhplan.Obstacles(discs, footprint=fp, clearance=CLEARANCE)]
    assert _least_distance(fp, discs, space.rollout(lam0).q) < 0  # the line hits them
    kw = dict(inverse=inverse, mode="adaptive", max_iterations=300, constraints=cons)
    stuck = nhplan.plan_motion(space, lam0, GOAL, constraint_escapes=0, **kw)
    assert not stuck.converged  # the local walk alone does not get around
    assert stuck.constraints.min_clearance < CLEARANCE
    res = nhplan.plan_motion(space, lam0, GOAL, **kw)
    assert res.converged, res.reason
    assert res.constraints.satisfied
    # the history is the chain that led to the result, one step per escape
    assert len(res.error_history) == res.iterations + 1
    assert len(res.condition_history) == res.iterations  # converged: no untaken step
    assert np.all(np.isfinite(res.condition_history))
    assert res.jacobian_evaluations > res.iterations + 1
    Q = _independent(space, res.lam)
    np.testing.assert_allclose(Q[-1], GOAL, atol=2e-4)  # tol 1e-4 plus the RK4 grid's error
    assert _least_distance(fp, discs, Q) >= CLEARANCE
    if discs is GAP:  # around the pair, not through the gap
        at = np.argmin(np.abs(Q[:, 0] - 1.5))
        assert abs(Q[at, 1]) > 0.5


def test_detour_targets_are_clear_and_the_via_point_passes_them(pioneer):
    space, fp, lam0 = pioneer
    cons = [nhplan.Obstacles(GAP, footprint=fp, clearance=CLEARANCE)]
    margin = 0.02
    ev = space.evaluate(lam0, jacobian=False, constraints=cons)
    targets = detour_targets(cons, ev, margin)
    assert len(targets) == 2
    assert targets[0].shift <= targets[1].shift
    # the straight line: heading 0, so the detours are straight up and down from the path
    ys = sorted(float(d.target[1]) for d in targets)
    assert ys[0] < 0.0 < ys[1]
    for d in targets:
        assert d.target[0] == pytest.approx(ev.q[d.node, 0], abs=1e-12)
        assert abs(ev.q[d.node, 0] - 1.5) < 0.25  # beside the pair (deepest violation)
        pose = np.array([[d.target[0], d.target[1], ev.q[d.node, 2]]])
        # clear of both discs by clearance + 2 margins, and only just (the nearest such shift)
        assert _least_distance(fp, GAP, pose) >= CLEARANCE + 2 * margin - 1e-12
        closer = pose.copy()
        closer[0, 1] -= np.sign(d.target[1]) * 0.01
        assert _least_distance(fp, GAP, closer) < CLEARANCE + 2 * margin
        lam, cond = via_point(space, lam0, GOAL, d, "dc", 1e-8, 1e-6)
        assert np.isfinite(cond) and cond >= 1.0
        traj = space.rollout(lam)
        np.testing.assert_allclose(traj.q[d.node, :2], d.target, atol=1e-7)
        np.testing.assert_allclose(traj.q[-1], GOAL, atol=1e-7)
    # a path that is clear gives no target
    far = [nhplan.Obstacles([nhplan.Disc([1.5, 3.0], 0.2)], footprint=fp, clearance=CLEARANCE)]
    ev_far = space.evaluate(lam0, jacobian=False, constraints=far)
    assert detour_targets(far, ev_far, margin) == []


def test_a_walk_that_does_not_stall_is_unchanged(pioneer):
    space, fp, lam0 = pioneer
    cons = [nhplan.Obstacles([nhplan.Disc([1.5, 0.05], 0.4)], footprint=fp, clearance=CLEARANCE)]
    runs = [
        nhplan.plan_motion(
            space, lam0, GOAL, inverse="dc", mode="adaptive", constraints=cons, constraint_escapes=k
        )  # fmt: skip
        for k in (0, 4)
    ]
    assert runs[0].converged and runs[1].converged
    np.testing.assert_array_equal(runs[0].lam, runs[1].lam)
    np.testing.assert_array_equal(runs[0].error_history, runs[1].error_history)
    assert runs[0].jacobian_evaluations == runs[1].jacobian_evaluations


@pytest.mark.parametrize("bad", [-1, 1.5, True, "2"])
def test_constraint_escapes_must_be_a_non_negative_integer(pioneer, bad):
    space, _, lam0 = pioneer
    with pytest.raises(OptionError, match="constraint_escapes"):
        nhplan.plan_motion(space, lam0, GOAL, constraint_escapes=bad)


def test_the_car_parks_in_a_short_slot_between_boxes_by_a_detour():
    # parallel parking between two parked cars 0.8 m closer than in the shipped config: DC
    # stalls against a box without the escape and parks with it (boxes, not discs; limits too)
    car = _load("car.urdf", "car")
    space = EndogenousSpace(car, np.zeros(4), 8.0, TrigonometricBasis(3), steps=100)
    lam0 = np.zeros(space.s)
    lam0[0] = lam0[9] = 0.1  # lambda0 of configs/car_parallel_park.yaml
    goal = np.array([0.0, 0.5, 0.0])
    fp = footprint_from_system(car)
    boxes = [nhplan.Box([1.85, 0.55], [0.8, 0.4]), nhplan.Box([-1.35, 0.55], [0.8, 0.4])]
    cons = [nhplan.JointLimits(car), nhplan.Obstacles(boxes, footprint=fp, clearance=CLEARANCE)]
    kw = dict(inverse="dc", mode="adaptive", max_iterations=300, constraints=cons)
    assert not nhplan.plan_motion(space, lam0, goal, constraint_escapes=0, **kw).converged
    res = nhplan.plan_motion(space, lam0, goal, **kw)
    assert res.converged, res.reason
    ev = space.evaluate(res.lam, jacobian=False, constraints=cons)
    Q = np.vstack([ev.Q_stage.reshape(-1, space.n), ev.q[-1:]])
    c, s = np.cos(Q[:, 2]), np.sin(Q[:, 2])
    least = np.inf
    for x, y, r in fp:  # axis-aligned boxes: the distance to the rectangle, by hand
        P = np.stack([Q[:, 0] + c * x - s * y, Q[:, 1] + s * x + c * y], axis=1)
        for b in boxes:
            d = np.maximum(np.abs(P - b.center) - b.size / 2, 0.0)
            least = min(least, float(np.min(np.linalg.norm(d, axis=1) - r)))
    assert least >= CLEARANCE - 1e-6
    assert np.linalg.norm(ev.y - goal) < 1e-4
