"""The exact polygon-footprint clearance (constraints/clearance.py): distances against shapely
and an independent penetration-depth oracle (the Minkowski difference), derivatives against
central differences, a car against a box in closed form, culling by counting the exactly
computed pairs, and the clearance certified between checked points against dense samples of
the interpolated motion."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import shapely
import shapely.geometry

from nhplan.constraints import (
    Box,
    Clearance,
    Disc,
    Footprint,
    Obstacles,
    augmented_state,
    certified_clearance,
)
from nhplan.constraints.certify import hermite_segments
from nhplan.exceptions import GeometryError


# -- stand-ins for the obstacle attributes another part adds (kind, pieces, label) -------------
class _Piece:
    """A convex polygon obstacle with the interface Clearance reads."""

    kind = "polygon"

    def __init__(self, vertices):
        self.pieces = (np.asarray(vertices, dtype=float),)
        self.label = f"polygon of {len(vertices)} vertices"


def _box(center, size, yaw=0.0):
    b = Box(center, size, yaw)
    c, s = math.cos(b.yaw), math.sin(b.yaw)
    h = 0.5 * b.size
    local = np.array([[-h[0], -h[1]], [h[0], -h[1]], [h[0], h[1]], [-h[0], h[1]]])
    if not hasattr(b, "pieces"):
        b.pieces = (local @ np.array([[c, -s], [s, c]]).T + b.center,)
    if not hasattr(b, "label"):
        b.label = f"box at ({b.center[0]:g}, {b.center[1]:g})"
    return b


def _disc(center, radius):
    d = Disc(center, radius)
    if not hasattr(d, "label"):
        d.label = f"disc at ({d.center[0]:g}, {d.center[1]:g})"
    return d


def _rect(x0, x1, y0, y1):
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


def _pose(P, q):
    c, s = math.cos(q[2]), math.sin(q[2])
    return P @ np.array([[c, -s], [s, c]]).T + np.asarray(q[:2])


def _random_convex(rng, k, centre, scale):
    pts = rng.normal(size=(3 * k, 2)) * scale + centre
    hull = shapely.convex_hull(shapely.MultiPoint(pts))
    return np.asarray(shapely.geometry.polygon.orient(hull, 1.0).exterior.coords)[:-1]


def _oracle(A, B):
    """Signed distance of convex polygons: shapely's distance apart, minus the distance from
    the origin to the boundary of the Minkowski difference B - A when they overlap."""
    pa, pb = shapely.Polygon(A), shapely.Polygon(B)
    if not pa.intersects(pb):
        return shapely.distance(pa, pb)
    diff = shapely.convex_hull(shapely.MultiPoint((B[:, None, :] - A[None, :, :]).reshape(-1, 2)))
    return -shapely.distance(shapely.Point(0.0, 0.0), diff.exterior)


# -- distances -------------------------------------------------------------------------------
def test_distance_of_random_convex_pairs_matches_shapely_and_the_depth_oracle():
    rng = np.random.default_rng(3)
    seen = {"apart": 0, "overlap": 0}
    for _ in range(150):
        A = _random_convex(rng, 5, [0.0, 0.0], 0.4)
        B = _random_convex(rng, 6, rng.normal(size=2), 0.4)
        q = np.array([*(0.3 * rng.normal(size=2)), rng.uniform(-math.pi, math.pi)])
        con = Clearance([_Piece(B)], Footprint([A]), cull=100.0)
        d = con.distances(q[None])[0][0, 0]
        ref = _oracle(_pose(A, q), B)
        seen["overlap" if ref < 0 else "apart"] += 1
        assert d == pytest.approx(ref, abs=1e-12)
        assert con.min_clearance(q[None]) == pytest.approx(ref, abs=1e-12)
    assert min(seen.values()) > 30  # both cases well represented


def test_distance_to_a_disc_is_the_centre_distance_minus_the_radius():
    rng = np.random.default_rng(4)
    A = _random_convex(rng, 6, [0.0, 0.0], 0.5)
    for _ in range(60):
        c, r = rng.normal(size=2) * 0.8, rng.uniform(0.0, 0.3)
        q = np.array([*(0.2 * rng.normal(size=2)), rng.uniform(-3, 3)])
        poly = shapely.Polygon(_pose(A, q))
        pt = shapely.Point(*c)
        sd = (
            shapely.distance(poly, pt)
            if not poly.contains(pt)
            else -shapely.distance(poly.exterior, pt)
        )
        con = Clearance([_disc(c, r)], Footprint(A), cull=100.0)
        assert con.distances(q[None])[0][0, 0] == pytest.approx(sd - r, abs=1e-12)


def test_derivatives_match_central_differences():
    rng = np.random.default_rng(5)
    foot = Footprint([_rect(-0.3, 0.9, -0.4, 0.4), _rect(0.9, 1.2, -0.2, 0.2)])
    obs = [
        _Piece(_random_convex(rng, 5, [1.2, 0.6], 0.3)),
        _box([0.4, -0.9], [0.8, 0.5], 0.3),
        _disc([-0.5, 0.7], 0.2),
    ]
    con = Clearance(obs, foot, clearance=0.05, cull=100.0)
    Q = np.column_stack([0.3 * rng.normal(size=(40, 2)), rng.uniform(-3, 3, 40), np.ones(40)])
    U = np.zeros((40, 2))
    dq, du = con.jacobians(Q, U)
    assert dq.shape == (40, con.size, 4) and not du.any() and not dq[:, :, 3].any()
    eps = 1e-6
    fd = np.stack(
        [
            (con.values(Q + eps * e, U) - con.values(Q - eps * e, U)) / (2 * eps)
            for e in np.eye(4)[:3]
        ],
        axis=-1,
    )
    # 40 poses x 6 pairs, a fifth of them overlapping, none within 1e-6 of a switch of the
    # active feature (where a difference quotient is no derivative)
    d = con.distances(Q)[0]
    assert 0.1 < np.mean(d < 0.0) < 0.9
    np.testing.assert_allclose(dq[:, :, :3], fd, rtol=0, atol=1e-8)


def test_a_car_rectangle_against_a_box_in_closed_form():
    car = Footprint(_rect(-1.0, 3.0, -0.9, 0.9))
    box = _box([10.0, 0.0], [2.0, 2.0])  # x in [9, 11], y in [-1, 1]
    con = Clearance([box], car, clearance=0.02)
    th = 0.1
    far = np.array([[0.0, 0.0, th]])  # 5.9 m away: culled, its value the bounding-circle bound
    rho = math.hypot(10.0 - math.cos(th), math.sin(th))
    bound = 0.02 - (rho - math.hypot(2.0, 0.9) - math.sqrt(2.0))
    assert con.values(far, np.zeros((1, 2)))[0, 0] == pytest.approx(bound, abs=1e-12)
    assert not con.jacobians(far, np.zeros((1, 2)))[0].any()
    for x in (5.7, 5.85, 5.9):
        q = np.array([[x, 0.0, th]])
        gap = 9.0 - x - (3.0 * math.cos(th) + 0.9 * math.sin(th))
        assert con.min_clearance(q) == pytest.approx(gap, abs=1e-12)
        g = con.values(q, np.zeros((1, 2)))[0, 0]
        dq = con.jacobians(q, np.zeros((1, 2)))[0][0, 0]
        assert g == pytest.approx(0.02 - gap, abs=1e-12)
        np.testing.assert_allclose(dq[:3], [1.0, 0.0, -3.0 * math.sin(th) + 0.9 * math.cos(th)])
    # overlapping: minus the depth of the front-right corner past the box's face x = 9 (the
    # car's own front-face axis gives -0.632, less: the box's face is the way out)
    q = np.array([[6.5, 0.2, th]])
    depth = 6.5 + 3.0 * math.cos(th) + 0.9 * math.sin(th) - 9.0
    assert con.min_clearance(q) == pytest.approx(-depth, abs=1e-12)
    np.testing.assert_allclose(
        con.jacobians(q, np.zeros((1, 2)))[0][0, 0],
        [1.0, 0.0, -3.0 * math.sin(th) + 0.9 * math.cos(th)],
        atol=1e-12,
    )
    assert con.names == (f"{box.label} piece 0 - footprint piece 0 >= 0.02 [m]",)
    assert con.width == pytest.approx(math.hypot(3.0, 0.9))


def test_per_obstacle_is_the_least_distance_to_each_obstacle():
    foot = Footprint([_rect(-0.5, 0.5, -0.3, 0.3), _rect(0.5, 0.8, -0.1, 0.1)])
    obs = [_box([3.0, 0.0], [1.0, 1.0]), _disc([0.0, 2.0], 0.5), _box([-3.0, 0.0], [1.0, 2.0])]
    con = Clearance(obs, foot)
    Q = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]])
    per = con.per_obstacle(Q)
    for n, q in enumerate(Q):
        fp = shapely.union_all([shapely.Polygon(P) for P in foot.world(q)])
        ref = [shapely.distance(fp, shapely.Polygon(obs[0].pieces[0])),
               shapely.distance(fp, shapely.Point(0.0, 2.0)) - 0.5,
               shapely.distance(fp, shapely.Polygon(obs[2].pieces[0]))]  # fmt: skip
        np.testing.assert_allclose(per[n], ref, atol=1e-12)
    np.testing.assert_allclose(con.min_clearance(Q), per.min())


# -- footprint -------------------------------------------------------------------------------
def test_footprint_pieces_outline_and_refusals():
    cw = _rect(0.0, 2.0, 0.0, 1.0)[::-1]
    foot = Footprint([cw, _rect(1.5, 2.5, 0.5, 1.5)])
    assert all(
        np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]) > 0
        for P in foot.pieces
    )
    (outline,) = foot.outline()
    assert shapely.Polygon(outline).area == pytest.approx(2.0 + 1.0 - 0.25)
    assert foot.radius == pytest.approx(math.hypot(2.5, 1.5))
    # vertex (2, 1) turned by 90 degrees about the base origin, then moved by (1, 0)
    np.testing.assert_allclose(foot.world([1.0, 0.0, math.pi / 2])[0][2], [0.0, 2.0], atol=1e-15)
    with pytest.raises(GeometryError, match="convex"):
        Footprint([[[0, 0], [2, 0], [1, 0.2], [2, 1], [0, 1]]])
    with pytest.raises(GeometryError, match="3 vertices"):
        Footprint([[[0, 0], [1, 0]]])
    with pytest.raises(GeometryError, match="clearance"):
        Clearance([], foot, clearance=-1.0)


# -- culling ---------------------------------------------------------------------------------
def test_culling_computes_the_same_pairs_with_50_far_obstacles():
    rng = np.random.default_rng(8)
    foot = Footprint(_rect(-0.9, 3.7, -0.97, 0.97))
    near = [_box([2.0, 2.0], [4.0, 1.5]), _box([-4.0, 0.0], [2.0, 2.0]), _box([8.0, 0.0], [1, 3])]
    far = [
        _box(rng.uniform(30, 80, 2), rng.uniform(0.5, 3, 2), rng.uniform(0, 3)) for _ in range(50)
    ]
    Q = np.column_stack([np.linspace(-1.0, 3.0, 400), np.linspace(-0.5, 0.2, 400),
                         np.linspace(0.0, 0.3, 400)])  # fmt: skip
    U = np.zeros((400, 2))
    small, big = Clearance(near, foot, 0.05), Clearance(near + far, foot, 0.05)
    g3, g53 = small.values(Q, U), big.values(Q, U)
    np.testing.assert_array_equal(g53[:, :3], g3)
    assert g53[:, 3:].max() < -big.cull  # the bound of a culled pair is safely negative
    assert small.pairs_computed == big.pairs_computed > 0
    d3, d53 = small.jacobians(Q, U)[0], big.jacobians(Q, U)[0]
    np.testing.assert_array_equal(d53[:, :3], d3)
    assert not d53[:, 3:].any()
    # the least clearance stays exact (and computes no far pair either)
    n3, n53 = small.pairs_computed, big.pairs_computed
    assert big.min_clearance(Q) == small.min_clearance(Q)
    assert big.pairs_computed - n53 == small.pairs_computed - n3


def test_min_clearance_is_exact_when_every_pair_is_culled():
    foot = Footprint(_rect(-0.5, 0.5, -0.5, 0.5))
    obs = [_box([20.0, 0.0], [2.0, 2.0]), _disc([0.0, -15.0], 1.0), _box([-30, 5], [1, 1], 0.4)]
    con = Clearance(obs, foot, 0.0)
    q = np.array([[0.0, 0.0, 0.3]])
    fp = shapely.Polygon(foot.world(q[0])[0])
    ref = min(shapely.distance(fp, shapely.Polygon(obs[0].pieces[0])),
              shapely.distance(fp, shapely.Point(0, -15)) - 1.0)  # fmt: skip
    assert con.values(q, np.zeros((1, 2))).max() < -con.cull
    assert con.min_clearance(q) == pytest.approx(ref, abs=1e-12)


# -- certified clearance between checked points ----------------------------------------------
def _hermite_samples(t, q, dq, k, samples):
    """``samples`` states of Hermite segment ``k`` (Bezier evaluation)."""
    C = hermite_segments(t, q, dq)[k]
    s = np.linspace(0.0, 1.0, samples)[:, None]
    b = [(1 - s) ** 3, 3 * s * (1 - s) ** 2, 3 * s**2 * (1 - s), s**3]
    return sum(bi * C[i] for i, bi in enumerate(b)), s[:, 0]


def _sampled_min(con, t, q, dq):
    """Least distance over 1e5 samples of the interpolant, refined around each segment's
    best sample."""
    best = math.inf
    for k in range(len(q) - 1):
        Qs, s = _hermite_samples(t, q, dq, k, 100_000 // (len(q) - 1) + 1)
        d = con.point_min(Qs)
        i = int(np.argmin(d))
        lo, hi = s[max(i - 1, 0)], s[min(i + 1, len(s) - 1)]
        C = hermite_segments(t, q, dq)[k]
        u = np.linspace(lo, hi, 10_001)[:, None]
        b = [(1 - u) ** 3, 3 * u * (1 - u) ** 2, 3 * u**2 * (1 - u), u**3]
        fine = con.point_min(sum(bi * C[j] for j, bi in enumerate(b)))
        best = min(best, float(d[i]), float(fine.min()))
    return best


def test_a_thin_wall_crossed_between_two_nodes_is_caught():
    foot = Footprint(_rect(-0.1, 0.1, -0.1, 0.1))
    wall = _box([0.0, 0.0], [0.01, 4.0])
    con = Clearance([wall], foot, 0.0)
    t = np.array([0.0, 0.1])
    q = np.array([[-0.5, 0.0, 0.0], [0.5, 0.1, 0.3]])
    dq = np.array([[10.0, 0.5, 1.0], [10.0, 1.5, 4.0]])  # 10 m/s, slightly curving
    assert con.point_min(q).min() > 0.35  # the checked points are clear
    cert = certified_clearance(con, t, q, dq)
    exact = _sampled_min(con, t, q, dq)
    assert exact < -0.1
    assert cert <= exact + 1e-12
    assert cert == pytest.approx(exact, abs=1e-6)


def test_a_slow_motion_along_a_wall_is_certified_to_the_sampled_minimum():
    foot = Footprint([_rect(-0.9, 3.7, -0.97, 0.97), _rect(2.5, 3.0, -1.05, -0.95)])
    wall = _box([1.5, -2.0], [10.0, 1.0])  # its top face at y = -1.5
    con = Clearance([wall, _disc([1.0, 3.0], 0.5)], foot, 0.02)
    t = np.linspace(0.0, 4.0, 5)
    x = np.linspace(0.0, 0.8, 5)
    q = np.column_stack([x, [0.0, -0.2, -0.3, -0.25, -0.1], [0.0, -0.03, 0.0, 0.04, 0.05]])
    dq = np.column_stack([np.full(5, 0.2), [-0.1, -0.12, -0.02, 0.1, 0.15], [0, 0, 0.03, 0.03, 0]])
    cert = certified_clearance(con, t, q, dq)
    exact = _sampled_min(con, t, q, dq)
    assert 0.0 < exact < con.point_min(q).min()
    assert cert <= exact + 1e-12
    assert cert == pytest.approx(exact, abs=1e-6)


def test_certificate_for_disc_footprints_is_a_lower_bound():
    obs = Obstacles([Disc([0.0, 0.0], 0.05)], [[0.2, 0.0, 0.1], [-0.2, 0.0, 0.1]], 0.0)
    t = np.array([0.0, 1.0])
    q = np.array([[-1.0, 0.3, 0.0], [1.0, 0.3, 0.0]])
    dq = np.array([[2.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    cert = certified_clearance(obs, t, q, dq)
    assert cert == pytest.approx(0.3 - 0.05 - 0.1, abs=1e-6)  # disc passes at y = 0.3
    assert cert <= 0.15 + 1e-12
    assert obs.width == pytest.approx(0.3)


def test_dense_check_fails_a_plan_that_jumps_a_wall():
    from nhplan.endogenous.task import dense_check

    foot = Footprint(_rect(-0.1, 0.1, -0.1, 0.1))
    con = Clearance([_box([0.3, 0.0], [0.01, 4.0])], foot, 0.0)
    q = np.array([[-0.6, 0.0, 0.0], [0.6, 0.0, 0.0]])  # one RK4 step of 1.2 m, straight
    stages = np.stack([q[0] + c * (q[1] - q[0]) for c in (0.0, 0.5, 0.5, 1.0)])[None]
    ev = SimpleNamespace(
        q=q, u=np.zeros((2, 2)), Q_stage=stages, U_stage=np.zeros((1, 4, 2)), Ud_stage=None
    )
    point = con.point_min(np.vstack([stages[0], q[-1:]])).min()
    assert point == pytest.approx(0.195)  # stages at x = -0.6, 0, 0.6: clear of x = 0.3
    rep = dense_check([con], ev)
    assert not rep.satisfied
    assert rep.min_clearance == pytest.approx(-0.105, abs=1e-6)


# -- the augmented state ---------------------------------------------------------------------
def _car_stages(Qn):
    """Stage arrays of a straight-line 'rollout' through the node states (N + 1, 4)."""
    c = np.array([0.0, 0.5, 0.5, 1.0])[None, :, None]
    return Qn[:-1, None, :] + c * (Qn[1:] - Qn[:-1])[:, None, :]


def test_augmented_state_is_zero_when_clear_and_has_the_exact_derivative_when_not():
    foot = Footprint(_rect(-0.9, 3.7, -0.97, 0.97))
    con = Clearance([_box([1.5, 2.5], [3.0, 1.0], 0.2), _disc([6.0, 0.0], 0.5)], foot, 0.05)
    N = 20
    x = np.linspace(0.0, 1.0, N + 1)
    clear = np.column_stack([x, np.zeros(N + 1), np.zeros(N + 1), np.zeros(N + 1)])
    U = np.zeros((N, 4, 2))
    assert augmented_state([con], _car_stages(clear), U, 0.05)[0] == 0.0

    def path(lam):  # a lateral bump of amplitude lam[0] and a heading swing lam[1]
        Qn = clear.copy()
        Qn[:, 1] = lam[0] * np.sin(np.pi * x)
        Qn[:, 2] = lam[1] * np.sin(np.pi * x)
        return _car_stages(Qn)

    lam = np.array([0.9, 0.15])  # (a heading of 0.2 would put the car parallel to the box)
    Qs = path(lam)
    # stage sensitivities dq/dlam through the same linear map
    S = np.zeros(Qs.shape + (2,))
    S[..., 1, 0] = path(np.array([1.0, 0.0]))[..., 1]
    S[..., 2, 1] = path(np.array([0.0, 1.0]))[..., 2]
    P = np.zeros((N, 4, 1))
    z, dz = augmented_state([con], Qs, U, 0.05, P, S)
    assert z > 1e-4
    eps = 1e-6
    fd = [
        (augmented_state([con], path(lam + eps * e), U, 0.05)[0]
         - augmented_state([con], path(lam - eps * e), U, 0.05)[0]) / (2 * eps)
        for e in np.eye(2)
    ]  # fmt: skip
    np.testing.assert_allclose(dz, fd, rtol=1e-6, atol=1e-10)


def test_a_straight_pass_along_a_wall_is_certified_without_splitting():
    # the Lipschitz bound alone would need intervals of 2e-6 m here; the bound along the
    # direction of the distance is exact for a motion parallel to the wall
    foot = Footprint(_rect(-0.9, 3.7, -0.97, 0.97))
    con = Clearance([_box([2.0, -2.0], [20.0, 1.0])], foot, 0.02)  # top face at y = -1.5
    N = 101
    t = np.linspace(0.0, 8.0, N)
    q = np.column_stack([np.linspace(0.0, 4.0, N), np.zeros(N), np.zeros(N)])
    dq = np.tile([0.5, 0.0, 0.0], (N, 1))
    cert = certified_clearance(con, t, q, dq)
    assert cert == pytest.approx(1.5 - 0.97, abs=1e-12)
    assert con.pairs_computed == N  # the nodes only


def test_the_swept_bound_is_below_every_sampled_distance():
    rng = np.random.default_rng(11)
    foot = Footprint([_random_convex(rng, 5, [0.0, 0.0], 0.4), _rect(0.3, 0.8, -0.2, 0.2)])
    obs = [_Piece(_random_convex(rng, 6, [1.5, 1.0], 0.4)), _disc([-1.0, -1.2], 0.3)]
    con = Clearance(obs, foot, cull=100.0)
    for _ in range(20):
        C = np.cumsum(rng.normal(scale=[0.2, 0.2, 0.3], size=(1, 4, 3)), axis=1)
        s = np.linspace(0.0, 1.0, 2001)[:, None]
        b = [(1 - s) ** 3, 3 * s * (1 - s) ** 2, 3 * s**2 * (1 - s), s**3]
        Qs = sum(bi * C[0, i] for i, bi in enumerate(b))
        D = con.distances(Qs, gradient=False)[0]  # (2001, P), all exact
        n = rng.normal(size=(1, con.size, 2))
        n /= np.linalg.norm(n, axis=2, keepdims=True)
        assert np.all(con.swept_bound(C, n)[0] <= D.min(axis=0) + 1e-12)
        # along the direction of the distance at the start, it is tight for a short segment
        short = C[:, :1] + 1e-3 * (C - C[:, :1])
        _, n0 = con.pair_table(short[:, 0], normals=True)
        d0 = con.distances(short[:, 0], gradient=False)[0]
        exact = np.any(n0 != 0.0, axis=2)  # the pairs that can hold the minimum there
        assert exact.any()
        sb = con.swept_bound(short, n0)
        assert np.all(sb[exact] >= d0[exact] - 2e-3) and np.all(sb[~exact] == -np.inf)


def test_the_pioneer_plans_around_a_disc_with_a_rectangular_footprint():
    from test_planner_constraints import ROOT, _fine_unicycle, _quiet_load

    from nhplan import plan_motion
    from nhplan.endogenous import EndogenousSpace, TrigonometricBasis

    robot = _quiet_load(ROOT / "urdf" / "pioneer2dx.urdf", "differential_drive")
    space = EndogenousSpace(robot, np.zeros(3), 8.0, TrigonometricBasis(2), steps=100)
    lam0 = np.zeros(space.s)
    lam0[0] = 3.0 / np.sqrt(8.0)  # straight through the disc to x = 3
    goal = np.array([3.0, 0.0, 0.0])
    foot = Footprint(_rect(-0.25, 0.2, -0.2, 0.2))
    con = Clearance([_disc([1.5, 0.05], 0.4)], foot, clearance=0.05)
    assert con.min_clearance(space.rollout(lam0).q) < 0.0
    res = plan_motion(space, lam0, goal, inverse="pinv", mode="adaptive", constraints=[con])
    assert res.converged, res.reason
    assert res.constraints.satisfied and res.constraints.min_clearance >= 0.05 - 1e-6
    fine = _fine_unicycle(space, res.lam, 8)  # an independent 8x finer RK4 of the same motion
    least = min(
        shapely.distance(shapely.Polygon(foot.world(q)[0]), shapely.Point(1.5, 0.05)) - 0.4
        for q in fine
    )
    assert least >= 0.05 - 1e-6
    assert res.constraints.min_clearance == pytest.approx(least, abs=1e-4)
