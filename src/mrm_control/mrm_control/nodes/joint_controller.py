"""``joint_<i>_controller`` node: game player i (one process per joint, parameter ``joint_index``).

Moves data between messages and a :class:`~mrm_control.base.JointPlayer` built by
:func:`mrm_control.factory.make_player`; when to compute a tick is
:class:`~mrm_control.nodes.player_core.PlayerScheduler`'s business. The controller's own
parameters (its ``PARAMS``) are declared as ``controller.<name>`` with their ranges, their
defaults taken from the scenario. Inputs that are not finite, of the wrong length, of the
wrong joint or stale are dropped and counted (``/diagnostics``).
"""

from __future__ import annotations

import math
import sys
import time

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from mrm_common import topics as T
from mrm_common.command_authority import CommandSigner, command_key_from_env
from mrm_common.errors import ParameterError
from mrm_common import signal_cdr
from mrm_common.ros import convert, wire
from mrm_common.ros.diagnostics import OK, WARN, Diagnostics, DropCounter, RateMeter
from mrm_common.ros.node import MrmNode, run_node
from mrm_common.ros.params import declare_fields
from mrm_common.ros.qos import topic_qos
from mrm_common.ros.run_params import declare_common, load_node_scenario
from mrm_common.safety import DEFAULT_COMMAND_LIFETIME_S
from mrm_common.schema import Field
from mrm_common.signals import EffortCommand, JointMeasurement
from mrm_control.nodes.player_core import NewRunDetector, PlayerScheduler
from mrm_control.factory import controller_params_schema, make_player, scenario_controller_params
from mrm_description.robot_spec import load_robot

CONTROLLER_FIELDS = {
    "joint_index": Field("int", default=1, low=1, high=64, doc="i: the joint this player drives (1-based)"),
    "late_after_s": Field("float", default=DEFAULT_COMMAND_LIFETIME_S, low=0.0, high=10.0,
                          doc="real time: joint_states older than this [s] when their turn comes are skipped (counted "
                              "as late) if newer ones are in, so a player that fell behind catches up: the bridge's command lifetime "
                              "(default: its default), past which the bridge refuses the answer"),
}


class JointController(MrmNode):
    """One game player on the contract topics."""

    def __init__(self) -> None:
        super().__init__("joint_controller")
        p = declare_common(self, CONTROLLER_FIELDS)
        self.p = p
        i = self.i = p["joint_index"]
        sc = load_node_scenario(p)

        robot = load_robot(sc.robot_path)
        self.n = robot.n
        if i > self.n:
            raise ParameterError("joint_index", f"must be in [1, {self.n}] for robot {robot.name!r}, got {i}")
        name = sc["controller"]["name"]
        own = scenario_controller_params(sc, p["lockstep"])  # with the run-dependent defaults
        values = declare_fields(self, controller_params_schema(name), prefix="controller.", defaults=own)
        values = {k: v for k, v in values.items() if v is not None}
        sc = load_node_scenario(p, {"controller.params": {**own, **values}})
        self.scenario = sc
        self.player = make_player(sc, robot, i, lockstep=p["lockstep"])
        self.period_ns = int(round(1e9 / sc.rate_hz))
        self.late_ns = None if p["lockstep"] else p["late_after_s"] * 1e9
        """Real time: a joint_states older than this [ns] when its turn comes is skipped (None: lockstep)."""
        self.alive_ticks = max(1, math.ceil(p["late_after_s"] * sc.rate_hz - 1e-9))
        """Real time: an input whose newest sample is this many ticks old is not waited for (the bound in periods)."""
        self.sched = self._scheduler()
        self.new_run = NewRunDetector(self.period_ns)
        self.new_runs = 0
        self.drops = DropCounter()
        self.rate = RateMeter()
        self.status_counts: dict[str, int] = {}
        self.last_js_stamp: int | None = None
        self.last_intent_stamp: int | None = None
        self.last_state_stamp: dict[int, int] = {}

        self.signer = CommandSigner(command_key_from_env())  # the run key: the bridge takes only signed commands
        self.pub_cmd = self.create_publisher(JointState, T.EFFORT_COMMAND.for_joint(i).relative, topic_qos(T.EFFORT_COMMAND))
        self.pub_state = self.create_publisher(JointTrajectory, T.PLAYER_STATE.for_joint(i).relative, topic_qos(T.PLAYER_STATE))
        self.pub_critic = self.create_publisher(Float64MultiArray, T.CRITIC.for_joint(i).relative, topic_qos(T.CRITIC))
        self.create_subscription(JointState, T.JOINT_STATES.relative, self.guard(self.on_joint_states), topic_qos(T.JOINT_STATES),
                                 raw=True)
        self.create_subscription(JointTrajectory, T.INTENTION.relative, self.guard(self.on_intention), topic_qos(T.INTENTION), raw=True)
        for j in self.player.neighbours:
            topic = T.PLAYER_STATE.for_joint(j)
            self.create_subscription(JointTrajectory, topic.relative, self.guard(lambda m, j=j: self.on_state(j, m)),
                                     topic_qos(topic), raw=True)
        self.diag = Diagnostics(self, self.collect, p["diagnostics_period_s"])
        labels, weights = getattr(self.player, "labels", None), getattr(self.player, "weights", None)
        signal_cdr.warm_encoders(self.n, i, len(self.signer.credential(EffortCommand(0, i, 0.0))),
                                 (labels, len(weights)) if labels is not None and weights is not None else None)
        self.get_logger().info(f"player {i}/{self.n}: {name}, neighbours {list(self.player.neighbours)}, "
                               f"{'lockstep' if p['lockstep'] else 'real time'}")

    def _scheduler(self) -> PlayerScheduler:
        return PlayerScheduler(tuple(self.player.neighbours), bool(self.p["lockstep"]), alive_ticks=self.alive_ticks,
                               intention_lag=self.scenario.intention_lag_ticks)

    # ---------------------------------------------------------------- inputs
    def _stale(self, stamp: int, last: int | None) -> bool:
        """Not newer than the last accepted stamp of the stream, or off the cycle grid."""
        if last is not None and (stamp <= last or (stamp - last) % self.period_ns):
            return True
        return self.last_js_stamp is not None and stamp > self.last_js_stamp + 1000 * self.period_ns

    def on_joint_states(self, data: bytes) -> None:
        js, reason = wire.joint_state_in(data, self.n)
        if js is not None and self._stale(js.stamp_ns, self.last_js_stamp):
            if not self.new_run.rejected(js.stamp_ns):
                js, reason = None, convert.STALE
            else:
                self.start_new_run(js.stamp_ns)
        if js is None:
            self.drops.drop(T.JOINT_STATES.name, reason)
            return
        self.new_run.clear()
        self.last_js_stamp = js.stamp_ns
        k = self.i - 1
        self.sched.add_measurement(JointMeasurement(js.stamp_ns, float(js.position[k]), float(js.velocity[k]),
                                                    float(js.effort[k])))
        self.compute()

    def start_new_run(self, stamp_ns: int) -> None:
        """The bridge started a new run (restart): forget the cycle state, keep learned weights."""
        self.get_logger().warn(f"joint_states restarted at stamp {stamp_ns} (new run): player reset")
        self.last_js_stamp = self.last_intent_stamp = None
        self.last_state_stamp = {}
        self.sched = self._scheduler()
        self.player.reset()
        self.new_runs += 1

    def on_intention(self, data: bytes) -> None:
        s, reason = wire.intention_in(data, self.n)
        if s is None or self._stale(s.stamp_ns, self.last_intent_stamp):
            self.drops.drop(T.INTENTION.name, reason or convert.STALE)
            return
        self.last_intent_stamp = s.stamp_ns
        self.sched.add_intention(s)
        self.compute()

    def on_state(self, j: int, data: bytes) -> None:
        s, reason = wire.player_state_in(data, j)
        if s is None or self._stale(s.stamp_ns, self.last_state_stamp.get(j)):
            self.drops.drop(T.PLAYER_STATE.name.format(i=j), reason or convert.STALE)
            return
        self.last_state_stamp[j] = s.stamp_ns
        self.sched.add_state(s)
        self.compute()

    # ---------------------------------------------------------------- the tick
    def compute(self) -> None:
        for meas, intent, states in self.sched.ready(time.time_ns(), self.late_ns, self._late):
            out = self.player.update(meas, intent, states)
            self.pub_cmd.publish(signal_cdr.effort_command_to_cdr(out.command, self.signer.credential(out.command)), out.command)
            self.pub_state.publish(signal_cdr.player_state_to_cdr(out.player_state), out.player_state)
            if out.critic is not None:
                self.pub_critic.publish(signal_cdr.critic_to_cdr(out.critic))
            self.rate.tick()
            self.status_counts[out.status] = self.status_counts.get(out.status, 0) + 1

    def _late(self) -> None:
        self.drops.drop(T.JOINT_STATES.name, "late")

    def collect(self) -> tuple[int, str, dict[str, str]]:
        kv = {"joint_index": str(self.i), "controller": self.scenario["controller"]["name"],
              "rate_hz": f"{self.rate.rate_hz():.1f}", "cycles": str(self.rate.count), "new_runs": str(self.new_runs),
              "input_waits": str(self.sched.waited_ticks), "input_waits_ended_by_newer": str(self.sched.wait_ended_by_newer),
              **{f"status_{k}": str(v) for k, v in sorted(self.status_counts.items())}, **self.drops.values()}
        if self.status_counts.get("fallback"):
            return WARN, "divergence guard tripped (fallback policy)", kv
        return OK, "running" if self.rate.count else "waiting for joint_states", kv


def main(args: list[str] | None = None) -> None:
    """``ros2 run mrm_control joint_controller --ros-args -r __node:=joint_<i>_controller -p joint_index:=<i>``."""
    sys.exit(run_node(JointController, args, "joint_controller"))


if __name__ == "__main__":
    main()
