"""The one exception type of the robot_policy package."""

__all__ = ["PolicyError"]


class PolicyError(ValueError):
    """Invalid planner configuration or input; the message names the offending value."""
