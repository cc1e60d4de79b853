"""Plain helpers shared by several test files: the analytic start states, the loaded systems of
the system tests, short run mappings, small edits of URDF/run data, finiteness checks."""

from __future__ import annotations

import io
import math
import pathlib

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from reference import Unicycle

import nhplan

URDF = pathlib.Path(__file__).resolve().parent.parent / "urdf"
TIAGO = "erd:tiago_description/robots/tiago.urdf"
TIAGO_ARM = [f"arm_{i}_joint" for i in range(1, 8)]

BALL_Q0 = [0.0, 0.0, 0.0, math.pi / 4, math.pi / 2]
BALL_GOAL = [1.0, 0.0, -math.pi / 2]
PIONEER_Q0 = [1.0, 0.0, math.pi / 4]


def ball_lam0():
    lam = np.zeros(14)
    lam[0], lam[7] = 5.0, 0.1
    return lam


def pioneer_lam0():
    lam = np.zeros(18)
    lam[0], lam[2], lam[9] = 1.0, 0.5, 0.5
    return lam


class Exploding(Unicycle):
    """A unicycle whose vector fields are NaN beyond x = 1.3: trial points there are rejected."""

    def G(self, q):
        G = super().G(q)
        return G * np.nan if abs(q[0]) > 1.3 else G


# -- the systems of the system tests, loaded once --------------------------------------------
SPECS = {
    "pioneer": (URDF / "pioneer2dx.urdf", "differential_drive", {}),
    "ball": (URDF / "rolling_ball.urdf", "rolling_ball", {}),
    "arm3r": (URDF / "planar_3r.urdf", "manipulator", {"frame": "ee"}),
    "car": (URDF / "car.urdf", "car", {}),
    "tiago_base": (TIAGO, "differential_drive", {}),
    "tiago_mm": (
        TIAGO,
        "mobile_manipulator",
        {"frame": "arm_tool_link", "joints": ["torso_lift_joint", *TIAGO_ARM]},
    ),
}
ALL = list(SPECS)
_CACHE: dict = {}


def system(name):
    if name not in _CACHE:
        path, kind, options = SPECS[name]
        _CACHE[name] = nhplan.load_system(path, kind, **options)
    return _CACHE[name]


def wheel_contacts(sys_):
    """(joint index, radius) of every rolling wheel of a wheeled system."""
    if sys_.kind == "car":
        out = [(w.info.index, w.radius) for w in sys_.rear]
        return out + [(sw.wheel.index, sw.radius) for sw in sys_.steered]
    if sys_.kind in ("differential_drive", "mobile_manipulator"):
        return [(w.info.index, w.radius) for w in sys_.wheels]
    return []


PROPERTY = settings(derandomize=True, max_examples=25, deadline=None)
small = st.floats(-1.2, 1.2, allow_nan=False, allow_infinity=False)


def state_and_control(sys_, data):
    q = data.draw(arrays(float, sys_.n, elements=small), label="q")
    u = data.draw(arrays(float, sys_.m, elements=st.floats(-2, 2)), label="u")
    return q, u


def edited_urdf(tmp_path, name, src, *replacements):
    """``src`` with each ``(old, new)`` replaced (``old`` must occur), as ``tmp_path/name``."""
    text = src.read_text()
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


# -- run mappings ----------------------------------------------------------------------------
def pioneer_run(urdf: str, **task) -> dict:
    """A short differential-drive plan (SPEC sec. 3) on ``urdf``; ``task`` updates its task."""
    data = {
        "name": "p",
        "robot": {"urdf": urdf, "system": "differential_drive"},
        "q0": [0, 0, 0],
        "horizon": 5.0,
        "basis": {"kind": "trigonometric", "harmonics": 1},
        "lambda0": [0.2, 0, 0, 0, 0.1, 0],
        "steps": 20,
        "task": {"kind": "plan", "goal": [0.5, 0.2, 0.3], "inverse": "dc", "max_iterations": 3},
        "output": {"animation": False, "plots": False},
    }
    data["task"].update(task)
    return data


#: ``set_key(data, path, DELETE)`` deletes the key
DELETE = object()


def set_key(data: dict, path: str, value) -> dict:
    """Set (with ``DELETE``: delete) the existing dotted ``path`` of ``data``; returns it."""
    node = data
    parts = path.split(".")
    for p in parts[:-1]:
        node = node[p]
    if value is DELETE:
        del node[parts[-1]]
    else:
        node[parts[-1]] = value
    return data


# -- results ---------------------------------------------------------------------------------
def central_differences(fun, x, eps: float = 1e-6) -> np.ndarray:
    """``(len(fun(x)), len(x))``: central differences of ``fun`` at ``x``, column by column
    (the reference exact derivatives are checked against)."""
    x = np.asarray(x, dtype=float)
    return np.column_stack(
        [(fun(x + eps * e) - fun(x - eps * e)) / (2 * eps) for e in np.eye(x.size)]
    )


def endpoint_central_differences(space, lam, eps: float = 1e-6) -> np.ndarray:
    """``(r, s)``: :func:`central_differences` of ``space.endpoint`` at ``lam``."""
    return central_differences(space.endpoint, lam, eps)


def space_of(system, q0, harmonics=2, steps=60, horizon=5.0):
    return nhplan.EndogenousSpace(
        system, q0, horizon=horizon, basis=nhplan.TrigonometricBasis(harmonics), steps=steps
    )


def all_finite(result) -> bool:
    arrays = [result.lam, result.y, result.error_history, result.condition_history]
    arrays += [result.trajectory.q, result.trajectory.u, [result.error]]
    return all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays)


# -- the animation page in Chromium (the ``browser`` fixture of conftest.py) -----------------
def open_page(browser, html: pathlib.Path, viewport=(900, 650)):
    """``html`` opened from disk, every non-file request aborted and recorded, once the page
    has loaded its scene: ``(page, left, errors)``, the requests that left it and its errors."""
    page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
    left: list[str] = []
    errors: list[str] = []

    def route(r):
        if r.request.url.startswith("file:"):
            r.continue_()
        else:
            left.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.on("request", lambda r: None if r.url.startswith("file:") else left.append(r.url))
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(html.as_uri())
    page.wait_for_function("window.nhplan !== undefined && window.nhplan.loaded > 0", timeout=90000)
    return page, left, errors


def changed_pixels(a: bytes, b: bytes) -> int:
    from PIL import Image

    x = np.asarray(Image.open(io.BytesIO(a)).convert("RGB"), dtype=int)
    y = np.asarray(Image.open(io.BytesIO(b)).convert("RGB"), dtype=int)
    return int(np.count_nonzero(np.abs(x - y).sum(axis=2) > 30))


def screenshots_hiding(page, nodes) -> tuple[bytes, bytes]:
    """Screenshots of the page before and after hiding the scene ``nodes``."""
    page.wait_for_timeout(300)
    shot = page.screenshot()
    for node in nodes:
        page.evaluate(f"nhplan.setVisible({node!r}, false)")
    page.wait_for_timeout(300)
    return shot, page.screenshot()


def unicycle_trajectory(v=0.4, w=0.3, T=5.0, N=100):
    """A unicycle's circle at speed ``v`` [m/s] and yaw rate ``w`` [rad/s], in closed form."""
    from nhplan.endogenous.results import Trajectory

    t = np.linspace(0, T, N + 1)
    th = w * t
    q = np.column_stack([v / w * np.sin(th), v / w * (1 - np.cos(th)), th])
    u = np.column_stack([np.full_like(t, v), np.full_like(t, w)])
    return Trajectory(t, q, u)
