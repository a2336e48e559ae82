"""``module_emulator``: emulated joint modules and handle force sensor on a CAN bus (python-can, any interface).

A reader thread hands every frame to the ModuleEmulator core and sends its
answers; the module-side watchdogs run on the wall clock. Publishes
``human/intention_true`` (ground truth z_Hd, evaluation only) after each SYNC and
``/diagnostics`` (module states, injected faults, watchdog trips). Each
module-side timeout is logged with the time since the last valid command.
"""

from __future__ import annotations

import signal
import sys
import threading
import time

import can
from geometry_msgs.msg import PointStamped, WrenchStamped

from mrm_common import signal_cdr
from mrm_common import topics
from mrm_common.errors import MrmError
from mrm_common.ros.diagnostics import Diagnostics
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.qos import topic_qos
from mrm_common.ros.run_params import declare_common, load_node_scenario
from mrm_hw_bridge.settings import EMULATOR_FIELDS, finish
from mrm_hw_bridge.transport import open_bus
from mrm_sim.module_emulator.build import make_emulator


class ModuleEmulatorNode(MrmNode):
    """The module_emulator node (see module docstring)."""

    def __init__(self) -> None:
        super().__init__("module_emulator")
        self.p = finish(declare_common(self, EMULATOR_FIELDS))
        self.scenario, self.emu = make_emulator(self.p, load_node_scenario(self.p))
        self.bus = open_bus(self.p["interface"], self.p["channel"], self.p["bitrate"], **self.p["interface_args"])
        self.pub_truth = self.create_publisher(PointStamped, topics.HUMAN_INTENTION_TRUE.relative,
                                               topic_qos(topics.HUMAN_INTENTION_TRUE))
        self.pub_force_true = self.create_publisher(WrenchStamped, topics.HUMAN_FORCE_TRUE.relative,
                                                    topic_qos(topics.HUMAN_FORCE_TRUE))
        self.diag = Diagnostics(self, self._collect, self.p["diagnostics_period_s"])
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.error: str | None = None
        self._reported = 0
        # the CAN thread must answer a SYNC within a fraction of T: don't let the executor hold the GIL
        # for Python's default 5 ms switch interval
        sys.setswitchinterval(2e-4)
        self.thread = threading.Thread(target=self._run, name="can_rx", daemon=True)
        self.thread.start()
        self.get_logger().info(f"module_emulator: modules {[m.node for m in self.emu.modules]}, force sensor "
                               f"{self.emu.force_id}, T = {self.emu.period_s * 1e3:.3f} ms, command timeout "
                               f"{self.p['command_timeout_s'] * 1e3:.1f} ms (wall clock: {self.emu.modules[0].command_timeout_s * 1e3:.0f} ms), bus {self.bus.channel_info}")

    def _send_all(self, frames: list[can.Message]) -> None:
        for f in frames:
            try:
                self.bus.send(f)
            except can.CanError as exc:
                self.get_logger().warning(f"send failed: {exc}")

    def _run(self) -> None:
        while not self.stop.is_set():
            msg = self.bus.recv(0.001)
            now = time.monotonic()
            with self.lock:
                try:
                    before = self.emu.cycle
                    out = self.emu.receive(msg, now) if msg is not None else []
                    out += self.emu.poll(now)
                except MrmError as exc:  # the plant diverged: nothing sensible to emulate any more
                    self.error = str(exc)
                    for m in self.emu.modules:
                        m.torque = 0.0
                    self.get_logger().error(f"emulation stopped: {exc}")
                    return
                synced = self.emu.cycle != before
            self._send_all(out)
            if synced:
                self._publish_truth()
            self._report_timeouts()

    def _publish_truth(self) -> None:
        lockstep_stamp = self.emu.stamp_ns if self.p["lockstep"] else None  # set by the SYNC that got us here
        stamp = lockstep_stamp if lockstep_stamp is not None else self.get_clock().now().nanoseconds
        truth = self.emu.truth
        self.pub_truth.publish(signal_cdr.point_to_cdr(stamp, truth.z_hd))
        self.pub_force_true.publish(signal_cdr.force_to_cdr(stamp, truth.f))

    def _report_timeouts(self) -> None:
        trips = self.emu.timeouts
        lags = [lag for m in self.emu.modules for lag in m.detect_lag_s]
        for node, cmd_s, off_s in trips[self._reported:]:
            self.get_logger().warning(
                f"module {node}: command timeout, torque off {1e3 * (off_s - cmd_s):.1f} ms after its last valid "
                f"command (timeout {1e3 * self.emu.modules[0].command_timeout_s:.1f} ms; noticed "
                f"{1e3 * max(lags, default=0.0):.1f} ms after the timer at most)")
        self._reported = len(trips)

    def _collect(self) -> tuple[int, str, dict[str, str]]:
        with self.lock:
            emu = self.emu
            kv = {f"joint_{i + 1}_module": f"node {m.node} {m.state.name} torque {m.torque:.3f}"
                  for i, m in enumerate(emu.modules)}
            kv.update({"cycle": str(emu.cycle), "timeouts": str(len(emu.timeouts)),
                       "dropped_in": str(emu.faults.dropped_in), "dropped_out": str(emu.faults.dropped_out),
                       "corrupted": str(emu.faults.corrupted), "unknown_sent": str(emu.faults.unknown_sent),
                       "bus_off_events": str(emu.stats["bus_off"])})
            kv.update({f"rejected_{k}": str(v) for k, v in emu.codec.stats.rejected.items()})
            level = 2 if self.error else (1 if emu.timeouts or emu.stats["bus_off"] else 0)
        return level, self.error or "emulating", kv

    def close(self) -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not abort the clean-up
        self.stop.set()
        self.thread.join(timeout=1.0)
        self.bus.shutdown()


def main(args: list[str] | None = None) -> None:
    sys.exit(run_node(ModuleEmulatorNode, args, "module_emulator"))


if __name__ == "__main__":
    main()
