"""What the constraint layer derived from a URDF, for ``nhplan inspect`` (text or JSON)."""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import InputError
from .base import System


def _q0(system: System, q0) -> np.ndarray:
    if q0 is None:
        return np.zeros(system.n)
    q = np.asarray(q0, dtype=float).reshape(-1)
    if q.shape != (system.n,):
        raise InputError(f"q0: expected {system.n} numbers ({', '.join(system.state_names)}); "
                         f"found {q.size}")  # fmt: skip
    if not np.all(np.isfinite(q)):
        raise InputError(f"q0: expected finite numbers; found {q.tolist()}")
    return q


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value) + 0.0  # -0.0 + 0.0 is 0.0: a user reads "0", never "-0"
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    return value


def _outline(pieces) -> list[np.ndarray]:
    """Outlines ``(k, 2)`` of the union of the pieces (shapely, where installed), else the
    pieces themselves."""
    try:
        from shapely.geometry import Polygon as ShapelyPolygon
        from shapely.ops import unary_union
    except ImportError:  # not a dependency of nhplan: list the pieces
        return [np.round(p, 9) for p in pieces]
    union = unary_union([ShapelyPolygon(p) for p in pieces])
    parts = getattr(union, "geoms", [union])
    return [np.round(np.asarray(g.simplify(0.0).exterior.coords)[:-1], 9) for g in parts]


def _footprint(system: System) -> dict | None:
    """The ``robot.footprint: auto`` of a wheeled system (base frame): its convex pieces, their
    extent, the outline of their union and the notes; ``{"error": ...}`` where the URDF gives
    none; None for a system without a planar base."""
    if getattr(system, "base", None) is None:
        return None
    from ..constraints.footprint import footprint_polygons
    from ..exceptions import GeometryError

    try:
        pieces, notes = footprint_polygons(system)
    except GeometryError as exc:
        return {"error": str(exc)}
    outline = _outline(pieces)
    allp = np.vstack(pieces)
    return {
        "pieces": [np.round(p, 9) for p in pieces],
        "extent": {
            "x": [allp[:, 0].min(), allp[:, 0].max()],
            "y": [allp[:, 1].min(), allp[:, 1].max()],
        },  # fmt: skip
        "outline": outline,
        "notes": list(notes),
    }


def _footprint_lines(fp: dict | None) -> list[str]:
    if fp is None:
        return []
    if "error" in fp:
        return [f"  footprint (auto): none: {fp['error']}"]

    def num(v):
        return f"{round(v, 6) + 0.0:.6g}"

    (x0, x1), (y0, y1) = fp["extent"]["x"], fp["extent"]["y"]
    lines = [
        f"  footprint (auto, base frame): {len(fp['pieces'])} convex pieces, "
        f"x from {num(x0)} to {num(x1)} m, y from {num(y0)} to {num(y1)} m"
    ]
    for i, ring in enumerate(fp["outline"]):
        pts = ", ".join(f"({round(x, 4) + 0.0:g}, {round(y, 4) + 0.0:g})" for x, y in ring)
        lines.append(f"    outline {i} ({len(ring)} vertices) [m]: {pts}")
    lines += [f"    note: {n}" for n in fp["notes"]]
    return lines


def inspect_json(system: System, q0=None) -> dict:
    """The system's :meth:`describe` at ``q0`` (default zeros) as JSON-safe data.

    Adds ``F_eigenvalues`` and ``F_condition`` (of ``F(q0)``) and ``AG_max`` (the largest
    entry of ``|A(q0) G(q0)|``, zero up to rounding).
    """
    q = _q0(system, q0)
    info = system.describe(q)
    F = system.F(q)
    eig = np.linalg.eigvalsh(F)
    info["F_eigenvalues"] = eig
    info["F_condition"] = float(eig[-1] / eig[0]) if eig[0] > 0 else math.inf
    A = system.constraint_matrix(q)
    info["A"] = A
    info["AG_max"] = float(np.abs(A @ system.G(q)).max()) if A.size else 0.0
    footprint = _footprint(system)
    if footprint is not None:
        info["footprint"] = footprint
    return _jsonable(info)


def _fmt_matrix(a, indent: str = "    ") -> str:
    a = np.atleast_2d(np.asarray(a, dtype=float))
    if a.size == 0:
        return f"{indent}(none)"
    rows = ["  ".join(f"{x + 0.0: .6g}".rjust(12) for x in row) for row in a]
    return "\n".join(indent + r for r in rows)


def inspect_text(system: System, q0=None) -> str:
    """A plain-text report of :func:`inspect_json`."""
    info = inspect_json(system, q0)
    lines = [
        f"system: {info['kind']}   ({info['urdf']})",
        f"  n = {info['n']} states: {', '.join(info['states'])}",
        f"  m = {info['m']} controls: {', '.join(info['controls'])}",
        f"  r = {info['r']} outputs: {', '.join(info['outputs'])}",
    ]
    for w in info.get("wheels", []):
        lines.append(
            f"  wheel {w['side']}: joint {w['joint']}, radius {w['radius']:.6g} m, "
            f"centre (x, y) = ({w['centre_in_base'][0]:.6g}, {w['centre_in_base'][1]:.6g}) m"
        )
    for w in info.get("rear_wheels", []):
        lines.append(f"  rear wheel {w['side']}: joint {w['joint']}, radius {w['radius']:.6g} m")
    for w in info.get("steered_wheels", []):
        lines.append(
            f"  steered wheel: steering {w['steering_joint']}, wheel {w['wheel_joint']}, "
            f"radius {w['radius']:.6g} m, lateral offset {w['lateral_offset']:.6g} m"
        )
    for key, unit in (("radius", "m"), ("track", "m"), ("wheelbase", "m"), ("mass", "kg")):
        if key in info:
            lines.append(f"  {key}: {info[key]:.6g} {unit}")
    if "inertia_about_centre" in info:
        lines.append("  inertia about the centre [kg m^2]:")
        lines.append(_fmt_matrix(info["inertia_about_centre"]))
    if info.get("skid_steer"):
        lines.append("  skid steer: the wheels on each side turn together (all in F)")
    for key in ("frame", "joints", "planar", "root_link", "mass_matrix_constant"):
        if key in info:
            value = ", ".join(info[key]) if isinstance(info[key], list) else info[key]
            lines.append(f"  {key.replace('_', ' ')}: {value}")
    lines += _footprint_lines(info.get("footprint"))
    lines.append(f"  at q0 = {info['q0']}:")
    if "y0" in info:
        lines.append(f"  y0 = k(q0) = {[round(v, 9) + 0.0 for v in info['y0']]}")
    lines.append("  G(q0) =")
    lines.append(_fmt_matrix(info["G"]))
    lines.append("  A(q0) =")
    lines.append(_fmt_matrix(info["A"]))
    lines.append(f"  max |A G| = {info['AG_max']:.3g}")
    lines.append("  F(q0) = G^T M G  (from Pinocchio) =")
    lines.append(_fmt_matrix(info["F"]))
    cond = info["F_condition"]
    cond_txt = "singular" if cond is None else f"condition {cond:.3g}"
    eig_txt = ", ".join(f"{e:.6g}" for e in info["F_eigenvalues"])
    lines.append(f"  eigenvalues of F: {eig_txt}   ({cond_txt})")
    return "\n".join(lines) + "\n"
