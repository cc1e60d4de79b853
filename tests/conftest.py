"""Shared fixtures: run files (shortened copies of the shipped configs) and the analytic
endogenous spaces of the solver unit tests."""

from __future__ import annotations

import copy
import os
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
#: the screenshots of the browser tests
ARTIFACTS = ROOT / "artifacts"
#: Debian's Chromium, driven by Playwright (no browser download)
CHROMIUM = "/usr/bin/chromium"

#: per config: overrides that keep a test run short (same schema, fewer steps/iterations)
SHORT = {
    "ball_planning": {"steps": 60, "task.max_iterations": 40},
    "pioneer_immobilization": {"steps": 40, "task.theta_end": 0.2},
    "arm3r_immobilization": {"task.duration": 1.0},
    "pioneer_plan": {"steps": 60},
    "tiago_base_plan": {"steps": 50},
    "tiago_reach": {"steps": 40},
    "car_parallel_park": {"steps": 60, "task.max_iterations": 20},
    "tiago_immobilization": {"steps": 40, "task.theta_end": 0.2},
    # the constrained configs
    "pioneer_around_obstacle": {"steps": 60},
    "car_parallel_park_limited": {"steps": 60, "task.max_iterations": 20},
    "tiago_reach_limited": {"steps": 40},
    "turtlebot3_plan": {"steps": 50},
    "mit_racecar_plan": {"steps": 50},
    "pioneer_map_doorway": {"steps": 100},
}


def set_path(data: dict, key_path: str, value) -> None:
    node = data
    parts = key_path.split(".")
    for p in parts[:-1]:
        node = node.setdefault(p, {})
    node[parts[-1]] = value


def absolute_run(path: Path, overrides: dict | None = None) -> dict:
    """A run mapping from ``path`` with its URDF made absolute and ``overrides`` applied."""
    data = yaml.safe_load(Path(path).read_text())
    data = copy.deepcopy(data)
    urdf = data["robot"]["urdf"]
    if not urdf.startswith("erd:") and not Path(urdf).is_absolute():
        data["robot"]["urdf"] = str((Path(path).parent / urdf).resolve())
    world_map = (data.get("world") or {}).get("map")
    if world_map is not None and not Path(world_map).is_absolute():
        data["world"]["map"] = str((Path(path).parent / world_map).resolve())
    for k, v in (overrides or {}).items():
        set_path(data, k, v)
    return data


@pytest.fixture
def write_run(tmp_path):
    """``write_run(data, name="run.yaml") -> Path``: dump a run mapping to a YAML file."""

    def _write(data: dict, name: str = "run.yaml") -> Path:
        p = tmp_path / name
        p.write_text(yaml.safe_dump(data, sort_keys=False))
        return p

    return _write


@pytest.fixture
def short_run(write_run):
    """``short_run(config_stem, **more) -> Path``: a shortened copy of a shipped config."""

    def _short(stem: str, extra: dict | None = None) -> Path:
        overrides = dict(SHORT.get(stem, {}))
        overrides.update(extra or {})
        return write_run(absolute_run(CONFIGS / f"{stem}.yaml", overrides), f"{stem}.yaml")

    return _short


@pytest.fixture(scope="module")
def ball_space():
    """The analytic ball's endogenous space (3 harmonics, 200 steps) of the solver unit tests."""
    from helpers import BALL_Q0
    from reference import Ball

    from nhplan.endogenous import EndogenousSpace, TrigonometricBasis

    return EndogenousSpace(Ball(), BALL_Q0, 5.0, TrigonometricBasis(3), steps=200)


@pytest.fixture(scope="module")
def pioneer_space():
    """The analytic unicycle's endogenous space (4 harmonics, 200 steps) of the unit tests."""
    from helpers import PIONEER_Q0
    from reference import Unicycle

    from nhplan.endogenous import EndogenousSpace, TrigonometricBasis

    return EndogenousSpace(Unicycle(), PIONEER_Q0, 5.0, TrigonometricBasis(4), steps=200)


@pytest.fixture(scope="module")
def browser():
    """Headless Chromium (software WebGL) for the browser tests of a module. Without
    ``/usr/bin/chromium`` the tests skip, or fail when ``NHPLAN_REQUIRE_BROWSER`` is set."""
    if not Path(CHROMIUM).exists():
        if os.environ.get("NHPLAN_REQUIRE_BROWSER"):
            pytest.fail(f"{CHROMIUM} is missing but NHPLAN_REQUIRE_BROWSER is set")
        pytest.skip(f"{CHROMIUM} not installed (apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(
            executable_path=CHROMIUM,
            args=["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
        )
        yield b
        b.close()


@pytest.fixture(autouse=True)
def _close_figures():
    """Tests that draw a figure themselves (the plot functions return it) leave it to this:
    every figure still open after a test is closed (the library's writers close their own)."""
    yield
    import sys

    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        plt.close("all")
