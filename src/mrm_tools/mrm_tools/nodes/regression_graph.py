"""Graph regression (``mrm replay BAG --regress --graph``): the real nodes recompute a bag's commands.

Starts fresh ``intention_estimator`` and ``joint_<i>_controller`` processes in lockstep mode
on the bag's scenario (from ``run_info``, written to a temporary scenario file; initial critic
weights, if run_info has them, through a weights file), then drives them from the bag, open
loop: for every cycle k it publishes ``/clock``, ``joint_states``(k) and ``wrench``(k) as the
recorded CDR bytes and waits until every player has answered with ``effort_command``(k)
(lockstep, so no message can be outrun). The answers are compared with the recorded commands
(:func:`mrm_tools.regression.compare_commands`).

Must run where rclpy may (inside the private network namespace: the CLI re-executes itself
there; tests run under ``scripts/in_netns.sh``).
"""

from __future__ import annotations

import os
import struct
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import rclpy
import yaml
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from mrm_bringup.graph_description import ROLE_CONTROLLER, ROLE_ESTIMATOR, describe_graph
from mrm_common import messages as msg
from mrm_common import message_decoding as MD
from mrm_common import topics as T
from mrm_common.bag import iter_raw
from mrm_common.errors import LockstepTimeout
from mrm_common.ros.qos import topic_qos
from mrm_common.ros.run_params import any_namespace
from mrm_common.scenario import scenario_from_dict
from mrm_description.robot_spec import load_robot
from mrm_tools.graph_procs import LaunchError, ManagedProcess, graph_env
from mrm_tools.launcher import node_argv
from mrm_tools.operator_node import OperatorNode
from mrm_tools.regression import (DEFAULT_TOLERANCE, RegressionReport, compare_commands, make_cores, mode_notes,
                                  read_recorded_run)

def write_node_config(run_info: dict, folder: Path) -> Path:
    """Scenario YAML (robot path absolute) + weights file + params YAML for the nodes; returns the params file."""
    scenario = scenario_from_dict(run_info["scenario"])
    data = dict(scenario.data)
    data["robot"] = str(scenario.robot_path)
    weights = run_info.get("initial_weights") or None
    ctrl = dict(data["controller"])
    ctrl["weights_file"] = None
    if weights:
        _estimator, players = make_cores(scenario, weights)
        wfile = folder / "initial_weights.npz"
        for p in players:
            if getattr(p, "critic", None) is not None:
                p.save_weights(wfile)
        ctrl["weights_file"] = str(wfile)
    data["controller"] = ctrl
    sc_file = folder / "scenario.yaml"
    sc_file.write_text(yaml.safe_dump(data, sort_keys=False))
    n = len(scenario_robot_modules(scenario))
    params = {"/**": {"ros__parameters": {"scenario": str(sc_file), "lockstep": True}},
              **describe_graph(n, lockstep=True, record=False).only((ROLE_CONTROLLER,)).params_sections()}
    path = folder / "params.yaml"
    path.write_text(yaml.safe_dump(any_namespace(params), sort_keys=False))
    return path


def scenario_robot_modules(scenario) -> list:
    return list(load_robot(scenario.robot_path).modules)


def _stamp(data: bytes) -> int:
    sec, nsec = struct.unpack_from("<iI", data, 4)
    return sec * 1_000_000_000 + nsec


class Driver:
    """The replaying side: publishes the bag's inputs cycle by cycle and collects the commands."""

    def __init__(self, node, n: int, readers: dict[int, int]) -> None:
        self.node, self.n = node, n
        self.executor = SingleThreadedExecutor(context=node.context)
        self.readers = readers  # joint → how many players read its player_state
        self.pub_js = node.create_publisher(JointState, T.JOINT_STATES.relative, topic_qos(T.JOINT_STATES))
        self.pub_wr = node.create_publisher(WrenchStamped, T.WRENCH.relative, topic_qos(T.WRENCH))
        self.pub_clock = node.create_publisher(Clock, T.CLOCK.relative, topic_qos(T.CLOCK))
        self.commands: dict[int, dict[int, float]] = {i: {} for i in range(1, n + 1)}
        self.intention: dict[int, list[float]] = {}
        node.create_subscription(JointTrajectory, T.INTENTION.relative, self._on_intention, topic_qos(T.INTENTION),
                                 raw=True)
        for i in range(1, n + 1):
            topic = T.EFFORT_COMMAND.for_joint(i)
            node.create_subscription(JointState, topic.relative, lambda data, i=i: self._on_cmd(i, data),
                                     topic_qos(topic), raw=True)

    def _on_cmd(self, i: int, data: bytes) -> None:
        c = MD.effort_command_from_cdr(data)
        self.commands[i].setdefault(c.stamp_ns, c.effort)

    def _on_intention(self, data: bytes) -> None:
        s = MD.intention_from_cdr(data)
        self.intention.setdefault(s.stamp_ns, list(s.position))

    def matched(self) -> list[str]:
        """What is not connected yet (empty when the graph is ready)."""
        node, n = self.node, self.n
        want = {T.JOINT_STATES.name: n + 1, T.WRENCH.name: 1, T.INTENTION.name: n}
        for i in range(1, n + 1):
            if self.readers.get(i):
                want[T.PLAYER_STATE.for_joint(i).name] = self.readers[i]
        missing = [f"{t}: {node.count_subscribers(t)}/{k} subscribers" for t, k in want.items()
                   if node.count_subscribers(t) < k]
        missing += [f"{T.EFFORT_COMMAND.for_joint(i).name}: no publisher" for i in range(1, n + 1)
                    if node.count_publishers(T.EFFORT_COMMAND.for_joint(i).relative) < 1]
        return missing

    def spin_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not done():
            if time.monotonic() > deadline:
                return False
            rclpy.spin_once(self.node, executor=self.executor, timeout_sec=0.005)
        return True


def regress_bag_graph(path: Path | str, *, tolerance: float = DEFAULT_TOLERANCE, cycle_timeout_s: float = 5.0,
                      ready_timeout_s: float = 60.0, log: Callable[[str], None] = print,
                      **_ignored) -> RegressionReport:
    """Recompute the bag's commands with the real nodes (separate processes) and compare.

    Raises:
        LockstepTimeout: a cycle's commands did not all arrive within ``cycle_timeout_s``.
        LaunchError: the nodes did not start or connect within ``ready_timeout_s``.
    """
    rec = read_recorded_run(path)
    n = max(len(rec.joint_states[0].position), 1)
    inputs: dict[int, list[tuple[str, bytes]]] = {}
    for raw in iter_raw(path, [T.JOINT_STATES.name, T.WRENCH.name]):
        inputs.setdefault(_stamp(raw.data), []).append((raw.topic, bytes(raw.data)))
    with tempfile.TemporaryDirectory(prefix="mrm_regress_") as tmp:
        folder = Path(tmp)
        params = write_node_config(rec.run_info, folder)
        env = graph_env()
        _est, players = make_cores(scenario_from_dict(rec.run_info["scenario"]), None)
        neighbours = {p.joint_index: tuple(p.neighbours) for p in players}
        desc = describe_graph(n, lockstep=True, record=False, neighbours=neighbours).only(
            (ROLE_ESTIMATOR, ROLE_CONTROLLER))
        procs = [ManagedProcess(nd.name, node_argv(nd.executable, nd.name, params, [], nd), env, folder / "logs", None)
                 for nd in desc.nodes]
        domain = int(env["ROS_DOMAIN_ID"])
        # the driver's own context on the nodes' domain and profile (never a context some caller left open)
        profile_env: dict[str, str] = {k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE",
                                           "FASTDDS_DEFAULT_PROFILES_FILE") if k in env}
        os.environ.update(profile_env)
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain)
        node = OperatorNode("mrm_regression_driver", context=context)
        t0 = time.monotonic()
        try:
            for p in procs:
                p.start()
            readers = {i: sum(1 for p in players if i in p.neighbours) for i in range(1, n + 1)}
            drv = Driver(node, n, readers)
            # publisher-side matches as the nodes report them: a writer delivers only to readers it has matched
            want = desc.dds_subscribers()
            want[T.INTENTION.name] = want.get(T.INTENTION.name, 0) + 1  # the driver reads it too
            want.update({T.EFFORT_COMMAND.for_joint(i).name: 1 for i in range(1, n + 1)})
            dead = lambda: [p.name for p in procs if p.poll() is not None]  # noqa: E731

            def not_ready() -> list[str]:
                return drv.matched() or node.matches_missing(desc.names, want, t0)

            if not drv.spin_until(lambda: not not_ready() or bool(dead()), ready_timeout_s) or dead():
                logs = "; ".join(f"{p.name}: {' | '.join(p.lines[-3:])}" for p in procs if p.poll() is not None)
                raise LaunchError(f"graph regression: nodes not ready ({'; '.join(not_ready())}) {logs}")
            drv.spin_until(lambda: False, 0.3)
            log(f"graph regression: {n + 1} nodes up in {time.monotonic() - t0:.1f} s; driving "
                f"{len(rec.joint_states)} cycles")
            t_drive = time.monotonic()
            for js in rec.joint_states:
                t = js.stamp_ns
                drv.pub_clock.publish(msg.encode_clock(t))
                for topic, data in sorted(inputs.get(t, []), key=lambda x: x[0] != T.JOINT_STATES.name):
                    (drv.pub_js if topic == T.JOINT_STATES.name else drv.pub_wr).publish(data)
                if not drv.spin_until(partial(_all_answered, drv.commands, t), cycle_timeout_s):
                    late = [i for i in drv.commands if t not in drv.commands[i]]
                    raise LockstepTimeout(f"graph regression: no effort_command of joint(s) {late} for t = "
                                          f"{t * 1e-9:.4f} s within {cycle_timeout_s:g} s")
            wall = time.monotonic() - t_drive
            log(f"graph regression: {len(rec.joint_states)} cycles in {wall:.2f} s "
                f"({1e3 * wall / max(1, len(rec.joint_states)):.2f} ms per cycle)")
        finally:
            node.destroy_node()
            for p in procs:
                p.stop(3.0)
            rclpy.try_shutdown(context=context)
    joints, notes = compare_commands(rec, drv.commands)
    diffs = [max(abs(a - b) for a, b in zip(q, rec.intention[t])) for t, q in drv.intention.items()
             if t in rec.intention and len(q)]
    info = rec.run_info
    return RegressionReport(str(path), info["scenario"]["controller"]["name"], info.get("mode"),
                            len(rec.joint_states), joints, max(diffs) if diffs else float("nan"), tolerance,
                            bool(info.get("initial_weights")), notes + mode_notes(info), variant="graph",
                            t0_ns=rec.joint_states[0].stamp_ns)


def _main(argv: list[str]) -> int:
    """``python -m mrm_tools.nodes.regression_graph BAG [TOLERANCE]`` (what the CLI runs in the namespace)."""
    report = regress_bag_graph(argv[0], tolerance=float(argv[1]) if len(argv) > 1 else DEFAULT_TOLERANCE)
    print(report.summary(), flush=True)
    return 0 if report.passed else 1


if __name__ == "__main__":
    import sys

    sys.exit(_main(sys.argv[1:]))


def _all_answered(commands: dict, stamp_ns: int) -> bool:
    """Every joint's effort_command for cycle ``stamp_ns`` arrived."""
    return all(stamp_ns in commands[i] for i in commands)
