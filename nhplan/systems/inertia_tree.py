r"""``F(q) = V(q)^T M(q_{pin}) V(q)`` compiled, for kinds whose mass matrix changes with ``q``
(the car: the steered wheels; the mobile manipulator: the arm's posture).

Written as the kinetic energy of the bodies rather than through ``M``:
:math:`F = \sum_b v_b^T I_b v_b`, with :math:`v_b` ``(6, m)`` the spatial velocity of body ``b``
in its own frame per unit control and :math:`I_b` its spatial inertia (Pinocchio's ``[linear;
angular]`` ordering), propagated down the tree as Pinocchio does,
:math:`v_b = {}^bX_{\lambda(b)} v_{\lambda(b)} + S_b V_{b,:}` -- the same sum ``crba`` forms
(``u^T F u = u^T V^T M V u = \sum_b v_b^T I_b v_b`` for every ``u``), only over fewer bodies:

* the root is a planar joint whose pose does not enter ``M`` (Pinocchio's body-frame
  velocities): its body velocity is read from ``V``'s first three rows, its pose is not used;
* every joint that the system never moves (held at neutral or at ``fixed``) and that has no
  velocity (a zero row of ``V`` at every ``q``) is welded to its parent at load, its
  inertia merged into the parent's (TIAGo: head and wrist; 13 bodies become 8).

The moving joints' values and ``V(q)`` come from the kind through a small compiled map
(:mod:`nhplan.systems.kernels.maps`; :data:`~nhplan.systems.kernels.MAP_CHAIN`: joint ``i``
is ``q[3 + i]``, ``V`` constant; :data:`~nhplan.systems.kernels.MAP_CAR`: the Ackermann angles
and ``V(delta)`` of :class:`~nhplan.systems.car.Car`). :func:`build_tree` refuses (returns
None) a joint it does not know (only 1-DoF revolute/prismatic joints and a planar root), and
the kind's :meth:`~nhplan.systems.System.numba_tree_metric` checks the compiled ``F`` against
the NumPy one (``V^T M V`` with Pinocchio's ``crba``) at seeded states before using it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from . import kernels

#: relative agreement required between the compiled F and System.F at the check states
CHECK_RTOL = 1e-12
_CHECK_SAMPLES, _CHECK_SEED = 6, 7

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _joint_axis(jmodel) -> tuple[int, np.ndarray] | None:
    """``(type, unit axis)``: 1 revolute, 2 prismatic, for the 1-DoF joints nhplan reads."""
    name = jmodel.shortname()
    for prefix, kind in (("JointModelRUB", 1), ("JointModelR", 1), ("JointModelP", 2)):
        tail = name[len(prefix) :]
        if name.startswith(prefix) and tail in _AXES:
            return kind, np.array(_AXES[tail])
    unaligned = {
        "JointModelRevoluteUnaligned": 1,
        "JointModelRevoluteUnboundedUnaligned": 1,
        "JointModelPrismaticUnaligned": 2,
    }
    if name in unaligned:
        # not every unaligned joint exposes its axis to Python (RevoluteUnboundedUnaligned):
        # then no compiled tree, the crba path
        axis = getattr(jmodel.extract(), "axis", None)
        if axis is None:
            return None
        axis = np.asarray(axis, dtype=float)
        return unaligned[name], axis / np.linalg.norm(axis)
    return None


@dataclass(frozen=True)
class InertiaTree:
    """The reduced body tree, as the arrays :func:`nhplan.systems.kernels.tree_metric` reads."""

    parent: np.ndarray  # (B,) int64, -1 for the root body
    P_R: np.ndarray  # (B, 3, 3) constant placement of the joint in its parent body (rotation)
    P_p: np.ndarray  # (B, 3) and translation
    jtype: np.ndarray  # (B,) int64: 1 revolute, 2 prismatic, -1/-2 the same held still, 0 root
    axis: np.ndarray  # (B, 3) joint axis in the joint frame
    qsrc: np.ndarray  # (B,) int64: index of the joint's value in the map's output, or -1
    vrow: np.ndarray  # (B,) int64: the joint's row of V (Pinocchio's idx_v), or -1
    ncol: np.ndarray  # (B,) int64: the body moves with the controls 0 .. ncol - 1 only
    inertia: np.ndarray  # (B, 6, 6) spatial inertia of each (merged) body in its frame
    joint_names: tuple[str, ...]

    def arrays(self) -> tuple:
        return (
            self.parent, self.P_R, self.P_p, self.jtype, self.axis, self.qsrc, self.vrow,
            self.ncol, self.inertia,
        )  # fmt: skip


def build_tree(
    robot, q_template, moving: dict[int, int], velocity_rows, columns
) -> InertiaTree | None:
    """The reduced tree of ``robot`` at the configuration ``q_template``.

    Args:
        robot: the :class:`~nhplan.robot.Robot` (planar root).
        q_template: Pinocchio configuration holding every joint that does not move.
        moving: Pinocchio joint index -> index of its value in the kind's map output.
        velocity_rows: Pinocchio velocity indices whose row of ``V(q)`` may be nonzero.
        columns: ``(nv, m)`` bools, True where ``V(q)`` may be nonzero.

    Returns:
        The tree, or None when the model has a joint this module does not handle.
    """
    model = robot.model
    if (
        robot.root != "planar"
        or model.njoints < 2
        or model.joints[1].shortname() != ("JointModelPlanar")
    ):
        return None
    if not model.jointPlacements[1].isIdentity():
        return None
    data = model.createData()
    pin.forwardKinematics(model, data, np.asarray(q_template, dtype=float))
    rows = {int(r) for r in velocity_rows}
    kept = {1}
    for j in range(2, model.njoints):
        if j in moving or set(range(model.idx_vs[j], model.idx_vs[j] + model.nvs[j])) & rows:
            kept.add(j)
    body = {j: pin.Inertia(model.inertias[j]) for j in range(1, model.njoints)}
    parent = {j: int(model.parents[j]) for j in range(1, model.njoints)}
    # constant placement before the joint motion (moving joints) or including it (the others)
    place = {
        j: pin.SE3(model.jointPlacements[j]) if j in moving else pin.SE3(data.liMi[j])
        for j in range(1, model.njoints)
    }
    for j in range(model.njoints - 1, 1, -1):
        if j in kept:
            continue
        p = parent[j]
        body[p] = body[p] + data.liMi[j].act(body[j])
        for c in kept:
            if parent[c] == j:
                parent[c] = p
                place[c] = data.liMi[j] * place[c]
    order = sorted(kept)
    index = {j: b for b, j in enumerate(order)}
    B = len(order)
    out = dict(
        parent=np.full(B, -1, dtype=np.int64),
        P_R=np.zeros((B, 3, 3)),
        P_p=np.zeros((B, 3)),
        jtype=np.zeros(B, dtype=np.int64),
        axis=np.zeros((B, 3)),
        qsrc=np.full(B, -1, dtype=np.int64),
        vrow=np.full(B, -1, dtype=np.int64),
        ncol=np.zeros(B, dtype=np.int64),
        inertia=np.zeros((B, 6, 6)),
    )
    columns = np.asarray(columns, dtype=bool)
    active = np.zeros((B, columns.shape[1]), dtype=bool)  # controls moving each body
    for b, j in enumerate(order):
        out["inertia"][b] = body[j].matrix()
        if j == 1:
            out["P_R"][b] = np.eye(3)
            active[b] = columns[0:3].any(axis=0)
            out["ncol"][b] = _leading(active[b])
            continue
        if model.nvs[j] != 1:
            return None
        kind_axis = _joint_axis(model.joints[j])
        if kind_axis is None:
            return None
        kind, axis = kind_axis
        out["parent"][b] = index[parent[j]]
        out["P_R"][b] = place[j].rotation
        out["P_p"][b] = place[j].translation
        out["axis"][b] = axis
        out["vrow"][b] = model.idx_vs[j]
        active[b] = active[index[parent[j]]] | columns[model.idx_vs[j]]
        out["ncol"][b] = _leading(active[b])
        # a joint's velocity column is its axis: (axis, 0) prismatic, (0, axis) revolute
        out["jtype"][b] = kind if j in moving else 0
        if j in moving:
            out["qsrc"][b] = moving[j]
        else:
            out["jtype"][b] = -kind  # constant configuration, velocity along the axis
    return InertiaTree(joint_names=tuple(model.names[j] for j in order), **out)


def _leading(active: np.ndarray) -> int:
    nz = np.flatnonzero(active)
    return int(nz[-1]) + 1 if nz.size else 0


class TreeMetric:
    """``R`` on the grid nodes through :func:`nhplan.systems.kernels.tree_metric` (``M``
    changes with ``q``: give the ``tree``) or :func:`nhplan.systems.kernels.map_metric`
    (``M`` constant, ``V`` not: give ``M_const`` and the number ``n_moving`` of joint values
    the map writes)."""

    def __init__(self, map_kind, map_prm, V_const, tree=None, M_const=None, n_moving=0):
        self.map_kind = int(map_kind)
        self.map_prm = np.ascontiguousarray(map_prm, dtype=float)
        self.V_const = np.ascontiguousarray(V_const, dtype=float)
        self.tree = tree
        if tree is None:
            self._arrays = (int(n_moving), np.ascontiguousarray(M_const, dtype=float))
            self._F, self._metric = kernels.map_F_at, kernels.map_metric
        else:
            self._arrays = tree.arrays()
            self._F, self._metric = kernels.tree_F_at, kernels.tree_metric

    def F(self, q: np.ndarray) -> np.ndarray:
        """``F(q)`` by the compiled kernel (the check against the NumPy form uses this)."""
        return self._F(
            self.map_kind, self.map_prm, self.V_const, *self._arrays,
            np.ascontiguousarray(q, dtype=float),
        )  # fmt: skip

    def metric(self, Q, weights, p_nodes, m: int) -> np.ndarray:
        return self._metric(
            self.map_kind, self.map_prm, self.V_const, *self._arrays,
            np.ascontiguousarray(Q), np.ascontiguousarray(weights),
            np.ascontiguousarray(p_nodes), int(m),
        )  # fmt: skip

    def agrees_with(self, system, rtol: float = CHECK_RTOL) -> bool:
        """The compiled ``F`` equals ``system.F`` (Pinocchio's crba) at seeded states."""
        rng = np.random.default_rng(_CHECK_SEED)
        lo, hi = system.state_limits()
        for _ in range(_CHECK_SAMPLES):
            q = rng.uniform(-1.0, 1.0, system.n)
            q = np.clip(q, np.where(np.isfinite(lo), lo, -1.0), np.where(np.isfinite(hi), hi, 1.0))
            ref = np.asarray(system.F(q), dtype=float)
            got = self.F(q)
            if not np.abs(got - ref).max() <= rtol * max(1.0, float(np.abs(ref).max())):
                return False
        return True
