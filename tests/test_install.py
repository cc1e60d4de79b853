"""Where the compiled kernels are cached (never inside the package), and the notice that they
compile, as a user meets them: `nhplan run` in a subprocess with an empty cache folder."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import CONFIGS, absolute_run

import nhplan
from nhplan import compile_cache

PACKAGE = Path(nhplan.__file__).resolve().parent
NOTICE = "compiling nhplan's kernels, once"


def _snapshot(folder: Path) -> dict[str, float]:
    return {str(p): p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def _env(home: Path, **extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("NHPLAN_CACHE_DIR", "NUMBA_CACHE_DIR")}
    # a fresh user: platformdirs' cache is $XDG_CACHE_HOME (Linux) or under $HOME
    env.update(HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"), PYTHONDONTWRITEBYTECODE="1")
    env.update(extra)
    return env


def _run(run_file: Path, out: Path, env: dict) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "nhplan.cli", "run", str(run_file), "--out", str(out)]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def two_cold_runs(tmp_path_factory):
    """The same short ball run twice for a new user (empty cache), the package snapshotted."""
    tmp = tmp_path_factory.mktemp("install")
    data = absolute_run(CONFIGS / "ball_planning.yaml", {"steps": 40, "task.max_iterations": 5})
    data["output"] = {"animation": False, "plots": False}
    run_file = tmp / "run.yaml"
    run_file.write_text(yaml.safe_dump(data, sort_keys=False))
    home = tmp / "home"
    home.mkdir()
    before = _snapshot(PACKAGE)
    first = _run(run_file, tmp / "out1", _env(home))
    second = _run(run_file, tmp / "out2", _env(home))
    after = _snapshot(PACKAGE)
    return {"home": home, "first": first, "second": second, "before": before, "after": after}


@pytest.mark.slow
def test_a_run_writes_nothing_inside_the_package(two_cold_runs):
    r = two_cold_runs
    assert r["first"].returncode in (0, 1), r["first"].stderr  # 5 iterations may not converge
    changed = {p for p, t in r["after"].items() if r["before"].get(p) != t}
    assert not changed, f"files written under {PACKAGE}: {sorted(changed)[:5]}"
    cached = list((r["home"] / ".cache" / "nhplan" / "numba").rglob("*.nbi"))
    assert cached, "no numba index under the user cache folder"
    assert any(p.name.startswith("rk4._rollout") for p in cached)


@pytest.mark.slow
def test_compile_notice_once_then_silent(two_cold_runs):
    first, second = two_cold_runs["first"], two_cold_runs["second"]
    assert first.stderr.count(NOTICE) == 1, first.stderr
    assert NOTICE not in second.stderr, second.stderr
    assert second.returncode == first.returncode
    # the library reported it through logging; the command line's line names the tool
    assert f"nhplan: {NOTICE}" in first.stderr


def test_cache_folder_choice_and_precedence(tmp_path):
    user = compile_cache.cache_dir({"XDG_CACHE_HOME": str(tmp_path / "xdg")})
    mine = compile_cache.cache_dir(
        {"NHPLAN_CACHE_DIR": str(tmp_path / "a"), "NUMBA_CACHE_DIR": str(tmp_path / "b")}
    )
    numbas = compile_cache.cache_dir({"NUMBA_CACHE_DIR": str(tmp_path / "b")})
    assert mine == (tmp_path / "a", "NHPLAN_CACHE_DIR")
    assert numbas == (tmp_path / "b", "NUMBA_CACHE_DIR")
    assert user[1] == "user cache" and user[0] is not None
    assert PACKAGE not in user[0].parents and user[0].name == "numba"
    # a folder that cannot be made (a file in the way): no cache rather than the package
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert compile_cache.cache_dir({"NHPLAN_CACHE_DIR": str(blocker / "sub")})[0] is None


def test_kernels_are_cached_outside_the_package():
    from nhplan.systems import kernels

    assert kernels.CACHE_DIR is not None
    assert PACKAGE not in Path(kernels.CACHE_DIR).resolve().parents
    # numba fixed each kernel's cache path at decoration: it is under CACHE_DIR
    path = Path(kernels.rollout._cache._cache_path).resolve()
    assert Path(kernels.CACHE_DIR).resolve() in path.parents
