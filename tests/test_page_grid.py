"""The page's floor grid at the motion's scale (issue 15 item 5), without a browser: round
cells, at least 1.5 times the motion's extent, centred on it, on the floor."""

from __future__ import annotations

import pytest

from nhplan.viz.scene import NICE_CELLS, floor_grid


@pytest.mark.parametrize(
    ("centre", "extent", "cell"),
    [
        ([0.53, -0.12, 0.1], 1.1, 0.05),  # the ball: 1.65 m wanted -> 40 cells of 5 cm
        ([2.0, 1.0, 0.0], 6.0, 0.25),  # a base plan: 9 m wanted -> 10 m
        ([0.0, 0.0, 0.5], 1.5, 0.1),  # a fixed arm's minimum extent: 2.25 m -> 4 m
        ([10.0, 0.0, 0.0], 1000.0, 10.0),  # beyond the largest cell: the largest
    ],
)
def test_floor_grid(centre, extent, cell):
    g = floor_grid(centre, extent)
    assert g["cell"] == cell and g["size"] == pytest.approx(40 * cell)
    assert g["scale"] == pytest.approx(g["size"] / 20.0)  # Meshcat's grid is 20 m wide
    if cell < NICE_CELLS[-1]:
        assert g["size"] >= 1.5 * extent
        smaller = [c for c in NICE_CELLS if c < cell]
        assert not smaller or 40 * smaller[-1] < 1.5 * extent  # the smallest that covers
    x, y, z = g["position"]
    assert z == 0.0
    assert abs(x - centre[0]) <= cell / 2 + 1e-12 and abs(y - centre[1]) <= cell / 2 + 1e-12
    assert x / cell == pytest.approx(round(x / cell)) and y / cell == pytest.approx(round(y / cell))
