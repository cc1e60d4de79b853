"""A map and a polygon obstacle on the page's floor in a real browser (headless Debian
Chromium driven by Playwright, every non-file request aborted): the map's plane sits where
its origin and size put it and shows its own image (the inline PNG decoded by the page: its red
cells on screen), the polygon's prism renders, and nothing is fetched."""

from __future__ import annotations

import io

import numpy as np
import pytest
from conftest import ROOT
from helpers import changed_pixels, open_page, screenshots_hiding
from PIL import Image

import nhplan
from nhplan.viz import meshcat_export, scene

pytestmark = pytest.mark.browser


class _RedMap:
    """3 x 2 m, 10 cm cells, every cell red (a colour nothing else on the page has)."""

    resolution = 0.1
    origin = (-1.0, -1.0, 0.3)
    occupied = np.ones((20, 30), dtype=bool)

    def image_rgba(self):
        img = np.zeros((20, 30, 4), dtype=np.uint8)
        img[..., 0], img[..., 3] = 220, 255
        return img


class _Triangle:
    kind = "polygon"
    vertices = np.array([[0.6, 0.4], [1.4, 0.4], [1.0, 1.0]])
    pieces = (vertices,)


def _red(png: bytes) -> int:
    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)
    return int(np.count_nonzero((rgb[..., 0] > 150) & (rgb[..., 1] < 70) & (rgb[..., 2] < 70)))


def test_map_and_polygon_on_the_floor(browser, tmp_path):
    system = nhplan.load_system(str(ROOT / "urdf" / "pioneer2dx.urdf"), kind="differential_drive")
    t = np.linspace(0, 2, 21)
    q = np.column_stack([0.5 * t, 0 * t, 0 * t])
    motions = meshcat_export.motions_from_trajectories(
        system, {"dc": nhplan.Trajectory(t=t, q=q, u=np.zeros((21, 2)))}
    )
    html = tmp_path / "animation.html"
    meshcat_export.write_animation(html, system, motions, "world", obstacles=[_Triangle()],
                                   world_map=_RedMap())  # fmt: skip
    page, left, errors = open_page(browser, html)
    try:
        polygon, world_map = page.evaluate("nhplan.meta")["nodes"]["world"]
        assert world_map.endswith("/world/map") and polygon.endswith("/world/obstacle000")
        assert page.evaluate(f"nhplan.childCount({world_map!r})") >= 1
        c, s = np.cos(0.3), np.sin(0.3)
        centre = [-1.0 + 1.5 * c - 1.0 * s, -1.0 + 1.5 * s + 1.0 * c, scene.MAP_Z]
        assert page.evaluate(f"nhplan.worldPosition({world_map!r})") == pytest.approx(centre)
        shot, no_polygon = screenshots_hiding(page, [polygon])
        assert changed_pixels(shot, no_polygon) > 100  # the prism is drawn
        _, bare = screenshots_hiding(page, [world_map])
        assert _red(shot) - _red(bare) > 2000  # the map's own image is on screen
        assert errors == []
        assert left == [], f"requests left the page: {left[:5]}"
    finally:
        page.close()
