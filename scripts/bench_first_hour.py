#!/usr/bin/env python
r"""What a new user's first hour costs: README's main command with and without its outputs,
against the time of importing what any run must import, and the test suite's CPU.

Usage::

    python scripts/bench_first_hour.py [--repeats 7] [--suite] [--out bench_first_hour.json]
    python scripts/bench.py --first-hour [--suite]      # the same, from the benchmark

Rows (every time here is a median over ``--repeats`` rounds; in each round the three commands
run one after the other, so that a change in the machine's load hits all three alike):

* ``import``: ``python -c "import numpy, pinocchio"``, the floor of any run;
* ``numba``: numpy, pinocchio and numba imported and one trivial function loaded from numba's
  disk cache and called: the floor of any process that runs compiled code (calling a cached
  function initialises numba's target, which imports scipy.linalg);
* ``bare``: ``nhplan run -q`` of the ball (``configs/ball_planning.yaml``) with every output
  off (``plots``, ``animation``, ``csv``, ``mcap``): what the run costs itself; target
  ``bare / import <= 5``;
* ``full``: README's main command, ``nhplan run configs/ball_planning.yaml`` (8 plots, the
  comparison, the animation page); target ``full / bare <= 1.5``;

Each is reported as wall time and as CPU time (user + system of the child, from
``resource.getrusage``), the steadier of the two on a shared machine. Then, in this process
after a warm-up: the CPU time of the solve, of each inverse's plots, of the comparison and of
the page; and which heavy packages the bare run imports (``-X importtime`` of its child).
``--suite``: README's test suite (``python -m pytest -q``) once, its CPU time including every
process it starts; target 300 s on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this checkout's nhplan, in process too
BALL = ROOT / "configs" / "ball_planning.yaml"
#: packages a run without outputs has no use for (it must not import them)
NOT_NEEDED = ("yourdfpy", "trimesh", "matplotlib", "meshcat", "shapely", "networkx", "ompl",
              "mcap", "mcap_ros2", "PIL")  # fmt: skip


def _child(cmd: list[str], env: dict) -> tuple[float, float, subprocess.CompletedProcess]:
    """``(wall s, CPU s, process)`` of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc


def bare_run_file(folder: Path) -> Path:
    """The ball's run with every output off (its URDF path made absolute)."""
    data = yaml.safe_load(BALL.read_text())
    data["robot"]["urdf"] = str((BALL.parent / data["robot"]["urdf"]).resolve())
    data["output"] = {"plots": False, "animation": False, "csv": False, "mcap": False}
    path = folder / "ball_bare.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


NUMBA_FLOOR = """import numpy, pinocchio, numba


@numba.njit(cache=True)
def total(x):
    return x.sum()


total(numpy.ones(3))
"""


def commands(folder: Path) -> dict[str, list[str]]:
    py = sys.executable
    floor = folder / "numba_floor.py"
    floor.write_text(NUMBA_FLOOR)
    return {
        "import": [py, "-c", "import numpy, pinocchio"],
        "numba": [py, str(floor)],
        "bare": [py, "-m", "nhplan.cli", "run", "-q", str(bare_run_file(folder)),
                 "--out", str(folder / "bare")],
        "full": [py, "-m", "nhplan.cli", "run", "-q", str(BALL), "--out", str(folder / "full")],
    }  # fmt: skip


def startup_rows(repeats: int, log) -> dict:
    """Median wall and CPU time of ``import``, ``bare`` and ``full`` (module doc), and the
    ratios the issue sets targets for."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    names = ("import", "numba", "bare", "full")
    rows: dict = {name: {"wall_s": [], "cpu_s": []} for name in names}
    with tempfile.TemporaryDirectory() as tmp:
        cmds = commands(Path(tmp))
        for cmd in cmds.values():  # warm: the kernels' cache, the file system
            _child(cmd, env)
        for r in range(repeats):
            for name, cmd in cmds.items():
                wall, cpu, proc = _child(cmd, env)
                if proc.returncode not in (0, 1):
                    raise RuntimeError(f"{name} failed ({proc.returncode}): {proc.stderr[-400:]}")
                rows[name]["wall_s"].append(wall)
                rows[name]["cpu_s"].append(cpu)
            log(f"[first hour] round {r + 1}/{repeats}: " + ", ".join(
                f"{n} {rows[n]['wall_s'][-1]:.2f} s" for n in rows))  # fmt: skip
    out = {name: {k: statistics.median(v) for k, v in row.items()} | {"samples": row}
           for name, row in rows.items()}  # fmt: skip
    for what in ("wall_s", "cpu_s"):
        out[f"bare_over_import_{what[:-2]}"] = out["bare"][what] / out["import"][what]
        out[f"numba_over_import_{what[:-2]}"] = out["numba"][what] / out["import"][what]
        out[f"full_over_bare_{what[:-2]}"] = out["full"][what] / out["bare"][what]
    return out


def imported_by_bare_run() -> dict:
    """Which of :data:`NOT_NEEDED` the bare run imports, and the packages it imports with
    their cumulative import time [s] (``-X importtime``, the slowest ten; a package imported
    inside another counts in both)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = commands(Path(tmp))["bare"]
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        proc = subprocess.run([cmd[0], "-X", "importtime", *cmd[1:]], capture_output=True,
                              text=True, env=env, cwd=ROOT)  # fmt: skip
    top: dict[str, float] = {}  # package: its largest cumulative import time, at any depth
    for line in proc.stderr.splitlines():
        if not line.startswith("import time:") or "cumulative" in line:
            continue
        _, cumulative, name = line.split("|")
        package = name.strip().split(".")[0]
        top[package] = max(top.get(package, 0.0), int(cumulative) * 1e-6)
    every = set(top)
    unneeded = sorted(p for p in NOT_NEEDED if p in every)
    slowest = dict(sorted(top.items(), key=lambda kv: -kv[1])[:10])
    return {"unneeded_imported": unneeded, "slowest_s": slowest}


def in_process_parts(log) -> dict:
    """CPU seconds of the solve, each inverse's plots, the comparison and the page of the
    ball, in this process after one warm-up round of each."""
    import dataclasses

    from nhplan.config import load_run
    from nhplan.run import execute_run, load_system_for, write_animation
    from nhplan.viz import plots

    config = load_run(BALL)
    bare = dataclasses.replace(config, output=dataclasses.replace(
        config.output, plots=False, animation=False, csv=False, mcap=False))  # fmt: skip
    system = load_system_for(config)
    parts: dict[str, list[float]] = {}

    def timed(name, fn):
        t0 = time.process_time()
        value = fn()
        parts.setdefault(name, []).append(time.process_time() - t0)
        return value

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for _ in range(3):  # the first round warms matplotlib's caches; the min of the rest
            done = timed("solve (both inverses)", lambda: execute_run(bare, out, system=system))
            for o in done:
                timed(f"plots {o.inverse}", lambda o=o: config.task.write_plots(
                    out / o.inverse, system, o.result, o.constraints, {}))  # fmt: skip
            timed("comparison.png", lambda done=done: plots.save(config.task.comparison(
                system, [o.result for o in done], config.name, done[0].constraints, {}),
                out / "comparison.png"))  # fmt: skip
            timed("animation.html", lambda done=done: write_animation(
                out / "animation.html", config, system, done))  # fmt: skip
    best = {name: min(v[1:]) for name, v in parts.items()}
    log("[first hour] in process (CPU s): " + ", ".join(f"{k} {v:.3f}" for k, v in best.items()))
    return best


def suite_cpu(log) -> dict:
    """README's test suite once (``python -m pytest -q``): wall and CPU time of it and every
    process it starts."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    wall, cpu, proc = _child([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"], env)
    tail = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
    log(f"[first hour] suite: {wall:.0f} s wall, {cpu:.0f} s CPU: {tail}")
    return {"wall_s": wall, "cpu_s": cpu, "returncode": proc.returncode, "summary": tail,
            "cores": os.cpu_count()}  # fmt: skip


def first_hour_section(repeats: int = 7, suite: bool = False, log=None) -> dict:
    log = log or (lambda m: print(m, file=sys.stderr, flush=True))
    res = {"startup": startup_rows(repeats, log), "imports": imported_by_bare_run(),
           "parts_cpu_s": in_process_parts(log)}  # fmt: skip
    if suite:
        res["suite"] = suite_cpu(log)
    return res


def print_section(res: dict) -> None:
    s = res["startup"]
    print("| what | wall | CPU | target |\n|---|---|---|---|")
    for name, what in (("import", "`import numpy, pinocchio`"),
                       ("numba", "the same + numba, one cached function called"),
                       ("bare", "the ball, every output off"),
                       ("full", "README's main command (plots, page)")):  # fmt: skip
        print(f"| {what} | {s[name]['wall_s']:.2f} s | {s[name]['cpu_s']:.2f} s | |")
    for key, what, target in (("numba_over_import", "numba floor / import", 5.0),
                              ("bare_over_import", "bare / import", 5.0),
                              ("full_over_bare", "full / bare", 1.5)):  # fmt: skip
        w, c = s[f"{key}_wall"], s[f"{key}_cpu"]
        met = "met" if w <= target else "NOT met"
        print(f"| {what} | {w:.2f}x | {c:.2f}x | <= {target:g}x: {met} (wall) |")
    print("\nin process, CPU s: " + ", ".join(f"{k} {v:.3f}" for k, v in
                                              res["parts_cpu_s"].items()))  # fmt: skip
    imp = res["imports"]
    print(f"bare run imports of packages it does not need: {imp['unneeded_imported'] or 'none'}")
    print("bare run's slowest imports: " + ", ".join(f"{k} {v:.2f} s" for k, v in
                                                      imp["slowest_s"].items()))  # fmt: skip
    if "suite" in res:
        t = res["suite"]
        met = "met" if t["cpu_s"] <= 300 else "NOT met"
        print(f"suite: {t['wall_s']:.0f} s wall, {t['cpu_s']:.0f} s CPU on {t['cores']} cores "
              f"(target <= 300 s CPU: {met}); {t['summary']}")  # fmt: skip


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--suite", action="store_true", help="also the test suite's CPU time")
    ap.add_argument("--out", default="bench_first_hour.json")
    args = ap.parse_args(argv)
    res = first_hour_section(args.repeats, args.suite)
    print_section(res)
    Path(args.out).write_text(json.dumps(res, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
