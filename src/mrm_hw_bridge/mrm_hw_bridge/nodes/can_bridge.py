"""``can_bridge``: python-can to the joint modules (contract: joint_states, wrench, robot_description,
effort_command, enable, estop, /diagnostics).

Real time: a timer at the control rate sends SYNC(k), waits up to
``feedback_deadline``·T for the modules' feedback, publishes ``joint_states`` and
``wrench`` stamped t_k; the command frames go out as soon as every player's t_k
command is in, at the latest at the next tick (the supervisor then applies the
newest command, or the safe torque for a stale one). Lockstep: cycle 0 starts once
``enable`` arrived and the players subscribed; the next SYNC is sent only once every command of the cycle arrived; waiting longer than
``lockstep_timeout_s`` stops the node with an error. estop sends torque-off
frames at once. Only data movement here: the logic is in CanBridgeCore.
"""

from __future__ import annotations

import sys
import time

import can
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from mrm_common import topics
from mrm_common.errors import MrmError, SafetyError
from mrm_common.signals import EffortCommand
from mrm_hw_bridge.build import make_bridge
from mrm_hw_bridge.nodes._ros import declare_and_validate, diagnostics, from_time, qos, to_time
from mrm_hw_bridge.settings import BRIDGE_PARAMS
from mrm_hw_bridge.transport import open_bus


class CanBridgeNode(Node):
    """The can_bridge node (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("can_bridge")
        self.p = declare_and_validate(self, BRIDGE_PARAMS)
        self.scenario, self.robot, self.core = make_bridge(self.p, clock=time.monotonic)
        self.n = self.core.n
        self.T_ns = self.core.config.period_ns
        self.lockstep = self.p["lockstep"]
        self.bus = open_bus(self.p["interface"], self.p["channel"], self.p["bitrate"], **self.p["interface_args"])
        self.log = can.Logger(self.p["can_log"]) if self.p["can_log"] else None
        self.core.origin_ns = 0 if self.lockstep else self.get_clock().now().nanoseconds
        self.core.supervisor.set_origin(self.core.origin_ns)
        self.sent_this_cycle = True
        self.failed: str | None = None
        self.pub_js = self.create_publisher(JointState, topics.JOINT_STATES.name, qos(topics.JOINT_STATES.qos))
        self.pub_wr = self.create_publisher(WrenchStamped, topics.WRENCH.name, qos(topics.WRENCH.qos))
        self.pub_rd = self.create_publisher(String, topics.ROBOT_DESCRIPTION.name, qos(topics.ROBOT_DESCRIPTION.qos))
        self.pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS.name, qos(topics.DIAGNOSTICS.qos))
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK.name, 10) if self.lockstep else None
        self.dropped: dict[str, int] = {}
        for i in range(1, self.n + 1):
            t = topics.EFFORT_COMMAND.for_joint(i)
            self.create_subscription(JointState, t.name, lambda m, i=i: self._on_command(i, m), qos(t.qos))
        self.create_subscription(Bool, topics.ENABLE.name, self._on_enable, qos(topics.ENABLE.qos))
        self.create_subscription(Bool, topics.ESTOP.name, self._on_estop, qos(topics.ESTOP.qos))
        self._publish_description()
        self.create_timer(self.p["diagnostics_period_s"], self._diagnostics)
        if self.lockstep:
            self.waiting_since = time.monotonic()
            self.create_timer(0.05, self._lockstep_watchdog)
            self.create_timer(0.2, self._lockstep_start)
        else:
            self.create_timer(self.T_ns * 1e-9, self._tick)
        self.get_logger().info(f"can_bridge: {self.n} modules {self.core.config.module_ids}, force sensor "
                               f"{self.core.config.force_id}, {1e9 / self.T_ns:.0f} Hz, "
                               f"{'lockstep' if self.lockstep else 'real time'}, bus {self.bus.channel_info}")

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

    def _drain(self, until: float | None) -> None:
        """Feed received frames to the core until the sample is complete or ``until`` (monotonic) passes."""
        while True:
            timeout = 0.0 if until is None else max(0.0, until - time.monotonic())
            if until is not None and self.core.sample_complete():
                timeout = 0.0
            msg = self.bus.recv(timeout)
            if msg is None:
                if until is None or self.core.sample_complete() or time.monotonic() >= until:
                    break
                continue
            if self.log is not None:
                self.log(msg)
            self.core.on_frame(msg, time.monotonic())
        if getattr(self.bus, "state", can.BusState.ACTIVE) == can.BusState.ERROR:
            self.core.set_bus_off(True)

    def _start_cycle(self, wait_s: float) -> None:
        self._drain(None)
        self._send(self.core.begin_cycle())
        self.sent_this_cycle = False
        self._drain(time.monotonic() + wait_s)
        js, wr = self.core.sample()
        stamp = to_time(js.stamp_ns)
        if self.pub_clock is not None:
            self.pub_clock.publish(Clock(clock=stamp))
        msg = JointState()
        msg.header.stamp = stamp
        msg.name = [topics.joint_name(i) for i in range(1, self.n + 1)]
        msg.position, msg.velocity, msg.effort = (js.position.tolist(), js.velocity.tolist(), js.effort.tolist())
        self.pub_js.publish(msg)
        w = WrenchStamped()
        w.header.stamp, w.header.frame_id = stamp, "base_link"
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in wr.force)
        self.pub_wr.publish(w)

    def _send_commands(self) -> None:
        if self.sent_this_cycle or self.core.cycle < 0:
            return
        for f in self.core.command_frames():
            self._send(f)
        self.sent_this_cycle = True

    # ------------------------------------------------------------------ real time
    def _tick(self) -> None:
        self._send_commands()  # deadline: whatever arrived (newest or stale → safe torque)
        self._start_cycle(self.p["feedback_deadline"] * self.T_ns * 1e-9)

    # ------------------------------------------------------------------ lockstep
    def _lockstep_start(self) -> None:
        if self.core.cycle < 0 and self.core.supervisor.state == "enabled" and \
                self.count_subscribers(topics.JOINT_STATES.name) >= self.n:
            self._lockstep_next()

    def _lockstep_next(self) -> None:
        self._start_cycle(self.p["lockstep_timeout_s"])
        if not self.core.sample_complete():
            self._fail(f"lockstep: feedback of cycle {self.core.cycle} incomplete after {self.p['lockstep_timeout_s']} s")
        self.waiting_since = time.monotonic()

    def _lockstep_watchdog(self) -> None:
        if self.core.cycle >= 0 and not self.sent_this_cycle and \
                time.monotonic() - self.waiting_since > self.p["lockstep_timeout_s"]:
            missing = sorted(set(range(1, self.n + 1)) - self.core._commanded)
            self._fail(f"lockstep: no command for cycle {self.core.cycle} from joints {missing} "
                       f"within {self.p['lockstep_timeout_s']} s")

    def _fail(self, why: str) -> None:
        self.failed = why
        self.get_logger().error(why + " — stopping (torque off)")
        self.core.set_estop(True)
        for f in self.core.off_frames():
            self._send(f)
        raise SystemExit(3)

    # ------------------------------------------------------------------ inputs
    def _on_command(self, i: int, msg: JointState) -> None:
        reason = None
        if len(msg.effort) != 1:
            reason = "length"
        elif msg.name and list(msg.name) != [topics.joint_name(i)]:
            reason = "joint_name"
        if reason:
            self.dropped[reason] = self.dropped.get(reason, 0) + 1
            return
        self.core.offer_command(EffortCommand(from_time(msg.header.stamp), i, float(msg.effort[0])))
        if self.core.commands_complete():
            self._send_commands()
            if self.lockstep:
                self._lockstep_next()

    def _on_enable(self, msg: Bool) -> None:
        try:
            self.core.set_enable(bool(msg.data))
            self.get_logger().info(f"enable = {bool(msg.data)}")
        except SafetyError as exc:
            self.get_logger().warning(str(exc))

    def _on_estop(self, msg: Bool) -> None:
        self.core.set_estop(bool(msg.data))
        if msg.data:
            for f in self.core.off_frames():
                self._send(f)
            self.get_logger().warning("estop: torque off frames sent")

    # ------------------------------------------------------------------ outputs
    def _publish_description(self) -> None:
        from mrm_sim.urdf import spec_to_urdf

        self.pub_rd.publish(String(data=spec_to_urdf(self.robot)))

    def _diagnostics(self) -> None:
        d = self.core.diagnostics(time.monotonic())
        values = dict(d.values)
        values.update({f"dropped_command_{k}": str(v) for k, v in self.dropped.items()})
        self.pub_diag.publish(diagnostics(self, "can_bridge", d.level, d.message, values))

    def close(self) -> None:
        try:
            for f in self.core.off_frames():
                self._send(f)
        finally:
            if self.log is not None:
                self.log.stop()
            self.bus.shutdown()


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = CanBridgeNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except RuntimeError:  # e.g. a publish racing the SIGINT shutdown of the context
        if rclpy.ok():
            raise
    except SystemExit as exc:
        code = int(exc.code or 0)
    except MrmError as exc:
        print(f"can_bridge: error: {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    sys.exit(code)


if __name__ == "__main__":
    main()
