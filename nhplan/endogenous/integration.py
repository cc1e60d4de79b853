r"""How far the RK4 grid is from the motion it stands for: the integration-error estimate of a
plan, and the verdict that includes it (docs/trust.md).

The walk converges on *its* grid: :math:`K_N(\lambda)`, the endpoint of ``N`` RK4 steps, is
within the tolerance. A coarse grid can have solutions of its own that use enormous controls
(a turn of radians per step), whose exact motion ends metres away. :func:`verify` rolls the
final ``lambda`` out once more on a grid ``c`` times finer (``c >= 2``, no Jacobian) and
takes Richardson's estimate of the coarse endpoint's error (RK4 is of order 4):

.. math:: E = \frac{c^4}{c^4 - 1}\,\|K_N - K_{cN}\|   \qquad (c = 2:\ \tfrac{16}{15}),

and the node shift: the largest displacement, between the two grids at the coarse nodes, of
the base's reference point (a wheeled base, the ball) or of the output (an arm). A plan is
*trusted* when ``error + E <= tol``; with constraints, also when

* the limits hold on every stage point of the finer grid (to :data:`LIMIT_TOL`: a plan timed to
  reach a cap on the walk's samples may pass it by a little between them);
* the clearance holds on the finer grid's nodes: exactly where it can be below the margin,
  elsewhere by the bound of the nearest coarse node's clearance less the footprint's travel
  from it (:func:`_fine_clearance`);
* the certified clearance of the coarse grid, less how far any footprint point moved between
  the grids (the node shift plus the footprint's reach times the heading's shift), keeps each
  obstacle constraint's clearance.

The finer grid is also the dense check's: ``c`` is raised (in powers of two, up to
:data:`MAX_FACTOR` and :data:`MAX_FINE_STEPS`) until no point of the footprint moves more than
``min(0.01 m, clearance / 2)`` (:data:`TRAVEL`) from one node to the next on the steps that can
come within :data:`NEAR` of an obstacle constraint's clearance; on the others the clearance is
bounded from their nodes.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .endpoint import EndogenousSpace, Evaluation, _stages

#: the largest travel [m] of a footprint point between two samples of the dense check
#: (also at most half the clearance)
TRAVEL = 0.01
#: the finest verification grid, in multiples of the walk's grid, and in steps (beyond them
#: the spacing above is not reached and the plan is not trusted with obstacles)
MAX_FACTOR = 256
MAX_FINE_STEPS = 1 << 17
#: tolerance of the constraint checks [m or rad] (that of the dense check)
CHECK_TOL = 1e-6
#: the limits on the finer grid's stage points [rad, m/s, rad/s]: what a plan timed to reach a
#: cap on the walk's samples may exceed it by between them (a steering rate on its cap of
#: 2 rad/s: 9e-5 rad/s)
LIMIT_TOL = 1e-4


@dataclass(frozen=True)
class IntegrationEstimate:
    """The integration error of a plan's grid (``result.json`` ``integration``).

    Attributes:
        steps: the RK4 steps ``N`` of the grid the result was computed on.
        error_estimate: ``E``, Richardson's estimate of ``||K_N - K_exact||`` [units of y].
        node_shift_m: the largest displacement of the base's reference point (or of the
            output, for an arm) between the grid and the finer one, at the grid's nodes [m].
        factor: the finer grid's steps over ``N`` (2, or more for the dense check's spacing).
        footprint_shift_m: the largest displacement of any footprint point between the two
            grids (the node shift plus the footprint's reach times the heading's shift) [m];
            equal to ``node_shift_m`` without obstacles.
    """

    steps: int
    error_estimate: float
    node_shift_m: float
    factor: int = 2
    footprint_shift_m: float = 0.0

    def block(self) -> dict:
        """The ``integration`` block of ``result.json`` (finite numbers; None otherwise)."""

        def num(x):
            x = float(x)
            return x if math.isfinite(x) else None

        return {
            "steps": int(self.steps),
            "error_estimate": num(self.error_estimate),
            "node_shift_m": num(self.node_shift_m),
        }


@dataclass(frozen=True)
class Verdict:
    """What :func:`verify` found.

    Attributes:
        estimate: the :class:`IntegrationEstimate`.
        error_ok: ``error + E <= tol``.
        constraints_ok: every constraint holds on the finer grid and the coarse clearance less
            the footprint shift keeps the margin (True without constraints).
        why: the constraint failure in words, or ``""`` (a spacing the finest grid does not
            reach is one).
    """

    estimate: IntegrationEstimate
    error_ok: bool
    constraints_ok: bool = True
    why: str = ""

    @property
    def trusted(self) -> bool:
        return self.error_ok and self.constraints_ok


def finer_space(space: EndogenousSpace, factor: int) -> EndogenousSpace:
    """The same space on ``factor`` times as many RK4 steps (same backend kind)."""
    return EndogenousSpace(space.system, space.q0, space.horizon, space.basis,
                           steps=space.steps * int(factor))  # fmt: skip


def _has_heading(system) -> bool:
    return getattr(system, "kind", "") in ("differential_drive", "car", "mobile_manipulator")


def _has_base(system) -> bool:
    return _has_heading(system) or getattr(system, "kind", "") == "rolling_ball"


def _worlds(constraints):
    from ..constraints.clearance import Clearance
    from ..constraints.obstacles import Obstacles

    return [c for c in constraints or () if isinstance(c, (Clearance, Obstacles)) and c.obstacles]


def _reach(worlds) -> float:
    """The largest distance from the base origin of a footprint point the distances use."""
    from ..constraints.certify import footprint_lever

    return max((footprint_lever(c) for c in worlds), default=0.0)


def _spacing(constraints) -> float:
    """The dense check's largest footprint travel between samples [m]."""
    worlds = _worlds(constraints)
    clear = [float(c.clearance) for c in worlds if float(c.clearance) > 0.0]
    return min([TRAVEL] + [0.5 * c for c in clear])


def _moves(a: np.ndarray, b: np.ndarray, lever: float) -> np.ndarray:
    """How far a footprint point ``lever`` from the base origin can be apart between the poses
    ``a`` and ``b`` (rows ``(x, y, theta, ...)``): the origin's distance plus the lever times
    the heading's difference."""
    moved = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1])
    return moved + lever * np.abs(a[:, 2] - b[:, 2]) if lever else moved


def _step_travel(system, q: np.ndarray, reach: float) -> np.ndarray:
    """The travel bound ``(N,)`` of a footprint point over each step of the nodes ``q``."""
    if not _has_base(system) or len(q) < 2:
        return np.zeros(max(len(q) - 1, 0))
    return _moves(q[1:], q[:-1], reach if _has_heading(system) else 0.0)


#: a step whose clearance can come within this of an obstacle constraint's [m] is sampled at
#: the dense check's spacing; farther steps are bounded by their nodes' clearance
NEAR = 0.01


def node_clearances(worlds, q: np.ndarray) -> list:
    """The least footprint-obstacle distance at each node of ``q``, per world constraint."""
    from ..constraints.certify import point_clearance

    return [point_clearance(con, q) for con in worlds]


def _near_steps(worlds, q: np.ndarray, travel: np.ndarray, clear=None) -> np.ndarray:
    """The steps of the nodes ``q`` whose footprint can come within :data:`NEAR` of a world
    constraint's clearance (by the clearance at the nearer end less 1.5 times the step's
    travel: a step's path is longer than its chord); ``clear``: the
    :func:`node_clearances`, when computed."""
    clear = node_clearances(worlds, q) if clear is None else clear
    near = np.zeros(len(travel), dtype=bool)
    for con, d in zip(worlds, clear, strict=True):
        low = np.maximum(d[:-1], d[1:]) - 1.5 * travel
        near |= low < float(con.clearance) + NEAR
    return near


def _factor(system, q, constraints, clear=None) -> tuple[int, bool]:
    """The finer grid's factor (a power of two >= 2) for the dense check's spacing on the steps
    near an obstacle, and whether the spacing is reached within :data:`MAX_FACTOR` and
    :data:`MAX_FINE_STEPS`."""
    worlds = _worlds(constraints)
    if not worlds:
        return 2, True
    travel = _step_travel(system, q, _reach(worlds))
    if not np.all(np.isfinite(travel)):
        return 2, False
    near = _near_steps(worlds, q, travel, clear)
    if not np.any(near):
        return 2, True
    # 1.5: a step's path is longer than its chord (a turn within the step)
    need = 1.5 * float(np.max(travel[near])) / _spacing(constraints)
    c = 2
    while c < need and c < MAX_FACTOR and 2 * c * len(travel) <= MAX_FINE_STEPS:
        c *= 2
    return c, c >= need


def _output_shift(system, qa: np.ndarray, qb: np.ndarray) -> float:
    """The largest distance between the outputs ``k`` at matching nodes."""
    out = 0.0
    for a, b in zip(qa, qb, strict=True):
        out = max(out, float(np.linalg.norm(np.asarray(system.k(a)) - np.asarray(system.k(b)))))
    return out


def _fine_evaluation(fine: EndogenousSpace, lam: np.ndarray, stages: bool) -> Evaluation:
    """The rollout of ``lam`` on the finer grid (no Jacobian); with ``stages``, the RK4 stage
    arrays the dense check reads (no augmented state: it is not walked on)."""
    m = fine.m
    u_nodes = fine.basis.controls(fine._p_nodes, lam, m)
    u_mid = fine.basis.controls(fine._p_mid, lam, m)
    ro = fine.backend.rollout(fine.q0, fine.grid, u_nodes, u_mid, False, False, stages=stages)
    y = np.asarray(fine.system.k(ro.Q[-1]), dtype=float)
    extra = {}
    if stages:
        extra = {"Q_stage": ro.Q_stage, "U_stage": _stages(u_nodes, u_mid)}
    return Evaluation(lam=lam, y=y, J=None, R=None, q=ro.Q, u=u_nodes, **extra)


def _with_rates(fine: EndogenousSpace, ev: Evaluation) -> Evaluation:
    """``ev`` with the stage controls' rates ``u'`` (for a constraint on them)."""
    pd_nodes, pd_mid = fine._rate_basis()
    m = fine.m
    ud = _stages(fine.basis.controls(pd_nodes, ev.lam, m), fine.basis.controls(pd_mid, ev.lam, m))
    return dataclasses.replace(ev, Ud_stage=ud)


def estimate(space: EndogenousSpace, lam, y=None, q=None, constraints=None):
    """``(IntegrationEstimate, finer evaluation, finer space)`` of ``lam`` on ``space``: the
    rollout on twice the steps (with the RK4 stage arrays the dense check of the limits reads
    when there are ``constraints``); ``y`` and ``q`` the coarse endpoint and nodes when
    already computed (:func:`verify` sets ``factor`` to that of the clearance's grid,
    :func:`clearance_grid`)."""
    lam = np.asarray(lam, dtype=float)
    if y is None or q is None:
        ev = space.evaluate(lam, jacobian=False)
        y, q = ev.y, ev.q
    c = 2
    with np.errstate(all="ignore"):
        fine = finer_space(space, c)
        fev = _fine_evaluation(fine, lam, stages=bool(constraints))
        E = float(np.linalg.norm(np.asarray(y) - fev.y)) * c**4 / (c**4 - 1.0)
        qf = fev.q[::c]
        system = space.system
        if _has_base(system):
            shift = float(np.max(_moves(q, qf, 0.0)))
        else:
            shift = _output_shift(system, q, qf)
        foot = shift
        worlds = _worlds(constraints)
        if worlds and _has_heading(system):
            foot = float(np.max(_moves(q, qf, _reach(worlds))))
    if not math.isfinite(E):
        E, shift, foot = math.inf, math.inf, math.inf
    est = IntegrationEstimate(space.steps, E, shift, c, foot)
    return est, fev, fine


def clearance_grid(space: EndogenousSpace, lam, q, constraints, twice=None, clear=None):
    """``(factor, spacing reached, nodes)``: the grid ``factor`` times as fine as ``space``'s
    on which no footprint point moves more than the dense check's spacing between nodes on
    the steps near an obstacle (:func:`_factor`), and its nodes (``twice``: the nodes of the
    doubled grid, already rolled out, used when the factor is 2)."""
    c, spaced = _factor(space.system, q, constraints, clear)
    if c == 2 and twice is not None:
        return c, spaced, twice
    with np.errstate(all="ignore"):
        fev = _fine_evaluation(finer_space(space, c), np.asarray(lam, dtype=float), False)
    return c, spaced, fev.q


def _fine_clearance(con, q, fq, c: int, lever: float, coarse: np.ndarray) -> float:
    """The least clearance [m] of the finer grid's nodes ``fq`` (``c`` per step of the
    coarse nodes ``q``, whose clearances are ``coarse``), exact where it can be below the
    constraint's clearance: elsewhere the lower bound from the nearest coarse node's clearance
    less the footprint's travel from it (the two grids' shift at that node, then along the
    finer nodes) is above it."""
    from ..constraints.certify import point_clearance

    n = len(q) - 1
    shift = _moves(q, fq[::c], lever)
    step = _moves(fq[1:], fq[:-1], lever).reshape(n, c)
    ahead = np.concatenate([np.zeros((n, 1)), np.cumsum(step, axis=1)[:, :-1]], axis=1)
    behind = np.cumsum(step[:, ::-1], axis=1)[:, ::-1]
    low = np.maximum(coarse[:-1, None] - shift[:-1, None] - ahead,
                     coarse[1:, None] - shift[1:, None] - behind)  # fmt: skip
    low = np.append(low.reshape(-1), coarse[-1] - shift[-1])  # (n c + 1,), the fine nodes
    near = low < float(con.clearance) + CHECK_TOL + 1e-3
    best = float(np.min(low))
    if np.any(near):
        best = min(float(np.min(point_clearance(con, fq[near]))),
                   float(np.min(low[~near])) if np.any(~near) else math.inf)  # fmt: skip
    return best


def verify(space: EndogenousSpace, lam, goal, tol: float, error: float, constraints=None,
           coarse_report=None, y=None, q=None) -> Verdict:  # fmt: skip
    """The verdict on the plan ``lam`` of ``space`` (module doc).

    Args:
        error: the plan's ``||K_N - y_d||``.
        constraints: the run's constraints (all of them: the walk's and the rescaling's).
        coarse_report: the coarse grid's dense check (its certified clearance), when done.
    """
    from ..constraints.certify import footprint_lever
    from .task import dense_check

    cons = [c for c in constraints or () if c.size]
    if y is None or q is None:
        ev = space.evaluate(np.asarray(lam, dtype=float), jacobian=False)
        y, q = ev.y, ev.q
    q = np.asarray(q, dtype=float)
    est, fev, fine = estimate(space, lam, y, q, cons)
    error_ok = bool(math.isfinite(est.error_estimate) and error + est.error_estimate <= tol)
    if not cons:
        return Verdict(est, error_ok)
    why = ""
    ok = True
    if not (fev.finite and math.isfinite(est.footprint_shift_m)):
        return Verdict(est, error_ok, False, "the finer grid's rollout is not finite")
    worlds = _worlds(cons)
    spaced, grid_steps = True, fine.steps
    if worlds:  # the clearance's grid: as fine as its spacing needs near the obstacles
        clear = node_clearances(worlds, q)
        c, spaced, fq = clearance_grid(space, lam, q, cons, fev.q, clear)
        est = dataclasses.replace(est, factor=c)
        grid_steps = space.steps * c
        if not np.all(np.isfinite(fq)):
            return Verdict(est, error_ok, False, "the finer grid's rollout is not finite")
    others = [c for c in cons if not any(c is w for w in worlds)]
    if others:  # the limits on every stage point of the finer grid
        if any(c.rate for c in others):
            fev = _with_rates(fine, fev)
        report = dense_check(others, fev)
        if not report.satisfied and report.max_limit_violation > LIMIT_TOL:
            ok = False
            what = ", ".join(report.violated) or "a limit"
            why = f"on {fine.steps} steps: {what}"
    for k, con in enumerate(worlds) if ok else ():  # the clearance on the finer grid's nodes
        lever = footprint_lever(con)
        least = _fine_clearance(con, q, fq, c, lever, clear[k])
        if least < float(con.clearance) - CHECK_TOL:
            ok = False
            why = (f"on {grid_steps} steps: least clearance {least:.4g} m, below "
                   f"{float(con.clearance):g} m")  # fmt: skip
    if ok and worlds and coarse_report is not None and coarse_report.min_clearance is not None:
        need = min(float(c.clearance) for c in worlds)
        margin = float(coarse_report.min_clearance) - est.footprint_shift_m
        if margin < need - CHECK_TOL:
            ok = False
            least = coarse_report.min_clearance
            why = (f"least clearance {least:.4g} m less the grids' footprint shift "
                   f"{est.footprint_shift_m:.3g} m is below {need:g} m")  # fmt: skip
    if ok and not spaced:
        ok = False
        why = (f"the motion moves more than {_spacing(cons):g} m between samples even on "
               f"{grid_steps} steps")  # fmt: skip
    return Verdict(est, error_ok, ok, why)
