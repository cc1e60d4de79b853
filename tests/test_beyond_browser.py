"""Issue 7's animations in headless Chromium: the faces' browser check of ``test_browser.py``
(WebGL renders, every visual geometry in the scene for each motion, duration, base position at
seek times, no request leaves the page) run on the TIAGo and car configs, shortened."""

from __future__ import annotations

import pytest
import test_browser as tb  # skips this module too when Chromium or Playwright is missing

pytestmark = pytest.mark.browser

browser = tb.browser  # the module-scoped Chromium fixture

#: per config: overrides that keep the run short (same schema)
CASES = {
    "tiago_reach": {"steps": 40, "task.max_iterations": 30},
    "tiago_immobilization": {"steps": 40, "task.theta_end": 0.2},
    "car_parallel_park": {"steps": 60, "task.max_iterations": 20},
}


# TIAGo's page embeds ~16 MB of meshes: its immobilization case takes ~22 s (slow)
PARAMS = [
    pytest.param(stem, marks=pytest.mark.slow) if stem == "tiago_immobilization" else stem
    for stem in sorted(CASES)
]


@pytest.mark.parametrize("stem", PARAMS)
def test_issue7_animation_in_chromium(stem, browser, short_run, tmp_path, monkeypatch):
    monkeypatch.setitem(tb.CASES, stem, CASES[stem])
    tb.test_animation_in_chromium(stem, browser, short_run, tmp_path)
