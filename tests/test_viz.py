"""Plots from synthetic results, and the Meshcat commands of the animation checked against
Pinocchio's forward kinematics."""

from __future__ import annotations

import base64
import json
import re
import types

import numpy as np
import pinocchio as pin
import pytest
from conftest import ROOT
from PIL import Image

import nhplan
from nhplan.endogenous.results import ImmobilizationResult, PlanResult, Trajectory
from nhplan.viz import plots
from nhplan.viz.meshcat_export import Motion, build_commands, render_html


def unicycle_trajectory(v=0.4, w=0.3, T=5.0, N=100):
    t = np.linspace(0, T, N + 1)
    th = w * t
    q = np.column_stack([v / w * np.sin(th), v / w * (1 - np.cos(th)), th])
    u = np.column_stack([np.full_like(t, v), np.full_like(t, w)])
    return Trajectory(t, q, u)


FAKE = types.SimpleNamespace(
    kind="differential_drive",
    state_names=("x [m]", "y [m]", "theta [rad]"),
    control_names=("v [m/s]", "omega [rad/s]"),
    output_names=("x [m]", "y [m]", "theta [rad]"),
    holonomic=False,
    planar_path=lambda Q: np.atleast_2d(Q)[:, :2],  # the System hooks plots ask
    output_path=lambda Q: None,
    state_markers=lambda: {},
)


def plan(inverse="dc"):
    traj = unicycle_trajectory()
    hist = np.array([1.0, 0.3, np.nan, 0.01, 1e-5])  # a NaN must not reach the plot
    return PlanResult(
        converged=True, iterations=4, jacobian_evaluations=5, error=1e-5, lam=np.zeros(6),
        y=traj.q[-1], goal=traj.q[-1] + 1e-5, error_history=hist, trajectory=traj,
        inverse=inverse, mode="fixed", reason="converged",
    )  # fmt: skip


def test_plan_plots_are_pngs(tmp_path):
    files = plots.write_plan_plots(tmp_path, FAKE, plan())
    assert files == ["controls.png", "error.png", "path.png", "states.png"]
    for f in files:
        with Image.open(tmp_path / f) as im:
            assert im.format == "PNG" and im.size[0] > 400 and im.size[1] > 300
            # not a blank image: many distinct colours
            assert len(im.convert("RGB").getcolors(1 << 20)) > 50
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temporaries


def test_error_plot_drops_non_finite():
    fig = plots.error_history([plan()])
    line = fig.axes[0].get_lines()[0]
    y = np.asarray(line.get_ydata(), dtype=float)
    assert np.all(np.isfinite(y)) and len(y) == 4
    np.testing.assert_array_equal(line.get_xdata(), [0, 1, 3, 4])


def test_comparison_has_one_column_per_inverse(tmp_path):
    fig = plots.compare(FAKE, [plan("dc"), plan("pinv")], "plan", title="t")
    assert len(fig.axes) == 2 * (1 + 3)  # per inverse: the path, then one panel per state
    path = fig.axes[0].get_lines()[0]
    np.testing.assert_allclose(path.get_xdata(), unicycle_trajectory().q[:, 0])
    plots.save(fig, tmp_path / "c.png")
    assert (tmp_path / "c.png").stat().st_size > 10000


def test_immobilization_plots(tmp_path):
    trajs = tuple(unicycle_trajectory(w=w) for w in (0.2, 0.3, 0.4))
    theta = np.linspace(0, 2, 11)
    y = np.tile([1.0, 2.0, 0.5], (11, 1)) + 1e-3 * theta[:, None]
    res = ImmobilizationResult(
        theta=theta, y=y, max_drift=float(np.linalg.norm(y[-1] - y[0])), lam=np.zeros((11, 6)),
        trajectories=trajs, inverse="pinv", theta_of_trajectories=np.array([0.0, 1.0, 2.0]),
    )  # fmt: skip
    files = plots.write_immobilization_plots(tmp_path, FAKE, res)
    assert set(files) == {"output.png", "paths.png", "controls.png", "states.png"}
    fig = plots.immobilization_output(FAKE, res)
    drift = fig.axes[0].get_lines()[0].get_ydata()
    np.testing.assert_allclose(drift, 1e-3 * theta)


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
    fields = ["title", "title", "mainjs", "meta", "commands", "blobs"]
    assert page._FIELD.findall(template) == fields
    filled = page.fill(template, {n: "{{ title }}" for n in set(fields)})
    assert filled.count("{{ title }}") == len(fields)  # one pass: values are not searched again
    with pytest.raises(KeyError):
        page.fill(template, {"title": "t"})
