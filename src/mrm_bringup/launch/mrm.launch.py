"""ROS 2 Jazzy launch file: the emulated graph (sim_bridge: the Pinocchio plant and the human).

``ros2 launch mrm_bringup mrm.launch.py`` (``ros2 launch mrm_bringup mrm.launch.py --show-args`` lists the
arguments; scenario, robot, controller, namespace, lockstep, params_file, record, out, network, frame_prefix). The processes come from :func:`mrm_bringup.launch_graph.graph_nodes`
(graph ``emulated``), one per node, all in the namespace given by ``namespace`` (default ``/mrm``),
robot_state_publisher included (``/tf``, ``/tf_static`` from ``joint_states``).

The bridge starts disabled; enable it (latched) with::

    ros2 topic pub -r 1 --qos-durability transient_local --qos-depth 1 /mrm/enable std_msgs/msg/Bool "{data: true}"

This file imports ``launch`` only inside its functions, so it can be imported (and its structure
tested) where the ``launch`` package is absent (the PyPI wheels).
"""

from __future__ import annotations

GRAPH = "emulated"


def _graph(context, *args, **kwargs):
    """OpaqueFunction body: read the scenario and robot, then one Node action per process."""
    from launch.actions import SetEnvironmentVariable
    from launch_ros.actions import Node

    from mrm_bringup.launch_graph import environment, graph_nodes

    cfg = dict(context.launch_configurations)
    actions = [SetEnvironmentVariable(k, v) for k, v in environment(cfg).items()]
    for spec in graph_nodes(GRAPH, cfg):
        actions.append(Node(package=spec.package, executable=spec.executable, name=spec.name,
                            namespace=spec.namespace, output="screen", parameters=spec.parameters,
                            arguments=spec.arguments))
    return actions


def generate_launch_description():
    """The launch description (arguments + the graph, built when the launch runs)."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    from mrm_bringup.launch_graph import arguments

    args = [DeclareLaunchArgument(name, default_value=default, description=doc) for name, default, doc in arguments(GRAPH)]
    return LaunchDescription(args + [OpaqueFunction(function=_graph)])
