"""pytest plugin: install the rclpy double when real rclpy is not importable."""
