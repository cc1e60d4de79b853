"""The animation page's own controls in a real browser (issue 15 item 5): the legend on the page,
play/pause, the time slider and the floor grid at the motion's scale -- headless Debian
Chromium driven by Playwright (no browser download), every non-file request aborted and
recorded, as in tests/test_browser.py."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ARTIFACTS, CONFIGS, absolute_run
from helpers import open_page

from nhplan.cli import main
from nhplan.viz.meshcat_export import TRACE_COLORS
from nhplan.viz.names import LABELS

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def ball_run(tmp_path_factory):
    """A short ball run (both inverses) through the CLI: its output folder."""
    tmp = tmp_path_factory.mktemp("page")
    data = absolute_run(
        CONFIGS / "ball_planning.yaml",
        {"steps": 60, "task.max_iterations": 40, "output.plots": False},
    )
    run = tmp / "ball.yaml"
    run.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp / "out"
    assert main(["run", str(run), "--out", str(out), "-q"]) in (0, 1)
    return out


@pytest.fixture
def page(browser, ball_run):
    """The ball's page; yields ``(page, left, errors)`` and checks nothing left the page."""
    pg, left, errors = open_page(browser, ball_run / "animation.html", viewport=(1000, 700))
    try:
        yield pg
        assert errors == []
        assert left == [], f"requests left the page: {left[:5]}"
    finally:
        pg.close()


def _trajectory(out: Path, label: str):
    with np.load(out / label / "trajectory.npz") as z:
        return z["t"], z["q"]


def _rgb(hex_colour: int) -> str:
    return f"rgb({hex_colour >> 16}, {(hex_colour >> 8) & 255}, {hex_colour & 255})"


def test_legend_names_each_inverse_with_its_final_error(page, ball_run):
    text = page.inner_text("#nhplan-legend")
    assert "ball_planning" in text  # the run's name
    for k, label in enumerate(("dc", "pinv")):
        record = json.loads((ball_run / label / "result.json").read_text())
        row = page.locator(f'#nhplan-legend .row[data-label="{label}"]')
        row_text = row.inner_text()
        assert row_text.startswith(f"{label}: {LABELS[label]}")
        assert f"final error {record['error']:.3g}" in row_text
        swatch = row.locator(".sw").first.evaluate("e => getComputedStyle(e).backgroundColor")
        assert swatch == _rgb(TRACE_COLORS[k])  # the colour of that motion's path
    assert page.locator("#nhplan-legend").is_visible()  # on the page, not in the controls menu
    assert page.evaluate("document.querySelector('.dg.main').contains("
                         "document.getElementById('nhplan-legend'))") is False  # fmt: skip


def test_pause_stops_time_and_play_resumes(page):
    page.wait_for_function("nhplan.playing() && nhplan.time() > 0", timeout=30000)
    t1 = page.evaluate("nhplan.time()")
    # playing: time moves (the clip loops; a software-rendered frame can take a while)
    page.wait_for_function(f"nhplan.time() !== {t1!r}", timeout=15000)
    assert page.inner_text("#nhplan-play") == "Pause"
    page.click("#nhplan-play")
    assert page.evaluate("nhplan.playing()") is False
    ta = page.evaluate("nhplan.time()")
    page.wait_for_timeout(600)
    assert page.evaluate("nhplan.time()") == ta  # paused: time stands still
    assert page.inner_text("#nhplan-play") == "Play"
    page.evaluate("nhplan.seek(0.5)")  # still paused, at 0.5 s
    page.click("#nhplan-play")
    assert page.evaluate("nhplan.playing()") is True
    page.wait_for_function("nhplan.time() !== 0.5", timeout=15000)
    now = page.evaluate("nhplan.time()")
    assert 0.5 < now < page.evaluate("nhplan.duration()")  # resumed from where it was


def test_slider_seeks_the_motion(page, ball_run):
    meta = page.evaluate("nhplan.meta")
    base = meta["nodes"]["dc"]["base"]
    t, q = _trajectory(ball_run, "dc")
    page.click("#nhplan-play")  # pause, so that the time read is the slider's
    if page.evaluate("nhplan.playing()"):  # the clip had not started yet: the click started it
        page.click("#nhplan-play")
    page.wait_for_function("!nhplan.playing()", timeout=15000)
    box = page.locator("#nhplan-time").bounding_box()
    seen = []
    for frac in (0.2, 0.75):
        page.mouse.click(box["x"] + frac * box["width"], box["y"] + 0.5 * box["height"])
        page.wait_for_timeout(200)
        value = float(page.input_value("#nhplan-time"))
        now = page.evaluate("nhplan.time()")
        step = float(page.get_attribute("#nhplan-time", "step"))  # the slider shows multiples
        assert now == pytest.approx(value, abs=step)  # the motion is where the slider says
        assert value == pytest.approx(frac * t[-1], abs=0.06 * t[-1])  # near the click
        x, y, _ = page.evaluate(f"nhplan.worldPosition({base!r})")
        assert [x, y] == pytest.approx([np.interp(now, t, q[:, 0]), np.interp(now, t, q[:, 1])],
                                       abs=1e-3)  # fmt: skip
        seen.append((x, y))
        clock = f"t = {now:.2f} s"  # shown at the next frame (software rendering: slow)
        page.wait_for_function(
            f"document.getElementById('nhplan-clock').textContent.startsWith({clock!r})",
            timeout=15000,
        )
    assert np.hypot(seen[1][0] - seen[0][0], seen[1][1] - seen[0][1]) > 0.05  # it moved
    # playing again, the slider follows the time (also right after it was clicked)
    page.click("#nhplan-play")
    start = float(page.input_value("#nhplan-time"))
    page.wait_for_function(
        f"parseFloat(document.getElementById('nhplan-time').value) !== {start!r}", timeout=15000
    )


def test_floor_grid_lies_under_the_motion_at_its_scale(page, ball_run):
    meta = page.evaluate("nhplan.meta")
    grid = page.evaluate(
        "(() => { const T = MeshCat.THREE, v = nhplan.viewer;"
        " const g = v.scene_tree.find(['Grid']).object; v.scene.updateMatrixWorld(true);"
        " const b = new T.Box3().setFromObject(g);"
        " const lo = v.scene.worldToLocal(b.min.clone()), hi = v.scene.worldToLocal(b.max.clone());"
        " return {scale: g.scale.toArray(), lo: lo.toArray(), hi: hi.toArray()}; })()"
    )
    assert grid["scale"] == pytest.approx([meta["grid"]["scale"]] * 3)
    lo = np.minimum(grid["lo"], grid["hi"])
    hi = np.maximum(grid["lo"], grid["hi"])
    size = hi[:2] - lo[:2]
    assert lo[2] == pytest.approx(0.0, abs=1e-9) and hi[2] == pytest.approx(0.0, abs=1e-9)
    # near the motion's extent: at least 1.5 times it, at most 2.5 times that (round cells)
    extent = meta["extent"]
    assert np.all(size >= 1.5 * extent - 1e-9) and np.all(size <= 2.5 * 1.5 * extent)
    assert size[0] < 20.0 / 4  # not Meshcat's 20 m default
    for label in ("dc", "pinv"):  # every path lies on the grid
        _, q = _trajectory(ball_run, label)
        assert np.all(q[:, :2] >= lo[:2]) and np.all(q[:, :2] <= hi[:2])
    centre = 0.5 * (lo[:2] + hi[:2])
    assert np.all(np.abs(centre - np.asarray(meta["centre"][:2])) <= meta["grid"]["cell"])


def test_screenshot_of_the_page(page):
    page.click("#nhplan-play")
    page.evaluate("nhplan.seek(0.5 * nhplan.duration())")
    page.wait_for_timeout(400)
    ARTIFACTS.mkdir(exist_ok=True)
    shot = page.screenshot(path=str(ARTIFACTS / "page_ball_legend_player.png"))
    assert len(shot) > 20000
