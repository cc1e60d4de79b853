"""``trajectory.csv`` and ``trajectory.mcap`` of resampled motion (docs/trajectories.md).

The MCAP file holds ROS 2 messages in CDR, written with the PyPI packages ``mcap`` and
``mcap-ros2-support`` (no ROS installation), the definitions from :mod:`.messages`:

* ``/nhplan/path``: ``nav_msgs/msg/Path``, one message, frame ``map``, a pose per sample;
* ``/nhplan/cmd_vel``: ``geometry_msgs/msg/TwistStamped``, one per sample (not for a fixed
  root): a planar base's twist in its own heading frame (``base_link``: ``linear.x = v``,
  ``angular.z = omega``), a free root's (the ball's) world velocity and angular velocity
  (frame ``map``);
* ``/nhplan/joint_trajectory``: ``trajectory_msgs/msg/JointTrajectory``, one message, every
  moving joint, a point per sample (positions, velocities, ``time_from_start``);
* ``/nhplan/joint_states``: ``sensor_msgs/msg/JointState``, one per sample.

Times: the file starts at the stamp :data:`START_NS` (the Unix epoch, so that the same plan
gives the same bytes); a sample at plan time ``t`` is logged, published and stamped at
``START_NS + t``; the single messages at the start.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from ..atomic import write_bytes, write_text
from .messages import definition
from .samples import Samples

__all__ = ["START_NS", "TOPICS", "csv_header", "mcap_bytes", "write_csv", "write_mcap"]

START_NS = 0

TOPICS = {
    "/nhplan/path": "nav_msgs/msg/Path",
    "/nhplan/cmd_vel": "geometry_msgs/msg/TwistStamped",
    "/nhplan/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/nhplan/joint_states": "sensor_msgs/msg/JointState",
}


def csv_header(s: Samples) -> list[str]:
    """``t``, the states, the controls, then ``<joint>.position``, ``<joint>.velocity``."""
    joints = [f"{j}.{what}" for j in s.joints for what in ("position", "velocity")]
    return ["t", *s.state_names, *s.control_names, *joints]


def write_csv(path, s: Samples) -> None:
    """``trajectory.csv``: the header, then one row per sample (``repr`` precision)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(csv_header(s))
    J = len(s.joints)
    inter = np.empty((len(s.t), 2 * J))
    inter[:, 0::2], inter[:, 1::2] = s.position, s.velocity
    rows = np.column_stack([s.t, s.q, s.u, inter])
    for row in rows:
        w.writerow([repr(float(v)) for v in row])
    write_text(path, buf.getvalue())


def _stamp(t: float) -> dict:
    ns = START_NS + int(round(float(t) * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _header(t: float, frame: str) -> dict:
    return {"stamp": _stamp(t), "frame_id": frame}


def _ns(t: float) -> int:
    return START_NS + int(round(float(t) * 1e9))


def _pose(p) -> dict:
    x, y, z, qx, qy, qz, qw = (float(v) for v in p)
    return {"position": {"x": x, "y": y, "z": z},
            "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}}  # fmt: skip


def _vec(v) -> dict:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def mcap_bytes(s: Samples) -> bytes:
    """The MCAP file of samples ``s`` (module doc), as bytes."""
    from mcap_ros2.writer import Writer

    buf = io.BytesIO()
    writer = Writer(buf)
    schema = {topic: writer.register_msgdef(name, definition(name))
              for topic, name in TOPICS.items()}  # fmt: skip
    t0 = float(s.t[0])
    path = {"header": _header(t0, "map"),
            "poses": [{"header": _header(t, "map"), "pose": _pose(p)}
                      for t, p in zip(s.t, s.pose, strict=True)]}  # fmt: skip
    writer.write_message("/nhplan/path", schema["/nhplan/path"], path, _ns(t0), _ns(t0))
    names = list(s.joints)
    points = [{"positions": [float(v) for v in s.position[i]],
               "velocities": [float(v) for v in s.velocity[i]],
               "accelerations": [], "effort": [], "time_from_start": _stamp(t - t0)}
              for i, t in enumerate(s.t)]  # fmt: skip
    traj = {"header": _header(t0, ""), "joint_names": names, "points": points}
    topic = "/nhplan/joint_trajectory"
    writer.write_message(topic, schema[topic], traj, _ns(t0), _ns(t0))
    for i, t in enumerate(s.t):
        if s.twist is not None:
            twist = {"header": _header(t, s.twist_frame),
                     "twist": {"linear": _vec(s.twist[i, 0:3]),
                               "angular": _vec(s.twist[i, 3:6])}}  # fmt: skip
            writer.write_message("/nhplan/cmd_vel", schema["/nhplan/cmd_vel"], twist,
                                 _ns(t), _ns(t), sequence=i)  # fmt: skip
        state = {"header": _header(t, ""), "name": names,
                 "position": [float(v) for v in s.position[i]],
                 "velocity": [float(v) for v in s.velocity[i]], "effort": []}  # fmt: skip
        writer.write_message("/nhplan/joint_states", schema["/nhplan/joint_states"], state,
                             _ns(t), _ns(t), sequence=i)  # fmt: skip
    writer.finish()
    return buf.getvalue()


def write_mcap(path, s: Samples) -> None:
    """``trajectory.mcap`` of samples ``s``, written atomically."""
    write_bytes(path, mcap_bytes(s))
