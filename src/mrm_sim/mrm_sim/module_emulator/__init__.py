"""Emulated joint-torque-sensor modules and force sensor on a CAN bus (ROS-free)."""
