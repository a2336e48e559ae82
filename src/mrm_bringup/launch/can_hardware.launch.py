"""ROS 2 Jazzy launch file: the graph on real modules (can_bridge on a CAN bus: SocketCAN set-up in docs/can.md).

``ros2 launch mrm_bringup can_hardware.launch.py`` (``ros2 launch mrm_bringup can_hardware.launch.py --show-args`` lists the
arguments; plus interface, channel, bitrate, module_ids, force_node_id, interface_args, can_params_file; can_bridge runs until stopped). The launch description is :func:`mrm_bringup.launch_description.launch_description`
(graph ``can_hardware``): one process per node (``composed:=true``: the cycle in one), all in the namespace given by ``namespace`` (default ``/mrm``),
robot_state_publisher included (``/tf``, ``/tf_static`` from ``joint_states``).

The bridge starts disabled; enable it (latched) with::

    ros2 topic pub -r 1 --qos-durability transient_local --qos-depth 1 /mrm/enable std_msgs/msg/Bool "{data: true}"

Like that function, this file imports ``launch`` only when the launch runs, so it can be imported
(and its structure tested) where the ``launch`` package is absent (the PyPI wheels).
"""

from mrm_bringup.launch_description import launch_description

GRAPH = "can_hardware"


def generate_launch_description():
    """The launch description of the ``can_hardware`` graph."""
    return launch_description(GRAPH)
