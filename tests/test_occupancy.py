"""ROS map_server maps (nhplan.geometry.occupancy): images read as nav2 reads them, the cells'
places in the world, their merge into rectangles, and every refusal naming its key."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from PIL import Image

from nhplan.exceptions import GeometryError
from nhplan.geometry.occupancy import OccupancyMap, load_map

ROOT = Path(__file__).resolve().parents[1]

#: grey values around the default thresholds (0.65 occupied, 0.196 free)
VALUES = np.array([[0, 89, 90, 128], [200, 205, 206, 255]], dtype=np.uint8)


def write_pgm(path: Path, img: np.ndarray, plain: bool = False, maxval: int = 255) -> Path:
    """A P5 (binary) or P2 (plain) PGM of the array ``img`` (row 0 the top)."""
    h, w = img.shape
    if plain:
        rows = "\n".join(" ".join(str(int(v)) for v in row) for row in img)
        path.write_text(f"P2\n# a comment\n{w} {h}\n{maxval}\n{rows}\n")
    else:
        data = img.astype(">u2" if maxval > 255 else np.uint8).tobytes()
        path.write_bytes(b"P5\n%d %d\n%d\n" % (w, h, maxval) + data)
    return path


def write_yaml(path: Path, image="m.pgm", **keys) -> Path:
    doc = {
        "image": image,
        "resolution": 0.5,
        "origin": "[1.0, 2.0, 0.0]",
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    doc.update(keys)
    lines = [f"{k}: {v}" for k, v in doc.items() if v is not None]
    path.write_text("\n".join(lines) + "\n")
    return path


def oracle(v: np.ndarray, negate=False, occ=0.65, free=0.196):
    """map_server's rule in integer arithmetic: p = (255 - v) / 255 (v / 255 negated)."""
    num = v.astype(int) if negate else 255 - v.astype(int)  # p = num / 255
    return num * 100 > round(occ * 100) * 255, num * 1000 < round(free * 1000) * 255


def test_p5_cells_are_occupied_free_unknown_by_the_thresholds(tmp_path):
    write_pgm(tmp_path / "m.pgm", VALUES)
    m = load_map(write_yaml(tmp_path / "m.yaml"))
    occ, free = oracle(VALUES)
    # 89 -> p = 0.651 > 0.65 occupied, 90 -> 0.647 not; 205 -> 0.19608 unknown, 206 -> free
    assert occ.tolist() == [[True, True, False, False], [False] * 4]
    assert free.tolist() == [[False] * 4, [False, False, True, True]]
    assert np.array_equal(m.occupied, occ) and np.array_equal(m.free, free)
    assert np.array_equal(m.unknown, ~occ & ~free)
    assert m.shape == (2, 4) and m.resolution == 0.5 and m.origin == (1.0, 2.0, 0.0)


def test_p2_reads_the_same_cells_as_p5(tmp_path):
    write_pgm(tmp_path / "a.pgm", VALUES)
    write_pgm(tmp_path / "b.pgm", VALUES, plain=True)
    a = load_map(write_yaml(tmp_path / "a.yaml", image="a.pgm"))
    b = load_map(write_yaml(tmp_path / "b.yaml", image="b.pgm"))
    assert np.array_equal(a.occupied, b.occupied) and np.array_equal(a.free, b.free)


def test_a_16_bit_pgm_is_scaled_to_its_maxval(tmp_path):
    img = np.array([[0, 65535, 40000]])  # 40000/65535*255 = 155.6 -> p = 0.39: unknown
    write_pgm(tmp_path / "m.pgm", img, maxval=65535)
    m = load_map(write_yaml(tmp_path / "m.yaml"))
    assert m.occupied.tolist() == [[True, False, False]]
    assert m.free.tolist() == [[False, True, False]]


def test_negate_swaps_black_and_white(tmp_path):
    write_pgm(tmp_path / "m.pgm", VALUES)
    m = load_map(write_yaml(tmp_path / "m.yaml", negate=1))
    occ, free = oracle(VALUES, negate=True)
    assert np.array_equal(m.occupied, occ) and np.array_equal(m.free, free)
    assert m.occupied[1].tolist() == [True, True, True, True]  # v >= 166 is occupied now
    assert m.free[0].tolist() == [True, False, False, False]  # v <= 49 is free now
    t = load_map(write_yaml(tmp_path / "t.yaml", negate="true"))
    assert np.array_equal(t.occupied, occ)


def test_other_thresholds_move_the_classes(tmp_path):
    write_pgm(tmp_path / "m.pgm", VALUES)
    m = load_map(write_yaml(tmp_path / "m.yaml", occupied_thresh=0.4, free_thresh=0.3))
    occ, free = oracle(VALUES, occ=0.4, free=0.3)
    assert np.array_equal(m.occupied, occ) and np.array_equal(m.free, free)
    assert m.occupied[0].tolist() == [True, True, True, True]  # 128 -> p = 0.498 > 0.4


def test_raw_mode_takes_the_value_as_percent_occupancy(tmp_path):
    img = np.array([[100, 66, 65, 20], [19, 0, 101, 255]], dtype=np.uint8)
    write_pgm(tmp_path / "m.pgm", img)
    raw = load_map(write_yaml(tmp_path / "r.yaml", mode="raw"))
    # 100 % and 66 % > 65 %: occupied; 65 % is not; 19 % and 0 % < 19.6 %: free; > 100: unknown
    assert raw.occupied.tolist() == [[True, True, False, False], [False] * 4]
    assert raw.free.tolist() == [[False] * 4, [True, True, False, False]]
    assert raw.unknown.tolist() == [[False, False, True, True], [False, False, True, True]]
    tri = load_map(write_yaml(tmp_path / "t.yaml", mode="trinary"))  # v <= 89 occupied there
    assert tri.occupied.tolist() == [[False, True, True, True], [True, True, False, False]]
    neg = load_map(write_yaml(tmp_path / "n.yaml", mode="raw", negate=1))  # raw ignores negate
    assert np.array_equal(neg.occupied, raw.occupied)


def test_png_grey_reads_as_the_pgm(tmp_path):
    Image.fromarray(VALUES, mode="L").save(tmp_path / "m.png")
    m = load_map(write_yaml(tmp_path / "m.yaml", image="m.png"))
    occ, free = oracle(VALUES)
    assert np.array_equal(m.occupied, occ) and np.array_equal(m.free, free)


def test_png_rgb_uses_the_mean_of_the_channels(tmp_path):
    rgb = np.array([[[255, 0, 0], [255, 255, 0], [200, 210, 220], [0, 0, 0]]], dtype=np.uint8)
    Image.fromarray(rgb, mode="RGB").save(tmp_path / "m.png")
    m = load_map(write_yaml(tmp_path / "m.yaml", image="m.png"))
    # means 85 (p = 0.667: occupied), 170 (0.333: unknown), 210 (0.176: free), 0 (occupied)
    assert m.occupied.tolist() == [[True, False, False, True]]
    assert m.free.tolist() == [[False, False, True, False]]


def test_png_rgba_alpha_is_averaged_in_trinary_and_unknown_in_scale(tmp_path):
    px = [[255, 255, 255, 255], [255, 255, 255, 0], [0, 0, 0, 128], [0, 0, 0, 255]]
    Image.fromarray(np.array([px], dtype=np.uint8), mode="RGBA").save(tmp_path / "m.png")
    tri = load_map(write_yaml(tmp_path / "t.yaml", image="m.png"))
    # trinary: mean of R, G, B, A: 255 free; 191.25 (p = 0.25) unknown; 32 occupied; 0 occupied
    assert tri.free.tolist() == [[True, False, False, False]]
    assert tri.occupied.tolist() == [[False, False, True, True]]
    sc = load_map(write_yaml(tmp_path / "s.yaml", image="m.png", mode="scale"))
    # scale: a pixel that is not opaque is unknown, an opaque one goes by R, G, B
    assert sc.free.tolist() == [[True, False, False, False]]
    assert sc.occupied.tolist() == [[False, False, False, True]]


def test_png_palette_grey_alpha_bilevel_and_16_bit_read_as_map_server_does(tmp_path):
    pal = Image.fromarray(np.array([[0, 1, 2]], dtype=np.uint8), mode="P")
    pal.putpalette([0, 0, 0, 255, 255, 255, 255, 255, 0])  # black, white, yellow (mean 170)
    pal.save(tmp_path / "p.png")
    m = load_map(write_yaml(tmp_path / "p.yaml", image="p.png"))
    assert m.occupied.tolist() == [[True, False, False]]
    assert m.free.tolist() == [[False, True, False]] and m.unknown[0, 2]
    la = np.array([[[255, 255], [255, 0], [0, 255]]], dtype=np.uint8)
    Image.fromarray(la, mode="LA").save(tmp_path / "la.png")
    t = load_map(write_yaml(tmp_path / "la.yaml", image="la.png"))
    # trinary: (3 L + A) / 4 = 255 free, 191.25 unknown, 63.75 occupied
    assert t.free.tolist() == [[True, False, False]]
    assert t.occupied.tolist() == [[False, False, True]]
    Image.fromarray(np.array([[True, False]])).save(tmp_path / "b.png")  # mode "1"
    b = load_map(write_yaml(tmp_path / "b.yaml", image="b.png"))
    assert b.free.tolist() == [[True, False]] and b.occupied.tolist() == [[False, True]]
    Image.fromarray(np.array([[0, 65535, 40000]], dtype=np.uint16)).save(tmp_path / "w.png")
    w = load_map(write_yaml(tmp_path / "w.yaml", image="w.png"))
    assert w.occupied.tolist() == [[True, False, False]]
    assert w.free.tolist() == [[False, True, False]]


def test_cell_of_inverts_cell_center():
    occ = np.zeros((5, 7), dtype=bool)
    for yaw in (0.0, 0.4, -2.0):
        m = OccupancyMap(occ, 0.2, (3.0, -1.0, yaw))
        i, j = np.meshgrid(np.arange(5), np.arange(7), indexing="ij")
        ci, cj = m.cell_of(m.cell_center(i, j))
        assert np.array_equal(ci, i) and np.array_equal(cj, j)
    m = OccupancyMap(occ, 0.2, (3.0, -1.0, 0.0))
    assert [int(v) for v in m.cell_of([2.9, -1.1])] == [5, -1]  # below-left: outside


def test_the_image_path_is_relative_to_the_yaml_file_or_absolute(tmp_path):
    (tmp_path / "maps" / "img").mkdir(parents=True)
    write_pgm(tmp_path / "maps" / "img" / "m.pgm", VALUES)
    m = load_map(write_yaml(tmp_path / "maps" / "m.yaml", image="img/m.pgm"))
    assert m.occupied.sum() == 2 and m.source == str(tmp_path / "maps" / "m.yaml")
    absolute = str(tmp_path / "maps" / "img" / "m.pgm")
    assert load_map(write_yaml(tmp_path / "a.yaml", image=absolute)).occupied.sum() == 2


def test_row_zero_is_the_top_and_the_bottom_left_corner_is_the_origin(tmp_path):
    img = np.full((3, 4), 255, dtype=np.uint8)
    img[0, 0] = 0  # the TOP-left pixel
    write_pgm(tmp_path / "m.pgm", img)
    m = load_map(write_yaml(tmp_path / "m.yaml"))
    assert m.occupied[0, 0] and m.occupied.sum() == 1
    # column 0: x = 1 + 0.25; top row of 3 (0.5 m each): y = 2 + 1.25
    assert np.allclose(m.cell_center(0, 0), [1.25, 3.25], atol=0, rtol=0)
    assert np.allclose(m.cell_center(2, 3), [2.75, 2.25], atol=0, rtol=0)
    (center, size, yaw), *rest = m.rectangles()
    assert not rest and center.tolist() == [1.25, 3.25] and size.tolist() == [0.5, 0.5]
    assert yaw == 0.0
    assert m.extent() == (1.0, 3.0, 2.0, 3.5) and m.bounds() == (1.0, 2.0, 3.0, 3.5)
    assert m.occupied_bounds() == (1.0, 3.0, 1.5, 3.5)


def test_origin_yaw_rotates_the_cells_about_the_origin(tmp_path):
    img = np.full((3, 4), 255, dtype=np.uint8)
    img[0, 0] = 0
    write_pgm(tmp_path / "m.pgm", img)
    m = load_map(write_yaml(tmp_path / "m.yaml", origin=f"[1.0, 2.0, {math.pi / 2!r}]"))
    # local (0.25, 1.25) turned by 90 degrees is (-1.25, 0.25)
    assert np.allclose(m.cell_center(0, 0), [1.0 - 1.25, 2.0 + 0.25], rtol=0, atol=1e-15)
    yaw = 0.3
    r = load_map(write_yaml(tmp_path / "r.yaml", origin=f"[1.0, 2.0, {yaw!r}]"))
    c, s = math.cos(yaw), math.sin(yaw)
    for i, j in [(0, 0), (2, 3), (1, 2)]:
        a, b = (j + 0.5) * 0.5, (3 - i - 0.5) * 0.5
        want = [1.0 + c * a - s * b, 2.0 + s * a + c * b]
        assert np.allclose(r.cell_center(i, j), want, rtol=0, atol=1e-15)
    corners = r.corners()
    assert np.allclose(corners[0], [1.0, 2.0]) and np.allclose(corners[2], r.cell_center(-0.5, 3.5))
    ((center, size, ryaw),) = r.rectangles()
    assert np.allclose(center, r.cell_center(0, 0), rtol=0, atol=1e-15) and ryaw == yaw


def cells_union(m: OccupancyMap):
    """The occupied cells as shapely squares in the world (the oracle)."""
    h = m.resolution / 2
    c, s = math.cos(m.origin[2]), math.sin(m.origin[2])
    R = np.array([[c, -s], [s, c]])
    squares = [
        shapely.Polygon(m.cell_center(i, j) + np.array([[-h, -h], [h, -h], [h, h], [-h, h]]) @ R.T)
        for i, j in zip(*np.nonzero(m.occupied), strict=True)
    ]
    return shapely.union_all(squares)


def rects_polygons(m: OccupancyMap):
    out = []
    for center, size, yaw in m.rectangles():
        c, s = math.cos(yaw), math.sin(yaw)
        half = 0.5 * size * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
        out.append(shapely.Polygon(center + half @ np.array([[c, -s], [s, c]]).T))
    return out


@pytest.mark.parametrize("yaw", [0.0, 0.7])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rectangles_cover_exactly_the_occupied_cells(seed, yaw):
    rng = np.random.default_rng(seed)
    occ = rng.random((23, 31)) < 0.45
    m = OccupancyMap(occ, 0.25, (-3.0, 5.0, yaw))
    rects = rects_polygons(m)
    union = shapely.union_all(rects)
    oracle_union = cells_union(m)
    cell = 0.25**2
    assert math.isclose(oracle_union.area, occ.sum() * cell, rel_tol=1e-12)
    # no overlap (the areas add up to the union's) and the same set as the cells
    assert math.isclose(sum(p.area for p in rects), union.area, rel_tol=1e-12)
    assert union.symmetric_difference(oracle_union).area < 1e-9 * cell
    runs = int((np.diff(np.pad(occ.astype(int), ((0, 0), (1, 0))), axis=1) == 1).sum())
    assert len(rects) <= runs


def test_an_l_is_two_rectangles_and_a_block_one():
    ell = np.zeros((6, 5), dtype=bool)
    ell[0:6, 0:2] = True  # the stem
    ell[4:6, 0:5] = True  # the foot
    m = OccupancyMap(ell, 0.1)
    assert m.rectangle_cells() == [(0, 3, 0, 1), (4, 5, 0, 4)]
    assert len(m.rectangles()) == 2
    assert OccupancyMap(np.ones((7, 9), dtype=bool), 0.1).rectangle_cells() == [(0, 6, 0, 8)]
    assert OccupancyMap(np.zeros((3, 3), dtype=bool), 0.1).rectangles() == []
    assert OccupancyMap(np.zeros((3, 3), dtype=bool), 0.1).occupied_bounds() is None


def test_shifted_moves_every_cell_by_minus_the_offset():
    occ = np.zeros((4, 4), dtype=bool)
    occ[1:3, 2] = True
    m = OccupancyMap(occ, 0.05, (4.5e9, -2.25e9, 0.2))
    local = m.shifted([4.5e9, -2.25e9])
    assert local.origin == (0.0, 0.0, 0.2)
    assert np.array_equal(local.occupied, m.occupied)
    c0 = local.cell_center(1, 2)
    assert np.allclose(c0, OccupancyMap(occ, 0.05, (0, 0, 0.2)).cell_center(1, 2), atol=1e-15)
    (center, size, _), *_ = local.rectangles()
    assert np.allclose(center, 0.5 * (local.cell_center(1, 2) + local.cell_center(2, 2)))
    assert np.allclose(size, [0.05, 0.1])
    with pytest.raises(GeometryError) as err:
        m.shifted([1.0, float("nan")])
    assert err.value.what == "offset"


def test_image_rgba_draws_occupied_dark_free_light_unknown_grey():
    occ = np.array([[True, False, False]])
    free = np.array([[False, True, False]])
    img = OccupancyMap(occ, 1.0, free=free).image_rgba()
    assert img.shape == (1, 3, 4) and img.dtype == np.uint8
    dark, light, grey = (int(img[0, k, :3].mean()) for k in range(3))
    assert dark < grey < light and (img[..., 3] == 255).all()


def test_the_sample_corridor_map_has_its_doorway_where_its_yaml_says():
    m = load_map(ROOT / "configs" / "maps" / "corridor.yaml")
    assert m.shape == (120, 200) and m.resolution == 0.05 and m.origin == (-1.0, -3.0, 0.0)

    def cell(x, y):
        j = math.floor((x + 1.0) / 0.05)
        i = 120 - 1 - math.floor((y + 3.0) / 0.05)
        return m.occupied[i, j], m.free[i, j], m.unknown[i, j]

    assert cell(0.0, 0.0) == (False, True, False)  # the start side of the corridor
    assert cell(8.0, 0.0) == (False, True, False)  # the far side
    assert cell(4.0, 0.6) == (False, True, False)  # the doorway
    assert cell(4.0, 0.0) == (True, False, False)  # the cross wall on the line y = 0
    assert cell(4.0, -1.0) == (True, False, False)
    assert cell(2.0, 1.25) == (True, False, False)  # the side wall
    assert cell(2.0, 2.0) == (False, False, True)  # outside: unknown
    assert m.bounds() == (-1.0, -3.0, 9.0, 3.0)
    assert len(m.rectangles()) == 6  # two long walls, two end walls, the cross wall's pieces


# ---- refusals: each names its key (what), or "" for the YAML file itself -----------------


def refused(path) -> GeometryError:
    with pytest.raises(GeometryError) as err:
        load_map(path)
    return err.value


def test_a_missing_yaml_file_or_one_that_is_not_a_mapping_is_refused(tmp_path):
    e = refused(tmp_path / "nope.yaml")
    assert e.what == "" and "nope.yaml" in str(e.found)
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    assert refused(tmp_path / "list.yaml").what == ""
    (tmp_path / "bad.yaml").write_text("image: [a\nresolution: 1\n")
    e = refused(tmp_path / "bad.yaml")
    assert e.what == "" and "line" in str(e.found)
    (tmp_path / "bin.yaml").write_bytes(bytes(range(256)) * 4)
    assert refused(tmp_path / "bin.yaml").what == ""
    assert refused(tmp_path).what == ""  # a folder
    (tmp_path / "big.yaml").write_text("# padding\n" * 200_000)
    e = refused(tmp_path / "big.yaml")
    assert e.what == "" and "bytes" in e.expected


def test_a_message_quotes_a_bounded_excerpt_of_the_input(tmp_path):
    e = refused(write_yaml(tmp_path / "m.yaml", image="x" * 5000 + ".pgm"))
    assert e.what == "image" and len(str(e)) < 400  # a name the OS refuses as too long
    assert refused(tmp_path / ("y" * 5000 + ".yaml")).what == ""
    e = refused(write_yaml(tmp_path / "r.yaml", resolution="[" + "1, " * 5000 + "1]"))
    assert e.what == "resolution" and len(str(e)) < 400
    e = refused(write_yaml(tmp_path / "k.yaml", resolution=None))
    assert str(e) == "resolution: expected a number > 0 (meters per cell) (the key is missing)"


def test_a_missing_image_or_one_that_is_not_an_image_names_the_file(tmp_path):
    e = refused(write_yaml(tmp_path / "m.yaml", image="gone.pgm"))
    assert e.what == "image" and "gone.pgm" in str(e.found)
    (tmp_path / "text.pgm").write_text("this is no image\n" * 1000)
    e = refused(write_yaml(tmp_path / "t.yaml", image="text.pgm"))
    assert e.what == "image" and "text.pgm" in str(e.found) and len(str(e)) < 600
    (tmp_path / "cut.pgm").write_bytes(b"P5\n40 40\n255\n" + bytes(10))  # truncated data
    assert refused(write_yaml(tmp_path / "c.yaml", image="cut.pgm")).what == "image"
    assert refused(write_yaml(tmp_path / "n.yaml", image="''")).what == "image"
    assert refused(write_yaml(tmp_path / "k.yaml", image=None)).what == "image"


@pytest.mark.parametrize("w, h", [(12_000, 10_000), (20_000, 10_000)])
def test_a_huge_image_is_refused_before_it_is_decoded(tmp_path, w, h):
    (tmp_path / "big.pgm").write_bytes(b"P5\n%d %d\n255\n" % (w, h))  # header only
    e = refused(write_yaml(tmp_path / "m.yaml", image="big.pgm"))
    assert e.what == "image" and "1e+08" in e.expected


@pytest.mark.parametrize(
    "key, value, what",
    [
        ("resolution", "abc", "resolution"),
        ("resolution", "-0.05", "resolution"),
        ("resolution", "0", "resolution"),
        ("resolution", "true", "resolution"),
        ("resolution", ".nan", "resolution"),
        ("resolution", None, "resolution"),
        ("origin", "[0.0, 0.0]", "origin"),
        ("origin", "here", "origin"),
        ("origin", "[0.0, a, 0.0]", "origin[1]"),
        ("origin", "[0.0, 0.0, .inf]", "origin[2]"),
        ("origin", None, "origin"),
        ("occupied_thresh", "1.5", "occupied_thresh"),
        ("occupied_thresh", "high", "occupied_thresh"),
        ("occupied_thresh", None, "occupied_thresh"),
        ("free_thresh", "-0.1", "free_thresh"),
        ("free_thresh", "0.65", "free_thresh"),  # not below occupied_thresh
        ("free_thresh", "0.9", "free_thresh"),
        ("negate", "2", "negate"),
        ("negate", "maybe", "negate"),
        ("negate", None, "negate"),
        ("mode", "fancy", "mode"),
    ],
)
def test_each_bad_key_is_refused_by_its_name(tmp_path, key, value, what):
    write_pgm(tmp_path / "m.pgm", VALUES)
    e = refused(write_yaml(tmp_path / "m.yaml", **{key: value}))
    assert e.what == what
    assert str(e).startswith(f"{what}: expected ")


def test_an_occupancy_map_built_from_arrays_checks_them():
    with pytest.raises(GeometryError) as err:
        OccupancyMap(np.zeros((2, 2)), 0.1)  # not bool
    assert err.value.what == "occupied"
    with pytest.raises(GeometryError) as err:
        OccupancyMap(np.ones((2, 2), dtype=bool), 0.1, free=np.ones((2, 2), dtype=bool))
    assert err.value.what == "free"
    with pytest.raises(GeometryError) as err:
        OccupancyMap(np.ones((2, 2), dtype=bool), -1)
    assert err.value.what == "resolution"
    with pytest.raises(GeometryError) as err:
        OccupancyMap(np.ones((2, 2), dtype=bool), 0.1, (0.0, "x", 0.0))
    assert err.value.what == "origin[1]"
