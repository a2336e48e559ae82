"""Sample values for every contract message type, built three ways: mrm encoder, rosbags, rclpy.

Each case is (msgtype, mrm_cdr_bytes, rosbags_message, rclpy_message). Test files import
:func:`contract_cases`; values deliberately vary string lengths so every padding case occurs.
"""

from __future__ import annotations

import math

import numpy as np

from mrm_common import messages as M
from mrm_common.messages import DiagnosticStatusEntry


def plain(value):
    """Nested plain-Python view of a rosbags or rclpy message, for value comparison."""
    if isinstance(value, (bytes, bytearray)):  # rclpy 'byte' fields
        return list(value)
    if isinstance(value, (list, tuple, np.ndarray)) or type(value).__name__ == "array":
        return [plain(v) for v in value]
    if hasattr(value, "__dataclass_fields__"):
        return {k: plain(getattr(value, k)) for k in value.__dataclass_fields__ if k != "__msgtype__"}
    if hasattr(value, "get_fields_and_field_types"):
        return {k: plain(getattr(value, k)) for k in value.get_fields_and_field_types()}
    if isinstance(value, float) or isinstance(value, np.floating):
        return ("nan",) if math.isnan(value) else float(value)
    if isinstance(value, (int, np.integer, bool, np.bool_)):
        return int(value)
    return value


def same_values(a, b):
    assert plain(a) == plain(b)


def _rb():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY).types


def _time(rb, ns):
    sec, nsec = divmod(ns, 10**9)
    return rb["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)


def _header(rb, ns, frame):
    return rb["std_msgs/msg/Header"](stamp=_time(rb, ns), frame_id=frame)


def _rclpy_header(msg, ns, frame):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 10**9)
    msg.header.frame_id = frame


def joint_state(ns, frame, names, pos, vel, eff):
    from sensor_msgs.msg import JointState

    rb = _rb()
    ros = rb["sensor_msgs/msg/JointState"](header=_header(rb, ns, frame), name=list(names),
                                           position=np.array(pos, float), velocity=np.array(vel, float),
                                           effort=np.array(eff, float))
    cl = JointState(name=list(names), position=list(pos), velocity=list(vel), effort=list(eff))
    _rclpy_header(cl, ns, frame)
    return M.JOINT_STATE, M.encode_joint_state(ns, names, pos, vel, eff, frame), ros, cl


def wrench(ns, frame, force, torque):
    from geometry_msgs.msg import WrenchStamped

    rb = _rb()
    v3 = rb["geometry_msgs/msg/Vector3"]
    ros = rb["geometry_msgs/msg/WrenchStamped"](
        header=_header(rb, ns, frame),
        wrench=rb["geometry_msgs/msg/Wrench"](force=v3(*force), torque=v3(*torque)))
    cl = WrenchStamped()
    _rclpy_header(cl, ns, frame)
    cl.wrench.force.x, cl.wrench.force.y, cl.wrench.force.z = force
    cl.wrench.torque.x, cl.wrench.torque.y, cl.wrench.torque.z = torque
    return M.WRENCH_STAMPED, M.encode_wrench_stamped(ns, force, torque, frame), ros, cl


def trajectory(ns, frame, names, pos, vel, acc, eff, tfs_ns):
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    rb = _rb()
    sec, nsec = divmod(tfs_ns, 10**9)
    point = rb["trajectory_msgs/msg/JointTrajectoryPoint"](
        positions=np.array(pos, float), velocities=np.array(vel, float), accelerations=np.array(acc, float),
        effort=np.array(eff, float), time_from_start=rb["builtin_interfaces/msg/Duration"](sec=sec, nanosec=nsec))
    ros = rb["trajectory_msgs/msg/JointTrajectory"](header=_header(rb, ns, frame), joint_names=list(names),
                                                    points=[point])
    cp = JointTrajectoryPoint(positions=list(pos), velocities=list(vel), accelerations=list(acc), effort=list(eff))
    cp.time_from_start.sec, cp.time_from_start.nanosec = sec, nsec
    cl = JointTrajectory(joint_names=list(names), points=[cp])
    _rclpy_header(cl, ns, frame)
    return M.JOINT_TRAJECTORY, M.encode_joint_trajectory(ns, names, pos, vel, acc, eff, tfs_ns, frame), ros, cl


def point(ns, frame, xyz):
    from geometry_msgs.msg import PointStamped

    rb = _rb()
    ros = rb["geometry_msgs/msg/PointStamped"](header=_header(rb, ns, frame), point=rb["geometry_msgs/msg/Point"](*xyz))
    cl = PointStamped()
    _rclpy_header(cl, ns, frame)
    cl.point.x, cl.point.y, cl.point.z = xyz
    return M.POINT_STAMPED, M.encode_point_stamped(ns, xyz, frame), ros, cl


def multi_array(dims, data, offset):
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    rb = _rb()
    dim = rb["std_msgs/msg/MultiArrayDimension"]
    ros = rb["std_msgs/msg/Float64MultiArray"](
        layout=rb["std_msgs/msg/MultiArrayLayout"](dim=[dim(label=a, size=b, stride=c) for a, b, c in dims],
                                                   data_offset=offset),
        data=np.array(data, float))
    cl = Float64MultiArray(data=list(data))
    cl.layout.dim = [MultiArrayDimension(label=a, size=b, stride=c) for a, b, c in dims]
    cl.layout.data_offset = offset
    return M.FLOAT64_MULTI_ARRAY, M.encode_float64_multi_array(data, dims, offset), ros, cl


def boolean(value):
    from std_msgs.msg import Bool

    return M.BOOL, M.encode_bool(value), _rb()["std_msgs/msg/Bool"](data=value), Bool(data=value)


def string(text):
    from std_msgs.msg import String

    return M.STRING, M.encode_string(text), _rb()["std_msgs/msg/String"](data=text), String(data=text)


def diagnostics(ns, entries):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    rb = _rb()
    kv, st = rb["diagnostic_msgs/msg/KeyValue"], rb["diagnostic_msgs/msg/DiagnosticStatus"]
    ros = rb["diagnostic_msgs/msg/DiagnosticArray"](
        header=_header(rb, ns, ""),
        status=[st(level=e.level, name=e.name, message=e.message, hardware_id=e.hardware_id,
                   values=[kv(key=k, value=v) for k, v in e.values.items()]) for e in entries])
    cl = DiagnosticArray(status=[DiagnosticStatus(level=bytes([e.level]), name=e.name, message=e.message,
                                                  hardware_id=e.hardware_id,
                                                  values=[KeyValue(key=k, value=v) for k, v in e.values.items()])
                                 for e in entries])
    _rclpy_header(cl, ns, "")
    return M.DIAGNOSTIC_ARRAY, M.encode_diagnostic_array(ns, entries), ros, cl


def clock(ns):
    from rosgraph_msgs.msg import Clock

    rb = _rb()
    cl = Clock()
    cl.clock.sec, cl.clock.nanosec = divmod(ns, 10**9)
    return M.CLOCK, M.encode_clock(ns), rb["rosgraph_msgs/msg/Clock"](clock=_time(rb, ns)), cl


def contract_cases() -> list[tuple]:
    """At least one case per contract type, with odd string lengths and empty arrays."""
    t = 1_765_500_000_123_456_789
    return [
        joint_state(t, "", ("joint_1", "joint_2"), (0.1, -0.2), (1.5, 2.5), (3.0, -4.0)),
        joint_state(t, "a", ("joint_7",), (), (), (12.5,)),
        joint_state(0, "base_link", (), (), (), ()),
        wrench(t, "base_link", (1.0, -2.0, 3.5), (0.0, 0.0, 0.0)),
        wrench(5, "abc", (float("inf"), -0.0, 1e-300), (1.0, 2.0, 3.0)),
        trajectory(t, "", ("joint_1", "joint_2", "joint_3"), (1, 2, 3), (4, 5, 6), (7, 8, 9), (), 0),
        trajectory(t, "xy", ("joint_2",), (0.5,), (0.25,), (-1.0,), (0.125,), 1_500_000_000),
        point(t, "base_link", (0.4, 0.0, -0.3)),
        point(3, "", (1.0, 2.0, 3.0)),
        multi_array((("own", 3, 3), ("neighbours", 2, 2), ("cost", 1, 1), ("residual", 1, 1)),
                    (1, 2, 3, 4, 5, 6.5, -7.25), 0),
        multi_array((), (), 0),
        multi_array((("x", 2, 2),), (1.0, 2.0), 3),
        boolean(True),
        boolean(False),
        string("joint_1: {a: 1}\nünïcode ✓"),
        string(""),
        diagnostics(t, [DiagnosticStatusEntry(0, "sim_bridge", "ok", "mrm", {"rate_hz": "1000", "a": "b"}),
                        DiagnosticStatusEntry(2, "joint_1_controller", "diverged", "", {})]),
        diagnostics(t, []),
        clock(t),
        clock(0),
    ]
