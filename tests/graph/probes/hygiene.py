"""Probe: inject NaN, inf, wrong-length, wrong-joint and stale-stamped messages on every
input topic of the running graph; report the readers' drop counters and whether any
output acted on them. Args: SCENARIO."""

from __future__ import annotations

import math
import sys
import time

from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from mrm_common import topics as T
from mrm_common.ros.convert import stamp_of, to_time
from mrm_common.ros.qos import topic_qos
from probe_util import result, session, wait_diag

scenario = sys.argv[1]
NAN, INF = math.nan, math.inf
out: dict = {"sent": {}}
with session(scenario, duration=120.0) as g:
    op = g.op
    T_ns = int(round(1e9 / g.scenario.rate_hz))
    # outputs as (stamp, names, values); this node also hears its own injections, filtered out below
    seen: dict[str, list] = {"js": [], "cmd1": [], "cmd2": [], "intent": []}

    def keep(key, values):
        return lambda m: seen[key].append((stamp_of(m), tuple(getattr(m, "name", ()) or m.joint_names),
                                            tuple(values(m))))

    op.create_subscription(JointState, T.JOINT_STATES.name, keep("js", lambda m: m.position), 100)
    op.create_subscription(JointState, T.EFFORT_COMMAND.for_joint(1).name, keep("cmd1", lambda m: m.effort), 100)
    op.create_subscription(JointState, T.EFFORT_COMMAND.for_joint(2).name, keep("cmd2", lambda m: m.effort), 100)
    op.create_subscription(JointTrajectory, T.INTENTION.name, keep("intent", lambda m: m.points[0].positions), 100)
    pubs = {t.name: op.create_publisher(cls, t.name, topic_qos(t)) for t, cls in (
        (T.JOINT_STATES, JointState), (T.WRENCH, WrenchStamped), (T.INTENTION, JointTrajectory),
        (T.PLAYER_STATE.for_joint(1), JointTrajectory), (T.EFFORT_COMMAND.for_joint(1), JointState))}
    g.enable()
    op.spin_for(10.0, lambda: len(seen["js"]) > 100)
    op.spin_for(1.0)  # the injectors match the readers

    def js(stamp, q=(0.1, 0.2), names=("joint_1", "joint_2")):
        return JointState(name=list(names), position=list(q), velocity=[0.0] * len(q), effort=[0.0] * len(q),
                          header=Header(stamp=to_time(stamp)))

    def traj(stamp, names, q):
        pt = JointTrajectoryPoint(positions=list(q), velocities=[0.0] * len(q), accelerations=[0.0] * len(q),
                                  effort=[0.0] * len(q) if len(names) == 1 else [])
        return JointTrajectory(header=Header(stamp=to_time(stamp)), joint_names=list(names), points=[pt])

    def wrench(stamp, f=(0.0, 0.0, 0.0), frame="base_link"):
        m = WrenchStamped()
        m.header.stamp, m.header.frame_id = to_time(stamp), frame
        m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = f
        return m

    def cmd(stamp, effort=(0.1,), names=("joint_1",)):
        return JointState(name=list(names), effort=list(effort), header=Header(stamp=to_time(stamp)))

    now = seen["js"][-1][0]
    old = now - 20 * T_ns  # on the cycle grid, but older than what every reader has accepted
    bad = {
        T.JOINT_STATES.name: [js(now, (NAN, 0.0)), js(now, (0.0, INF)), js(now, (0.1,), ("joint_1",)),
                              js(now, names=("joint_1", "joint_9")), js(old)],
        T.WRENCH.name: [wrench(now, (NAN, 0.0, 0.0)), wrench(now, (0.0, -INF, 0.0)), b"\x00\x01\x00\x00\x07",
                        wrench(now, frame="tool0"), wrench(old)],
        T.INTENTION.name: [traj(now, ("joint_1", "joint_2"), (NAN, 0.0)), traj(now, ("joint_1", "joint_2"), (INF, 0.0)),
                           traj(now, ("joint_1",), (0.0,)), traj(now, ("joint_2", "joint_1"), (0.0, 0.0)),
                           traj(old, ("joint_1", "joint_2"), (0.0, 0.0))],
        T.PLAYER_STATE.for_joint(1).name: [traj(now, ("joint_1",), (NAN,)), traj(now, ("joint_1",), (INF,)),
                                           traj(now, ("joint_1", "joint_2"), (0.0, 0.0)),
                                           traj(now, ("joint_3",), (0.0,)), traj(old, ("joint_1",), (0.0,))],
        T.EFFORT_COMMAND.for_joint(1).name: [cmd(now, (NAN,)), cmd(now, (INF,)), cmd(now, (0.1, 0.2)),
                                             cmd(now, names=("joint_2",)), cmd(old)],
    }
    for topic, msgs in bad.items():
        for m in msgs:
            pubs[topic].publish(m)
        out["sent"][topic] = len(msgs)
    t_sent = time.monotonic()
    op.spin_for(1.5)
    for name in ("sim_bridge", "joint_1_controller", "joint_2_controller", "intention_estimator"):
        d = wait_diag(op, name, lambda d: True, 3.0, after=t_sent + 0.5)
        out[name] = {"level": d[1], "values": d[3]} if d else None
    def genuine(key, names, n):
        """The real node's outputs: contract-shaped, finite, not one of the injected messages."""
        return [t for t, nm, v in seen[key] if nm == names and len(v) == n and all(map(math.isfinite, v))
                and not (t == old or (t == now and key == "cmd1" and v == (0.1,)))]

    out["outputs"] = {}
    for key, names, n in (("cmd1", ("joint_1",), 1), ("cmd2", ("joint_2",), 1), ("intent", ("joint_1", "joint_2"), 2)):
        stamps = genuine(key, names, n)
        out["outputs"][key] = {"n": len(stamps), "unique": len(set(stamps)),
                               "increasing": all(a < b for a, b in zip(stamps, stamps[1:]))}
    out["injected_stamp_in_outputs"] = sum(1 for key in ("cmd1", "cmd2", "intent") for t in genuine(key, (), 0) if t == old)
result(out)
