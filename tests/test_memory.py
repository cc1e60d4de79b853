"""The memory estimate of a run: an upper bound of what an evaluation allocates, not a wild
one, and a run too large for the machine refused before anything is written."""

from __future__ import annotations

import math
import re
import tracemalloc

import numpy as np
import pytest
from cli_helpers import ROOT, ball_run, cli, one_line_error

import nhplan
from nhplan.exceptions import ConfigError
from nhplan.memory import check_run_memory, machine_bytes, run_bytes


def test_run_too_large_for_memory_is_refused_naming_steps(tmp_path):
    cfg = ball_run(tmp_path, steps=100_000_000)
    proc = cli("run", cfg, "--out", tmp_path / "out")
    line = one_line_error(proc, "run")
    assert ": steps: " in line and "100000000 steps need about" in line
    need = run_bytes(5, 2, 14, 100_000_000, 7, 2)
    assert f"{need / 2**30:.3g} GiB" in line  # the estimate, for the ball's n, m, s and nq
    have = machine_bytes()
    assert f"{have / 2**30:.3g} GiB" in line
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_memory_estimate_bounds_what_an_evaluation_allocates():
    """``run_bytes`` is an upper bound of the arrays of a space and a full evaluation
    (sensitivities on every node, metric), and not a wild one."""
    system = nhplan.load_system(ROOT / "urdf" / "rolling_ball.urdf", kind="rolling_ball")
    q0 = np.array([0.0, 0.0, 0.0, math.pi / 4, math.pi / 2])
    lam = np.zeros(14)
    lam[0], lam[7] = 5.0, 0.1
    basis = nhplan.TrigonometricBasis(harmonics=3)
    nhplan.EndogenousSpace(system, q0, 5.0, basis, steps=10).evaluate(lam, sensitivities=True)
    steps = 5000
    tracemalloc.start()
    try:
        space = nhplan.EndogenousSpace(system, q0, horizon=5.0, basis=basis, steps=steps)
        ev = space.evaluate(lam, sensitivities=True, metric=True)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert ev.S.shape == (steps + 1, 5, 14)
    est = run_bytes(system.n, system.m, space.s, steps, system.robot.model.nq)
    assert peak <= est <= 4 * peak  # the stage sensitivities of a constrained plan included


def test_check_run_memory_against_a_given_cap():
    need = run_bytes(5, 2, 14, 1000)
    assert check_run_memory(5, 2, 14, 1000, available=need) == need
    with pytest.raises(ConfigError) as err:
        check_run_memory(5, 2, 14, 1000, available=need - 1, source="x.yaml")
    assert err.value.path == "steps" and err.value.found == 1000
    # the steps that would fit, per the linear estimate
    fits = int(re.search(r"at most about (\d+) steps fit", str(err.value)).group(1))
    assert run_bytes(5, 2, 14, fits) <= need - 1 + need / 1000
