"""ROS 2 Jazzy launch file: the CAN bench (can_bridge ↔ loopback CAN ↔ module_emulator, no hardware).

``ros2 launch mrm_bringup can_bench.launch.py`` (``ros2 launch mrm_bringup can_bench.launch.py --show-args`` lists the
arguments; as can_hardware.launch.py, the bus defaulting to mrm_loopback on 127.0.0.1). The launch description is :func:`mrm_bringup.launch_description.launch_description`
(graph ``can_bench``): one process per node (``composed:=true``: the cycle in one), all in the namespace given by ``namespace`` (default ``/mrm``),
robot_state_publisher included (``/tf``, ``/tf_static`` from ``joint_states``).

The bridge starts disabled; enable it (latched) with::

    ros2 topic pub -r 1 --qos-durability transient_local --qos-depth 1 /mrm/enable std_msgs/msg/Bool "{data: true}"

Like that function, this file imports ``launch`` only when the launch runs, so it can be imported
(and its structure tested) where the ``launch`` package is absent (the PyPI wheels).
"""

from mrm_bringup.launch_description import launch_description

GRAPH = "can_bench"


def generate_launch_description():
    """The launch description of the ``can_bench`` graph."""
    return launch_description(GRAPH)
