"""Fuzzy nonzero-sum-game joint controllers, the intention estimator and the recorder (rclpy nodes over ROS-free cores)."""
