"""trajectory.csv and trajectory.mcap (output.csv, output.mcap, output.rate_hz) and the limits
drawn in controls.png: the files' numbers against the plan, closed forms and a finer rollout."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers import URDF

from nhplan.config import parse_run
from nhplan.endogenous import EndogenousSpace, TrigonometricBasis
from nhplan.endogenous.results import Trajectory
from nhplan.exceptions import ConfigError
from nhplan.export import csv_header, sample_times
from nhplan.export.messages import definition
from nhplan.run import execute_run

ROOT = Path(__file__).resolve().parents[1]
PUBLISHED = ROOT / "tests" / "data" / "published"
TOPICS = ("/nhplan/path", "/nhplan/cmd_vel", "/nhplan/joint_trajectory", "/nhplan/joint_states")


def _run(urdf, system, q0, horizon, harmonics, lam0, goal, steps=40, output=None, **task):
    return {
        "name": "files",
        "robot": {"urdf": str(urdf), "system": system},
        "q0": q0,
        "horizon": horizon,
        "basis": {"kind": "trigonometric", "harmonics": harmonics},
        "lambda0": lam0,
        "steps": steps,
        "task": {"kind": "plan", "goal": goal, "inverse": "dc", "max_iterations": 4, **task},
        "output": {"animation": False, "plots": False, **(output or {})},
    }


def _turtlebot(output=None):
    lam0 = [0.1, 0, 0, 0, 0, 0, 0.1, 0, 0, 0]
    urdf = PUBLISHED / "turtlebot3_burger.urdf"
    return _run(urdf, "differential_drive", [0.2, -0.1, 0.3], 5.0, 2, lam0, [0.6, 0.4, 1.2],
                steps=50, output=output, mode="adaptive")  # fmt: skip


def _car(output=None):
    lam0 = [0.3, 0, 0, 0, 0, 0, 0.05, 0, 0, 0]
    return _run(PUBLISHED / "mit_racecar.urdf", "car", [0, 0, 0, 0], 4.0, 2, lam0,
                [1.5, 0.4, 0], output=output, mode="adaptive")  # fmt: skip


def _ball(output=None):
    lam0 = [5, 0, 0, 0, 0, 0, 0, 0.1, 0, 0, 0, 0, 0, 0]
    return _run(URDF / "rolling_ball.urdf", "rolling_ball", [0, 0, 0, math.pi / 4, math.pi / 2],
                5.0, 3, lam0, [1, 0, -math.pi / 2], output=output)  # fmt: skip


def _solve(tmp_path, data, rate=20.0):
    data["output"].update(csv=True, mcap=True, rate_hz=rate)
    config = parse_run(data, base_dir=tmp_path)
    out = tmp_path / "out"
    (outcome,) = execute_run(config, out)
    return config, outcome, out / "dc"


def _read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def _messages(path):
    from mcap_ros2.reader import read_ros2_messages

    out = {t: [] for t in TOPICS}
    for m in read_ros2_messages(str(path)):
        out[m.channel.topic].append(m)
    return out


def _fine_states(config, system, lam, t, factor=16):
    """States at times ``t`` from a rollout ``factor`` times finer (``t`` on its nodes)."""
    steps = config.steps * factor
    space = EndogenousSpace(system, config.q0, config.horizon,
                            TrigonometricBasis(config.basis.harmonics), steps=steps)  # fmt: skip
    fine = space.rollout(lam)
    idx = np.rint(t / (config.horizon / steps)).astype(int)
    assert np.allclose(fine.t[idx], t, atol=1e-12)
    return fine.q[idx]


def _columns(header, table, names):
    return table[:, [header.index(n) for n in names]]


# -- the sample times ---------------------------------------------------------------------------
def test_sample_times_from_zero_to_the_horizon_inclusive():
    t = sample_times(5.0, 20.0)
    assert len(t) == 101 and t[0] == 0.0 and t[-1] == 5.0
    assert np.allclose(np.diff(t), 0.05, atol=1e-15)
    t = sample_times(1.0, 3.0)  # 1/3 does not divide... 3 samples a second does: 0, 1/3, 2/3, 1
    assert np.allclose(t, [0, 1 / 3, 2 / 3, 1], atol=1e-15)
    t = sample_times(1.05, 10.0)  # T is not a sample: it is added
    assert len(t) == 12 and t[-2] == pytest.approx(1.0) and t[-1] == 1.05


def test_message_definitions_are_the_concatenated_ros2_form():
    text = definition("nav_msgs/msg/Path")
    parts = text.split("=" * 80 + "\n")
    assert parts[0] == "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n"
    heads = [p.splitlines()[0] for p in parts[1:]]
    assert heads == ["MSG: std_msgs/Header", "MSG: geometry_msgs/PoseStamped",
                     "MSG: builtin_interfaces/Time", "MSG: geometry_msgs/Pose",
                     "MSG: geometry_msgs/Point", "MSG: geometry_msgs/Quaternion"]  # fmt: skip
    point = definition("trajectory_msgs/msg/JointTrajectoryPoint")
    assert "builtin_interfaces/Duration time_from_start" in point
    assert "MSG: builtin_interfaces/Duration\nint32 sec\nuint32 nanosec" in point


# -- a differential drive --------------------------------------------------------------------
@pytest.fixture(scope="module")
def turtlebot(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("turtlebot")
    return _solve(tmp, _turtlebot())


def test_csv_header_and_controls_from_the_coefficients(turtlebot):
    config, outcome, folder = turtlebot
    header, table = _read_csv(folder / "trajectory.csv")
    assert header == ["t", "x", "y", "theta", "v", "omega", "wheel_left_joint.position",
                      "wheel_left_joint.velocity", "wheel_right_joint.position",
                      "wheel_right_joint.velocity"]  # fmt: skip
    t = table[:, 0]
    assert np.array_equal(t, sample_times(5.0, 20.0))
    lam = np.asarray(outcome.result.lam)
    P = TrigonometricBasis(2).matrix(t, 5.0, 2)  # (K, m, s)
    assert np.max(np.abs(_columns(header, table, ["v", "omega"]) - P @ lam)) < 1e-12


def test_csv_states_match_a_finer_rollout(turtlebot):
    config, outcome, folder = turtlebot
    from nhplan.config.load import load_system_for

    system = load_system_for(config)
    header, table = _read_csv(folder / "trajectory.csv")
    t, q = table[:, 0], _columns(header, table, ["x", "y", "theta"])
    lam = np.asarray(outcome.result.lam)
    ref = _fine_states(config, system, lam, t)
    nodes = outcome.result.trajectory
    on_node = np.isin(np.round(t, 9), np.round(nodes.t, 9))
    node_err = np.max(np.abs(nodes.q - _fine_states(config, system, lam, nodes.t)))
    err = np.max(np.abs(q - ref))
    assert err < 1e-6  # RK4 with 50 steps of 0.1 s on this motion
    assert err <= 1.5 * node_err + 1e-12  # no worse than the solver's own nodes
    # between nodes: against a fine integration from the node before, the step's own error
    basis = TrigonometricBasis(2)

    def f(tt, x):
        return system.G(x) @ (basis.matrix([tt], 5.0, 2)[0] @ lam)

    def fine(x, t0, t1, n=64):
        h = (t1 - t0) / n
        for _ in range(n if h > 0 else 0):
            k1 = f(t0, x)
            k2 = f(t0 + h / 2, x + h / 2 * k1)
            k3 = f(t0 + h / 2, x + h / 2 * k2)
            k4 = f(t0 + h, x + h * k3)
            x, t0 = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t0 + h
        return x

    local = 0.0
    for ti, qi in zip(t, q, strict=True):
        k = int(np.searchsorted(nodes.t, ti + 1e-12, side="right")) - 1
        local = max(local, float(np.max(np.abs(qi - fine(nodes.q[k], nodes.t[k], ti)))))
    step = max(float(np.max(np.abs(nodes.q[k + 1] - fine(nodes.q[k], nodes.t[k], nodes.t[k + 1]))))
               for k in range(len(nodes.t) - 1))  # fmt: skip
    assert local < 1e-9 and local < 0.1 * step  # half a step: well below a whole step's error
    npz = np.load(folder / "trajectory.npz")
    k = np.searchsorted(npz["t"], t[on_node])
    assert np.array_equal(q[on_node], npz["q"][k])  # a sample on a node is that node


def test_wheel_rates_and_angles_are_the_rolling_closed_form(turtlebot):
    config, outcome, folder = turtlebot
    from nhplan.config.load import load_system_for

    system = load_system_for(config)
    r, b = system.radius, system.track
    header, table = _read_csv(folder / "trajectory.csv")
    v, w = table[:, header.index("v")], table[:, header.index("omega")]
    left, right = (_columns(header, table, [f"wheel_{s}_joint.velocity"])[:, 0]
                   for s in ("left", "right"))  # fmt: skip
    assert np.max(np.abs(left - (v - 0.5 * b * w) / r)) < 1e-12
    assert np.max(np.abs(right - (v + 0.5 * b * w) / r)) < 1e-12
    pl, pr = (_columns(header, table, [f"wheel_{s}_joint.position"])[:, 0]
              for s in ("left", "right"))  # fmt: skip
    assert pl[0] == 0.0 and pr[0] == 0.0
    theta = table[:, header.index("theta")]
    # the spins' difference is the heading turned (theta' = omega: the same RK4 stages)
    assert np.max(np.abs((pr - pl) * r / b - (theta - theta[0]))) < 1e-12
    # their mean is the distance driven, int_0^t v: against a dense Simpson rule of P(t) lam
    lam = np.asarray(outcome.result.lam)
    t = table[:, 0]
    fine = np.linspace(0.0, 5.0, 20 * 4000 + 1)
    vf = (TrigonometricBasis(2).matrix(fine, 5.0, 2) @ lam)[:, 0]
    from scipy.integrate import cumulative_simpson

    s = np.interp(t, fine, np.concatenate([[0.0], cumulative_simpson(vf, x=fine)]))
    assert np.max(np.abs(0.5 * (pl + pr) * r - s)) < 1e-8  # Simpson on the 0.1 s RK4 steps


def test_mcap_topics_decode_to_the_plan(turtlebot):
    config, outcome, folder = turtlebot
    header, table = _read_csv(folder / "trajectory.csv")
    t = table[:, 0]
    ns = np.rint(t * 1e9).astype(int)
    msgs = _messages(folder / "trajectory.mcap")
    assert [m.schema.name for m in (msgs[k][0] for k in TOPICS)] == [
        "nav_msgs/msg/Path", "geometry_msgs/msg/TwistStamped",
        "trajectory_msgs/msg/JointTrajectory", "sensor_msgs/msg/JointState"]  # fmt: skip
    assert [len(msgs[k]) for k in TOPICS] == [1, len(t), 1, len(t)]
    x, y, th = (table[:, header.index(n)] for n in ("x", "y", "theta"))
    poses = msgs["/nhplan/path"][0].ros_msg.poses
    assert msgs["/nhplan/path"][0].ros_msg.header.frame_id == "map"
    px = np.array([[p.pose.position.x, p.pose.position.y] for p in poses])
    assert np.array_equal(px, np.column_stack([x, y]))
    yaw = np.array([2 * math.atan2(p.pose.orientation.z, p.pose.orientation.w) for p in poses])
    assert np.max(np.abs(np.angle(np.exp(1j * (yaw - th))))) < 1e-12
    stamps = [p.header.stamp.sec * 10**9 + p.header.stamp.nanosec for p in poses]
    assert stamps == list(ns)
    cmd = msgs["/nhplan/cmd_vel"]
    assert [m.log_time_ns for m in cmd] == list(ns) == [m.publish_time_ns for m in cmd]
    lin = np.array([[m.ros_msg.twist.linear.x, m.ros_msg.twist.linear.y] for m in cmd])
    ang = np.array([m.ros_msg.twist.angular.z for m in cmd])
    assert np.max(np.abs(lin[:, 0] - table[:, header.index("v")])) < 1e-12
    assert np.max(np.abs(lin[:, 1])) < 1e-12 and np.array_equal(ang, table[:, 5])
    assert cmd[0].ros_msg.header.frame_id == "base_link"
    jt = msgs["/nhplan/joint_trajectory"][0].ros_msg
    assert jt.joint_names == ["wheel_left_joint", "wheel_right_joint"]
    pos = np.array([p.positions for p in jt.points])
    vel = np.array([p.velocities for p in jt.points])
    assert np.array_equal(pos, table[:, [6, 8]]) and np.array_equal(vel, table[:, [7, 9]])
    tfs = [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in jt.points]
    assert tfs == list(ns)
    js = msgs["/nhplan/joint_states"]
    assert [m.log_time_ns for m in js] == list(ns)
    assert np.array_equal(np.array([m.ros_msg.position for m in js]), pos)
    assert np.array_equal(np.array([m.ros_msg.velocity for m in js]), vel)
    assert all(m.ros_msg.name == jt.joint_names for m in js)


def test_result_files_unchanged_by_the_new_keys(turtlebot, tmp_path):
    config, outcome, folder = turtlebot
    plain = parse_run(_turtlebot(), base_dir=tmp_path)
    execute_run(plain, tmp_path / "plain")
    there = tmp_path / "plain" / "dc"
    assert not (there / "trajectory.csv").exists() and not (there / "trajectory.mcap").exists()
    assert (there / "trajectory.npz").read_bytes() == (folder / "trajectory.npz").read_bytes()
    a, b = (json.loads((f / "result.json").read_text()) for f in (there, folder))
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b
    assert plain.output.csv is False and plain.output.mcap is False
    assert plain.output.rate_hz == 50.0


# -- a car, the ball -------------------------------------------------------------------------
def test_car_files_steering_joints_and_twist(tmp_path):
    config, outcome, folder = _solve(tmp_path, _car(), rate=25.0)
    from nhplan.config.load import load_system_for

    system = load_system_for(config)
    header, table = _read_csv(folder / "trajectory.csv")
    assert header[:7] == ["t", "x", "y", "theta", "delta", "v", "delta'"]
    assert header == csv_header_of(system, header)
    t = table[:, 0]
    lam = np.asarray(outcome.result.lam)
    assert np.max(np.abs(table[:, 5:7] - TrigonometricBasis(2).matrix(t, 4.0, 2) @ lam)) < 1e-12
    q = table[:, 1:5]
    assert np.max(np.abs(q - _fine_states(config, system, lam, t, factor=20))) < 1e-6
    delta = q[:, 3]
    steer = np.array([system.steering_angles(d) for d in delta])  # (K, wheels)
    for j, sw in enumerate(system.steered):
        got = table[:, header.index(f"{sw.steer.name}.position")]
        assert np.max(np.abs(got - sw.sign * steer[:, j])) < 1e-12
    msgs = _messages(folder / "trajectory.mcap")
    cmd = msgs["/nhplan/cmd_vel"]
    v = table[:, header.index("v")]
    lin = np.array([m.ros_msg.twist.linear.x for m in cmd])
    ang = np.array([m.ros_msg.twist.angular.z for m in cmd])
    assert np.max(np.abs(lin - v)) < 1e-12
    assert np.max(np.abs(ang - v * np.tan(delta) / system.wheelbase)) < 1e-12
    names = msgs["/nhplan/joint_trajectory"][0].ros_msg.joint_names
    assert names == [h[: -len(".position")] for h in header if h.endswith(".position")]


def csv_header_of(system, header):
    """The header the files module gives for the joints found in ``header``."""
    from nhplan.export import Samples

    joints = tuple(h[: -len(".position")] for h in header if h.endswith(".position"))
    empty = np.zeros((0, 0))
    s = Samples(empty, empty, empty,
                tuple(n.split(" [")[0] for n in system.state_names),
                tuple(n.split(" [")[0] for n in system.control_names),
                joints, empty, empty, empty, None, "")  # fmt: skip
    return csv_header(s)


def test_ball_writes_no_joints_and_its_world_twist(tmp_path):
    config, outcome, folder = _solve(tmp_path, _ball(), rate=10.0)
    from nhplan.config.load import load_system_for

    system = load_system_for(config)
    header, table = _read_csv(folder / "trajectory.csv")
    assert header == ["t", "x", "y", "phi", "theta", "psi", "phi'", "theta'"]
    assert not any(h.endswith(".position") for h in header)  # one rigid body: no joints
    msgs = _messages(folder / "trajectory.mcap")
    assert len(msgs["/nhplan/joint_states"]) == len(table)
    assert msgs["/nhplan/joint_trajectory"][0].ros_msg.joint_names == []
    n, m = system.n, system.m
    q, u = table[:, 1 : 1 + n], table[:, 1 + n : 1 + n + m]
    qd = np.array([system.G(a) @ b for a, b in zip(q, u, strict=True)])
    cmd = msgs["/nhplan/cmd_vel"]
    assert cmd[0].ros_msg.header.frame_id == "map"
    lin = np.array([[c.ros_msg.twist.linear.x, c.ros_msg.twist.linear.y] for c in cmd])
    assert np.max(np.abs(lin - qd[:, 0:2])) < 1e-12  # the centre moves as the contact point
    ang = np.array([[c.ros_msg.twist.angular.x, c.ros_msg.twist.angular.y,
                     c.ros_msg.twist.angular.z] for c in cmd])  # fmt: skip
    s4, s5, c5 = np.sin(q[:, 3]), np.sin(q[:, 4]), np.cos(q[:, 4])
    omega = np.column_stack([u[:, 0] * s4 * c5 - u[:, 1] * s5,
                             u[:, 0] * s4 * s5 + u[:, 1] * c5, 0 * s4])  # fmt: skip
    assert np.max(np.abs(ang - omega)) < 1e-12  # no spin about the vertical
    poses = msgs["/nhplan/path"][0].ros_msg.poses
    placed = np.array([system.pin_configuration(a) for a in q])  # the root link's placement
    got = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z,
                     p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z,
                     p.pose.orientation.w] for p in poses])  # fmt: skip
    assert np.array_equal(got, placed)


# -- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [0, -1.0, "fast", True, float("inf"), [50]])
def test_rate_hz_refused_naming_the_key(tmp_path, value):
    data = _turtlebot({"rate_hz": value})
    with pytest.raises(ConfigError) as err:
        parse_run(data, base_dir=tmp_path)
    assert err.value.path == "output.rate_hz"


@pytest.mark.parametrize("key", ["csv", "mcap"])
def test_csv_mcap_must_be_booleans(tmp_path, key):
    with pytest.raises(ConfigError, match=f"output.{key}"):
        parse_run(_turtlebot({key: "yes"}), base_dir=tmp_path)


def test_rate_hz_refusal_exits_2_writing_nothing(tmp_path):
    import yaml
    from cli_helpers import cli, one_line_error

    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_turtlebot({"csv": True, "rate_hz": -5})))
    proc = cli("run", path, "--out", tmp_path / "out")
    line = one_line_error(proc, "run")
    assert "output.rate_hz" in line and "> 0" in line and "-5" in line
    assert not (tmp_path / "out").exists()


# -- controls.png ----------------------------------------------------------------------------
def _arm():
    from nhplan import load_system

    return load_system(URDF / "planar_3r.urdf", "manipulator", frame="ee")


def _traj(system, t):
    u = np.column_stack([np.sin((i + 1) * t) for i in range(system.m)])
    return Trajectory(t=t, q=np.zeros((len(t), system.n)), u=u)


def test_controls_plot_without_limits_is_one_axes():
    from nhplan.viz.controls_plot import controls

    system = _arm()
    fig = controls(system, _traj(system, np.linspace(0, 1, 11)))
    assert len(fig.axes) == 1 and len(fig.axes[0].lines) == system.m


def test_controls_plot_draws_velocity_and_speed_caps():
    from nhplan import VelocityLimits
    from nhplan.viz.controls_plot import control_caps, controls

    class Caps:  # a per-control speed limit (what a constraint with caps_array() gives)
        def caps_array(self):
            return np.array([np.inf, 0.5, np.inf])

    system = _arm()
    traj = _traj(system, np.linspace(0, 1, 11))
    con = VelocityLimits(system)
    speed, accel = control_caps([con, Caps()], traj.q, system.m)
    assert accel == []
    assert sorted((i, c) for i, c, _ in speed) == [(0, 10.0), (1, 0.5), (1, 10.0), (2, 10.0)]
    fig = controls(system, traj, constraints=[con, Caps()])
    assert len(fig.axes) == system.m
    for i, ax in enumerate(fig.axes):
        assert ax.get_ylabel() == system.control_names[i]
        levels = sorted(float(line.get_ydata()[0]) for line in ax.lines[1:])
        want = sorted([10.0, -10.0] + ([0.5, -0.5] if i == 1 else []))
        assert levels == want
        assert np.array_equal(ax.lines[0].get_ydata(), traj.u[:, i])


def test_differential_drive_wheel_limits_cap_no_single_control(tmp_path):
    from helpers import edited_urdf

    from nhplan import VelocityLimits, load_system
    from nhplan.viz.controls_plot import control_caps

    limit = '<axis xyz="0 0 1"/>\n    <limit effort="1" velocity="6"/>'
    urdf = edited_urdf(tmp_path, "tb.urdf", PUBLISHED / "turtlebot3_burger.urdf",
                       ('<axis xyz="0 0 1"/>', limit))  # fmt: skip
    system = load_system(urdf, "differential_drive")
    con = VelocityLimits(system)
    Q = np.zeros((3, 3))
    assert len(con.joints) == 2  # the wheels' limits: each acts on v and omega together
    assert control_caps([con], Q, system.m) == ([], [])


# -- an arm, an immobilization, a far start --------------------------------------------------
def test_arm_joints_are_its_states_and_its_path_the_output_frame(tmp_path):
    lam0 = [0.3, 0, 0, 0.2, 0, 0, -0.1, 0, 0]
    data = _run(URDF / "planar_3r.urdf", "manipulator", [0.1, 0.5, 0.2], 2.0, 1, lam0,
                [0.5, 0.5], steps=40)  # fmt: skip
    data["robot"]["frame"] = "ee"
    config, outcome, folder = _solve(tmp_path, data, rate=10.0)
    from nhplan.config.load import load_system_for

    system = load_system_for(config)
    header, table = _read_csv(folder / "trajectory.csv")
    n = system.n
    q, u = table[:, 1 : 1 + n], table[:, 1 + n : 1 + 2 * n]
    joints = [system.robot.model.names[j] for j in range(1, system.robot.model.njoints)]
    assert header[1 + 2 * n :] == [f"{j}.{w}" for j in joints for w in ("position", "velocity")]
    assert np.max(np.abs(table[:, 1 + 2 * n :: 2] - q)) < 1e-15  # positions: the states
    assert np.array_equal(table[:, 2 + 2 * n :: 2], u)  # velocities: the controls (G = I)
    msgs = _messages(folder / "trajectory.mcap")
    assert msgs["/nhplan/cmd_vel"] == []  # a fixed root has no base to command
    poses = msgs["/nhplan/path"][0].ros_msg.poses
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in poses])
    assert np.max(np.abs(xy - np.array([system.k(a)[:2] for a in q]))) < 1e-12


def test_endogenous_immobilization_writes_its_last_motion(tmp_path):
    lam0 = [1, 0, 0.5, 0, 0, 0.5, 0, 0, 0, 0]
    data = {
        "name": "imm", "robot": {"urdf": str(URDF / "pioneer2dx.urdf"),
                                 "system": "differential_drive"},
        "q0": [1, 0, math.pi / 4], "horizon": 5.0, "basis": {"kind": "trigonometric",
                                                              "harmonics": 2},
        "lambda0": lam0, "steps": 40,
        "task": {"kind": "immobilize", "inverse": "dc", "theta_end": 0.2,
                 "f0": [0, 0, 1, 0, 0, 0, 0, 0.1, 0, 1]},
        "output": {"animation": False, "plots": False, "csv": True, "rate_hz": 10},
    }  # fmt: skip
    config = parse_run(data, base_dir=tmp_path)
    (outcome,) = execute_run(config, tmp_path / "out")
    header, table = _read_csv(tmp_path / "out" / "dc" / "trajectory.csv")
    lam = np.asarray(outcome.result.lam)[-1]
    P = TrigonometricBasis(2).matrix(table[:, 0], 5.0, 2)
    assert np.max(np.abs(table[:, 4:6] - P @ lam)) < 1e-12
    assert not (tmp_path / "out" / "dc" / "trajectory.mcap").exists()  # csv only


def test_far_start_files_are_in_the_world_frame(tmp_path):
    data = _turtlebot()
    data["q0"] = [2000.2, -0.1, 0.3]
    data["task"]["goal"] = [2000.6, 0.4, 1.2]
    config, outcome, folder = _solve(tmp_path, data)
    assert outcome.frame.offset == (2000.0, 0.0)
    header, table = _read_csv(folder / "trajectory.csv")
    npz = np.load(folder / "trajectory.npz")
    assert np.array_equal(table[0, 1:4], npz["q"][0]) and table[0, 1] == 2000.2
    assert np.array_equal(table[-1, 1:4], npz["q"][-1])
    poses = _messages(folder / "trajectory.mcap")["/nhplan/path"][0].ros_msg.poses
    assert np.array_equal([p.pose.position.x for p in poses], table[:, 1])


def test_controls_plot_acceleration_caps_on_a_rate_panel(monkeypatch):
    from nhplan.viz import controls_plot

    class Accel:  # a per-control acceleration limit [unit/s]
        def caps_array(self):
            return np.array([2.0, np.inf, np.inf])

    monkeypatch.setattr(controls_plot, "_acceleration_class", lambda: Accel)
    system = _arm()
    t = np.linspace(0, 1, 201)
    traj = _traj(system, t)
    speed, accel = controls_plot.control_caps([Accel()], traj.q, system.m)
    assert speed == [] and [(i, c) for i, c, _ in accel] == [(0, 2.0)]
    fig = controls_plot.controls(system, traj, constraints=[Accel()])
    assert len(fig.axes) == system.m + 1
    rate = fig.axes[-1]
    assert rate.get_ylabel() == "joint1'' [rad/s^2]"
    du = rate.lines[0].get_ydata()  # d/dt sin(t) = cos(t), central differences
    assert np.max(np.abs(du[1:-1] - np.cos(t[1:-1]))) < 1e-4
    assert sorted(float(line.get_ydata()[0]) for line in rate.lines[1:]) == [-2.0, 2.0]


def test_the_same_plan_gives_the_same_mcap_bytes(turtlebot):
    config, outcome, folder = turtlebot
    from nhplan.config.load import load_system_for
    from nhplan.export import mcap_bytes, resample

    system = load_system_for(config)
    lam = np.asarray(outcome.result.lam)
    s = resample(system, TrigonometricBasis(2), 5.0, lam, outcome.result.trajectory, 20.0)
    assert mcap_bytes(s) == (folder / "trajectory.mcap").read_bytes()
