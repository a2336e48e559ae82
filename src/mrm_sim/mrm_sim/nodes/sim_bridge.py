"""``sim_bridge`` node: the Pinocchio plant and the emulated human on the contract topics.

Only moves data between messages and :class:`~mrm_sim.nodes.bridge_core.SimBridgeCore`.
The run starts at the first ``enable = true`` (tick 0). Real time: a timer at the control
rate; each tick applies the newest commands (stale after ``stale_periods`` periods → safe
torque) and publishes ``joint_states``/``wrench`` stamped on the tick grid. Lockstep: tick
k+1 only once every player's command for t_k arrived; ``/clock`` carries t_k; waiting
longer than ``lockstep_timeout_s`` stops the run with an error (exit code 3). The bridge
exits by itself after the scenario's duration (``exit_when_done``).
"""

from __future__ import annotations

import json
import sys
import time
from collections import deque
from pathlib import Path

from geometry_msgs.msg import PointStamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from mrm_common.errors import SafetyError
from mrm_common import messages as M
from mrm_common.messages import joint_names
from mrm_common.ros import wire
from mrm_common.ros.command_intake import intake_command
from mrm_common.ros.command_watch import make_command_authority, watch_command_publishers
from mrm_common.ros.diagnostics import ERROR, OK, WARN, Diagnostics, DropCounter, RateMeter
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.qos import topic_qos
from mrm_common.ros.run_params import declare_common, load_node_scenario
from mrm_common.schema import Field
from mrm_common import topics as T
from mrm_sim.nodes.bridge_core import SimBridgeCore
from mrm_sim.nodes.latency import LatencyStats, TickMonitor

BRIDGE_FIELDS = {
    "lockstep_timeout_s": Field("float", default=10.0, low=0.05, high=3600.0,
                                doc="lockstep: longest wait for a cycle's commands before the run stops [s]"),
    "stale_periods": Field("int", default=2, low=1, high=1000,
                           doc="a command older than this many periods is stale → safe torque"),
    "safe_damping": Field("float", default=0.0, low=0.0, high=1e4,
                          doc="safe-torque damping [N·m·s/rad]; 0 = 5 % of each module's effort limit per rad/s"),
    "force_trip_cycles": Field("int", default=3, low=1, high=100000,
                               doc="ticks with |f| > b_f before the compliant stop"),
    "watchdog_arm_s": Field("float", default=0.5, low=0.0, high=60.0,
                            doc="time a joint delivers commands after enable before a stale command latches "
                                "it in damping [s] (start-up transient: damping, not latched)"),
    "exit_when_done": Field("bool", default=True, doc="stop the node after the scenario's duration"),
    "stats_file": Field("str", default="", doc="write timing statistics (JSON) here at exit ('' = none)"),
}


class SimBridge(MrmNode):
    """The sim bridge node (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("sim_bridge")
        p = declare_common(self, BRIDGE_FIELDS)
        self.p = p
        self.scenario = load_node_scenario(p)
        arm = max(1, int(round(p["watchdog_arm_s"] * self.scenario.rate_hz)))
        self.core = SimBridgeCore(self.scenario, p["stale_periods"], p["safe_damping"] or None, p["force_trip_cycles"],
                                  arm)
        self.n = self.core.n
        self.names = joint_names(self.n)
        self.lockstep = bool(p["lockstep"])
        self.T = self.core.period_ns
        self.sup = self.core.supervisor
        self.drops = DropCounter()
        self.authority = make_command_authority(self.n)
        self.rate = RateMeter()
        self.latency = LatencyStats(self.n)
        self.started = False
        self.done = False
        self.recent: deque[int] = deque(maxlen=8)
        self.wait_since = 0.0
        self.estop_heard = False
        self.start_pending = False
        self.timeout_msg = ""
        self.published_stamps: deque[int] = deque(maxlen=64)
        self.ticks = TickMonitor()
        self.stale_published: dict[int, int] = {}
        self.estop_wall: float | None = None
        self.estop_reaction_wall_s: float | None = None
        self.pending_enable: float | None = None

        self.pub_js = self.create_publisher(JointState, T.JOINT_STATES.name, topic_qos(T.JOINT_STATES))
        self.pub_wr = self.create_publisher(WrenchStamped, T.WRENCH.name, topic_qos(T.WRENCH))
        self.pub_true = self.create_publisher(PointStamped, T.HUMAN_INTENTION_TRUE.name, topic_qos(T.HUMAN_INTENTION_TRUE))
        self.pub_force_true = self.create_publisher(WrenchStamped, T.HUMAN_FORCE_TRUE.name,
                                                    topic_qos(T.HUMAN_FORCE_TRUE))
        self.pub_desc = self.create_publisher(String, T.ROBOT_DESCRIPTION.name, topic_qos(T.ROBOT_DESCRIPTION))
        self.pub_clock = (self.create_publisher(Clock, T.CLOCK.name, topic_qos(T.CLOCK)) if self.lockstep else None)
        self.pub_desc.publish(String(data=self.core.robot.to_urdf()))
        for i in range(1, self.n + 1):
            topic = T.EFFORT_COMMAND.for_joint(i)
            self.create_subscription(JointState, topic.name, self.guard(lambda m, i=i: self.on_command(i, m)),
                                     topic_qos(topic), raw=True)
        self.create_subscription(Bool, T.ENABLE.name, self.guard(self.on_enable), topic_qos(T.ENABLE))
        self.create_subscription(Bool, T.ESTOP.name, self.guard(self.on_estop), topic_qos(T.ESTOP))
        watch_command_publishers(self, self.authority)
        self.diag = Diagnostics(self, self.collect, p["diagnostics_period_s"])
        self.create_timer(0.02, self.guard(self.check_pending_enable))
        if self.lockstep:
            self.create_timer(0.05, self.guard(self.check_timeout))
        else:
            self.timer = self.create_timer(self.T * 1e-9, self.guard(self.on_timer))
        self.get_logger().info(f"{self.scenario.name}: {self.n} joints, {self.scenario.rate_hz:g} Hz, "
                               f"{'lockstep' if self.lockstep else 'real time'}, {self.core.n_cycles} cycles; "
                               "waiting for enable")

    # ---------------------------------------------------------------- inputs
    def now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def tick_ref_ns(self) -> int:
        """Stamp of the newest published tick (commands are judged against it)."""
        return self.core.stamp(max(self.core.k, 0)) if self.started else 0

    def on_enable(self, msg: Bool) -> None:
        if msg.data and not self.estop_heard:
            # a latched estop may still be on its way (transient-local samples arrive in any
            # order): hold the enable until the estop state is known (see check_pending_enable)
            self.pending_enable = time.monotonic()
            return
        self.apply_enable(bool(msg.data))

    def apply_enable(self, value: bool) -> None:
        self.pending_enable = None
        if value:
            self.stale_published.clear()
        try:
            self.sup.set_enable(value, self.tick_ref_ns())
        except SafetyError as exc:
            self.get_logger().error(str(exc))
            return
        self.get_logger().info(f"enable = {value} → {self.sup.state}")
        if value and not self.started:
            if self.lockstep:
                self.start_run()
            else:
                self.start_pending = True  # tick 0 = the next timer tick: the grid follows the timer's phase

    def check_pending_enable(self) -> None:
        """Apply a held enable once the estop state is known, or no estop publisher shows up."""
        if self.pending_enable is None:
            return
        waited = time.monotonic() - self.pending_enable
        if self.estop_heard or (self.count_publishers(T.ESTOP.name) == 0 and waited > 0.2) or waited > 1.0:
            self.apply_enable(True)

    def on_estop(self, msg: Bool) -> None:
        self.estop_heard = True
        was = self.sup.estop_latched
        self.sup.set_estop(bool(msg.data), self.tick_ref_ns())
        if msg.data and not was:
            self.estop_wall = time.monotonic()
            self.estop_reaction_wall_s = None
        if msg.data:
            self.get_logger().error(f"estop = true → {self.sup.state} (torque off)")
        elif was:
            self.get_logger().warn(f"estop = false → {self.sup.state} (enable needed)")
        if self.pending_enable is not None:
            self.check_pending_enable()

    def on_command(self, i: int, data: bytes) -> None:
        def offer(c) -> str | None:
            return self.sup.offer_command(i, c.effort, c.stamp_ns, self.tick_ref_ns(), self.core.oldest_current_ns())

        cmd = intake_command(self.drops, i, wire.effort_command_in(data, i), self.started, offer, self.authority,
                             wire.command_credential(data))
        if cmd is None:
            return
        k = (cmd.stamp_ns - self.core.origin_ns) // self.T
        if self.latency.command(k, i, time.perf_counter_ns()) and self.lockstep and k == self.core.k:
            self.step_lockstep()

    # ---------------------------------------------------------------- the cycle
    def start_run(self) -> None:
        self.started = True
        self.ticks.armed = True
        origin = 0 if self.lockstep else self.now_ns()
        self.publish(self.core.start(origin))
        self.t_start = time.monotonic()

    def publish(self, s) -> None:
        if self.pub_clock is not None:
            self.pub_clock.publish(M.encode_clock(s.stamp_ns))
        self.pub_js.publish(M.joint_state_to_cdr(s.joint_state, self.names))
        self.pub_wr.publish(M.wrench_to_cdr(s.wrench))
        self.latency.published(s.k, time.perf_counter_ns())
        self.core.mark_published(s.k)
        self.published_stamps.append(s.stamp_ns)
        self.pub_true.publish(M.encode_point_stamped(s.stamp_ns, s.z_hd))
        self.pub_force_true.publish(M.encode_wrench_stamped(s.stamp_ns, s.force_true))
        self.rate.tick()
        self.wait_since = time.monotonic()

    @property
    def missed(self) -> int:
        return self.ticks.missed_count

    def finished(self) -> bool:
        if self.core.k + 1 >= self.core.n_cycles:
            if not self.done:
                self.done = True
                self.get_logger().info(f"run complete: {self.core.n_cycles} cycles, {self.missed} missed")
                if self.p["exit_when_done"]:
                    self.request_stop(0)
            return True
        return False

    def step_lockstep(self) -> None:
        if self.finished():
            return
        self.publish(self.advance())

    def check_timeout(self) -> None:
        if not self.started or self.done or self.exit_code is not None:
            return
        waited = time.monotonic() - self.wait_since
        if waited > self.p["lockstep_timeout_s"]:
            missing = self.latency.missing(self.core.k)
            self.timeout_msg = (f"lockstep timeout: no command for cycle {self.core.k} from "
                                f"{', '.join(f'joint_{j}' for j in missing)} after {waited:.2f} s; stopping the run")
            self.diag.publish()
            self.request_stop(3, self.timeout_msg)

    def on_timer(self) -> None:
        t_in = self.ticks.enter()
        try:
            self._on_timer()
        finally:
            if self.started:
                self.ticks.exit(t_in, self.core.k)

    def _on_timer(self) -> None:
        if self.start_pending:
            self.start_pending = False
            self.start_run()
            return
        if not self.started or self.done:
            return
        due = (self.now_ns() - self.core.origin_ns + self.T // 2) // self.T  # nearest tick: robust to jitter
        if due <= self.core.k:
            return
        while self.core.k < due - 1 and not self.finished():
            self.advance()  # a missed tick: the plant keeps wall time, nothing is published
            self.ticks.missed(self.core.k)
        if not self.finished():
            self.publish(self.advance())

    def advance(self):
        before = len(self.sup.stale_at_ns)
        s = self.core.advance()
        if len(self.sup.stale_at_ns) > before:
            for j in self.sup.stale_at_ns:
                if j not in self.stale_published:
                    last = self.sup.last_command_stamp(j) or 0
                    self.stale_published[j] = sum(1 for t in self.published_stamps if t > last)
        if self.estop_wall is not None and self.estop_reaction_wall_s is None and self.sup.torque_off_at_ns is not None:
            self.estop_reaction_wall_s = time.monotonic() - self.estop_wall
        return s

    # ---------------------------------------------------------------- diagnostics
    def collect(self) -> tuple[int, str, dict[str, str]]:
        lvl = self.sup.level()
        kv = {"mode": "lockstep" if self.lockstep else "realtime", "cycle": str(self.core.k),
              "cycles_total": str(self.core.n_cycles), "rate_hz": f"{self.rate.rate_hz():.1f}",
              "missed_cycles": str(self.missed), **self.sup.status(), **self.drops.values(),
              **self.latency.values(), **self.authority.status()}
        for j, count in self.stale_published.items():
            kv[f"joint_{j}_stale_after_published_cycles"] = str(count)
        if self.core.last_output is not None:
            kv["applied_effort"] = ",".join(f"{x:.6g}" for x in self.core.last_output.effort)
        if self.sup.estop_at_ns is not None and self.sup.torque_off_at_ns is not None:
            # estop_at = newest published tick at receipt, torque_off_at = the tick the zero torque starts:
            # one period = torque off from the very next tick
            kv["estop_to_torque_off_s"] = f"{(self.sup.torque_off_at_ns - self.sup.estop_at_ns) * 1e-9:.6f}"
            if self.estop_reaction_wall_s is not None:
                kv["estop_reaction_wall_s"] = f"{self.estop_reaction_wall_s:.6f}"
        if self.timeout_msg:
            return ERROR, self.timeout_msg, kv
        if self.authority.level() == ERROR:
            return ERROR, self.authority.message(), kv
        if not self.started:
            return WARN, "waiting for enable", kv
        if self.done:
            return max(lvl, OK), "run complete", kv
        msg = {0: "running", 1: f"{self.sup.state}", 2: f"{self.sup.state}"}[lvl]
        if self.sup.stale_joints:
            msg = f"stale command on joint(s) {kv['stale_joints']}: damping"
        return lvl if lvl in (OK, WARN, ERROR) else ERROR, msg, kv

    def close(self) -> None:
        if self.p["stats_file"]:
            stats = {"n_joints": self.n, "rate_hz": self.scenario.rate_hz, "cycles": self.core.k + 1,
                     "missed_cycles": self.missed, **self.ticks.summary(), **self.latency.summary(),
                     "worst_diagnostics_ms": self.diag.worst_publish_ms, **self.authority.status()}
            if self.started:
                stats["wall_s"] = time.monotonic() - self.t_start
            Path(self.p["stats_file"]).write_text(json.dumps(stats, indent=1))


def main(args: list[str] | None = None) -> None:
    """``ros2 run mrm_sim sim_bridge``."""
    sys.exit(run_node(SimBridge, args, "sim_bridge"))


if __name__ == "__main__":
    main()
