#!/usr/bin/env python
r"""The TPCAP automated-parking benchmark cases as nhplan runs.

The 20 published case files (``tests/data/tpcap/Case1.csv`` ... ``Case20.csv``, fetched from
github.com/wenqing-2021/AutomatedValetParking, ``BenchmarkCases/``; their source, commits and
licence in ``tests/data/tpcap/SOURCE.md``) are one line of comma-separated numbers each::

    x0, y0, yaw0, xf, yf, yawf, n, k_1, ..., k_n, x_11, y_11, ..., x_1k_1, y_1k_1, x_21, ...

the start and goal poses of the rear-axle midpoint [m, m, rad], the number ``n`` of obstacles,
their vertex counts, then their vertices, obstacle after obstacle. The competition's vehicle:
wheelbase 2.8 m, front overhang 0.96 m, rear overhang 0.929 m, width 1.942 m (the repository's
``BenchmarkCases/RunMe.py`` and ``map/costmap.py``, class ``Vehicle``), steering
``|delta| <= 0.75`` rad, ``|v| <= 2.5`` m/s, ``|delta'| <= 0.5`` rad/s (``map/costmap.py``,
which credits the vehicle and map data to Bai Li's TPCAP_demo_Python).

Usage::

    python scripts/tpcap.py tests/data/tpcap/Case5.csv --out run.yaml   # a run file
    python scripts/tpcap.py --summary                                   # the 20 cases

The run (:func:`run_yaml`) drives ``urdf/tpcap_car.urdf`` (the ``car`` system) from the start
(steering 0) to the goal pose, the obstacles as ``{kind: polygon, vertices: ...}``, the
footprint the vehicle rectangle in the base frame (:func:`vehicle_rectangle` at the origin), the
URDF's steering limits and velocity limits as constraints, clearance 0. The goal yaw is written
as the angle equal to it modulo ``2 pi`` nearest the start's (the car's ``theta`` is not
wrapped). Importable: ``load_case``, ``vehicle_rectangle``, ``run_yaml``, ``yaml_text``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "tests" / "data" / "tpcap"
CAR_URDF = ROOT / "urdf" / "tpcap_car.urdf"


@dataclass(frozen=True)
class Vehicle:
    """The competition's car [m, rad, m/s, rad/s]."""

    wheelbase: float = 2.8
    front_overhang: float = 0.96
    rear_overhang: float = 0.929
    width: float = 1.942
    max_steering: float = 0.75
    max_speed: float = 2.5
    max_steering_rate: float = 0.5

    @property
    def length(self) -> float:
        """Bumper to bumper [m]: rear overhang + wheelbase + front overhang."""
        return self.rear_overhang + self.wheelbase + self.front_overhang


VEHICLE = Vehicle()


@dataclass(frozen=True)
class TpcapCase:
    """One benchmark case.

    Attributes:
        name: the file's stem (``Case5``).
        start, goal: rear-axle poses ``(x, y, yaw)`` [m, m, rad] as in the file.
        obstacles: the obstacles' vertices as in the file, ``(k_i, 2)`` arrays.
        vehicle: the competition's car.
    """

    name: str
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    obstacles: tuple[np.ndarray, ...]
    vehicle: Vehicle = field(default=VEHICLE)

    def polygons(self) -> tuple[np.ndarray, ...]:
        """The obstacles as simple vertex lists: repeated neighbouring vertices (case 19 lists
        each corner of its rectangles two or three times) and a last vertex equal to the first
        are dropped; the order (clockwise or not) is kept."""
        return tuple(distinct_vertices(v) for v in self.obstacles)

    def distance(self) -> float:
        """Start-goal distance of the rear-axle midpoint [m]."""
        return math.hypot(self.goal[0] - self.start[0], self.goal[1] - self.start[1])

    def magnitude(self) -> float:
        """The largest ``|coordinate|`` of the case [m] (poses and vertices)."""
        big = max(abs(c) for c in (*self.start[:2], *self.goal[:2]))
        return float(max(big, *(np.abs(v).max() for v in self.obstacles)))


def distinct_vertices(vertices) -> np.ndarray:
    """``vertices`` without a vertex equal to the one before it, nor a last vertex equal to the
    first (the first of each run of equal vertices is kept, in order)."""
    v = np.asarray(vertices, dtype=float)
    keep = np.ones(len(v), dtype=bool)
    keep[1:] = np.any(v[1:] != v[:-1], axis=1)
    v = v[keep]
    while len(v) > 1 and np.array_equal(v[-1], v[0]):
        v = v[:-1]
    return v


def _numbers(path: Path) -> list[float]:
    text = path.read_text(encoding="utf-8").strip()
    try:
        return [float(t) for t in text.replace("\n", ",").split(",") if t.strip()]
    except ValueError as exc:
        raise ValueError(f"{path}: expected comma-separated numbers; found {exc}") from None


def load_case(path) -> TpcapCase:
    """Read one TPCAP case file (format in the module doc).

    Raises:
        ValueError: the file is not a case file (too short, counts not whole numbers, numbers
            left over or missing, non-finite values); the message names what was found.
    """
    path = Path(path)
    v = _numbers(path)
    if len(v) < 7:
        raise ValueError(
            f"{path}: expected at least 7 numbers (two poses, a count); found {len(v)}"
        )
    if not all(math.isfinite(x) for x in v):
        raise ValueError(f"{path}: expected finite numbers; found a nan or inf")
    n = v[6]
    if n != int(n) or n < 0 or len(v) < 7 + int(n):
        raise ValueError(
            f"{path}: expected an obstacle count n >= 0 and n vertex counts; found {n}"
        )
    n = int(n)
    counts = v[7 : 7 + n]
    if any(k != int(k) or k < 1 for k in counts):
        raise ValueError(f"{path}: expected whole vertex counts >= 1; found {counts}")
    counts = [int(k) for k in counts]
    expected = 7 + n + 2 * sum(counts)
    if len(v) != expected:
        raise ValueError(
            f"{path}: expected {expected} numbers for {n} obstacles of {sum(counts)} vertices; "
            f"found {len(v)}"
        )
    flat = np.array(v[7 + n :], dtype=float).reshape(-1, 2)
    ends = np.cumsum(counts)
    obstacles = tuple(flat[e - k : e] for e, k in zip(ends, counts, strict=True))
    return TpcapCase(path.stem, tuple(v[0:3]), tuple(v[3:6]), obstacles)


def vehicle_rectangle(pose=(0.0, 0.0, 0.0), vehicle: Vehicle = VEHICLE) -> np.ndarray:
    """The car's outline at the rear-axle pose ``(x, y, yaw)``: ``(4, 2)`` corners,
    counter-clockwise from the rear right one (``-rear_overhang`` behind the axle,
    ``wheelbase + front_overhang`` ahead, ``width / 2`` to each side)."""
    x, y, yaw = (float(c) for c in pose)
    back, front = -vehicle.rear_overhang, vehicle.wheelbase + vehicle.front_overhang
    half = 0.5 * vehicle.width
    local = np.array([[back, -half], [front, -half], [front, half], [back, half]])
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def nearest_angle(angle: float, reference: float) -> float:
    """``angle + 2 pi k`` nearest ``reference``."""
    return angle + 2.0 * math.pi * round((reference - angle) / (2.0 * math.pi))


def default_horizon(case: TpcapCase) -> float:
    """``T`` [s]: twice the time the start-goal distance takes at the top speed, rounded up to
    5 s, at least 20 s (parking manoeuvres are longer than the straight line)."""
    return max(20.0, 5.0 * math.ceil(2.0 * case.distance() / case.vehicle.max_speed / 5.0))


def initial_coefficients(case: TpcapCase, horizon: float, harmonics: int) -> list[float]:
    """``lambda0``: the constant speed that covers the start-goal distance along the start's
    heading (backwards when the goal lies behind) in ``horizon``, and a small first cosine of
    the steering rate (as ``configs/car_parallel_park.yaml``) so the car does not start
    singular."""
    per = 2 * harmonics + 1
    lam = [0.0] * (2 * per)
    dx, dy = case.goal[0] - case.start[0], case.goal[1] - case.start[1]
    along = dx * math.cos(case.start[2]) + dy * math.sin(case.start[2])
    lam[0] = (along if abs(along) > 1e-9 else 1.0) / horizon
    if harmonics >= 1:
        lam[per + 2] = 0.1
    return lam


def run_yaml(
    case: TpcapCase,
    urdf,
    horizon: float | str | None = None,
    harmonics: int | None = 4,
    steps: int = 300,
    velocity_limits: bool = True,
    seed=None,
    caps: bool = False,
) -> dict:
    """The nhplan run of ``case`` as a mapping (what :func:`yaml_text` writes).

    Args:
        case: a loaded case.
        urdf: ``robot.urdf`` as written (relative to the run file, or absolute).
        horizon, harmonics, steps: ``horizon`` (None: :func:`default_horizon`; ``"auto"``:
            nhplan's ``horizon: auto``), ``basis.harmonics`` (None with a seed: no ``basis``
            key, nhplan's default), ``steps``.
        velocity_limits: ``task.constraints.velocity_limits`` (the URDF's wheel and steering
            rate limits: ``|v| <= 2.5`` m/s, ``|delta'| <= 0.5`` rad/s).
        seed: None (no key): ``lambda0`` from :func:`initial_coefficients`; else the value of
            ``task.seed`` (``"auto"``, or a mapping such as ``{planner: rrtconnect}``), and no
            ``lambda0`` (the seed provides it).
        caps: True: the competition's limits on the bicycle, ``task.constraints.speed_limits:
            {v: 2.5, steering_rate: 0.5}``, and ``velocity_limits: false`` (not the wheels'
            joint rates).
    """
    x0, y0, yaw0 = case.start
    auto = isinstance(horizon, str)
    if auto and horizon != "auto":
        raise ValueError(f"run_yaml: horizon: expected a number, None or 'auto'; found {horizon!r}")
    T = default_horizon(case) if horizon is None or auto else float(horizon)
    goal_yaw = nearest_angle(case.goal[2], yaw0)
    footprint = vehicle_rectangle((0.0, 0.0, 0.0), case.vehicle)
    constraints = {"limits": True, "velocity_limits": bool(velocity_limits) and not caps}
    if caps:
        v = case.vehicle
        constraints["speed_limits"] = {"v": v.max_speed, "steering_rate": v.max_steering_rate}
    constraints["clearance"] = 0.0
    run = {
        "name": f"tpcap_{case.name.lower()}",
        "robot": {
            "urdf": str(urdf),
            "system": "car",
            "footprint": {"polygon": footprint.tolist()},
        },
        "q0": [x0, y0, yaw0, 0.0],
        "horizon": "auto" if auto else float(T),
    }
    if harmonics is not None or seed is None:
        harmonics = 4 if harmonics is None else int(harmonics)
        run["basis"] = {"kind": "trigonometric", "harmonics": harmonics}
    if seed is None:
        run["lambda0"] = initial_coefficients(case, T, harmonics)
    run["steps"] = int(steps)
    run["world"] = {
        "obstacles": [{"kind": "polygon", "vertices": p.tolist()} for p in case.polygons()]
    }
    task = {
        "kind": "plan",
        "goal": [case.goal[0], case.goal[1], goal_yaw],
        "inverse": "dc",
        "mode": "adaptive",
        "tolerance": 1.0e-4,
        "max_iterations": 500,
        "constraints": constraints,
    }
    if seed is not None:
        task["seed"] = seed
    run["task"] = task
    run["output"] = {"animation": True, "plots": True}
    return run


# -- a small YAML writer (block mappings, flow lists; numbers round-trip) -----------------------
def _scalar(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int | np.integer):
        return str(int(x))
    if isinstance(x, float | np.floating):
        text = repr(float(x))
        if "e" in text and "." not in text:  # YAML 1.1 reads 1e-05 as a string
            text = text.replace("e", ".0e")
        return text
    return '"' + str(x).replace("\\", "\\\\").replace('"', '\\"') + '"'


def _flow(value) -> str:
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    return _scalar(value)


def _block(mapping: dict, indent: int, out: list[str]) -> None:
    pad = " " * indent
    for key, value in mapping.items():
        if isinstance(value, dict):
            out.append(f"{pad}{key}:")
            _block(value, indent + 2, out)
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            out.append(f"{pad}{key}:")
            out.extend(f"{pad}  - {_flow(v)}" for v in value)
        else:
            out.append(f"{pad}{key}: {_flow(value)}")


def yaml_text(run: dict, comment: str = "") -> str:
    """``run`` as YAML text, ``comment`` lines first."""
    out = [f"# {line}" if line else "#" for line in comment.splitlines()]
    _block(run, 0, out)
    return "\n".join(out) + "\n"


# -- the summary ---------------------------------------------------------------------------------
def is_axis_aligned_rectangle(vertices, tol: float = 1e-9) -> bool:
    """Four distinct corners whose every edge is parallel to ``x`` or ``y``."""
    v = distinct_vertices(vertices)
    if len(v) != 4:
        return False
    edges = np.roll(v, -1, axis=0) - v
    scale = max(1.0, float(np.abs(edges).max()))
    return bool(np.all(np.abs(edges).min(axis=1) <= tol * scale))


def summary_rows(folder=CASES) -> list[dict]:
    """One row per case file ``Case1.csv`` ... in ``folder``, in case order."""
    paths = sorted(Path(folder).glob("Case*.csv"), key=lambda p: int(p.stem[4:]))
    rows = []
    for path in paths:
        case = load_case(path)
        counts = [len(v) for v in case.obstacles]
        rows.append(
            dict(
                case=case.name,
                obstacles=len(counts),
                vertices_min=min(counts, default=0),
                vertices_max=max(counts, default=0),
                not_axis_aligned=sum(not is_axis_aligned_rectangle(v) for v in case.obstacles),
                distance=case.distance(),
                magnitude=case.magnitude(),
            )
        )
    return rows


def print_summary(rows, file=None) -> None:
    """The table of :func:`summary_rows` and a line of totals, on ``file`` (standard output)."""
    file = sys.stdout if file is None else file
    head = ("case", "obst.", "vertices", "not a.a.", "dist. [m]", "|coord| [m]")
    print("{:7} {:>5} {:>8} {:>8} {:>10} {:>12}".format(*head), file=file)
    for r in rows:
        verts = f"{r['vertices_min']}-{r['vertices_max']}"
        print(
            f"{r['case']:7} {r['obstacles']:5d} {verts:>8} {r['not_axis_aligned']:8d} "
            f"{r['distance']:10.3f} {r['magnitude']:12.4g}",
            file=file,
        )
    total = sum(r["obstacles"] for r in rows)
    odd = sum(r["not_axis_aligned"] for r in rows)
    most = max((r["vertices_max"] for r in rows), default=0)
    print(
        f"{len(rows)} cases, {total} obstacles, {odd} not axis-aligned rectangles, "
        f"up to {most} vertices",
        file=file,
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case", nargs="?", help="a TPCAP case file (CaseN.csv)")
    ap.add_argument("--out", help="write the nhplan run file here")
    ap.add_argument("--urdf", default=str(CAR_URDF), help="the car's URDF (default: %(default)s)")
    ap.add_argument("--horizon", type=float, help="T [s] (default: 2 x distance / 2.5 m/s, >= 20)")
    ap.add_argument("--harmonics", type=int, default=4)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--summary", action="store_true", help="print a table of the 20 cases")
    args = ap.parse_args(argv)
    if args.summary:
        print_summary(summary_rows())
        return 0
    if args.case is None or args.out is None:
        ap.error("give a case file and --out (or --summary)")
    try:
        case = load_case(args.case)
    except (OSError, ValueError) as exc:
        print(f"tpcap.py: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    urdf = os.path.relpath(Path(args.urdf).resolve(), out.resolve().parent)
    run = run_yaml(case, urdf, args.horizon, args.harmonics, args.steps)
    comment = (
        f"TPCAP {case.name} (from {Path(args.case).name}; the cases' source: "
        "tests/data/tpcap/SOURCE.md),\nwritten by scripts/tpcap.py: the competition's car from "
        "the start to the goal pose of the rear axle."
    )
    out.write_text(yaml_text(run, comment), encoding="utf-8")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
