"""rclpy nodes of mrm_control: joint_controller, intention_estimator, recorder (and their ROS-free cores)."""
