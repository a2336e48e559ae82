"""rclpy nodes of mrm_tools (the only place rclpy is imported in this package)."""
