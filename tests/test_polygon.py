"""Simple polygons (nhplan.geometry.polygon) and the Polygon obstacle, against shapely as the
independent oracle for areas, distances and containment, and against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from nhplan.constraints import Box, Disc, Obstacles, Polygon
from nhplan.endogenous.escape import _extent
from nhplan.exceptions import GeometryError
from nhplan.geometry import (
    check_polygon,
    convex_hull,
    convex_pieces,
    disc_polygon,
    is_convex,
    point_distance,
    segments_distance,
    signed_area,
)

L_SHAPE = [[0, 0], [2, 0], [2, 0.2], [0.2, 0.2], [0.2, 2], [0, 2]]
U_SHAPE = [[0, 0], [3, 0], [3, 2], [2, 2], [2, 1], [1, 1], [1, 2], [0, 2]]


def star(points=5, r_out=2.0, r_in=0.8):
    ang = math.pi / points * np.arange(2 * points)
    r = np.where(np.arange(2 * points) % 2 == 0, r_out, r_in)
    return np.column_stack([r * np.cos(ang), r * np.sin(ang)])


def random_polygons(count, seed=0):
    """Simple polygons: star-shaped ones with random radii and exteriors of unions of random
    rectangles (not star-shaped, with collinear runs and right angles)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        if len(out) % 2 == 0:
            k = int(rng.integers(3, 30))
            ang = np.sort(rng.uniform(0.0, 2.0 * math.pi, k))
            if np.min(np.diff(np.r_[ang, ang[0] + 2 * math.pi])) < 1e-3:
                continue
            r = rng.uniform(0.2, 3.0, k)
            V = np.column_stack([r * np.cos(ang), r * np.sin(ang)]) + rng.uniform(-5, 5, 2)
            shape = shapely.Polygon(V)
        else:
            boxes = [
                shapely.box(x, y, x + w, y + h)
                for x, y, w, h in zip(
                    *rng.uniform([0, 0, 0.3, 0.3], [4, 4, 2, 2], (6, 4)).T, strict=True
                )
            ]
            shape = shapely.union_all(boxes)
            if shape.geom_type != "Polygon" or shape.interiors:
                continue
            V = np.array(shape.exterior.coords)[:-1]
            if rng.uniform() < 0.5:
                V = V[::-1]
        if shape.is_valid and shape.area > 1e-3:
            out.append(V)
    return out


def pieces_ok(V, pieces):
    """The union of the pieces is the polygon, their interiors are disjoint, each is a convex
    CCW polygon (shapely for areas, the hull for convexity)."""
    poly = shapely.Polygon(V)
    shapes = [shapely.Polygon(P) for P in pieces]
    union = shapely.union_all(shapes)
    assert abs(union.area - poly.area) < 1e-9
    assert shapely.symmetric_difference(union, poly).area < 1e-9
    assert abs(sum(s.area for s in shapes) - poly.area) < 1e-9  # disjoint interiors
    for a in range(len(shapes)):
        assert signed_area(pieces[a]) > 0.0
        assert abs(shapely.convex_hull(shapes[a]).area - shapes[a].area) < 1e-12
        assert is_convex(pieces[a])
        for b in range(a):
            assert shapely.intersection(shapes[a], shapes[b]).area < 1e-12


def shapely_sdf(P, V):
    poly = shapely.Polygon(V)
    pts = shapely.points(P)
    d = shapely.distance(pts, poly.exterior)
    return np.where(shapely.contains(poly, pts), -d, d)


# -- check_polygon ------------------------------------------------------------------------
def test_check_polygon_reverses_a_clockwise_input_keeping_its_first_vertex():
    cw = [[0, 0], [0, 2], [0.2, 2], [0.2, 0.2], [2, 0.2], [2, 0]]
    V = check_polygon(cw)
    assert V.shape == (6, 2) and V.dtype == float
    assert V.tolist() == [[0, 0], [2, 0], [2, 0.2], [0.2, 0.2], [0.2, 2], [0, 2]]
    assert signed_area(V) == pytest.approx(0.76, abs=1e-15)
    assert check_polygon(L_SHAPE).tolist() == V.tolist()  # CCW kept as given


@pytest.mark.parametrize(
    ("vertices", "what", "expected", "found"),
    [
        ([[0, 0], [1, 0]], "vertices", "at least 3", "2 vertices"),
        ([[0, 0], [1, 0], [float("nan"), 1]], "vertices[2]", "finite", "nan"),
        ([[0, 0], [1, 0], [1, math.inf]], "vertices[2]", "finite", "inf"),
        (
            [[0, 0], [1, 1], [1, 0], [0, 1]],
            "vertices",
            "simple",
            "edges 0 and 2 cross at (0.5, 0.5)",
        ),
        ([[0, 0], [1, 0], [2, 0]], "vertices", "non-zero area", "area 0"),
        (
            [[0, 0], [1, 0], [1, 1], [1, 0], [0, 1]],
            "vertices",
            "simple",
            "vertices 1 and 3 coincide",
        ),
        ([[0, 0], [1, 0], [1, 0], [0, 1]], "vertices", "simple", "vertices 1 and 2 coincide"),
        (
            [[0, 0], [4, 0], [4, 2], [2, 0], [0, 2]],
            "vertices",
            "simple",
            "edges 0 and 2 touch at (2.0, 0.0)",
        ),
        (
            [[0, 0], [2, 0], [1, 0], [1, 1]],
            "vertices",
            "simple",
            "edges 0 and 2 touch at (1.0, 0.0)",
        ),
        ([[0, 0], [3, 0], [3, 1], [3, 0.5]], "vertices", "simple", "edges 1 and 3 touch"),
        ("square", "vertices", "list of at least 3 vertices", "square"),
        ([[0, 0], [1, 0, 2], [0, 1]], "vertices[1]", "a vertex [x, y]", "[1, 0, 2]"),
        ([[0, 0], [1, "a"], [0, 1]], "vertices[1][1]", "a number", "'a'"),
        ([[0, 0], [1, True], [0, 1]], "vertices[1][1]", "a number", "True"),
    ],
)
def test_check_polygon_refuses_with_what_it_found(vertices, what, expected, found):
    with pytest.raises(GeometryError) as err:
        check_polygon(vertices, what="vertices")
    assert err.value.what == what
    assert expected in err.value.expected
    assert found in str(err.value)


def test_check_polygon_names_the_key_path_it_is_given():
    with pytest.raises(GeometryError) as err:
        check_polygon([[0, 0], [1, 1], [1, 0], [0, 1]], what="world.obstacles[2].vertices")
    assert str(err.value).startswith("world.obstacles[2].vertices: expected a simple polygon")


def test_check_polygon_accepts_collinear_vertices_and_a_needle_of_real_width():
    V = check_polygon([[0, 0], [1, 0], [2, 0], [2, 1], [0, 1]])  # a vertex on an edge
    assert len(V) == 5
    needle = check_polygon([[0, 0], [10, 0], [0, 1e-3]])
    assert signed_area(needle) == pytest.approx(5e-3)


# -- convex_pieces -----------------------------------------------------------------------
def test_a_convex_polygon_is_its_one_piece_unchanged():
    V = check_polygon([[0, 0], [1, 0], [2, 0], [2, 1], [0, 1]])
    (P,) = convex_pieces(V)
    assert P.tolist() == V.tolist()


@pytest.mark.parametrize(
    ("vertices", "least", "most"), [(L_SHAPE, 2, 2), (U_SHAPE, 3, 3), (star(), 4, 11)]
)
def test_convex_pieces_of_an_l_a_u_and_a_star(vertices, least, most):
    """L and U: the least number of pieces; the star's 5 reflex vertices r: between the lower
    bound ceil(r / 2) + 1 of any decomposition and Hertel-Mehlhorn's 2 r + 1."""
    V = check_polygon(vertices)
    pieces = convex_pieces(V)
    assert least <= len(pieces) <= most
    pieces_ok(V, pieces)
    for P in pieces:  # the pieces' corners are the polygon's own vertices, bit for bit
        assert all(any(np.array_equal(p, v) for v in V) for p in P)


def test_convex_pieces_of_200_random_simple_polygons():
    for V in random_polygons(200):
        ccw = check_polygon(V)
        pieces_ok(ccw, convex_pieces(ccw))


# -- point_distance ----------------------------------------------------------------------
@pytest.mark.parametrize("vertices", [L_SHAPE, U_SHAPE, star()], ids=["L", "U", "star"])
def test_point_distance_equals_shapely_inside_and_outside(vertices):
    V = check_polygon(vertices)
    rng = np.random.default_rng(1)
    lo, hi = V.min(axis=0) - 1.0, V.max(axis=0) + 1.0
    P = rng.uniform(lo, hi, (4000, 2))
    d, g = point_distance(P, V)
    ref = shapely_sdf(P, V)
    assert np.count_nonzero(ref < 0.0) > 150  # many points inside
    np.testing.assert_allclose(d, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.hypot(g[:, 0], g[:, 1]), 1.0, atol=1e-12)
    d2, g2 = point_distance(P.reshape(40, 100, 2), V)  # any leading shape
    assert d2.shape == (40, 100) and g2.shape == (40, 100, 2)
    np.testing.assert_array_equal(d2.ravel(), d)


def test_point_distance_on_random_polygons_equals_shapely():
    rng = np.random.default_rng(2)
    for V in random_polygons(40, seed=3):
        ccw = check_polygon(V)
        P = rng.uniform(ccw.min(axis=0) - 0.5, ccw.max(axis=0) + 0.5, (300, 2))
        d, _ = point_distance(P, ccw)
        np.testing.assert_allclose(d, shapely_sdf(P, ccw), rtol=0, atol=1e-12)


def test_point_distance_gradient_equals_central_differences_off_the_medial_axis():
    V = check_polygon(U_SHAPE)
    edges = [shapely.LineString([V[i], V[(i + 1) % len(V)]]) for i in range(len(V))]
    rng = np.random.default_rng(4)
    P = rng.uniform(-1.0, 4.0, (1500, 2))
    h, checked = 1e-6, 0
    d0, g = point_distance(P, V)
    for p, grad in zip(P, g, strict=True):
        pt = shapely.Point(p)
        dist = np.array([e.distance(pt) for e in edges])
        near = [shapely.shortest_line(e, pt).coords[0] for e in edges]
        best = np.flatnonzero(dist < dist.min() + 1e-3)
        if not all(np.allclose(near[i], near[best[0]], atol=1e-9) for i in best):
            continue  # two distinct nearest points: the medial axis (or a U's mouth)
        if dist.min() < 1e-3:
            continue
        fd = [
            (point_distance(p + h * e, V)[0] - point_distance(p - h * e, V)[0]) / (2 * h)
            for e in np.eye(2)
        ]
        np.testing.assert_allclose(fd, grad, atol=1e-7)
        checked += 1
    assert checked > 1000


def test_point_distance_sign_at_the_heights_of_vertices():
    """Points level with vertices (where the crossing ray passes through a vertex)."""
    V = check_polygon(U_SHAPE)
    xs = np.linspace(-0.5, 3.5, 41)
    P = np.array([[x, y] for y in (0.0, 1.0, 2.0) for x in xs])
    d, _ = point_distance(P, V)
    np.testing.assert_allclose(d, shapely_sdf(P, V), rtol=0, atol=1e-12)
    d, _ = point_distance([[0.5, 1.0], [1.5, 1.5], [2.5, 2.0 - 1e-9]], V)
    np.testing.assert_allclose(d, [-0.5, 0.5, -1e-9], atol=1e-15)


def test_point_distance_on_the_boundary_is_zero_with_the_outward_normal():
    V = check_polygon(L_SHAPE)
    d, g = point_distance([[1.0, 0.0], [0.2, 1.0], [1.0, 0.2]], V)
    np.testing.assert_array_equal(d, 0.0)
    np.testing.assert_allclose(g, [[0, -1], [1, 0], [0, 1]], atol=1e-15)


def test_map_sized_coordinates_keep_the_distance_to_1e_6():
    V = check_polygon(L_SHAPE)
    offset = np.array([4.5e9, -3.2e9])
    far = check_polygon(V + offset)
    rng = np.random.default_rng(5)
    P = rng.uniform(-0.5, 2.5, (500, 2))
    d, g = point_distance(P, V)
    d_far, g_far = point_distance(P + offset, far)
    np.testing.assert_allclose(d_far, d, rtol=0, atol=1e-6)
    pieces_far = convex_pieces(far)
    assert len(pieces_far) == len(convex_pieces(V)) == 2


# -- hull, disc polygon, segments --------------------------------------------------------
def test_convex_hull_equals_shapely_and_is_ccw():
    rng = np.random.default_rng(6)
    pts = rng.normal(size=(300, 2))
    H = convex_hull(pts)
    ref = shapely.convex_hull(shapely.multipoints(pts))
    assert signed_area(H) == pytest.approx(ref.area, abs=1e-12)
    assert {tuple(p) for p in H} == {tuple(p) for p in np.array(ref.exterior.coords)[:-1]}
    square = convex_hull([[0, 0], [1, 0], [2, 0], [2, 2], [0, 2], [1, 1]])
    assert square.tolist() == [[0, 0], [2, 0], [2, 2], [0, 2]]  # no collinear vertex


@pytest.mark.parametrize("sides", [3, 8, 16])
def test_disc_polygon_is_circumscribed(sides):
    c, r = np.array([1.0, -2.0]), 0.5
    V = disc_polygon(c, r, sides)
    assert V.shape == (sides, 2) and signed_area(V) > 0.0
    d, _ = point_distance(c, V)
    assert d == pytest.approx(-r, abs=1e-14)  # every edge touches the circle: apothem r
    np.testing.assert_allclose(np.hypot(*(V - c).T), r / math.cos(math.pi / sides))
    assert shapely.Polygon(V).contains(shapely.Point(c).buffer(r * (1 - 1e-9), 256))
    with pytest.raises(GeometryError):
        disc_polygon(c, 0.0)
    with pytest.raises(GeometryError):
        disc_polygon(c, r, 2)


def test_segments_distance_against_shapely():
    rng = np.random.default_rng(7)
    S = rng.uniform(-1, 1, (500, 4, 2))
    d = segments_distance(S[:, 0], S[:, 1], S[:, 2], S[:, 3])
    ref = shapely.distance(shapely.linestrings(S[:, :2]), shapely.linestrings(S[:, 2:]))
    np.testing.assert_allclose(d, ref, rtol=0, atol=1e-14)


# -- the Polygon obstacle ----------------------------------------------------------------
def test_a_square_polygon_has_the_box_sdf():
    box = Box([1.0, -0.5], [2.0, 2.0], yaw=0.3)
    poly = Polygon(box.pieces[0][::-1])  # clockwise corners
    assert poly.kind == "polygon" and len(poly.pieces) == 1
    rng = np.random.default_rng(8)
    P = rng.uniform(-2.0, 4.0, (3000, 2))
    d_box, g_box = box.sdf(P)
    d_poly, g_poly = poly.sdf(P)
    np.testing.assert_allclose(d_poly, d_box, rtol=0, atol=1e-12)
    local = np.abs((P - box.center) @ box._R)
    off_axis = np.abs(local[:, 0] - local[:, 1]) > 1e-6  # off the box's medial axis
    np.testing.assert_allclose(g_poly[off_axis], g_box[off_axis], atol=1e-9)


def test_polygon_vertices_and_pieces_are_read_only():
    poly = Polygon(L_SHAPE)
    with pytest.raises(ValueError):
        poly.vertices[0, 0] = 5.0
    with pytest.raises(ValueError):
        poly.pieces[0][0, 0] = 5.0
    assert repr(poly) == f"Polygon(vertices={poly.vertices.tolist()})"
    assert poly.label == "polygon of 6 vertices at (0.0, 0.0)"


def test_a_bad_polygon_names_its_vertices():
    with pytest.raises(GeometryError) as err:
        Polygon([[0, 0], [1, 1], [1, 0], [0, 1]])
    assert err.value.what == "vertices" and "edges 0 and 2 cross" in err.value.found


def test_shifted_bounds_diameter_pieces_of_every_kind():
    disc, box, poly = Disc([1.0, 2.0], 0.5), Box([3.0, 1.0], [1.0, 0.5], 0.0), Polygon(U_SHAPE)
    assert disc.bounds() == (0.5, 1.5, 1.5, 2.5) and disc.diameter == 1.0 and disc.pieces == ()
    assert box.bounds() == (2.5, 0.75, 3.5, 1.25) and box.diameter == math.hypot(1.0, 0.5)
    assert poly.bounds() == (0.0, 0.0, 3.0, 2.0) and poly.diameter == math.hypot(3.0, 2.0)
    turned = Box([0.0, 0.0], [2.0, 2.0], yaw=math.pi / 4)
    np.testing.assert_allclose(turned.bounds(), [-math.sqrt(2)] * 2 + [math.sqrt(2)] * 2)
    assert signed_area(turned.pieces[0]) == pytest.approx(4.0)
    for ob in (disc, box, poly):
        assert _extent(ob) == ob.diameter
    o = np.array([10.0, -20.0])
    for ob in (disc, box, poly):
        moved = ob.shifted(o)
        assert type(moved) is type(ob) and moved.kind == ob.kind
        np.testing.assert_allclose(moved.bounds(), np.array(ob.bounds()) - np.r_[o, o])
        assert moved.diameter == pytest.approx(ob.diameter, rel=1e-15)
        P = np.random.default_rng(9).uniform(-1.0, 4.0, (200, 2))
        np.testing.assert_allclose(moved.sdf(P - o)[0], ob.sdf(P)[0], atol=1e-12)
        for a, b in zip(moved.pieces, ob.pieces, strict=True):
            np.testing.assert_array_equal(a, b - o)
    assert disc.label == "disc of radius 0.5 m at (1.0, 2.0)"
    assert box.label == "box 1 x 0.5 m at (3.0, 1.0)"
    assert Box([0, 0], [1, 1], 0.5).label == "box 1 x 1 m at (0.0, 0.0) yaw 0.5"


def test_obstacles_with_a_polygon_gives_the_disc_footprint_clearance():
    poly = Polygon(U_SHAPE)
    footprint = [[0.0, 0.0, 0.2], [0.4, 0.1, 0.1]]
    con = Obstacles([poly, Disc([5.0, 5.0], 0.3)], footprint, clearance=0.05)
    rng = np.random.default_rng(10)
    Q = np.column_stack([rng.uniform(-1, 4, 50), rng.uniform(-1, 3, 50), rng.uniform(-3, 3, 50)])
    U = np.zeros((50, 2))
    P = con.centres(Q)  # (N, k, 2)
    ref = shapely_sdf(P.reshape(-1, 2), poly.vertices).reshape(50, 2) - [0.2, 0.1]
    g = con.values(Q, U)
    np.testing.assert_allclose(g[:, :2], 0.05 - ref, atol=1e-12)
    ref_disc = np.hypot(*(P - [5.0, 5.0]).transpose(2, 0, 1)) - 0.3 - [0.2, 0.1]
    assert con.min_clearance(Q) == pytest.approx(min(ref.min(), ref_disc.min()), abs=1e-12)
    dq, du = con.jacobians(Q, U)
    h = 1e-7
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        fd = (con.values(Q + e, U) - con.values(Q - e, U)) / (2 * h)
        smooth = np.abs(fd - dq[:, :, i]) < 1e-4  # kinks of a concave polygon aside
        assert np.count_nonzero(smooth) > 0.95 * smooth.size
    np.testing.assert_array_equal(du, 0.0)


def test_obstacles_refuses_what_is_not_an_obstacle():
    with pytest.raises(GeometryError) as err:
        Obstacles([Polygon(L_SHAPE), "wall"], [[0, 0, 0.1]])
    assert err.value.what == "obstacles[1]"
    assert err.value.expected == "a Disc, a Box or a Polygon"
