"""The Jazzy launch description of an mrm graph, written once for every ``launch/*.launch.py``.

``launch_description(graph)`` declares the graph's launch arguments
(:func:`mrm_bringup.launch_graph.arguments`) and, when the launch runs, sets the environment
(:func:`mrm_bringup.launch_graph.environment`) and starts one ``launch_ros`` ``Node`` per process of
:func:`mrm_bringup.launch_graph.graph_nodes`. Each launch file is a few lines that call it with its
graph (``emulated``, ``can_hardware``, ``can_bench``).

``launch`` and ``launch_ros`` are imported inside the functions on purpose: they come with a ROS
installation only (no PyPI wheel), and this module (with the launch files) must stay importable, and
its structure testable with stand-in modules, where they are absent.
"""

from __future__ import annotations

from typing import Any

from mrm_bringup.launch_graph import arguments, environment, graph_nodes


def graph_actions(graph: str, context: Any) -> list[Any]:
    """The actions of ``graph`` for a running launch (``OpaqueFunction`` body): environment, then the nodes."""
    from launch.actions import SetEnvironmentVariable  # ROS-only package: see the module docstring
    from launch_ros.actions import Node

    cfg = dict(context.launch_configurations)
    actions: list[Any] = [SetEnvironmentVariable(k, v) for k, v in environment(cfg).items()]
    for spec in graph_nodes(graph, cfg):
        actions.append(Node(package=spec.package, executable=spec.executable, name=spec.name,
                            namespace=spec.namespace, output="screen", parameters=spec.parameters,
                            arguments=spec.arguments, ros_arguments=spec.ros_arguments))
    return actions


def launch_description(graph: str) -> Any:
    """The ``LaunchDescription`` of ``graph``: its arguments, and the graph built when the launch runs.

    Raises:
        ValueError: ``graph`` is not one of :data:`mrm_bringup.launch_graph.GRAPHS`.
    """
    from launch import LaunchDescription  # ROS-only package: see the module docstring
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    declared = [DeclareLaunchArgument(name, default_value=default, description=doc)
                for name, default, doc in arguments(graph)]

    def _graph(context: Any, *args: Any, **kwargs: Any) -> list[Any]:
        return graph_actions(graph, context)

    return LaunchDescription(declared + [OpaqueFunction(function=_graph)])
