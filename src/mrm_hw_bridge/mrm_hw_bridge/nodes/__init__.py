"""rclpy nodes: can_bridge and module_emulator (the only place rclpy is imported in mrm_hw_bridge)."""
