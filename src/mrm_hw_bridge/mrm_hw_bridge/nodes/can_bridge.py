"""``can_bridge``: python-can to the joint modules (contract: joint_states, wrench, robot_description,
effort_command, enable, estop, /diagnostics; /clock in lockstep).

The run starts at the first ``enable = true`` (cycle 0), as sim_bridge's. Real time: a timer
at the control rate sends SYNC(k), waits up to ``feedback_deadline``·T for the feedback and
publishes ``joint_states``/``wrench`` stamped t_k; the command frames go out as soon as every
player's t_k command is in, at the latest at the next tick (the supervisor then applies the
newest command, or the safe torque for a stale one). Lockstep: SYNC(k+1) only once every command
of cycle k arrived; waiting longer than ``lockstep_timeout_s`` stops the run (exit code 3, torque
off); feedback is awaited as long (``lockstep_feedback_wait_s`` > 0: that long, for fault
injection; a missing frame is then lost, counted and held), no feedback at all for
``feedback_loss_cycles`` cycles stops the run. ``estop`` sends torque-off frames at once. The node stops after the scenario's duration
(``exit_when_done``). Only data movement here: the logic is in CanBridgeCore.
"""

from __future__ import annotations

import signal
import sys
import time

import can
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from mrm_common import topics as T
from mrm_common.errors import SafetyError
from mrm_common.messages import joint_names
from mrm_common.ros import convert
from mrm_common.ros.command_intake import intake_command
from mrm_common.ros.command_watch import make_command_authority, watch_command_publishers
from mrm_common.ros.diagnostics import Diagnostics, DropCounter, RateMeter
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.qos import topic_qos
from mrm_common.ros.run_params import declare_common, load_node_scenario
from mrm_hw_bridge.bridge.diagnostics import module_diagnostics
from mrm_hw_bridge.build import make_bridge
from mrm_hw_bridge.settings import BRIDGE_FIELDS, finish
from mrm_hw_bridge.transport import open_bus


LOCKSTEP_BURST_S = 0.02
"""Lockstep with ``lockstep_feedback_wait_s``: after the cycle's first feedback frame the rest must follow
within this time [s]."""


class _LoggedIO:
    """The node's bus for a protocol start-up: every frame sent and received goes to the CAN log."""

    def __init__(self, node: "CanBridgeNode") -> None:
        self.node = node

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.node._send(msg)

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
        self.scenario, self.robot, self.core = make_bridge(self.p, load_node_scenario(self.p), clock=time.monotonic)
        self.n, self.T_ns = self.core.n, self.core.config.period_ns
        self.n_cycles = int(round(self.scenario["duration_s"] * 1e9 / self.T_ns))
        self.names = joint_names(self.n)
        self.lockstep = bool(self.p["lockstep"])
        self.bus = open_bus(self.p["interface"], self.p["channel"], self.p["bitrate"], **self.p["interface_args"])
        self.log = can.Logger(self.p["can_log"]) if self.p["can_log"] else None
        self.core.codec.start(_LoggedIO(self))  # the protocol's start-up (CiA 402: NMT + SDO), logged
        self.started = False
        self.done = False
        self.sent_this_cycle = True
        self.wait_since = time.monotonic()
        self.resent = 0
        self.drops = DropCounter()
        self.authority = make_command_authority(self.n)
        self.rate = RateMeter()
        self.pub_js = self.create_publisher(JointState, T.JOINT_STATES.name, topic_qos(T.JOINT_STATES))
        self.pub_wr = self.create_publisher(WrenchStamped, T.WRENCH.name, topic_qos(T.WRENCH))
        self.pub_rd = self.create_publisher(String, T.ROBOT_DESCRIPTION.name, topic_qos(T.ROBOT_DESCRIPTION))
        self.pub_clock = self.create_publisher(Clock, T.CLOCK.name, topic_qos(T.CLOCK)) if self.lockstep else None
        self.pub_rd.publish(String(data=self.robot.to_urdf()))
        self.cmd_subs = []
        for i in range(1, self.n + 1):
            t = T.EFFORT_COMMAND.for_joint(i)
            self.cmd_subs.append(self.create_subscription(
                JointState, t.name, self.guard(lambda m, i=i: self.on_command(i, m)), topic_qos(t)))
        self.create_subscription(Bool, T.ENABLE.name, self.guard(self.on_enable), topic_qos(T.ENABLE))
        self.create_subscription(Bool, T.ESTOP.name, self.guard(self.on_estop), topic_qos(T.ESTOP))
        watch_command_publishers(self, self.authority)
        self.diag = Diagnostics(self, self.collect, self.p["diagnostics_period_s"],
                                parts=lambda: module_diagnostics(self.core))
        if self.lockstep:
            self.create_timer(0.05, self.guard(self.check_timeout))
        else:
            self.create_timer(self.T_ns * 1e-9, self.guard(self.on_timer))
        self.create_timer(0.1, self.guard(self.on_idle_timer))
        self.get_logger().info(f"{self.scenario.name}: {self.n} modules {self.core.config.module_ids}, force sensor "
                               f"{self.core.config.force_id}, {1e9 / self.T_ns:g} Hz, "
                               f"{'lockstep' if self.lockstep else 'real time'}, bus {self.bus.channel_info}; "
                               "waiting for enable")

    # ------------------------------------------------------------------ bus
    def _send(self, msg: can.Message) -> None:
        try:
            self.bus.send(msg)
        except can.CanError as exc:
            if not self.core.bus_off:
                self.get_logger().error(f"CAN send failed ({exc}): bus-off, all modules torque off until enable")
            self.core.set_bus_off(True)
            return
        if self.log is not None:
            msg.timestamp = time.time()
            self.log(msg)

    def _drain(self, until: float | None, burst_s: float | None = None) -> None:
        """Feed received frames to the core until the sample is complete or ``until`` (monotonic) passes;
        with ``burst_s``, at most that long after the cycle's first feedback frame (the modules answer
        a SYNC together: what is missing then was lost)."""
        while True:
            wait = 0.0 if until is None or self.core.sample_complete() else max(0.0, until - time.monotonic())
            msg = self.bus.recv(wait)
            if msg is None:
                if until is None or self.core.sample_complete() or time.monotonic() >= until:
                    break
                continue
            if self.log is not None:
                self.log(msg)
            dec = self.core.on_frame(msg)
            if burst_s is not None and until is not None and dec is not None and dec.kind in ("feedback", "force") \
                    and dec.values["Counter"] == self.core.cycle % 16:
                until = min(until, time.monotonic() + burst_s)
        self.core.note_bus_state(getattr(self.bus, "state", can.BusState.ACTIVE) == can.BusState.ERROR)

    def on_idle_timer(self) -> None:
        """Heartbeats and error reports between cycles; the CAN log reaches the disk at least every 0.1 s."""
        self._drain(None)
        self.flush_log()

    def flush_log(self) -> None:
        f = getattr(self.log, "file", None)
        if f is not None:
            try:
                f.flush()
            except (OSError, ValueError):
                pass

    # ------------------------------------------------------------------ the cycle
    def start_cycle(self, wait_s: float) -> None:
        self._drain(None)
        self._send(self.core.begin_cycle())
        self.sent_this_cycle = False
        burst = LOCKSTEP_BURST_S if self.lockstep and self.p["lockstep_feedback_wait_s"] > 0 else None
        self._drain(time.monotonic() + wait_s, burst)
        js, wr = self.core.sample()
        self.last_js, self.last_wr, self.resent = js, wr, 0
        if self.pub_clock is not None:
            self.pub_clock.publish(convert.clock_msg(js.stamp_ns))
        self.pub_js.publish(convert.joint_state_msg(js, self.names))
        self.pub_wr.publish(convert.wrench_msg(wr))
        self.rate.tick()
        self.wait_since = time.monotonic()

    def send_commands(self) -> None:
        if self.sent_this_cycle or self.core.cycle < 0:
            return
        for f in self.core.command_frames():
            self._send(f)
        self.sent_this_cycle = True

    def finished(self) -> bool:
        if self.core.cycle + 1 >= self.n_cycles:
            if not self.done:
                self.done = True
                self.send_commands()
                self.get_logger().info(f"run complete: {self.n_cycles} cycles")
                if self.p["exit_when_done"]:
                    self.request_stop(0)
            return True
        return False

    def start_run(self) -> None:
        self.started = True
        self.core.origin_ns = 0 if self.lockstep else self.get_clock().now().nanoseconds
        self.core.supervisor.set_origin(self.core.origin_ns)
        self.start_cycle(self.feedback_wait_s() if self.lockstep else self.p["feedback_deadline"] * self.T_ns * 1e-9)

    def on_timer(self) -> None:
        if not self.started or self.done:
            return
        self.send_commands()  # deadline: whatever arrived (newest or stale → safe torque)
        if not self.finished():
            self.start_cycle(self.p["feedback_deadline"] * self.T_ns * 1e-9)

    def step_lockstep(self) -> None:
        self.send_commands()
        if self.finished():
            return
        self.start_cycle(self.feedback_wait_s())
        self.check_feedback()

    def feedback_wait_s(self) -> float:
        """Lockstep: how long a cycle's feedback may take (default: as long as a command may)."""
        return self.p["lockstep_feedback_wait_s"] or self.p["lockstep_timeout_s"]

    def check_feedback(self) -> None:
        """Lockstep: a lost feedback frame is counted and held (as in real time); no feedback at all
        from any module for ``feedback_loss_cycles`` cycles stops the run."""
        if self.core.sample_complete():
            return
        if all(m.missing_cycles + 1 >= self.p["feedback_loss_cycles"] for m in self.core.modules):
            self.stop_with_error(f"lockstep: no module feedback for {self.p['feedback_loss_cycles']} cycles "
                                 f"(cycle {self.core.cycle}; {self.core.diagnostics(time.monotonic()).message})")

    def check_timeout(self) -> None:
        waited = time.monotonic() - self.wait_since
        if self.started and not self.done and not self.sent_this_cycle and waited > 1.0 and \
                waited - 1.0 > self.resent * 1.0:
            self.resent += 1  # a player that missed this cycle's joint_states (late DDS match) gets it again
            self.pub_js.publish(convert.joint_state_msg(self.last_js, self.names))
            self.pub_wr.publish(convert.wrench_msg(self.last_wr))
        if self.started and not self.done and not self.sent_this_cycle and \
                waited > self.p["lockstep_timeout_s"]:
            missing = sorted(set(range(1, self.n + 1)) - self.core.commanded)
            self.stop_with_error(f"lockstep timeout: no command for cycle {self.core.cycle} from "
                                 f"{', '.join(f'joint_{j}' for j in missing)} after {self.p['lockstep_timeout_s']} s")

    def stop_with_error(self, why: str) -> None:
        self.core.set_estop(True)
        for f in self.core.off_frames():
            self._send(f)
        self.request_stop(3, why + "; torque off, stopping the run")

    # ------------------------------------------------------------------ inputs
    def on_command(self, i: int, msg: JointState) -> None:
        if intake_command(self.drops, i, convert.effort_command_in(msg, i), self.started,
                          self.core.offer_command, self.authority, msg.header.frame_id) is None:
            return
        if self.core.commands_complete():
            if self.lockstep:
                self.step_lockstep()
            else:
                self.send_commands()

    def on_enable(self, msg: Bool) -> None:
        try:
            self.core.set_enable(bool(msg.data))
        except SafetyError as exc:
            self.get_logger().error(str(exc))
            return
        self.get_logger().info(f"enable = {bool(msg.data)} → {self.core.supervisor.state}")
        if msg.data and not self.started:
            self.start_run()

    def on_estop(self, msg: Bool) -> None:
        self.core.set_estop(bool(msg.data))
        if msg.data:
            for f in self.core.off_frames():
                self._send(f)
            self.flush_log()
        (self.get_logger().error if msg.data else self.get_logger().warn)(
            f"estop = {bool(msg.data)} → {self.core.supervisor.state}")

    # ------------------------------------------------------------------ diagnostics
    def collect(self) -> tuple[int, str, dict[str, str]]:
        d = self.core.diagnostics(time.monotonic())
        kv = {"mode": "lockstep" if self.lockstep else "realtime", "rate_hz": f"{self.rate.rate_hz():.1f}",
              "cycles_total": str(self.n_cycles), "started": str(self.started).lower(),
              "matched_joint_states_readers": str(self.pub_js.get_subscription_count()),
              "matched_effort_command_writers": ",".join(str(s.get_publisher_count()) for s in self.cmd_subs),
              **d.values, **self.drops.values(), **self.authority.status()}
        if self.authority.level() > d.level:
            return self.authority.level(), self.authority.message(), kv
        return d.level, d.message, kv

    def close(self) -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not abort the clean-up
        try:
            for f in self.core.off_frames():
                self._send(f)
        finally:
            if self.log is not None:
                self.log.stop()
            self.bus.shutdown()


def main(args: list[str] | None = None) -> None:
    sys.exit(run_node(CanBridgeNode, args, "can_bridge"))


if __name__ == "__main__":
    main()
