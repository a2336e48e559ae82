"""The processes of the Jazzy launch files, ROS-free: which node runs where, with which parameters.

Three graphs (``launch/*.launch.py`` turn the :class:`NodeSpec` list into ``launch_ros`` actions):

- ``emulated``: sim_bridge, intention_estimator, one joint_<i>_controller per module, the
  recorder (optional) and robot_state_publisher (``/tf``, ``/tf_static`` from ``joint_states``);
- ``can_hardware``: the same with ``can_bridge`` on a real bus in place of sim_bridge
  (``interface``, ``channel``, ``bitrate``, ``module_ids``, ``force_node_id`` are launch arguments);
- ``can_bench``: ``can_hardware`` plus the ``module_emulator`` on the loopback bus.

One process per node, all in the launch argument ``namespace`` (default ``/mrm``), all with the
same parameter files as ``mrm launch`` / ``mrm can-bench``. ``use_sim_time`` is set where ``/clock``
drives the run (lockstep) for robot_state_publisher, the one node that stamps with ROS time (the
mrm nodes stamp from the data they move). Until the one graph description of the composed
control process lands (``mrm_bringup.graph_description``), the node list mirrors
``mrm_tools.launcher.Graph``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from mrm_common.ros.scenario_select import node_scenario
from mrm_common.scenario import config_dir
from mrm_common.topics import normalize_namespace
from mrm_description.robot_spec import load_robot

GRAPHS = ("emulated", "can_hardware", "can_bench")

COMMON_ARGUMENTS: tuple[tuple[str, str, str], ...] = (
    ("scenario", "nominal", "scenario YAML or name under config/scenarios (rate, limits, controller)"),
    ("robot", "", "module-chain YAML ('' = the scenario's)"),
    ("controller", "", "controller ('' = the scenario's): fuzzy_nzsg, actor_critic, pd, pd_comp"),
    ("namespace", "/mrm", "ROS namespace of the whole graph (two robots in one domain: one each)"),
    ("lockstep", "false", "lockstep: the bridge steps when every command arrived; /clock drives the run"),
    ("params_file", "", "node parameter YAML ('' = config/params/mrm.yaml)"),
    ("record", "true", "start the recorder"),
    ("out", "runs/ros2_launch/bag", "bag directory of the recorder"),
    ("network", "false", "true: do not restrict DDS discovery to this host"),
    ("frame_prefix", "", "tf frame prefix of robot_state_publisher (e.g. 'arm_a/' for a second arm)"),
)
CAN_ARGUMENTS: tuple[tuple[str, str, str], ...] = (
    ("interface", "socketcan", "python-can interface (socketcan, pcan, kvaser, slcan, mrm_loopback, ...)"),
    ("channel", "can0", "python-can channel (can0, PCAN_USBBUS1, 127.0.0.1:47500)"),
    ("bitrate", "1000000", "nominal bitrate [bit/s] (set the SocketCAN link to the same: docs/can.md)"),
    ("module_ids", "", "CAN node ids of the modules in joint order, e.g. '1, 2, 3' ('' = 1..n)"),
    ("force_node_id", "16", "CAN node id of the handle force sensor (0 = none)"),
    ("interface_args", "", "extra python-can arguments 'key=value, ...'"),
    ("can_params_file", "", "can_bridge / module_emulator parameter YAML ('' = config/can/params.yaml)"),
)


def arguments(graph: str) -> tuple[tuple[str, str, str], ...]:
    """(name, default, description) of every launch argument of ``graph``."""
    if graph not in GRAPHS:
        raise ValueError(f"unknown graph {graph!r} (known: {', '.join(GRAPHS)})")
    if graph == "emulated":
        return COMMON_ARGUMENTS
    bench = {"interface": "mrm_loopback", "channel": "127.0.0.1:47500"} if graph == "can_bench" else {}
    return COMMON_ARGUMENTS + tuple((n, bench.get(n, d), doc) for n, d, doc in CAN_ARGUMENTS)


@dataclass(frozen=True)
class NodeSpec:
    """One process of the graph (what a ``launch_ros.actions.Node`` needs)."""

    package: str
    executable: str
    name: str
    namespace: str
    parameters: list[Any] = field(default_factory=list)


def _true(cfg: dict[str, str], key: str, default: str = "false") -> bool:
    return str(cfg.get(key, default)).strip().lower() in ("true", "1", "yes")


def environment(cfg: dict[str, str]) -> dict[str, str]:
    """Environment variables the launch sets (localhost-only DDS unless ``network``)."""
    if _true(cfg, "network"):
        return {}
    profile = str(config_dir() / "fastdds_localhost.xml")
    return {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTRTPS_DEFAULT_PROFILES_FILE": profile,
            "FASTDDS_DEFAULT_PROFILES_FILE": profile}


def graph_nodes(graph: str, cfg: dict[str, str]) -> list[NodeSpec]:
    """The processes of ``graph`` for the launch configuration ``cfg`` (argument name → string)."""
    defaults = {n: d for n, d, _ in arguments(graph)}
    cfg = {**defaults, **{k: v for k, v in cfg.items() if v is not None}}
    ns = normalize_namespace(cfg["namespace"])
    lockstep = _true(cfg, "lockstep")
    params_file = cfg["params_file"] or str(config_dir() / "params" / "mrm.yaml")
    sc = node_scenario(cfg["scenario"], cfg["controller"], robot=cfg["robot"])
    robot = load_robot(sc.robot_path)
    common = {"scenario": cfg["scenario"], "robot": cfg["robot"], "controller": cfg["controller"], "lockstep": lockstep}
    nodes: list[NodeSpec] = []
    if graph == "emulated":
        nodes.append(NodeSpec("mrm_sim", "sim_bridge", "sim_bridge", ns, [params_file, common]))
    else:
        can_file = cfg["can_params_file"] or str(config_dir() / "can" / "params.yaml")
        bus = {"interface": cfg["interface"], "channel": cfg["channel"], "bitrate": int(cfg["bitrate"]),
               "module_ids": cfg["module_ids"], "force_node_id": int(cfg["force_node_id"]),
               "interface_args": cfg["interface_args"]}
        if graph == "can_bench":
            emu_bus = {**bus, "interface_args": cfg["interface_args"] or "index=1, size=2"}
            nodes.append(NodeSpec("mrm_hw_bridge", "module_emulator", "module_emulator", ns,
                                  [params_file, can_file, {**common, **emu_bus}]))
            bus["interface_args"] = cfg["interface_args"] or "index=0, size=2"
        if graph == "can_hardware":
            bus["run_until_stopped"] = True  # real modules: until Ctrl-C, not for the scenario's duration
        nodes.append(NodeSpec("mrm_hw_bridge", "can_bridge", "can_bridge", ns, [params_file, can_file, {**common, **bus}]))
    nodes.append(NodeSpec("mrm_control", "intention_estimator", "intention_estimator", ns, [params_file, common]))
    for i in range(1, robot.n + 1):
        nodes.append(NodeSpec("mrm_control", "joint_controller", f"joint_{i}_controller", ns,
                              [params_file, {**common, "joint_index": i}]))
    if _true(cfg, "record", "true"):
        nodes.append(NodeSpec("mrm_control", "recorder", "recorder", ns, [params_file, {**common, "out": cfg["out"]}]))
    nodes.append(NodeSpec("robot_state_publisher", "robot_state_publisher", "robot_state_publisher", ns,
                          [{"robot_description": robot.to_urdf(), "use_sim_time": lockstep,
                            "frame_prefix": cfg["frame_prefix"]}]))
    return nodes
