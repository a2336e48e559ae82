"""ROS 2 Jazzy launch file: the emulated graph (sim_bridge: the Pinocchio plant and the human).

``ros2 launch mrm_bringup mrm.launch.py`` (``ros2 launch mrm_bringup mrm.launch.py --show-args`` lists the
arguments; scenario, robot, controller, namespace, lockstep, params_file, record, out, network, frame_prefix, keystore, enclave, security_strategy). The launch description is :func:`mrm_bringup.launch_description.launch_description`
(graph ``emulated``): one process per node (``composed:=true``: the cycle in one), all in the namespace given by ``namespace`` (default ``/mrm``),
robot_state_publisher included (``/tf``, ``/tf_static`` from ``joint_states``).

The bridge starts disabled; enable it (latched) with::

    ros2 topic pub -r 1 --qos-durability transient_local --qos-depth 1 /mrm/enable std_msgs/msg/Bool "{data: true}"

Like that function, this file imports ``launch`` only when the launch runs, so it can be imported
(and its structure tested) where the ``launch`` package is absent (the PyPI wheels).
"""

from mrm_bringup.launch_description import launch_description

GRAPH = "emulated"


def generate_launch_description():
    """The launch description of the ``emulated`` graph."""
    return launch_description(GRAPH)
