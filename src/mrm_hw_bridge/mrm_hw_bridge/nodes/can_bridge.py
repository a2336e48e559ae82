"""``can_bridge``: python-can to the joint modules (contract: joint_states, wrench, robot_description,
effort_command, enable, estop, /diagnostics; /clock in lockstep).

Only moves data between messages and the ROS-free run: :class:`~mrm_common.bridge_run.BridgeRun`
(enable, estop, lockstep / real time, command lifetime, lockstep timeout, end of the run; the same
as sim_bridge's) driving :class:`~mrm_hw_bridge.bridge.can_cycle.CanCycle` (SYNC, feedback, command
frames; the logic of the frames is in CanBridgeCore). Real time: a timer at the control rate; each
cycle waits up to ``feedback_deadline``·T for the feedback. Lockstep: feedback is awaited as long as
a command may (``lockstep_feedback_wait_s`` > 0: that long, for fault injection; a missing frame is
then lost, counted and held); no feedback at all for ``feedback_loss_cycles`` cycles stops the run.
``estop`` sends torque-off frames at once.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from pathlib import Path

import can
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from mrm_common import messages as M
from mrm_common import signal_cdr
from mrm_common import topics as T
from mrm_common.bridge_run import BridgeRun, RunEnd
from mrm_common.messages import joint_names
from mrm_common.ros import wire
from mrm_common.ros.command_intake import intake_command
from mrm_common.ros.command_watch import make_command_authority, watch_command_publishers
from mrm_common.ros.diagnostics import Diagnostics, DropCounter, RateMeter
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.params import apply_at_runtime
from mrm_common.ros.qos import topic_qos
from mrm_common.ros.run_params import declare_common, load_node_scenario
from mrm_hw_bridge.bridge.can_cycle import CanCycle
from mrm_hw_bridge.bridge.diagnostics import module_diagnostics
from mrm_hw_bridge.build import make_bridge
from mrm_hw_bridge.settings import BRIDGE_FIELDS, finish
from mrm_hw_bridge.transport import open_bus

RESEND_AFTER_S = 1.0
"""Lockstep: a cycle's joint_states go out again after this long without every command [s]
(a player that missed it through a late DDS match gets it again)."""


class _LoggedIO:
    """The node's bus for a protocol start-up: every frame sent and received goes to the CAN log."""

    def __init__(self, node: "CanBridgeNode") -> None:
        self.node = node

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.node.cycle.send(msg)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        msg = self.node.bus.recv(timeout)
        if msg is not None and self.node.log is not None:
            self.node.log(msg)
        return msg


class CanBridgeNode(MrmNode):
    """The can_bridge node (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("can_bridge")
        self.p = finish(declare_common(self, BRIDGE_FIELDS))
        apply_at_runtime(self, BRIDGE_FIELDS, self.p)
        self.scenario, self.robot, self.core = make_bridge(self.p, load_node_scenario(self.p), clock=time.monotonic)
        self.n, self.T_ns = self.core.n, self.core.config.period_ns
        self.names = joint_names(self.n)
        self.lockstep = bool(self.p["lockstep"])
        self.bus = open_bus(self.p["interface"], self.p["channel"], self.p["bitrate"], **self.p["interface_args"])
        self.log = can.Logger(self.p["can_log"]) if self.p["can_log"] else None
        self.resent = 0
        self.drops = DropCounter()
        self.authority = make_command_authority(self.n)
        self.rate = RateMeter()
        n_cycles = (sys.maxsize if self.p["run_until_stopped"]  # real modules: until stopped
                    else int(round(self.scenario["duration_s"] * 1e9 / self.T_ns)))
        burst = self.lockstep and self.p["lockstep_feedback_wait_s"] > 0
        self.cycle = CanCycle(self.core, self.bus, n_cycles, self.publish, self.log, burst,
                              on_bus_error=self.get_logger().error)
        self.core.codec.start(_LoggedIO(self))  # the protocol's start-up (CiA 402: NMT + SDO), logged
        self.run = BridgeRun(self.cycle, self.lockstep, self.p, self.on_end, self.log_at, self.feedback_wait_s,
                             clock_ns=lambda: self.get_clock().now().nanoseconds)
        self.pub_js = self.create_publisher(JointState, T.JOINT_STATES.relative, topic_qos(T.JOINT_STATES))
        self.pub_wr = self.create_publisher(WrenchStamped, T.WRENCH.relative, topic_qos(T.WRENCH))
        self.pub_rd = self.create_publisher(String, T.ROBOT_DESCRIPTION.relative, topic_qos(T.ROBOT_DESCRIPTION))
        self.pub_clock = self.create_publisher(Clock, T.CLOCK.relative, topic_qos(T.CLOCK)) if self.lockstep else None
        self.pub_rd.publish(String(data=self.robot.to_urdf()))
        self.cmd_subs = []
        for i in range(1, self.n + 1):
            t = T.EFFORT_COMMAND.for_joint(i)
            self.cmd_subs.append(self.create_subscription(   # raw CDR: decoded by wire, as sim_bridge does
                JointState, t.relative, self.guard(lambda m, i=i: self.on_command(i, m)), topic_qos(t), raw=True))
        self.create_subscription(Bool, T.ENABLE.relative, self.guard(self.on_enable), topic_qos(T.ENABLE))
        self.create_subscription(Bool, T.ESTOP.relative, self.guard(self.on_estop), topic_qos(T.ESTOP))
        watch_command_publishers(self, self.authority)
        signal_cdr.warm_encoders(self.n)   # the cycle's CDR templates now, not in the first cycle
        self.diag = Diagnostics(self, self.collect, self.p["diagnostics_period_s"],
                                parts=lambda: module_diagnostics(self.core))
        self.create_background_timer(0.02, self.guard(lambda: self.run.poll_enable(self.count_publishers(T.ESTOP.relative))))
        if self.lockstep:
            self.create_timer(0.05, self.guard(self.check_timeout))
        else:
            self.run.tick_source = self.create_cycle_timer(self.T_ns * 1e-9, self.guard(self.run.on_timer))
        self.create_background_timer(0.1, self.guard(self.on_idle_timer))
        self.get_logger().info(f"{self.scenario.name}: {self.n} modules {self.core.config.module_ids}, force sensor "
                               f"{self.core.config.force_id}, {1e9 / self.T_ns:g} Hz, "
                               f"{'lockstep' if self.lockstep else 'real time'}, command lifetime "
                               f"{self.p['command_lifetime_s'] * 1e3:g} ms, bus {self.bus.channel_info}; "
                               "waiting for enable")

    # ------------------------------------------------------------------ run
    def on_end(self, end: RunEnd) -> None:
        self.diag.publish_final()   # the run's last status (its final counts), complete or not
        self.request_stop(end.code, end.message)

    def feedback_wait_s(self) -> float:
        """How long a cycle may wait for its feedback [s] (lockstep default: as long as a command may)."""
        if self.lockstep:
            return self.p["lockstep_feedback_wait_s"] or self.p["lockstep_timeout_s"]
        return self.p["feedback_deadline"] * self.T_ns * 1e-9

    def publish(self, js, wr) -> None:
        self.resent = 0
        if self.pub_clock is not None:
            self.pub_clock.publish(M.encode_clock(js.stamp_ns))
        self._publish_sample(js, wr)
        self.rate.tick()
        if self.lockstep:
            self.check_feedback()

    def on_idle_timer(self) -> None:
        """Heartbeats and error reports between cycles; the CAN log reaches the disk at least every 0.1 s."""
        self.cycle.drain(None)
        self.cycle.flush_log()

    def check_feedback(self) -> None:
        """Lockstep: a lost feedback frame is counted and held (as in real time); no feedback at all
        from any module for ``feedback_loss_cycles`` cycles stops the run."""
        if self.core.sample_complete():
            return
        if all(m.missing_cycles + 1 >= self.p["feedback_loss_cycles"] for m in self.core.modules):
            self.run.stop_with_error(f"lockstep: no module feedback for {self.p['feedback_loss_cycles']} cycles "
                                     f"(cycle {self.core.cycle}; {self.core.diagnostics(time.monotonic()).message})")

    def check_timeout(self) -> None:
        waited = self.run.waited_s()
        if self.run.started and not self.run.done and not self.cycle.sent_this_cycle and \
                waited > RESEND_AFTER_S * (1 + self.resent) and self.cycle.last_sample is not None:
            self.resent += 1
            self._publish_sample(*self.cycle.last_sample)
        self.run.check_timeout()

    def _publish_sample(self, js, wr) -> None:
        """The sample as CDR bytes (the contract's encoders: no message objects on the cycle's path)."""
        self.pub_js.publish(signal_cdr.joint_state_to_cdr(js, self.names), js)
        self.pub_wr.publish(signal_cdr.wrench_to_cdr(wr), wr)

    # ------------------------------------------------------------------ inputs
    def on_command(self, i: int, data: bytes) -> None:
        intake_command(self.drops, i, wire.effort_command_in(data, i), self.run.started, self.run.on_command,
                       self.authority, wire.command_credential(data))

    def on_enable(self, msg: Bool) -> None:
        self.run.on_enable(bool(msg.data), self.count_publishers(T.ESTOP.relative))

    def on_estop(self, msg: Bool) -> None:
        self.run.on_estop(bool(msg.data))

    # ------------------------------------------------------------------ diagnostics
    def collect(self) -> tuple[int, str, dict[str, str]]:
        d = self.core.diagnostics(time.monotonic())
        kv = {**self.run.values(), "rate_hz": f"{self.rate.rate_hz():.1f}",
              "matched_joint_states_readers": str(self.pub_js.get_subscription_count()),
              "matched_effort_command_writers": ",".join(str(s.get_publisher_count()) for s in self.cmd_subs),
              "tx_queue_full_retries": str(self.cycle.tx.retries), "tx_queue_full_dropped": str(self.cycle.tx.dropped),
              **d.values, **self.drops.values(), **self.authority.status()}
        if self.authority.level() > d.level:
            return self.authority.level(), self.authority.message(), kv
        return d.level, d.message, kv

    def close(self) -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not abort the clean-up
        try:
            self.cycle.torque_off()
            self.run.close()
            if self.p["stats_file"]:
                stats = {"n_joints": self.n, **self.run.stats(), "can": dict(self.core.counters)}
                Path(self.p["stats_file"]).write_text(json.dumps(stats, indent=1))
        finally:
            if self.log is not None:
                self.log.stop()
            self.bus.shutdown()


def main(args: list[str] | None = None) -> None:
    sys.exit(run_node(CanBridgeNode, args, "can_bridge"))


if __name__ == "__main__":
    main()
