"""`nhplan run`'s live progress (a tqdm bar on a terminal, nothing when piped) and its result
lines, printed as each plan ends (before that plan's plots, before the next plan)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import yaml
from conftest import CONFIGS, absolute_run

from nhplan import cli, run

CMD = [sys.executable, "-m", "nhplan.cli", "run"]


def _ball(tmp_path, **overrides):
    data = absolute_run(CONFIGS / "ball_planning.yaml", overrides)
    data["output"] = {"animation": False, "plots": False}
    path = tmp_path / "run.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _on_pty(cmd: list[str]) -> tuple[int, str]:
    """Run ``cmd`` with stdout and stderr on a pseudo-terminal; its exit code and output."""
    import pty

    master, slave = pty.openpty()
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=slave, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    return proc.wait(timeout=600), b"".join(chunks).decode("utf-8", "replace")


@pytest.mark.slow
def test_progress_bar_on_a_terminal(tmp_path):
    # the paper's plan, 522 iterations per inverse: long enough for the bar to refresh
    code, text = _on_pty([*CMD, str(_ball(tmp_path)), "--out", str(tmp_path / "out")])
    assert code == 0, text
    assert "[dc]:" in text and "/5000" in text  # tqdm: desc, then n/total
    assert "error " in text and "it/s" in text
    assert "[dc] converged: error 9.936e-05 after 522 iterations" in text
    assert "[pinv] converged" in text


def test_no_progress_when_piped(tmp_path):
    out = tmp_path / "out"
    p = subprocess.run(
        [*CMD, str(_ball(tmp_path, steps=60, **{"task.max_iterations": 40})), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 1, p.stderr  # 40 iterations: not converged
    assert "\r" not in p.stderr and "it/s" not in p.stderr and "%|" not in p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith("[") and "converged" in ln]
    assert [ln.split("]")[0] for ln in lines] == ["[dc", "[pinv"]
    assert all("NOT converged (max_iterations (40))" in ln for ln in lines), lines
    grids = [ln for ln in p.stderr.splitlines() if "] grid: " in ln]
    assert [ln.split("]")[0] for ln in grids] == ["[dc", "[pinv"]  # each one's grid
    assert all("grid: 60 RK4 steps, integration error " in ln for ln in grids), grids


def test_result_line_when_its_plan_ends(tmp_path, monkeypatch):
    """Order of events: dc solved -> its line -> its files; then pinv the same way."""
    events: list[str] = []
    solve, write_outcome = run.solve, run.write_outcome

    def solving(config, system, inverse, *a, **k):
        events.append(f"solve {inverse}")
        return solve(config, system, inverse, *a, **k)

    def writing(folder, config, system, outcome):
        events.append(f"files {outcome.inverse}")
        return write_outcome(folder, config, system, outcome)

    class Stream:
        def write(self, text):
            if text.startswith("[") and "converged" in text:
                events.append("line " + text[1 : text.index("]")])

        def flush(self):
            pass

        def isatty(self):
            return False

    monkeypatch.setattr(run, "solve", solving)
    monkeypatch.setattr(run, "write_outcome", writing)
    monkeypatch.setattr(sys, "stderr", Stream())
    path = _ball(tmp_path, steps=60, **{"task.max_iterations": 40})
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out")]) == 1
    assert events == [
        "solve dc", "line dc", "files dc", "solve pinv", "line pinv", "files pinv",
    ]  # fmt: skip
