r"""A plan's motion resampled at a fixed rate, with every moving URDF joint (docs/trajectories.md).

The samples lie at ``t_j = j / rate`` from 0 up to ``T``, and at ``T`` itself. At each one:

* the controls are exactly :math:`u(t_j) = P(t_j)\lambda` (the basis at the sample time);
* the state comes from the RK4 node :math:`q_k` at or before ``t_j`` by one RK4 step of
  length :math:`\tau = t_j - t_k` with the exact controls at its stages (the solver's own
  scheme, so a sample on a node is that node, and between nodes the error is RK4's local
  error, :math:`O(\tau^5)`);
* every moving 1-DoF joint's velocity is Pinocchio's :math:`v = V(q) u`; its position is the
  joint's value in Pinocchio's configuration when the state sets it (steering, arm), and the
  integral of its rate from 0 when the system holds it still there (the wheels' spin), by
  the same RK4 stages;
* the base's pose (for the path) and twist (for a velocity command), when the root moves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["Samples", "bare_name", "resample", "sample_times"]


@dataclass(frozen=True)
class Samples:
    """A motion at fixed sample times.

    Attributes:
        t: sample times [s], ``(K,)``, 0 to ``T`` inclusive.
        q: states ``(K, n)`` (world frame); u: controls ``(K, m)``.
        state_names, control_names: bare names (no unit) of the states and controls.
        joints: the moving 1-DoF URDF joints, in Pinocchio's order.
        position, velocity: ``(K, len(joints))`` [rad or m], [rad/s or m/s].
        pose: ``(K, 7)`` ``x, y, z, qx, qy, qz, qw`` of what the path follows (a planar base's
            ``(x, y, 0)`` and yaw, a free root's placement, a fixed arm's output frame).
        twist: ``(K, 6)`` linear then angular velocity, or None (a fixed root).
        twist_frame: the frame the twist is written in (``base_link``: a planar base, in its
            own heading frame; ``map``: a free root's world velocity).
    """

    t: np.ndarray
    q: np.ndarray
    u: np.ndarray
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    joints: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    pose: np.ndarray
    twist: np.ndarray | None
    twist_frame: str


def bare_name(label: str) -> str:
    """``"x [m]"`` -> ``"x"``: a name without its unit."""
    return label.split(" [", 1)[0].strip()


def sample_times(horizon: float, rate_hz: float) -> np.ndarray:
    """``j / rate`` for ``j = 0, 1, ...`` below ``T``, then ``T`` itself."""
    T = float(horizon)
    count = int(math.floor(T * rate_hz * (1.0 + 1e-12)))
    t = np.arange(count + 1, dtype=float) / float(rate_hz)
    t = t[t < T - 1e-9 * max(1.0, T)]
    return np.append(t, T)


def _moving_joints(system, Q: np.ndarray, U: np.ndarray):
    """The 1-DoF joints that move along states ``Q`` with controls ``U``: ``(indices,
    per-sample Pinocchio positions, velocities)``."""
    model = system.robot.model
    first = 1 if system.robot.root == "fixed" else 2
    qpin = np.array([system.pin_configuration(q) for q in Q])
    vpin = np.einsum("kvm,km->kv", np.asarray(system.pin_velocity_map_batch(Q)), U)
    out, pos, vel = [], [], []
    for j in range(first, model.njoints):
        if model.nvs[j] != 1:
            continue
        iq, iv = model.idx_qs[j], model.idx_vs[j]
        if model.nqs[j] == 2:  # continuous: (cos, sin)
            p = np.unwrap(np.arctan2(qpin[:, iq + 1], qpin[:, iq]))
        else:
            p = qpin[:, iq]
        if np.ptp(p) == 0.0 and not np.any(vpin[:, iv] != 0.0):
            continue
        out.append(j)
        pos.append(p)
        vel.append(vpin[:, iv])
    return out, pos, vel


def _rk4(system, lam_u, q: np.ndarray, t0: float, tau: float, rows: np.ndarray):
    """One RK4 step of length ``tau`` from ``q`` at ``t0``: ``(q_end, d_rows)``, ``d_rows`` the
    same step's increment of the integral of ``V(q)[rows] u``."""
    ts = np.array([t0, t0 + 0.5 * tau, t0 + tau])
    u0, um, u1 = lam_u(ts)
    k1 = system.G(q) @ u0
    q2 = q + 0.5 * tau * k1
    k2 = system.G(q2) @ um
    q3 = q + 0.5 * tau * k2
    k3 = system.G(q3) @ um
    q4 = q + tau * k3
    k4 = system.G(q4) @ u1
    q_end = q + tau / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    if rows.size == 0:
        return q_end, np.zeros(0)
    w = [np.asarray(system.pin_velocity_map(x), float)[rows] @ v
         for x, v in ((q, u0), (q2, um), (q3, um), (q4, u1))]  # fmt: skip
    return q_end, tau / 6.0 * (w[0] + 2.0 * w[1] + 2.0 * w[2] + w[3])


def _pose_and_twist(system, Q: np.ndarray, U: np.ndarray):
    """``(pose (K, 7), twist (K, 6) or None, twist frame)`` (:class:`Samples`)."""
    K = Q.shape[0]
    root = system.robot.root
    pose = np.zeros((K, 7))
    if root == "planar":
        th = Q[:, 2]
        pose[:, 0:2] = Q[:, 0:2]
        pose[:, 5], pose[:, 6] = np.sin(0.5 * th), np.cos(0.5 * th)
        qd = np.array([system.G(q) @ u for q, u in zip(Q, U, strict=True)])
        c, s = np.cos(th), np.sin(th)
        twist = np.zeros((K, 6))
        twist[:, 0] = c * qd[:, 0] + s * qd[:, 1]
        twist[:, 1] = -s * qd[:, 0] + c * qd[:, 1]
        twist[:, 5] = qd[:, 2]
        return pose, twist, "base_link"
    qpin = np.array([system.pin_configuration(q) for q in Q])
    if root == "free_flyer":
        pose[:] = qpin[:, 0:7]
        vpin = np.einsum("kvm,km->kv", np.asarray(system.pin_velocity_map_batch(Q)), U)
        twist = np.zeros((K, 6))
        for i in range(K):
            R = pin.Quaternion(qpin[i, 3:7]).toRotationMatrix()
            twist[i, 0:3] = R @ vpin[i, 0:3]
            twist[i, 3:6] = R @ vpin[i, 3:6]
        return pose, twist, "map"
    kind, index = system.display_frame()
    for i in range(K):
        M = system.robot.frame_placement(qpin[i], index) if kind == "frame" else None
        M = M if M is not None else pin.SE3.Identity()
        pose[i, 0:3] = M.translation
        pose[i, 3:7] = pin.Quaternion(M.rotation).coeffs()
    return pose, None, ""


def resample(system, basis, horizon: float, lam, traj, rate_hz: float, frame=None) -> Samples:
    """The motion of coefficients ``lam`` (nodes ``traj``) at ``rate_hz`` (module doc).

    Args:
        system: the planned system.
        basis: the control basis; ``horizon``: its ``T`` [s].
        lam: the coefficients ``(s,)``; traj: the solver's trajectory under them (its
            nodes ``t``, ``q``).
        rate_hz: the sample rate [Hz] > 0.
        frame: the :class:`~nhplan.tasks.frame.LocalFrame` the nodes are in (the samples are
            returned in the world frame); default the world's.
    """
    lam = np.asarray(lam, dtype=float)
    m = system.m

    def lam_u(ts):
        return basis.controls(basis.evaluate(np.asarray(ts, float), horizon), lam, m)

    t_nodes = np.asarray(traj.t, dtype=float)
    q_nodes = np.asarray(traj.q, dtype=float)
    t = sample_times(horizon, rate_hz)
    k_of, taus = _node_before(t_nodes, t)
    Q = np.empty((len(t), system.n))
    u = lam_u(t)
    for i, (k, tau) in enumerate(zip(k_of, taus, strict=True)):
        Q[i] = q_nodes[k] if tau == 0.0 else _rk4(system, lam_u, q_nodes[k], t_nodes[k], tau,
                                                  np.zeros(0, int))[0]  # fmt: skip
    joints, pos, vel = _moving_joints(system, Q, u)
    model = system.robot.model
    spin = [i for i, p in enumerate(pos) if np.ptp(p) == 0.0]  # held still: integrate
    if spin:
        _integrate_spin(system, lam_u, t_nodes, q_nodes, k_of, taus,
                        [model.idx_vs[joints[i]] for i in spin], pos, spin)  # fmt: skip
    pose, twist, twist_frame = _pose_and_twist(system, Q, u)
    if frame is not None and not frame.identity:
        Q = frame.states_to_world(Q)
        pose[:, 0] += frame.offset[0]
        pose[:, 1] += frame.offset[1]
    empty = np.zeros((len(t), 0))
    return Samples(
        t=t, q=Q, u=u,
        state_names=tuple(bare_name(s) for s in system.state_names),
        control_names=tuple(bare_name(s) for s in system.control_names),
        joints=tuple(model.names[j] for j in joints),
        position=np.column_stack(pos) if pos else empty,
        velocity=np.column_stack(vel) if vel else empty,
        pose=pose, twist=twist, twist_frame=twist_frame,
    )  # fmt: skip


def _node_before(t_nodes: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each time of ``t``: the node at or before it and the time since (0 on a node, a
    time within round-off of a node counting as on it)."""
    eps = 1e-12 * max(1.0, float(t_nodes[-1]))
    k = np.clip(np.searchsorted(t_nodes, t + eps, side="right") - 1, 0, len(t_nodes) - 1)
    tau = t - t_nodes[k]
    tau[np.abs(tau) <= eps] = 0.0
    return k, tau


def _integrate_spin(system, lam_u, t_nodes, q_nodes, k_of, taus, rows, pos, spin) -> None:
    """Replace ``pos[i]`` (``i`` in ``spin``) by the joint's value at ``q0`` plus the integral of
    its rate, RK4 stage by stage from the nodes."""
    rows = np.asarray(rows, dtype=int)
    at_nodes = np.zeros((len(t_nodes), len(rows)))
    for k in range(len(t_nodes) - 1):
        h = t_nodes[k + 1] - t_nodes[k]
        at_nodes[k + 1] = at_nodes[k] + _rk4(system, lam_u, q_nodes[k], t_nodes[k], h, rows)[1]
    integral = np.empty((len(k_of), len(rows)))
    for i, (k, tau) in enumerate(zip(k_of, taus, strict=True)):
        integral[i] = at_nodes[k]
        if tau != 0.0:
            integral[i] += _rk4(system, lam_u, q_nodes[k], t_nodes[k], tau, rows)[1]
    for c, idx in enumerate(spin):
        pos[idx] = float(pos[idx][0]) + integral[:, c]
