"""The animation of a run with obstacles in a real browser: headless Debian
Chromium driven by Playwright, the page opened from disk with every non-file request aborted.
The obstacle nodes exist in the scene, lie flat on the floor where ``world.obstacles`` puts
them, render (hiding them changes pixels), and the page still plays the motions offline."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import changed_pixels, open_page, screenshots_hiding

from nhplan.cli import main
from nhplan.config import load_run
from nhplan.viz.meshcat_export import OBSTACLE_HEIGHT

pytestmark = pytest.mark.browser


def test_obstacles_in_the_animation(browser, short_run, tmp_path):
    box = {"kind": "box", "center": [2.2, 0.9], "size": [0.8, 0.3], "yaw": 0.4}
    disc = {"kind": "disc", "center": [1.5, 0.0], "radius": 0.4}
    run = short_run(
        "pioneer_around_obstacle",
        {"steps": 60, "output.plots": False, "world.obstacles": [disc, box]},
    )
    out = tmp_path / "out"
    assert main(["run", str(run), "--out", str(out), "-q"]) in (0, 1)
    cfg = load_run(run)
    page, left, errors = open_page(browser, out / "animation.html")
    try:
        meta = page.evaluate("nhplan.meta")
        nodes = meta["nodes"]["world"]
        assert len(nodes) == len(cfg.obstacles) == 2
        for node, ob in zip(nodes, cfg.obstacles, strict=True):
            assert page.evaluate(f"nhplan.childCount({node!r})") >= 1  # the mesh is there
            x, y, z = page.evaluate(f"nhplan.worldPosition({node!r})")
            assert [x, y, z] == pytest.approx([*ob.center, 0.5 * OBSTACLE_HEIGHT], abs=1e-6)
        # the motions still play: the base follows the trajectory
        label = meta["labels"][0]
        with np.load(out / label / "trajectory.npz") as zf:
            t, q = zf["t"], zf["q"]
        ti = float(t[len(t) // 2])
        page.evaluate(f"nhplan.seek({ti!r})")
        x, y, _ = page.evaluate(f"nhplan.worldPosition({meta['nodes'][label]['base']!r})")
        assert [x, y] == pytest.approx([np.interp(ti, t, q[:, 0]), np.interp(ti, t, q[:, 1])],
                                       abs=1e-3)  # fmt: skip
        # the obstacles are drawn: hiding them changes pixels of the screenshot
        shot, hidden = screenshots_hiding(page, nodes)
        assert changed_pixels(shot, hidden) > 300
        assert errors == []
        assert left == [], f"requests left the page: {left[:5]}"
    finally:
        page.close()
