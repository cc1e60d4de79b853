"""Every shipped config runs from the command line and writes its result files; result.json
holds the numbers the Python API computes for the same run; view serves on 127.0.0.1 only."""

from __future__ import annotations

import json
import math
import os
import re
import signal
import socket
import subprocess
import sys
import urllib.request

import numpy as np
import pytest
import yaml
from cli_helpers import ROOT, cli
from conftest import CONFIGS, SHORT

import nhplan
from nhplan.cli import main
from nhplan.config import load_run

PLAN_KEYS = {
    "name", "system", "inverse", "task", "converged", "iterations",
    "jacobian_evaluations", "error", "goal", "y_final", "lambda", "wall_time_s",
    "steps", "basis", "integration",
}  # fmt: skip
IMM_KEYS = {"name", "system", "inverse", "task", "theta", "y", "max_drift", "wall_time_s"}
#: the grid the motion was computed on and its integration error (docs/trust.md)
GRID_KEYS = {"steps", "basis", "integration"}
RUNS = sorted(p.stem for p in CONFIGS.glob("*.yaml") if "base" not in yaml.safe_load(p.read_text()))


def api_constraints(cfg, system) -> dict:
    """The run's constraints built with the public API (no faces code)."""
    from nhplan.constraints import footprint_polygons

    if not cfg.constrained:
        return {}
    cons, opts = [], cfg.constraints
    if opts is not None and opts.limits:
        cons.append(nhplan.JointLimits(system))
    if opts is not None and opts.velocity_limits:
        cons.append(nhplan.VelocityLimits(system))
    if cfg.obstacles or cfg.map:
        obs = [nhplan.Disc(o.center, o.radius) if o.kind == "disc"
               else nhplan.Box(o.center, o.size, yaw=o.yaw) for o in cfg.obstacles]  # fmt: skip
        if cfg.map:
            from nhplan.geometry.occupancy import load_map

            obs += [nhplan.Box(c, size, yaw) for c, size, yaw in load_map(cfg.map).rectangles()]
        clearance = opts.clearance if opts else 0.0
        if cfg.footprint is not None and cfg.footprint.kind == "discs":
            cons.append(nhplan.Obstacles(obs, cfg.footprint.discs, clearance=clearance))
        else:  # auto: the outline of the URDF's geometry that moves with the base
            pieces, _ = footprint_polygons(system)
            cons.append(nhplan.Clearance(obs, nhplan.Footprint(pieces), clearance=clearance))
    o = cfg.task.options
    return {
        "constraints": cons,
        "constraint_margin": o.constraint_margin,
        "constraint_form": o.constraint_form,
        "constraint_windows": o.constraint_windows,
    }


def api_results(cfg):
    """The same run through the Python API (no faces code)."""
    system = nhplan.load_system(cfg.robot.urdf, kind=cfg.robot.system, **cfg.robot.options())
    t = cfg.task
    extra = api_constraints(cfg, system)
    out = {}
    for inv in t.inverse:
        if cfg.holonomic_immobilization:
            out[inv] = nhplan.immobilize(
                system, cfg.q0, t.f0, inverse=inv, duration=t.options.duration
            )
            continue
        space = nhplan.EndogenousSpace(
            system, cfg.q0, horizon=cfg.horizon,
            basis=nhplan.TrigonometricBasis(harmonics=cfg.basis.harmonics), steps=cfg.steps,
        )  # fmt: skip
        if t.kind == "plan":
            out[inv] = nhplan.plan_motion(
                space, cfg.lambda0, t.goal, inverse=inv, gamma=t.options.gamma, tol=t.options.tol,
                mode=t.options.mode, max_iterations=t.options.max_iterations, **extra,
            )  # fmt: skip
        else:
            out[inv] = nhplan.immobilize(
                space, cfg.lambda0, t.f0, inverse=inv, theta_end=t.options.theta_end
            )
    return out


def test_every_config_is_covered():
    assert set(RUNS) <= set(SHORT), "add shortened settings for new configs to conftest.SHORT"
    assert {"ball_planning", "pioneer_immobilization", "arm3r_immobilization"} <= set(RUNS)


@pytest.mark.parametrize("stem", RUNS)
def test_config_runs_and_writes_spec_files(stem, short_run, tmp_path, capsys):
    run = short_run(stem)
    out = tmp_path / "out"
    code = main(["run", str(run), "--out", str(out)])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    cfg = load_run(run)
    api = api_results(cfg)
    assert (out / "config.yaml").is_file() and (out / "animation.html").is_file()
    resolved = yaml.safe_load((out / "config.yaml").read_text())
    assert load_run_from_dict(resolved, tmp_path).to_dict() == cfg.to_dict()
    converged_all = True
    for inv in cfg.task.inverse:
        rec = json.loads((out / inv / "result.json").read_text())
        res = api[inv]
        if cfg.task.kind == "plan":
            wheeled = cfg.robot.system in ("differential_drive", "car", "mobile_manipulator")
            assert set(rec) == (PLAN_KEYS | ({"constraints"} if cfg.constrained else set())
                                | ({"path_length_m", "cusps"} if wheeled else set()))  # fmt: skip
            if wheeled:  # the base's travel: at least the straight line from start to end
                q = np.asarray(res.trajectory.q)
                chord = float(np.hypot(*(q[-1, :2] - q[0, :2])))
                assert rec["path_length_m"] >= chord - 1e-12
                assert isinstance(rec["cusps"], int) and rec["cusps"] >= 0
            if res.constraints is not None:
                block = rec["constraints"]
                assert block["satisfied"] == res.constraints.satisfied
                assert block["max_limit_violation"] == res.constraints.max_limit_violation
                assert block["min_clearance"] == res.constraints.min_clearance
            assert rec["converged"] == res.converged and rec["iterations"] == res.iterations
            assert rec["jacobian_evaluations"] == res.jacobian_evaluations
            assert rec["error"] == pytest.approx(res.error, rel=1e-12, abs=1e-15)
            np.testing.assert_allclose(rec["lambda"], res.lam, rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(rec["y_final"], res.y, rtol=1e-12, atol=1e-14)
            assert rec["error"] == pytest.approx(
                np.linalg.norm(np.array(rec["y_final"]) - rec["goal"]), rel=1e-9, abs=1e-15
            )
            est = res.integration
            assert rec["steps"] == est.steps == len(res.trajectory.t) - 1
            assert rec["integration"] == est.block()
            assert rec["converged"] <= (rec["error"] + est.error_estimate <= cfg.task.options.tol)
            assert rec["basis"]["harmonics"] == res.basis.harmonics
            converged_all &= rec["converged"]
            for png in ("path.png", "controls.png", "states.png", "error.png"):
                assert (out / inv / png).stat().st_size > 5000
            traj = res.trajectory
        else:
            assert set(rec) == IMM_KEYS | (GRID_KEYS if cfg.task.in_space else set())
            np.testing.assert_allclose(rec["theta"], res.theta, rtol=1e-12)
            np.testing.assert_allclose(rec["y"], res.y, rtol=1e-12, atol=1e-14)
            assert rec["max_drift"] == pytest.approx(res.max_drift, rel=1e-9, abs=1e-15)
            for png in ("output.png", "paths.png"):
                assert (out / inv / png).stat().st_size > 5000
            traj = res.trajectories[-1]
        assert rec["name"] == cfg.name and rec["system"] == cfg.robot.system
        assert rec["inverse"] == inv and rec["task"] == cfg.task.kind
        assert rec["wall_time_s"] > 0
        with np.load(out / inv / "trajectory.npz") as z:
            assert set(z.files) == {"t", "q", "u"}
            np.testing.assert_allclose(z["q"], traj.q, rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(z["t"], traj.t)
            assert z["u"].shape[0] == z["t"].shape[0] == z["q"].shape[0]
        assert "NaN" not in (out / inv / "result.json").read_text()
    if len(cfg.task.inverse) > 1:
        assert (out / "comparison.png").stat().st_size > 10000
    expected = 0 if (cfg.task.kind != "plan" or converged_all) else 1
    assert code == expected


def load_run_from_dict(data, tmp_path):
    p = tmp_path / "resolved.yaml"
    p.write_text(yaml.safe_dump(data))
    return load_run(p, check_system=False)


def test_not_converged_exits_1(short_run, tmp_path, capsys):
    quiet = {"output.plots": False, "output.animation": False}  # the exit code and the record
    run = short_run("pioneer_plan", {"task.max_iterations": 1, "task.mode": "fixed", **quiet})
    assert main(["run", str(run), "--out", str(tmp_path / "o"), "-q"]) == 1
    rec = json.loads((tmp_path / "o" / "dc" / "result.json").read_text())
    assert rec["converged"] is False and rec["iterations"] == 1


def test_progress_and_quiet(short_run, tmp_path, capsys):
    run = short_run("pioneer_plan", {"task.inverse": "dc", "output.animation": False,
                                     "output.plots": False})  # fmt: skip
    main(["run", str(run), "--out", str(tmp_path / "a")])
    err = capsys.readouterr().err
    assert "iteration" in err and "error" in err and "converged" in err
    main(["run", str(run), "--out", str(tmp_path / "b"), "--quiet"])
    assert capsys.readouterr().err == ""


def test_help_shows_examples(capsys):
    for cmd in ("run", "batch", "view", "inspect"):
        with pytest.raises(SystemExit) as info:
            main([cmd, "--help"])
        assert info.value.code == 0
        out = capsys.readouterr().out
        assert "example" in out and f"nhplan {cmd}" in out


def test_inspect_text_and_json(capsys):
    urdf = str(CONFIGS.parent / "urdf" / "pioneer2dx.urdf")
    assert main(["inspect", urdf, "--system", "differential_drive", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert json.dumps(data)  # JSON-safe
    assert main(["inspect", urdf, "--system", "differential_drive", "--q0", "0", "0", "0"]) == 0
    assert capsys.readouterr().out.strip()
    assert main(["inspect", urdf, "--system", "differential_drive", "--q0", "0", "0"]) == 2
    assert "--q0" in capsys.readouterr().err
    assert main(["inspect", urdf, "--system", "hovercraft"]) == 2
    assert "hovercraft" in capsys.readouterr().err


def test_internal_error_exit_3_without_traceback(short_run, tmp_path, capsys, monkeypatch):
    import nhplan.run as run_mod

    def boom(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(run_mod, "solve", boom)
    run = short_run("pioneer_plan")
    assert main(["run", str(run), "--out", str(tmp_path / "o")]) == 3
    err = capsys.readouterr().err
    assert "internal error" in err and "boom" in err and "Traceback" not in err
    assert main(["run", str(run), "--out", str(tmp_path / "o"), "--debug"]) == 3
    assert "Traceback" in capsys.readouterr().err


def _other_ipv4() -> str | None:
    """A non-loopback address of this machine, if any."""
    try:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.connect(("10.255.255.255", 1))  # no packet is sent for UDP connect
        ip = s.getsockname()[0]
        s.close()
        return None if ip.startswith("127.") else ip
    except OSError:
        return None


def test_view_serves_on_loopback_and_stops(tmp_path):
    (tmp_path / "animation.html").write_text("<html><body>nhplan test page</body></html>")
    proc = subprocess.Popen(
        [sys.executable, "-m", "nhplan.cli", "view", str(tmp_path), "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONFAULTHANDLER": "1"},  # SIGABRT dumps its threads' stacks
        # Ctrl-C as a terminal delivers it: a test runner started in the background of a
        # shell without job control has SIGINT ignored, and Python keeps an inherited
        # SIG_IGN (the view then never sees the signal; found so from a fresh venv)
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    try:
        line = proc.stdout.readline()
        url = line.split(" at ")[1].split()[0]
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=10) as resp:
            assert resp.status == 200 and b"nhplan test page" in resp.read()
        port = int(url.split(":")[2].split("/")[0])
        ip = _other_ipv4()
        if ip is not None:  # nothing listens on the machine's other interfaces
            with pytest.raises(OSError):
                socket.create_connection((ip, port), timeout=2).close()
        proc.send_signal(signal.SIGINT)
        try:
            code = proc.wait(timeout=20)
        except subprocess.TimeoutExpired:  # say where it hung
            proc.send_signal(signal.SIGABRT)
            _, err = proc.communicate(timeout=10)
            pytest.fail(f"nhplan view still running 20 s after SIGINT; its stacks:\n{err[-4000:]}")
        assert code == 0
        with pytest.raises(OSError):
            socket.create_connection(("127.0.0.1", port), timeout=2).close()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_view_without_animation_exits_2(tmp_path, capsys):
    assert main(["view", str(tmp_path)]) == 2
    assert "animation.html" in capsys.readouterr().err


_MINUS_ZERO = re.compile(r"(?<![\w.])-0(?![\w.])|(?<![\w.])-0\.0+(?![\d])(?!e)")


@pytest.mark.parametrize(
    ("urdf", "kind"),
    [("pioneer2dx.urdf", "differential_drive"), ("rolling_ball.urdf", "rolling_ball")],
)
def test_inspect_prints_zero_not_minus_zero(urdf, kind):
    text = cli("inspect", ROOT / "urdf" / urdf, "--system", kind)
    assert text.returncode == 0, text.stderr
    assert not _MINUS_ZERO.findall(text.stdout), text.stdout
    js = cli("inspect", ROOT / "urdf" / urdf, "--system", kind, "--json")
    assert js.returncode == 0
    assert "-0.0," not in js.stdout and "-0.0\n" not in js.stdout

    def floats(v):
        if isinstance(v, dict):
            return [x for w in v.values() for x in floats(w)]
        if isinstance(v, list):
            return [x for w in v for x in floats(w)]
        return [v] if isinstance(v, float) else []

    zeros = [x for x in floats(json.loads(js.stdout)) if x == 0.0]
    assert zeros and all(math.copysign(1.0, x) > 0 for x in zeros)
