"""rclpy helpers shared by every mrm node (the only place besides ``nodes/`` that imports rclpy).

- :mod:`.qos`: contract :class:`~mrm_common.topics.QosSpec` → rclpy QoSProfile.
- :mod:`.convert`: ROS messages ↔ :mod:`mrm_common.signals`, with input hygiene (drop reasons).
- :mod:`.params`: parameters declared from :class:`~mrm_common.schema.Field` dicts with
  descriptors and validated ranges; a bad value is a :class:`~mrm_common.errors.ParameterError`.
- :mod:`.diagnostics`: ``/diagnostics`` publisher, rate meters and drop counters.
- :mod:`.node`: :class:`MrmNode` base class (guarded callbacks, stop requests) and
  :func:`run_node`, the Jazzy ``main()`` idiom with the executor choice.
"""
