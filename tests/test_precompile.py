"""Kernels compiled when pip builds nhplan (nhplan/_build_kernels.py), and their hand-over to the
per-user cache (nhplan.compile_cache.seed): the first run after `pip install .` loads them
instead of compiling. The build's own path through pip is what CI's quick start runs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import CONFIGS, ROOT, absolute_run

from nhplan import compile_cache
from nhplan.systems import kernels

NOTICE = "compiling nhplan's kernels, once"

# every kind and every compiled path a run takes: the fixed loop (ball, both inverses), the
# adaptive rollout with constraint stages (Pioneer round a disc, the car within its limits), the
# compiled posture-dependent metrics (TIAGo's body tree, the car's Ackermann map); and (in the
# script) the detour escape of a walk stalled between two discs
_RUNS = {
    "ball_planning.yaml": {"steps": 40, "task.max_iterations": 3},
    "pioneer_around_obstacle.yaml": {"task.max_iterations": 3},
    "car_parallel_park_limited.yaml": {"task.max_iterations": 3},
    "tiago_reach_limited.yaml": {"task.max_iterations": 3},
    "arm3r_immobilization.yaml": {},
    "pioneer_immobilization.yaml": {},
}

_DUMP = r"""
import json, sys, warnings
warnings.simplefilter("ignore")
URDF = sys.argv[1]
del sys.argv[1]
from nhplan.cli import main
from nhplan.systems import kernels
for path in sys.argv[2:]:
    try:
        main(["run", path, "--out", sys.argv[1] + "/out-" + path.rsplit("/", 1)[-1][:-5], "-q"])
    except SystemExit:
        pass
# the detour escape (a walk stalled between two discs, nhplan.endogenous.escape)
import numpy as np, nhplan
from nhplan.constraints import footprint_from_system
from nhplan.endogenous import EndogenousSpace, TrigonometricBasis
robot = nhplan.load_system(URDF, "differential_drive")
space = EndogenousSpace(robot, np.zeros(3), 8.0, TrigonometricBasis(2), steps=100)
lam0 = np.zeros(space.s)
lam0[0] = 3.0 / np.sqrt(8.0)
discs = [nhplan.Disc([1.5, 0.3], 0.2), nhplan.Disc([1.5, -0.3], 0.2)]
cons = [nhplan.Obstacles(discs, footprint=footprint_from_system(robot), clearance=0.05)]
escaped = nhplan.plan_motion(space, lam0, np.array([3.0, 0.0, 0.0]), inverse="dc",
                             mode="adaptive", max_iterations=300, constraints=cons)
assert escaped.converged, escaped.reason
print(json.dumps({name: [str(s) for s in getattr(kernels, name).signatures]
                  for name in kernels.entry_signatures()}))
"""


def _short_runs(tmp_path) -> list[str]:
    paths = []
    for name, overrides in _RUNS.items():
        if not (CONFIGS / name).exists():
            continue
        data = absolute_run(CONFIGS / name, overrides)
        data["output"] = {"animation": False, "plots": False}
        p = tmp_path / name
        p.write_text(yaml.safe_dump(data, sort_keys=False))
        paths.append(str(p))
    return paths


def test_entry_signatures_cover_every_specialisation_runs_create(tmp_path):
    """What the build precompiles is what runs call: every specialisation of an entry point
    created by runs of every kind (in a fresh interpreter) is one of ``entry_signatures``."""
    runs = _short_runs(tmp_path)
    assert len(runs) == len(_RUNS)
    pioneer = str(ROOT / "urdf" / "pioneer2dx.urdf")
    done = subprocess.run([sys.executable, "-c", _DUMP, pioneer, str(tmp_path), *runs],
                          capture_output=True, text=True, timeout=900)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    used = json.loads(done.stdout.strip().splitlines()[-1])
    declared = {name: {str(tuple(s)) for s in sigs}
                for name, sigs in kernels.entry_signatures().items()}  # fmt: skip
    assert used["rollout"] and used["fixed_plan"] and used["tree_metric"] and used["map_metric"]
    for name, sigs in used.items():
        missing = set(sigs) - declared[name]
        assert not missing, f"{name} was compiled for {missing}, not in entry_signatures()"


def _fake_build(tmp_path) -> Path:
    """A build's ``_compiled`` folder made from this process's cache (precompiled here)."""
    kernels.precompile()
    sub = compile_cache.cache_subfolder(kernels.SOURCES)
    packaged = tmp_path / "_compiled"
    shutil.copytree(Path(kernels.CACHE_DIR) / sub, packaged / sub)
    (packaged / compile_cache.BUILD_INFO).write_text(json.dumps(compile_cache.build_info()))
    return packaged


def test_seed_copies_each_function_once_and_a_run_then_compiles_nothing(tmp_path):
    packaged = _fake_build(tmp_path)
    sub = compile_cache.cache_subfolder(kernels.SOURCES)
    n_index = len(list((packaged / sub).glob("*.nbi")))
    cache = tmp_path / "user-cache"
    assert compile_cache.seed(cache, kernels.SOURCES, packaged) == n_index > 10
    assert sorted(p.name for p in (cache / sub).iterdir()) == sorted(
        p.name for p in (packaged / sub).iterdir()
    )
    assert compile_cache.seed(cache, kernels.SOURCES, packaged) == 0  # nothing overwritten
    data = absolute_run(CONFIGS / "ball_planning.yaml", {"steps": 40, "task.max_iterations": 3})
    data["output"] = {"animation": False, "plots": False}
    run = tmp_path / "run.yaml"
    run.write_text(yaml.safe_dump(data, sort_keys=False))
    env = dict(os.environ, NHPLAN_CACHE_DIR=str(cache))
    env.pop("NUMBA_CACHE_DIR", None)
    done = subprocess.run(
        [sys.executable, "-m", "nhplan.cli", "run", str(run), "--out", str(tmp_path / "out")],
        capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert done.returncode in (0, 1), done.stderr
    assert NOTICE not in done.stderr


def test_seed_refuses_another_build_and_missing_folders(tmp_path):
    packaged = _fake_build(tmp_path)
    info = compile_cache.build_info()
    other = dict(info, numba="0.0.1")
    (packaged / compile_cache.BUILD_INFO).write_text(json.dumps(other))
    assert compile_cache.seed(tmp_path / "c1", kernels.SOURCES, packaged) == 0
    (packaged / compile_cache.BUILD_INFO).write_text("{not json")
    assert compile_cache.seed(tmp_path / "c2", kernels.SOURCES, packaged) == 0
    assert compile_cache.seed(None, kernels.SOURCES, packaged) == 0
    assert compile_cache.seed(tmp_path / "c3", kernels.SOURCES, tmp_path / "absent") == 0
    # other sources (any kernel file edited) have another sub-folder: nothing of this build fits
    edited = tmp_path / "edited" / "kernels"
    shutil.copytree(kernels.SOURCES, edited, ignore=shutil.ignore_patterns("__pycache__"))
    maps = edited / "maps.py"
    maps.write_text(maps.read_text() + "\n# edited\n")
    (packaged / compile_cache.BUILD_INFO).write_text(json.dumps(info))
    assert compile_cache.cache_subfolder(edited) != compile_cache.cache_subfolder(kernels.SOURCES)
    assert compile_cache.seed(tmp_path / "c4", edited, packaged) == 0


def test_cache_folder_is_keyed_on_the_sources_not_their_path(tmp_path):
    copy = tmp_path / "elsewhere" / "kernels"
    shutil.copytree(kernels.SOURCES, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert compile_cache.cache_subfolder(copy) == compile_cache.cache_subfolder(kernels.SOURCES)
    sub = compile_cache.cache_subfolder(kernels.SOURCES)
    assert sub == f"kernels-{compile_cache.source_digest(kernels.SOURCES)}"
    # one folder for every kernel, whichever file defines it
    for name in ("rollout", "tree_metric", "fixed_plan", "compiled_ackermann", "car"):
        assert Path(getattr(kernels, name)._cache._cache_path).name == sub, name


def test_cache_key_covers_every_kernel_file(tmp_path):
    """A kernel inlines kernels of other files (the rollout the kinds' kinematics, the car's
    map the Ackermann formula): an edit of any one file is a new key for all."""
    base = compile_cache.source_digest(kernels.SOURCES)
    files = sorted(p.name for p in Path(kernels.SOURCES).glob("*.py"))
    assert {"kinds.py", "rk4.py", "ackermann.py", "maps.py", "__init__.py"} <= set(files)
    copy = tmp_path / "kernels"
    shutil.copytree(kernels.SOURCES, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert compile_cache.source_digest(copy) == base
    for name in files:
        f = copy / name
        text = f.read_text()
        f.write_text(text + "\n")
        assert compile_cache.source_digest(copy) != base, name
        f.write_text(text)
    (copy / "new.py").write_text("")
    assert compile_cache.source_digest(copy) != base


@pytest.mark.slow
def test_build_hook_compiles_into_the_package_copy(tmp_path):
    """nhplan/_build_kernels.py on a copy of the package, as setuptools' build folder holds it:
    the copy then carries its kernels, and a fresh user's first run with it compiles nothing."""
    pytest.importorskip("setuptools")
    from nhplan import _build_kernels as build_kernels

    lib = tmp_path / "lib"
    shutil.copytree(ROOT / "nhplan", lib / "nhplan",
                    ignore=shutil.ignore_patterns("__pycache__", "_compiled"))  # fmt: skip
    ok, message = build_kernels.precompile_into(lib)
    assert ok, message
    packaged = lib / "nhplan" / "_compiled"
    assert json.loads((packaged / compile_cache.BUILD_INFO).read_text()) == (
        compile_cache.build_info()
    )
    sub = packaged / compile_cache.cache_subfolder(kernels.SOURCES)
    assert list(sub.glob("fixed_loop._fixed_plan-*.nbi")) and list(sub.glob("rk4._rollout-*.nbi"))
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("NHPLAN_CACHE_DIR", "NUMBA_CACHE_DIR")}
    env.update(HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"), PYTHONPATH=str(lib))
    data = absolute_run(CONFIGS / "ball_planning.yaml", {"steps": 40, "task.max_iterations": 3})
    data["output"] = {"animation": False, "plots": False}
    run = tmp_path / "run.yaml"
    run.write_text(yaml.safe_dump(data, sort_keys=False))
    probe = "import nhplan, sys; print(nhplan.__file__)"
    where = subprocess.run([sys.executable, "-c", probe], env=env, cwd=tmp_path,
                           capture_output=True, text=True)  # fmt: skip
    assert where.stdout.strip().startswith(str(lib)), where.stdout + where.stderr
    done = subprocess.run(
        [sys.executable, "-m", "nhplan.cli", "run", str(run), "--out", str(tmp_path / "out")],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600,
    )  # fmt: skip
    assert done.returncode in (0, 1), done.stderr
    assert NOTICE not in done.stderr, done.stderr
    assert list((home / ".cache" / "nhplan" / "numba" / sub.name).glob("*.nbi"))
