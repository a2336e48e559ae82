"""``sim_bridge`` node: the Pinocchio plant and the emulated human on the contract topics.

Only moves data between messages and the ROS-free run (:class:`~mrm_common.bridge_run.BridgeRun`
driving :class:`~mrm_sim.nodes.bridge_core.SimBridgeCore`): enable, estop, lockstep / real time,
the command lifetime (a late command is held, counted, and only past ``command_lifetime_s`` the
joint is damped), the lockstep timeout (exit code 3) and the end of the run (``exit_when_done``)
are decided there, as for can_bridge.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from geometry_msgs.msg import PointStamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from mrm_common import messages as M
from mrm_common import signal_cdr
from mrm_common import topics as T
from mrm_common.bridge_run import RUN_FIELDS, BridgeRun, RunEnd, arm_after_commands
from mrm_common.messages import joint_names
from mrm_common.ros import wire
from mrm_common.ros.command_intake import intake_command
from mrm_common.ros.command_watch import make_command_authority, watch_command_publishers
from mrm_common.ros.diagnostics import ERROR, OK, WARN, Diagnostics, DropCounter, RateMeter
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.params import apply_at_runtime
from mrm_common.ros.qos import topic_qos
from mrm_common.ros.run_params import declare_common, load_node_scenario
from mrm_common.safety import DEFAULT_WATCHDOG_S
from mrm_common.schema import Field
from mrm_sim.nodes.bridge_core import SimBridgeCore

BRIDGE_FIELDS = {
    **RUN_FIELDS,
    "safe_damping": Field("float", default=0.0, low=0.0, high=1e4,
                          doc="safe-torque damping [N·m·s/rad]; 0 = 5 % of each module's effort limit per rad/s"),
    "command_delay_periods": Field("int", default=1, low=0, high=1,
                                   doc="real time: 1 = the command answering sample k drives [t_k+1, t_k+2) "
                                       "(deterministic, as hardware: the plant is integrated right after a publish); "
                                       "0 = it drives [t_k, t_k+1) when it arrives within the period, else it is held "
                                       "(lockstep is always 0)"),
    "force_trip_cycles": Field("int", default=3, low=1, high=100000,
                               doc="ticks with |f| > b_f before the compliant stop"),
    "late_ticks": Field("str", default="slip", choices=("slip", "catch_up"),
                        doc="real time, ticks the bridge itself was late for: slip = the emulated time slips "
                            "(nothing integrated for them; slipped_cycles, real_time_factor < 1), as a simulator "
                            "under load; catch_up = stepped unpublished so the plant keeps wall time (as "
                            "hardware, where the robot moves on while the bridge stalls; missed_cycles)"),
    "command_wait_s": Field("float", default=DEFAULT_WATCHDOG_S, low=0.0, high=1.0,
                            doc="real time with late_ticks = slip: at a due tick whose answers (from joints still "
                                "answering) are not all in, the emulation waits up to this long for them, its "
                                "time slipping (waited_cycles; on hardware each a held command) [s] (default: the "
                                "default watchdog, the longest silence the safety layer tolerates: a process of "
                                "the graph paused that long, e.g. by the kernel's real-time throttling, is waited "
                                "for; 0 = hold at once)"),
}


class SimBridge(MrmNode):
    """The sim bridge node (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("sim_bridge")
        p = declare_common(self, BRIDGE_FIELDS)
        self.p = p
        apply_at_runtime(self, BRIDGE_FIELDS, self.p)
        self.scenario = load_node_scenario(p)
        self.core = SimBridgeCore(self.scenario, p["command_lifetime_s"], p["safe_damping"] or None,
                                  p["force_trip_cycles"], arm_after_commands(p["watchdog_arm_s"], self.scenario.rate_hz),
                                  command_delay_periods=0 if p["lockstep"] else int(p["command_delay_periods"]),
                                  watchdog_s=p["watchdog_s"], catch_up=p["late_ticks"] == "catch_up")
        self.n = self.core.n
        self.names = joint_names(self.n)
        self.lockstep = bool(p["lockstep"])
        self.sup = self.core.supervisor
        self.drops = DropCounter()
        self.authority = make_command_authority(self.n)
        self.rate = RateMeter()
        self.timeout_msg = ""
        self.run = BridgeRun(self.core, self.lockstep, p, self.on_end, self.log_at,
                             clock_ns=lambda: self.get_clock().now().nanoseconds, command_wait_s=p["command_wait_s"])
        self.core.sink = self.publish

        self.pub_js = self.create_publisher(JointState, T.JOINT_STATES.relative, topic_qos(T.JOINT_STATES))
        self.pub_wr = self.create_publisher(WrenchStamped, T.WRENCH.relative, topic_qos(T.WRENCH))
        self.pub_true = self.create_publisher(PointStamped, T.HUMAN_INTENTION_TRUE.relative, topic_qos(T.HUMAN_INTENTION_TRUE))
        self.pub_force_true = self.create_publisher(WrenchStamped, T.HUMAN_FORCE_TRUE.relative,
                                                    topic_qos(T.HUMAN_FORCE_TRUE))
        self.pub_desc = self.create_publisher(String, T.ROBOT_DESCRIPTION.relative, topic_qos(T.ROBOT_DESCRIPTION))
        self.pub_clock = (self.create_publisher(Clock, T.CLOCK.relative, topic_qos(T.CLOCK)) if self.lockstep else None)
        self.pub_desc.publish(String(data=self.core.robot.to_urdf()))
        for i in range(1, self.n + 1):
            topic = T.EFFORT_COMMAND.for_joint(i)
            self.create_subscription(JointState, topic.relative, self.guard(lambda m, i=i: self.on_command(i, m)),
                                     topic_qos(topic), raw=True)
        self.create_subscription(Bool, T.ENABLE.relative, self.guard(self.on_enable), topic_qos(T.ENABLE))
        self.create_subscription(Bool, T.ESTOP.relative, self.guard(self.on_estop), topic_qos(T.ESTOP))
        watch_command_publishers(self, self.authority)
        self.diag = Diagnostics(self, self.collect, p["diagnostics_period_s"])
        signal_cdr.warm_encoders(self.n)   # the cycle's CDR templates now, not in the first cycle
        self.create_background_timer(0.02, self.guard(lambda: self.run.poll_enable(self.count_publishers(T.ESTOP.relative))))
        if self.lockstep:
            self.create_timer(0.05, self.guard(self.run.check_timeout))
        else:
            self.run.tick_source = self.create_cycle_timer(self.core.period_ns * 1e-9, self.guard(self.run.on_timer))
        self.get_logger().info(f"{self.scenario.name}: {self.n} joints, {self.scenario.rate_hz:g} Hz, "
                               f"{'lockstep' if self.lockstep else 'real time'}, {self.core.n_cycles} cycles, "
                               f"command lifetime {p['command_lifetime_s'] * 1e3:g} ms; waiting for enable")

    # ---------------------------------------------------------------- inputs and outputs
    def on_end(self, end: RunEnd) -> None:
        if end.code:
            self.timeout_msg = end.message
        self.diag.publish_final()   # the run's last status (its final counts), complete or not
        self.request_stop(end.code, end.message)

    def on_enable(self, msg: Bool) -> None:
        self.run.on_enable(bool(msg.data), self.count_publishers(T.ESTOP.relative))

    def on_estop(self, msg: Bool) -> None:
        self.run.on_estop(bool(msg.data))

    def on_command(self, i: int, data: bytes) -> None:
        intake_command(self.drops, i, wire.effort_command_in(data, i), self.run.started, self.run.on_command,
                       self.authority, wire.command_credential(data))

    def publish(self, s) -> None:
        if self.pub_clock is not None:
            self.pub_clock.publish(M.encode_clock(s.stamp_ns))
        self.pub_js.publish(signal_cdr.joint_state_to_cdr(s.joint_state, self.names), s.joint_state)
        self.pub_wr.publish(signal_cdr.wrench_to_cdr(s.wrench), s.wrench)
        self.pub_true.publish(signal_cdr.point_to_cdr(s.stamp_ns, s.z_hd))
        self.pub_force_true.publish(signal_cdr.force_to_cdr(s.stamp_ns, s.force_true))
        self.rate.tick()

    # ---------------------------------------------------------------- diagnostics
    def collect(self) -> tuple[int, str, dict[str, str]]:
        lvl = self.sup.level()
        kv = {**self.run.values(), "rate_hz": f"{self.rate.rate_hz():.1f}", **self.drops.values(),
              **self.authority.status()}
        kv.update({f"wrench.{k}": v for k, v in self.core.wrench_source.state().items()})   # the observer's state
        if self.core.last_output is not None:
            kv["applied_effort"] = ",".join(f"{x:.6g}" for x in self.core.last_output.effort)
        if self.timeout_msg:
            return ERROR, self.timeout_msg, kv
        if self.authority.level() == ERROR:
            return ERROR, self.authority.message(), kv
        if not self.run.started:
            return WARN, "waiting for enable", kv
        if self.run.done:
            return max(lvl, OK), "run complete", kv
        msg = {0: "running", 1: f"{self.sup.state}", 2: f"{self.sup.state}"}[lvl]
        if self.sup.stale_joints:
            msg = f"stale command on joint(s) {kv['stale_joints']} (older than the lifetime): damping"
        return lvl if lvl in (OK, WARN, ERROR) else ERROR, msg, kv

    def close(self) -> None:
        self.run.close()
        if self.p["stats_file"]:
            stats = {"n_joints": self.n, **self.run.stats(), "worst_diagnostics_ms": self.diag.worst_publish_ms,
                     **self.authority.status()}
            Path(self.p["stats_file"]).write_text(json.dumps(stats, indent=1))


def main(args: list[str] | None = None) -> None:
    """``ros2 run mrm_sim sim_bridge``."""
    sys.exit(run_node(SimBridge, args, "sim_bridge"))


if __name__ == "__main__":
    main()
