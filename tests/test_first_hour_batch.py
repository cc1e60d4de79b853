"""The first hour with a user's own robot, batch and install side: the batch summary's medians
(printed and in summary.json), the example-robot-data bound kept equal to what the installed
loaders accept, and a wheeled base whose collision meshes are absent planning around an
obstacle (or refused naming robot.footprint), never ``cannot load geometry``."""

from __future__ import annotations

import importlib.metadata
import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from cli_helpers import ROOT, ball_run, cli, one_line_error
from packaging.requirements import Requirement
from packaging.version import Version
from shapely import affinity
from shapely.geometry import Point
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.ops import unary_union

import nhplan
from nhplan.batch import row_medians, summary_line
from nhplan.cli import main
from nhplan.constraints import footprint_polygons

PUBLISHED = Path(__file__).parent / "data" / "published"


# -- batch summary medians ---------------------------------------------------------------------
def _np_median(rows, name):
    values = [r[name] for r in rows if isinstance(r.get(name), int | float)]
    return float(np.median(values)) if values else None


def test_batch_summary_medians_equal_numpys_median_of_the_rows(tmp_path, capsys):
    off = {"plots": False, "animation": False}
    run = ball_run(tmp_path, **{"steps": 50, "output": off, "task.inverse": "dc"})
    goals = [[1, 0, "-pi/2"], [0.8, 0.2, -1.2], [1.0, 2.0], [0.6, -0.1, -1.0]]  # one invalid
    batch = {"name": "m", "base": str(run), "sweep": {"task.goal": goals}}
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump(batch))
    out = tmp_path / "out"
    code = main(["batch", str(path), "--out", str(out), "--workers", "1"])
    err = capsys.readouterr().err
    assert code in (0, 1)
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["rows"]
    assert [r["status"] for r in rows].count("invalid") == 1
    numbered = [r for r in rows if r["iterations"] is not None]
    assert len(numbered) == 3  # the invalid case has no iterations and does not count
    medians = summary["medians"]
    assert set(medians) == {"iterations", "wall_time_s", "error", "max_drift"}
    for name in ("iterations", "wall_time_s", "error"):
        assert medians[name] == _np_median(rows, name)
    assert medians["iterations"] == float(np.median([r["iterations"] for r in numbered]))
    assert medians["max_drift"] is None  # plans have no drift
    # the per-case rows are those of case.json, unchanged
    for r in rows:
        assert json.loads((out / r["case"] / "case.json").read_text())["rows"] == [r]
    line = [x for x in err.splitlines() if x.startswith("summary: ")]
    assert len(line) == 1
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    told = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    assert line[0] == (
        f"summary: {told} of 4; median {medians['iterations']:g} iterations, "
        f"{medians['wall_time_s']:.3g} s, error {medians['error']:.1e}"
    )


def test_row_medians_skip_missing_numbers_and_tell_the_drift():
    rows = [
        {"status": "done", "iterations": None, "error": None, "max_drift": 3e-9, "wall_time_s": 1},
        {"status": "done", "iterations": None, "error": None, "max_drift": 1e-8, "wall_time_s": 2},
        {"status": "incomplete", "max_drift": 5e-7, "wall_time_s": 4.0},
        {"status": "error", "max_drift": None, "wall_time_s": None, "converged": False},
    ]
    m = row_medians(rows)
    assert m == {"iterations": None, "wall_time_s": 2.0, "error": None, "max_drift": 1e-8}
    assert summary_line(rows) == (
        "summary: done 2, error 1, incomplete 1 of 4; median 2 s, max drift 1.0e-08"
    )
    # an even count: numpy's mean of the two middle values
    even = [{"status": "converged", "iterations": n, "converged": True} for n in (3, 8, 5, 10)]
    assert row_medians(even)["iterations"] == float(np.median([3, 8, 5, 10])) == 6.5
    assert summary_line(even) == "summary: converged 4 of 4; median 6.5 iterations"
    assert row_medians([]) == dict.fromkeys(("iterations", "wall_time_s", "error", "max_drift"))


# -- pyproject's example-robot-data bound --------------------------------------------------------
def _dependency(name: str) -> Requirement:
    # the quoted lines of [project] dependencies (no tomllib before Python 3.11)
    text = (ROOT / "pyproject.toml").read_text()
    text = text[text.index("\ndependencies = [") :]
    text = text[: text.index("\n]")]
    deps = re.findall(r'^\s*"([A-Za-z][^"]*)",\s*$', text, flags=re.M)
    found = [Requirement(d) for d in deps if Requirement(d).name == name]
    assert len(found) == 1, deps
    return found[0]


def test_example_robot_data_bound_agrees_with_the_installed_loaders():
    loaders_version = Version(importlib.metadata.version("example-robot-data-loaders"))
    wanted = [
        Requirement(r)
        for r in importlib.metadata.requires("example-robot-data-loaders") or []
        if Requirement(r).name == "example-robot-data" and Requirement(r).marker is None
    ]
    assert len(wanted) == 1
    ours = _dependency("example-robot-data").specifier
    ours_loaders = _dependency("example-robot-data-loaders").specifier
    assert loaders_version in ours_loaders
    # every version the installed loaders accept is allowed by our bound ...
    pins = [Version(s.version) for s in wanted[0].specifier if s.operator in ("==", "===")]
    assert pins, wanted  # the loaders pin their own version of the data
    assert all(v in ours for v in pins)
    # ... and our bound stops before the next major release, which has no loaders yet: the
    # resolver never downloads a data release it has to back out of
    upper = [Version(s.version) for s in ours if s.operator == "<"]
    assert upper == [Version(f"{loaders_version.major + 1}")]
    assert [Version(s.version) for s in ours_loaders if s.operator == "<"] == upper
    assert Version(f"{loaders_version.major + 1}.0.0") not in ours
    assert Version(importlib.metadata.version("example-robot-data")) in ours


# -- a base whose collision meshes are absent, with a world -----------------------------------
def _freight_run(tmp_path: Path, urdf: Path, **robot) -> Path:
    """Fetch's wheeled base (Freight: the same base) driving past a disc, few iterations."""
    run = {
        "name": "freight",
        "robot": {"urdf": str(urdf), "system": "differential_drive", **robot},
        "q0": [0, 0, 0],
        "horizon": 8.0,
        "basis": {"kind": "trigonometric", "harmonics": 2},
        "lambda0": [0.2, 0, 0, 0, 0, 0, 0.1, 0, 0, 0],
        "steps": 60,
        "world": {"obstacles": [{"kind": "disc", "center": [1.5, 0.0], "radius": 0.3}]},
        "task": {
            "kind": "plan",
            "goal": [3, 0, 0],
            "inverse": "dc",
            "max_iterations": 3,
            "constraints": {"limits": False, "clearance": 0.05},
        },
        "output": {"animation": False, "plots": False},
    }
    path = tmp_path / "freight.yaml"
    path.write_text(yaml.safe_dump(run, sort_keys=False))
    return path


def test_freight_without_collision_meshes_plans_around_an_obstacle(tmp_path):
    path = _freight_run(tmp_path, PUBLISHED / "fetch.urdf", wheel_radius=0.055325)
    out = tmp_path / "out"
    proc = cli("run", path, "--out", out)
    assert proc.returncode in (0, 1), proc.stderr  # 3 iterations: converged or not, it plans
    assert "cannot load geometry" not in proc.stderr and "Traceback" not in proc.stderr
    notes = [x for x in proc.stderr.splitlines() if "box of the base's inertia" in x]
    assert len(notes) == 1 and "robot.footprint" in notes[0]
    # the box is the uniform box of the base body's mass and principal moments (fixed links
    # merged, as Pinocchio holds them): sides sqrt(6 (I_j + I_k - I_i) / m) along the principal
    # axes, about the centre of mass; the note gives its extent along x and y
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        system = nhplan.load_system(
            PUBLISHED / "fetch.urdf", "differential_drive", wheel_radius=0.055325
        )
    inertia = system.robot.model.inertias[1]
    m, (moments, axes) = float(inertia.mass), np.linalg.eigh(np.asarray(inertia.inertia))
    sides = [math.sqrt(6 * (sum(moments) - 2 * moments[i]) / m) for i in range(3)]
    half_extent = [sum(abs(axes[k, i]) * sides[i] / 2 for i in range(3)) for k in (0, 1)]
    told = re.search(r"\(([\d.]+) x ([\d.]+) m\)", notes[0])
    assert [float(v) for v in told.groups()] == pytest.approx(
        [2 * h for h in half_extent], abs=6e-4
    )
    record = json.loads((out / "dc" / "result.json").read_text())
    assert record["iterations"] >= 1 and math.isfinite(record["error"])
    with np.load(out / "dc" / "trajectory.npz") as z:
        q = z["q"]
    assert np.all(np.isfinite(q)) and q.shape[1] == 3
    # the clearance written is the least distance of that footprint (shapely, the oracle) from
    # the disc over the motion written
    shape = unary_union([ShapelyPolygon(p) for p in footprint_polygons(system)[0]])
    least = min(
        affinity.translate(
            affinity.rotate(shape, th, origin=(0, 0), use_radians=True), x, y
        ).distance(Point(1.5, 0.0))
        - 0.3
        for x, y, th in q
    )
    assert record["constraints"]["min_clearance"] == pytest.approx(least, abs=1e-9)


def test_a_base_with_no_geometry_at_all_is_refused_naming_robot_footprint(tmp_path):
    from test_footprint_auto import _bare_car

    urdf = _bare_car(tmp_path)
    data = yaml.safe_load((ROOT / "configs" / "car_parallel_park.yaml").read_text())
    data["robot"]["urdf"] = str(urdf)
    data.update(steps=40, output={"animation": False, "plots": False})
    data["task"].update(inverse="dc", max_iterations=3)
    data["world"] = {"obstacles": [{"kind": "disc", "center": [2.0, 2.0], "radius": 0.3}]}
    path = tmp_path / "bare.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "out"
    proc = cli("run", path, "--out", out)
    line = one_line_error(proc, "run")
    assert "cannot load geometry" not in proc.stderr
    assert "robot.footprint" in line and "expected collision, visual or inertial" in line
    assert not out.exists()  # nothing written


def test_a_mesh_file_that_does_not_load_leaves_the_page_drawn_without_meshes(tmp_path):
    # a broken checkout: the package resolves, one collision mesh is an empty file
    pkg = tmp_path / "ws" / "fetch_description"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>fetch_description</name></package>\n")
    (pkg / "meshes" / "base_link_collision.STL").write_bytes(b"")
    path = _freight_run(
        tmp_path,
        PUBLISHED / "fetch.urdf",
        wheel_radius=0.055325,
        package_dirs=[str(tmp_path / "ws")],
    )
    data = yaml.safe_load(path.read_text())
    data["output"]["animation"] = True
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    out = tmp_path / "out"
    proc = cli("run", path, "--out", out)
    assert proc.returncode in (0, 1), proc.stderr
    assert "internal error" not in proc.stderr and "cannot load geometry" not in proc.stderr
    page = (out / "animation.html").read_text()
    subs = json.loads(re.search(r'"substituted": (\{[^}]*\})', page).group(1))
    # its visual mesh is absent, its collision one broken: drawn as the box of its inertia
    assert subs["base_link"] == "inertial box"
    assert (out / "dc" / "result.json").is_file()
