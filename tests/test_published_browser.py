"""The animations of the configs on published URDFs (issue 11), meshes absent, in headless
Chromium: the page loads without errors or requests leaving it, WebGL renders the robot (drawn
from its collision shapes and markers), every visual geometry is in the scene for each motion
and the base follows the planned path at seek times."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ARTIFACTS
from helpers import changed_pixels, open_page, screenshots_hiding

from nhplan.cli import main
from nhplan.config import load_run
from nhplan.run import load_system_for
from nhplan.viz.scene import visual_model

pytestmark = pytest.mark.browser

CASES = {"turtlebot3_plan": {"steps": 50}, "mit_racecar_plan": {"steps": 50}}


@pytest.mark.parametrize("stem", sorted(CASES))
def test_published_robot_animation_in_chromium(stem, browser, short_run, tmp_path):
    run = short_run(stem, {**CASES[stem], "output.plots": False})
    out = tmp_path / "out"
    assert main(["run", str(run), "--out", str(out), "-q"]) == 0
    cfg = load_run(run)
    system = load_system_for(cfg)
    assert system.robot.missing_meshes  # the point: no mesh at hand
    vmodel, substituted = visual_model(system.robot)
    page, left, errors = open_page(browser, out / "animation.html")
    try:
        meta = page.evaluate("nhplan.meta")
        assert meta["labels"] == list(cfg.task.inverse)
        assert meta["substituted"] == substituted and substituted
        page.evaluate("nhplan.seek(0)")
        robots = [meta["nodes"][label]["robot"] for label in meta["labels"]]
        shot, hidden = screenshots_hiding(page, robots)
        assert changed_pixels(shot, hidden) > 100
        ARTIFACTS.mkdir(exist_ok=True)
        (ARTIFACTS / f"browser_{stem}.png").write_bytes(shot)
        for label in meta["labels"]:
            nodes = meta["nodes"][label]["geometries"]
            assert len(nodes) == len(vmodel.geometryObjects) > 0
            assert all(page.evaluate(f"nhplan.childCount({n!r})") >= 1 for n in nodes)
            with np.load(out / label / "trajectory.npz") as z:
                t, q = z["t"], z["q"]
            assert page.evaluate("nhplan.duration()") == pytest.approx(t[-1] - t[0], abs=1e-6)
            base = meta["nodes"][label]["base"]
            for ti in (t[0], t[len(t) // 3], 0.37 * t[-1], t[-1]):
                page.evaluate(f"nhplan.seek({float(ti)!r})")
                x, y, _ = page.evaluate(f"nhplan.worldPosition({base!r})")
                expected = [np.interp(ti, t, q[:, 0]), np.interp(ti, t, q[:, 1])]
                assert [x, y] == pytest.approx(expected, abs=1e-3)
        assert errors == []
        assert left == [], f"requests left the page: {left[:5]}"
    finally:
        page.close()
