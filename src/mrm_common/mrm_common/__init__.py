"""Shared ROS-free pieces of mrm: errors, signal types, scenario schema, bag I/O, safety supervisor."""
