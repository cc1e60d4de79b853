"""``load_system``: every shipped URDF loads with its kind, missing and malformed files,
unknown kinds and options; and ``inspect``'s JSON and text."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import (
    TIAGO,
    URDF,
    system,
)

import nhplan
from nhplan import ConfigError, FrameNotFound, ModelError
from nhplan.systems.inspect import inspect_json, inspect_text

# -- every shipped URDF loads with its kind ---------------------------------------------------
INTENDED = {
    "pioneer2dx.urdf": ("differential_drive", {}),
    "rolling_ball.urdf": ("rolling_ball", {}),
    "planar_3r.urdf": ("manipulator", {"frame": "ee"}),
    "car.urdf": ("car", {}),
    "tpcap_car.urdf": ("car", {}),
}


@pytest.mark.parametrize("path", sorted(URDF.glob("*.urdf")), ids=lambda p: p.name)
def test_every_shipped_urdf_loads_with_its_kind(path):
    assert path.name in INTENDED, f"add {path.name} to INTENDED with its kind"
    kind, options = INTENDED[path.name]
    s = nhplan.load_system(path, kind, **options)
    q = np.full(s.n, 0.2)
    assert np.all(np.isfinite(s.F(q))) and np.linalg.eigvalsh(s.F(q)).min() > 0
    assert s.robot.visual_model.ngeoms > 0


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ModelError, match="absent.urdf"):
        nhplan.load_system(tmp_path / "absent.urdf", "differential_drive")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="bad.urdf: malformed XML"):
        nhplan.load_system(bad, "rolling_ball")


def test_unknown_kind_and_options():
    with pytest.raises(ConfigError, match="robot.system.*differential_drive.*car"):
        nhplan.load_system(URDF / "pioneer2dx.urdf", "hovercraft")
    with pytest.raises(ConfigError, match="robot.frame.*valid: wheels, fixed"):
        nhplan.load_system(URDF / "pioneer2dx.urdf", "differential_drive", frame="ee")
    with pytest.raises(ConfigError, match="robot.frame"):
        nhplan.load_system(URDF / "planar_3r.urdf", "manipulator")
    with pytest.raises(FrameNotFound, match="tool0.*ee"):
        nhplan.load_system(URDF / "planar_3r.urdf", "manipulator", frame="tool0")
    with pytest.raises(FrameNotFound, match="no joint named 'elbow'"):
        nhplan.load_system(URDF / "planar_3r.urdf", "manipulator", frame="ee", joints=["elbow"])
    with pytest.raises(ConfigError, match="robot.fixed.arm_1_joint"):
        nhplan.load_system(
            TIAGO, "mobile_manipulator", frame="arm_tool_link", fixed={"arm_1_joint": 0.1}
        )


# -- inspect ------------------------------------------------------------------------------
def test_inspect_json_and_text():
    s = system("pioneer")
    info = inspect_json(s, [1.0, 0.0, np.pi / 4])
    json.dumps(info)  # JSON-safe
    assert info["radius"] == 0.0825 and info["track"] == 0.326
    np.testing.assert_allclose(info["F"], np.diag([8.67, 0.256]), atol=1e-12)
    np.testing.assert_allclose(
        info["G"], [[np.sqrt(0.5), 0], [np.sqrt(0.5), 0], [0, 1]], atol=1e-15
    )
    assert [w["joint"] for w in info["wheels"]] == ["left_wheel_joint", "right_wheel_joint"]
    text = inspect_text(s)
    assert "radius: 0.0825 m" in text and "track: 0.326 m" in text and "8.67" in text
    with pytest.raises(nhplan.InputError, match="3 numbers"):
        inspect_json(s, [1.0, 2.0])
