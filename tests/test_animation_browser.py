"""The animation page in a real browser: headless Debian Chromium driven by Playwright (no browser
download), the page opened from disk with every non-file request aborted and recorded; WebGL
renders, every visual geometry is in the scene for each motion, the duration and the base
position at seek times match ``trajectory.npz``, for the paper's configs and the TIAGo and car
configs (shortened)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from conftest import ARTIFACTS
from helpers import changed_pixels, open_page, screenshots_hiding

from nhplan.cli import main
from nhplan.config import load_run
from nhplan.run import load_system_for

pytestmark = pytest.mark.browser


CASES = {
    "ball_planning": {"steps": 60, "task.max_iterations": 40},
    "tiago_base_plan": {"steps": 50},
    "arm3r_immobilization": {"task.duration": 1.0},
}


@pytest.mark.parametrize("stem", sorted(CASES))
def test_animation_in_chromium(stem, browser, short_run, tmp_path):
    run = short_run(stem, {**CASES[stem], "output.plots": False})
    out = tmp_path / "out"
    assert main(["run", str(run), "--out", str(out), "-q"]) in (0, 1)
    cfg = load_run(run)
    system = load_system_for(cfg)
    html = out / "animation.html"
    page, left, errors = open_page(browser, html)
    try:
        meta = page.evaluate("nhplan.meta")
        assert meta["labels"] == list(cfg.task.inverse)
        # WebGL is there and renders: hiding the robots changes many pixels of the screenshot
        assert page.evaluate(
            "(() => { const c = document.querySelector('canvas');"
            " return !!(c.getContext('webgl2') || c.getContext('webgl')); })()"
        )
        page.evaluate("nhplan.seek(0)")
        robots = [meta["nodes"][label]["robot"] for label in meta["labels"]]
        shot, hidden = screenshots_hiding(page, robots)
        assert changed_pixels(shot, hidden) > 300
        for label in meta["labels"]:
            page.evaluate(f"nhplan.setVisible({meta['nodes'][label]['robot']!r}, true)")
        ARTIFACTS.mkdir(exist_ok=True)
        (tmp_path / f"{stem}.png").write_bytes(shot)
        shutil.copy(tmp_path / f"{stem}.png", ARTIFACTS / f"browser_{stem}.png")

        # the scene holds every visual geometry of the URDF, for each motion
        ngeom = len(system.robot.visual_model.geometryObjects)
        for label in meta["labels"]:
            nodes = meta["nodes"][label]["geometries"]
            assert len(nodes) == ngeom
            assert all(page.evaluate(f"nhplan.childCount({n!r})") >= 1 for n in nodes)
        if cfg.robot.system == "rolling_ball":
            markers = meta["nodes"]["dc"]["markers"]
            assert page.evaluate(f"nhplan.childCount({markers!r})") == 6

        for label in meta["labels"]:
            with np.load(out / label / "trajectory.npz") as z:
                t, q = z["t"], z["q"]
            assert page.evaluate("nhplan.duration()") == pytest.approx(t[-1] - t[0], abs=1e-6)
            base = meta["nodes"][label]["base"]
            if meta["mobile"]:
                times = [t[0], t[len(t) // 3], 0.5 * (t[7] + t[8]), 0.37 * t[-1], t[-1]]
                for ti in times:
                    page.evaluate(f"nhplan.seek({float(ti)!r})")
                    x, y, _ = page.evaluate(f"nhplan.worldPosition({base!r})")
                    expected = [np.interp(ti, t, q[:, 0]), np.interp(ti, t, q[:, 1])]
                    assert [x, y] == pytest.approx(expected, abs=1e-3)
            else:  # a fixed-base arm: 'base' follows the output frame, check at the samples
                for i in (0, len(t) // 2, len(t) - 1):
                    page.evaluate(f"nhplan.seek({float(t[i])!r})")
                    x, y, _ = page.evaluate(f"nhplan.worldPosition({base!r})")
                    assert [x, y] == pytest.approx(list(system.k(q[i])[:2]), abs=1e-3)
        assert errors == []
        assert left == [], f"requests left the page: {left[:5]}"
    finally:
        page.close()


#: the TIAGo and car configs: overrides that keep the run short (same schema)
TIAGO_CAR_CASES = {
    "tiago_reach": {"steps": 40, "task.max_iterations": 30},
    "tiago_immobilization": {"steps": 40, "task.theta_end": 0.2},
    "car_parallel_park": {"steps": 60, "task.max_iterations": 20},
}


# TIAGo's page embeds ~16 MB of meshes: its immobilization case takes ~22 s (slow)
PARAMS = [
    pytest.param(stem, marks=pytest.mark.slow) if stem == "tiago_immobilization" else stem
    for stem in sorted(TIAGO_CAR_CASES)
]


@pytest.mark.parametrize("stem", PARAMS)
def test_tiago_and_car_animation_in_chromium(stem, browser, short_run, tmp_path, monkeypatch):
    monkeypatch.setitem(CASES, stem, TIAGO_CAR_CASES[stem])
    test_animation_in_chromium(stem, browser, short_run, tmp_path)
