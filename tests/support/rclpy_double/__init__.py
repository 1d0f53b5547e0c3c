"""In-memory double of the rclpy Jazzy subset used by this project's nodes (test support only)."""
