"""The one exception type of the sim_robot package."""

__all__ = ["SimRobotError"]


class SimRobotError(ValueError):
    """Invalid configuration, command or state of the simulated arm; the message names the value."""
