"""Shared ROS-free pieces of mrm: errors, signal types, scenario schema, bag I/O, safety supervisor,
the bridges' run lifecycle (``bridge_run``) and timing (``run_timing``)."""
