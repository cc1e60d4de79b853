#!/usr/bin/env python
r"""What the verdict costs (docs/trust.md): on every shipped plan, the integration estimate and
the finer grid's dense check as a share of the plan's time, and what the refinement of
``steps: auto`` costs where it happens.

Usage::

    python scripts/bench_trust.py [--repeats 5] [--out bench_trust.json]
    python scripts/bench.py --trust [--repeats 5]          # the same, from the benchmark

Rows, per shipped plan and inverse (CPU time in this process, the median over ``--repeats``
rounds, each round running the plan and then the verdict alone on its result, so a slow spell
of a shared machine hits both alike):

* ``guard``: :func:`nhplan.endogenous.integration.verify` of the final ``lambda`` on the grid
  the plan ended on (the finer rollout, its dense check with the run's constraints) over the
  whole plan (which includes it once); target: median over the shipped plans <= 2 %;
* ``refinement``: where ``steps: auto`` went on on finer grids, the plan's time over the same
  plan kept on its first grid (the walk that converged there, then only the verdict).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: the target of the guard's median share of a plan's time
TARGET = 0.02


def _plans():
    """The shipped single runs whose task is a plan (no batch file, no immobilization)."""
    import yaml

    for path in sorted((ROOT / "configs").glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        if "base" in data or "sweep" in data or (data.get("task") or {}).get("kind") != "plan":
            continue
        yield path


def _prepared(path):
    from nhplan.config import load_run
    from nhplan.config.load import check_against, load_system_for
    from nhplan.tasks.frame import LocalFrame

    config = load_run(path)
    system = load_system_for(config)
    work = LocalFrame.of(config, system).to_local(config)
    constraints, _ = check_against(config, system)
    return work, system, constraints


def _verdict_of(work, system, constraints, result):
    """``verify`` of ``result`` on the grid, horizon and basis it was computed on."""
    from nhplan.endogenous import EndogenousSpace, RestBasis
    from nhplan.endogenous.integration import verify

    basis = result.basis
    lam = np.asarray(result.lam, dtype=float)
    if getattr(work, "rest", False):
        basis = RestBasis(basis)
        lam = basis.reduce(lam, system.m)
    space = EndogenousSpace(system, np.asarray(work.q0, float), float(result.trajectory.t[-1]),
                            basis, steps=int(result.integration.steps))  # fmt: skip
    goal = np.asarray(work.task.goal, dtype=float)
    tol = float(work.task.options.tol)
    cons = [c for c in constraints if c.size]

    def run():
        return verify(space, lam, goal, tol, float(result.error), cons, result.constraints,
                      y=result.y, q=result.trajectory.q)  # fmt: skip

    return run


def _plan(work, system, inverse, constraints, space=None):
    """The plan of one inverse, as ``nhplan run`` solves it (its space built when None)."""
    from nhplan.run import solve

    space = work.task.space(work, system) if space is None else space
    return solve(work, system, inverse, None, space=space, constraints=constraints)[0]


def bench(repeats: int, log=print) -> dict:
    rows = []
    for path in _plans():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            work, system, constraints = _prepared(path)
            for inverse in work.task.inverse:
                space = work.task.space(work, system)

                plan = functools.partial(_plan, work, system, inverse, constraints, space)
                result = plan()
                guard = _verdict_of(work, system, constraints, result)
                kept = None
                first = int(work.steps)
                refined = int(result.integration.steps) != first
                if refined:  # the same plan kept on its first grid
                    fixed = dataclasses.replace(work, steps_auto=False)
                    kept = functools.partial(_plan, fixed, system, inverse, constraints, None)

                t_plan, t_guard, t_kept = [], [], []
                for _ in range(repeats):
                    t0 = time.process_time()
                    plan()
                    t_plan.append(time.process_time() - t0)
                    t0 = time.process_time()
                    guard()
                    t_guard.append(time.process_time() - t0)
                    if kept is not None:
                        t0 = time.process_time()
                        kept()
                        t_kept.append(time.process_time() - t0)
                row = {
                    "run": path.stem,
                    "inverse": inverse,
                    "steps": int(result.integration.steps),
                    "first_steps": first,
                    "converged": bool(result.converged),
                    "error_estimate": float(result.integration.error_estimate),
                    "plan_cpu_s": statistics.median(t_plan),
                    "guard_cpu_s": statistics.median(t_guard),
                    "guard_share": statistics.median(
                        g / p for g, p in zip(t_guard, t_plan, strict=True)
                    ),
                }
                if t_kept:
                    row["refinement_ratio"] = statistics.median(
                        p / k for p, k in zip(t_plan, t_kept, strict=True)
                    )
                rows.append(row)
                log(f"{path.stem:28s} {inverse:4s} steps {row['steps']:5d} "
                    f"plan {row['plan_cpu_s']:.3f} s, guard {row['guard_cpu_s']:.4f} s "
                    f"({100 * row['guard_share']:.2f} %)"
                    + (f", refined: {row['refinement_ratio']:.2f}x the first grid's plan"
                       if t_kept else ""))  # fmt: skip
    shares = [r["guard_share"] for r in rows]
    median = statistics.median(shares)
    return {"rows": rows, "median_guard_share": median, "max_guard_share": max(shares),
            "target": TARGET, "met": median <= TARGET}  # fmt: skip


def print_section(res, log=print) -> None:
    log(f"guard: median {100 * res['median_guard_share']:.2f} % of a plan's CPU time "
        f"(largest {100 * res['max_guard_share']:.1f} %); target <= {100 * res['target']:g} %: "
        f"{'met' if res['met'] else 'NOT met'}")  # fmt: skip


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default="bench_trust.json")
    args = ap.parse_args(argv)
    res = bench(args.repeats)
    print_section(res)
    Path(args.out).write_text(json.dumps(res, indent=2))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
