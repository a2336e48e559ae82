"""rclpy nodes of mrm_sim (sim_bridge) and their ROS-free cores."""
