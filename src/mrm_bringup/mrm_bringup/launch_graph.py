"""The processes of the Jazzy launch files, ROS-free: which node runs where, with which parameters.

Three graphs (``launch/*.launch.py`` turn the :class:`NodeSpec` list into ``launch_ros`` actions):

- ``emulated``: sim_bridge, intention_estimator, one joint_<i>_controller per module, the
  recorder (optional) and robot_state_publisher (``/tf``, ``/tf_static`` from ``joint_states``);
- ``can_hardware``: the same with ``can_bridge`` on a real bus in place of sim_bridge
  (``interface``, ``channel``, ``bitrate``, ``module_ids``, ``force_node_id`` are launch arguments);
- ``can_bench``: ``can_hardware`` plus the ``module_emulator`` on the loopback bus.

The nodes, their order and the composed process come from the ONE graph description
(:func:`mrm_bringup.graph_description.describe_graph`, as for ``mrm launch`` / ``mrm can-bench``):
one process per node, or ``composed:=true`` for the cycle's nodes in ``control_graph``. All run in
the launch argument ``namespace`` (default ``/mrm``) with the same parameter files as ``mrm launch``.
``use_sim_time`` is set where ``/clock`` drives the run (lockstep) for robot_state_publisher, the one
node that stamps with ROS time (the mrm nodes stamp from the data they move).

SROS2 (docs/security.md): ``keystore:=DIR`` sets ``ROS_SECURITY_KEYSTORE``, ``ROS_SECURITY_ENABLE=true``
and ``ROS_SECURITY_STRATEGY`` (``security_strategy``, default ``Enforce``) for every process, and each
process runs in the enclave ``<enclave>/<process name>`` (``--ros-args --enclave``; ``enclave`` default:
the namespace, the layout ``mrm keystore`` writes). The PyPI Fast DDS has no security plugins, so
here only the environment and arguments are tested, not an authenticated graph.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from mrm_bringup.graph_description import COMPOSED_PROCESS, ROLE_EMULATOR, ROLE_RECORDER, describe_graph
from mrm_common.errors import ConfigError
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
    ("composed", "false", "true: bridge, controllers and estimator in one process (control_graph)"),
    ("out", "runs/ros2_launch/bag", "bag directory of the recorder"),
    ("network", "false", "true: do not restrict DDS discovery to this host"),
    ("frame_prefix", "", "tf frame prefix of robot_state_publisher (e.g. 'arm_a/' for a second arm)"),
    ("keystore", "", "SROS2 keystore directory ('' = security off; `mrm keystore DIR` writes one)"),
    ("enclave", "", "SROS2 enclave prefix: each process runs in <enclave>/<process> ('' = the namespace)"),
    ("security_strategy", "Enforce", "ROS_SECURITY_STRATEGY with a keystore: Enforce or Permissive"),
)
SECURITY_STRATEGIES = ("Enforce", "Permissive")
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
class LaunchNode:
    """One process of the launched graph (what a ``launch_ros.actions.Node`` needs)."""

    package: str
    executable: str
    name: str
    namespace: str
    parameters: list[Any] = field(default_factory=list)
    arguments: list[str] = field(default_factory=list)
    ros_arguments: list[str] = field(default_factory=list)
    """``--ros-args`` of the process (the SROS2 ``--enclave``)."""


def _true(cfg: dict[str, str], key: str, default: str = "false") -> bool:
    return str(cfg.get(key, default)).strip().lower() in ("true", "1", "yes")


def environment(cfg: dict[str, str]) -> dict[str, str]:
    """Environment variables the launch sets: localhost-only DDS unless ``network``; SROS2 with a ``keystore``.

    Raises:
        ConfigError: the keystore is not a keystore directory, or an unknown ``security_strategy``.
    """
    env: dict[str, str] = {}
    if not _true(cfg, "network"):
        profile = str(config_dir() / "fastdds_localhost.xml")
        env.update({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTRTPS_DEFAULT_PROFILES_FILE": profile,
                    "FASTDDS_DEFAULT_PROFILES_FILE": profile})
    keystore = str(cfg.get("keystore") or "").strip()
    if keystore:
        env.update({"ROS_SECURITY_KEYSTORE": str(_keystore(keystore)), "ROS_SECURITY_ENABLE": "true",
                    "ROS_SECURITY_STRATEGY": _strategy(cfg)})
    return env


def _keystore(path: str) -> Path:
    p = Path(path).expanduser().resolve()
    if not (p / "enclaves").is_dir():
        raise ConfigError("keystore", f"{p} is not an SROS2 keystore (no enclaves/ folder; `mrm keystore {path}` "
                                      "or `ros2 security create_keystore` writes one)")
    return p


def _strategy(cfg: dict[str, str]) -> str:
    s = str(cfg.get("security_strategy") or "Enforce").strip()
    if s not in SECURITY_STRATEGIES:
        raise ConfigError("security_strategy", f"must be one of {', '.join(SECURITY_STRATEGIES)}, got {s!r}")
    return s


def enclaves(cfg: dict[str, str], processes: list[str], namespace: str) -> dict[str, list[str]]:
    """``--ros-args`` per process: ``--enclave <enclave>/<process>`` with a keystore, none without.

    Raises:
        ConfigError: the keystore has no enclave for one of the processes (named).
    """
    keystore = str(cfg.get("keystore") or "").strip()
    if not keystore:
        return {p: [] for p in processes}
    root = _keystore(keystore)
    prefix = normalize_namespace(cfg.get("enclave") or namespace)
    out = {p: ["--enclave", f"{prefix.rstrip('/')}/{p}"] for p in processes}
    missing = [args[1] for args in out.values() if not (root / "enclaves" / args[1].strip("/")).is_dir()]
    if missing:
        raise ConfigError("enclave", f"keystore {root} has no enclave {', '.join(missing)} "
                                     "(`mrm keystore` writes one per node; `ros2 security create_enclave`)")
    return out


def graph_nodes(graph: str, cfg: dict[str, str]) -> list[LaunchNode]:
    """The processes of ``graph`` for the launch configuration ``cfg`` (argument name → string)."""
    defaults = {n: d for n, d, _ in arguments(graph)}
    cfg = {**defaults, **{k: v for k, v in cfg.items() if v is not None}}
    ns = normalize_namespace(cfg["namespace"])
    lockstep = _true(cfg, "lockstep")
    params_file = cfg["params_file"] or str(config_dir() / "params" / "mrm.yaml")
    sc = node_scenario(cfg["scenario"], cfg["controller"], robot=cfg["robot"])
    robot = load_robot(sc.robot_path)
    common = {"scenario": cfg["scenario"], "robot": cfg["robot"], "controller": cfg["controller"], "lockstep": lockstep}
    desc = describe_graph(robot.n, bridge="sim" if graph == "emulated" else "can", lockstep=lockstep,
                          record=_true(cfg, "record", "true"), composed=_true(cfg, "composed"))
    files = [params_file]
    extra: dict[str, dict[str, Any]] = {}
    if graph != "emulated":
        files.append(cfg["can_params_file"] or str(config_dir() / "can" / "params.yaml"))
        bus = {"interface": cfg["interface"], "channel": cfg["channel"], "bitrate": int(cfg["bitrate"]),
               "module_ids": cfg["module_ids"], "force_node_id": int(cfg["force_node_id"]),
               "interface_args": cfg["interface_args"]}
        if graph == "can_hardware":  # real modules: no emulator, the bridge runs until stopped
            desc = desc.only(tuple({nd.role for nd in desc.nodes} - {ROLE_EMULATOR}))
            extra["can_bridge"] = {**bus, "run_until_stopped": True}
        else:
            extra["module_emulator"] = {**bus, "interface_args": cfg["interface_args"] or "index=1, size=2"}
            extra["can_bridge"] = {**bus, "interface_args": cfg["interface_args"] or "index=0, size=2"}
    nodes: list[LaunchNode] = []
    for process, members in desc.processes().items():
        if process == COMPOSED_PROCESS:
            params = {**common}
            for nd in members:
                params.update(extra.get(nd.name, {}))
            nodes.append(LaunchNode("mrm_bringup", COMPOSED_PROCESS, COMPOSED_PROCESS, ns, [*files, params],
                                    ["--bridge", desc.bridge, "--nodes", ",".join(nd.name for nd in members)]))
            continue
        nd = members[0]
        own = {"out": cfg["out"]} if nd.role == ROLE_RECORDER else {}
        nodes.append(LaunchNode(nd.package, nd.executable, nd.name, ns,
                                [*files, {**common, **nd.params, **extra.get(nd.name, {}), **own}]))
    nodes.append(LaunchNode("robot_state_publisher", "robot_state_publisher", "robot_state_publisher", ns,
                            [{"robot_description": robot.to_urdf(), "use_sim_time": lockstep,
                              "frame_prefix": cfg["frame_prefix"]}]))
    ros_args = enclaves(cfg, [nd.name for nd in nodes], ns)
    return [replace(nd, ros_arguments=ros_args[nd.name]) for nd in nodes]
