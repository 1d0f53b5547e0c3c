"""robot_policy package."""
