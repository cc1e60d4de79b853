"""The Meshcat scene and the offline page: keyframes checked against Pinocchio's forward
kinematics, the floor grid at the motion's scale, the page template shipped as package data."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT
from helpers import unicycle_trajectory

import nhplan
from nhplan.viz.meshcat_export import Motion, build_commands, render_html
from nhplan.viz.scene import NICE_CELLS, floor_grid


def _decode(commands_b64):
    import umsgpack

    return [umsgpack.unpackb(base64.b64decode(c)) for c in commands_b64]


def test_animation_keyframes_follow_forward_kinematics():
    system = nhplan.load_system(ROOT / "urdf" / "pioneer2dx.urdf", kind="differential_drive")
    traj = unicycle_trajectory(N=20)
    qp = np.array([system.pin_configuration(q) for q in traj.q])
    commands, meta = build_commands(system, [Motion("dc", traj.t, qp), Motion("pinv", traj.t, qp)])
    page = render_html(commands, meta, title="t")
    found = re.search(r'id="nhplan-commands">(.*?)</script>', page, re.S).group(1)
    decoded = _decode(json.loads(found))
    assert "fetch(" not in page.split("<script>", 2)[-1]  # commands are replayed, never fetched
    anim = [c for c in decoded if c["type"] == "set_animation"]
    assert len(anim) == 1
    clips = {a["path"]: a["clip"] for a in anim[0]["animations"]}
    assert meta["duration"] == pytest.approx(traj.t[-1])
    base = clips[meta["nodes"]["dc"]["base"]]
    pos = {tr["name"]: tr for tr in base["tracks"]}[".position"]["keys"]
    np.testing.assert_allclose([k["time"] for k in pos], traj.t)
    np.testing.assert_allclose([k["value"][:2] for k in pos], traj.q[:, :2], atol=1e-12)
    # every geometry node carries oMg from Pinocchio at every sample
    model, vmodel = system.robot.model, system.robot.visual_model
    data, gdata = model.createData(), pin.GeometryData(vmodel)
    i = 13
    pin.forwardKinematics(model, data, qp[i])
    pin.updateGeometryPlacements(model, data, vmodel, gdata)
    for gi, node in enumerate(meta["nodes"]["pinv"]["geometries"]):
        tracks = {tr["name"]: tr for tr in clips[node]["tracks"]}
        p = tracks[".position"]["keys"][i]["value"]
        quat = tracks[".quaternion"]["keys"][i]["value"]  # three.js order x, y, z, w
        np.testing.assert_allclose(p, gdata.oMg[gi].translation, atol=1e-12)
        R = pin.Quaternion(quat[3], quat[0], quat[1], quat[2]).toRotationMatrix()
        np.testing.assert_allclose(R, gdata.oMg[gi].rotation, atol=1e-9)
    # both motions, the second translucent; a trace per motion
    objs = [c for c in decoded if c["type"] == "set_object"]
    assert any("pinv/trace" in c["path"] for c in objs) and any(
        "dc/trace" in c["path"] for c in objs
    )
    pinv_mats = [
        m for c in objs if "/pinv/robot/" in c["path"] for m in c["object"].get("materials", [])
    ]
    assert pinv_mats and all(m["opacity"] < 1 and m["transparent"] for m in pinv_mats)


def test_page_template_is_package_data_with_its_fields():
    from nhplan.viz import page

    template = page.page_template()
    assert template.startswith("<!DOCTYPE html>") and template.endswith("</html>\n")
    fields = ["title", "title", "grid", "mainjs", "meta", "commands", "blobs"]
    assert page._FIELD.findall(template) == fields
    filled = page.fill(template, {n: "{{ title }}" for n in set(fields)})
    assert filled.count("{{ title }}") == len(fields)  # one pass: values are not searched again
    with pytest.raises(KeyError):
        page.fill(template, {"title": "t"})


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
