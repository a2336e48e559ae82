"""``intention_estimator`` node: q̂ (``intention``) and ẑ_Hd (``intention_cartesian``) at t_k.

Pairs ``joint_states``(k) with ``wrench``(k) by stamp and calls the estimator core
(:func:`mrm_control.estimator_factory.make_estimator`) once per tick, in stamp order.
Bad inputs are dropped and counted; a ``joint_states`` whose wrench never comes is
dropped (``unpaired``) once a newer complete pair has been processed.
"""

from __future__ import annotations

import sys
import time

from geometry_msgs.msg import PointStamped, WrenchStamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from mrm_common import topics as T
from mrm_common import signal_cdr
from mrm_common.messages import joint_names
from mrm_common.ros import convert, wire
from mrm_common.safety import DEFAULT_COMMAND_LIFETIME_S
from mrm_common.ros.diagnostics import OK, Diagnostics, DropCounter, RateMeter
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.qos import topic_qos
from mrm_common.ros.run_params import declare_common, load_node_scenario
from mrm_common.schema import Field
from mrm_common.signals import JointStateSample, WrenchSample
from mrm_control.nodes.player_core import NewRunDetector, skip_late
from mrm_control.estimator_factory import make_estimator
from mrm_description.robot_spec import load_robot


class IntentionEstimatorNode(MrmNode):
    """The intention estimator on the contract topics."""

    def __init__(self) -> None:
        super().__init__("intention_estimator")
        p = declare_common(self, {"late_after_s": Field(
            "float", default=DEFAULT_COMMAND_LIFETIME_S, low=0.0, high=10.0,
            doc="real time: a sample older than this [s] when complete is skipped (late) if newer ones are in: the "
                "bridge's command lifetime (default: its default), past which no answer is applied")})
        sc = load_node_scenario(p)

        robot = load_robot(sc.robot_path)
        self.n = robot.n
        self.names = joint_names(self.n)
        self.period_ns = int(round(1e9 / sc.rate_hz))
        self.late_ns = None if p["lockstep"] else p["late_after_s"] * 1e9
        self.estimator = make_estimator(sc, robot, lockstep=bool(p["lockstep"]))
        self.drops = DropCounter()
        self.new_run = NewRunDetector(self.period_ns)
        self.rate = RateMeter()
        self._js: dict[int, JointStateSample] = {}
        self._wr: dict[int, WrenchSample] = {}
        self.last_done: int | None = None
        self.last_js: int | None = None
        self.last_wr: int | None = None
        self.pub_int = self.create_publisher(JointTrajectory, T.INTENTION.relative, topic_qos(T.INTENTION))
        self.pub_cart = self.create_publisher(PointStamped, T.INTENTION_CARTESIAN.relative, topic_qos(T.INTENTION_CARTESIAN))
        self.create_subscription(JointState, T.JOINT_STATES.relative, self.guard(self.on_js), topic_qos(T.JOINT_STATES), raw=True)
        self.create_subscription(WrenchStamped, T.WRENCH.relative, self.guard(self.on_wrench), topic_qos(T.WRENCH), raw=True)
        self.diag = Diagnostics(self, self.collect, p["diagnostics_period_s"])
        signal_cdr.warm_encoders(self.n)   # the cycle's CDR templates now, not in the first cycle
        self.get_logger().info(f"{type(self.estimator).__name__}: {self.n} joints, {sc.rate_hz:g} Hz")

    def _stale(self, stamp: int, last: int | None) -> bool:
        return last is not None and (stamp <= last or (stamp - last) % self.period_ns != 0)

    def on_js(self, data: bytes) -> None:
        js, reason = wire.joint_state_in(data, self.n)
        if js is not None and self._stale(js.stamp_ns, self.last_js):
            if not self.new_run.rejected(js.stamp_ns):
                js, reason = None, convert.STALE
            else:  # the bridge started a new run (restart): start the estimate again
                self.get_logger().warn(f"joint_states restarted at stamp {js.stamp_ns} (new run): estimator reset")
                self.last_wr, self._js, self._wr = None, {}, {}
                self.estimator.reset()
        if js is None:
            self.drops.drop(T.JOINT_STATES.name, reason)
            return
        self.new_run.clear()
        self.last_js = js.stamp_ns
        self._js[js.stamp_ns] = js
        self.process()

    def on_wrench(self, data: bytes) -> None:
        wr, reason = wire.wrench_in(data)
        if wr is None or self._stale(wr.stamp_ns, self.last_wr):
            self.drops.drop(T.WRENCH.name, reason or convert.STALE)
            return
        self.last_wr = wr.stamp_ns
        self._wr[wr.stamp_ns] = wr
        self.process()

    def process(self) -> None:
        for stamp in sorted(set(self._js) & set(self._wr)):
            js, wr = self._js.pop(stamp), self._wr.pop(stamp)
            for old in [t for t in self._js if t < stamp]:
                del self._js[old]
                self.drops.drop(T.JOINT_STATES.name, "unpaired")
            for old in [t for t in self._wr if t < stamp]:
                del self._wr[old]
                self.drops.drop(T.WRENCH.name, "unpaired")
            if skip_late(stamp, time.time_ns(), self.late_ns, sum(1 for t in self._js if t > stamp)):
                self.drops.drop(T.JOINT_STATES.name, "late")
                continue
            s = self.estimator.update(js, wr)
            self.pub_int.publish(signal_cdr.intention_to_cdr(s, self.names), s)
            self.pub_cart.publish(signal_cdr.intention_cartesian_to_cdr(s))
            self.rate.tick()
            self.last_done = stamp

    def collect(self):
        kv = {"rate_hz": f"{self.rate.rate_hz():.1f}", "cycles": str(self.rate.count), **self.drops.values()}
        bound = getattr(self.estimator, "force_loop", None)
        if bound is not None:  # E11: the identified human damping and the force-loop gain scale
            kv["human_damping_n_s_per_m"] = " / ".join(f"{c:.1f}" for c in bound.damping)
            kv["force_loop_scale"] = f"{bound.scale:.3f}"
        return OK, "running" if self.rate.count else "waiting for joint_states and wrench", kv


def main(args: list[str] | None = None) -> None:
    """``ros2 run mrm_control intention_estimator``."""
    sys.exit(run_node(IntentionEstimatorNode, args, "intention_estimator"))


if __name__ == "__main__":
    main()
