"""ROS 2 Jazzy launch file of the mrm node graph: ``ros2 launch mrm_tools mrm.launch.py``.

Arguments: ``scenario`` (YAML path or name under config/scenarios/), ``robot`` (module-chain
YAML overriding the scenario's), ``controller`` (fuzzy_nzsg | actor_critic | pd | pd_comp),
``lockstep`` (true/false), ``params_file`` (default config/params/mrm.yaml), ``record``
(true/false) and ``out`` (bag directory), ``composed`` (true = the cycle's nodes in one
process, ``mrm_bringup control_graph``), ``network`` (true = do not restrict DDS to this
host), ``keystore`` (an SROS2 keystore, ``mrm keystore DIR``: security on, each process in its
enclave ``<enclave_prefix>/<process>``; '' = off), ``enclave_prefix`` (default ``/mrm``). One
``joint_<i>_controller`` is started per module of the robot (read from the
scenario when the launch runs), all with the same parameter file as ``mrm launch``.

The bridge starts disabled; enable it (latched) with::

    ros2 topic pub -r 1 --qos-durability transient_local --qos-depth 1 /mrm/enable std_msgs/msg/Bool "{data: true}"

This file imports ``launch`` only inside :func:`generate_launch_description`, so it can be
imported (and its structure tested) where the ``launch`` package is absent (the PyPI wheels).
"""

from __future__ import annotations

def graph_actions(desc, params_file: str, common: dict, record_out: str, enclave=lambda process: []) -> list:
    """One ``launch_ros`` Node action per process of the graph description (the composed process
    ``control_graph`` holds its nodes; ``--nodes`` names them); ``enclave(process)``: its ros_arguments."""
    from launch_ros.actions import Node

    from mrm_bringup.graph_description import COMPOSED_PROCESS

    actions = []
    for process, nodes in desc.processes().items():
        if process == COMPOSED_PROCESS:
            actions.append(Node(package="mrm_bringup", executable=COMPOSED_PROCESS, name=COMPOSED_PROCESS,
                                output="screen", parameters=[params_file, common],
                                arguments=["--bridge", desc.bridge, "--nodes", ",".join(n.name for n in nodes)],
                                ros_arguments=enclave(COMPOSED_PROCESS)))
            continue
        nd = nodes[0]
        extra = {"out": record_out} if nd.role == "recorder" else {}
        actions.append(Node(package=nd.package, executable=nd.executable, name=nd.name, output="screen",
                            parameters=[params_file, {**common, **nd.params, **extra}], ros_arguments=enclave(nd.name)))
    return actions


def _graph_nodes(context, *args, **kwargs):
    """OpaqueFunction body: read the scenario, then the graph of :mod:`mrm_bringup.graph_description`."""
    from launch.actions import SetEnvironmentVariable

    from mrm_bringup.graph_description import describe_graph
    from mrm_common.ros.scenario_select import node_scenario
    from mrm_common.scenario import config_dir
    from mrm_description.robot_spec import load_robot

    cfg = context.launch_configurations
    scenario, robot, controller = cfg["scenario"], cfg.get("robot", ""), cfg.get("controller", "")
    lockstep = cfg.get("lockstep", "false").lower() == "true"
    params_file = cfg.get("params_file") or str(config_dir() / "params" / "mrm.yaml")
    sc = node_scenario(scenario, controller, robot=robot)
    n = load_robot(sc.robot_path).n
    common = {"scenario": scenario, "robot": robot, "controller": controller, "lockstep": lockstep}
    actions = []
    if cfg.get("network", "false").lower() != "true":
        profile = str(config_dir() / "fastdds_localhost.xml")
        actions += [SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
                    SetEnvironmentVariable("FASTRTPS_DEFAULT_PROFILES_FILE", profile),
                    SetEnvironmentVariable("FASTDDS_DEFAULT_PROFILES_FILE", profile)]
    from mrm_common.command_authority import COMMAND_KEY_ENV, new_command_key

    # the run's command key: the bridge takes only commands its controllers signed (docs/security.md)
    actions.append(SetEnvironmentVariable(COMMAND_KEY_ENV, new_command_key()))
    keystore, prefix = cfg.get("keystore", ""), cfg.get("enclave_prefix", "/mrm").rstrip("/")
    if keystore:
        actions += [SetEnvironmentVariable("ROS_SECURITY_KEYSTORE", keystore),
                    SetEnvironmentVariable("ROS_SECURITY_ENABLE", "true"),
                    SetEnvironmentVariable("ROS_SECURITY_STRATEGY", "Enforce")]

    def enclave(process: str) -> list[str]:
        return ["--enclave", f"{prefix}/{process}"] if keystore else []

    desc = describe_graph(n, lockstep=lockstep, record=cfg.get("record", "true").lower() == "true",
                          composed=cfg.get("composed", "false").lower() == "true")
    return actions + graph_actions(desc, params_file, common, cfg.get("out", "runs/ros2_launch/bag"), enclave)


def generate_launch_description():
    """The launch description (arguments + the graph, built when the launch runs)."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    args = [
        DeclareLaunchArgument("scenario", default_value="nominal", description="scenario YAML or name"),
        DeclareLaunchArgument("robot", default_value="", description="module-chain YAML ('' = the scenario's)"),
        DeclareLaunchArgument("controller", default_value="", description="controller ('' = the scenario's)"),
        DeclareLaunchArgument("lockstep", default_value="false", description="lockstep bridge (true/false)"),
        DeclareLaunchArgument("params_file", default_value="", description="node parameter YAML "
                              "('' = config/params/mrm.yaml)"),
        DeclareLaunchArgument("record", default_value="true", description="start the recorder"),
        DeclareLaunchArgument("out", default_value="runs/ros2_launch/bag", description="bag directory"),
        DeclareLaunchArgument("composed", default_value="false",
                              description="true: bridge, controllers and estimator in one process (control_graph)"),
        DeclareLaunchArgument("network", default_value="false",
                              description="true: do not restrict DDS discovery to this host"),
        DeclareLaunchArgument("keystore", default_value="",
                              description="SROS2 keystore (mrm keystore DIR); '' = security off"),
        DeclareLaunchArgument("enclave_prefix", default_value="/mrm", description="enclave of process X: <prefix>/X"),
    ]
    return LaunchDescription(args + [OpaqueFunction(function=_graph_nodes)])
