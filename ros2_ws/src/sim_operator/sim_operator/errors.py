"""The one exception type of the sim_operator package."""

__all__ = ["SimOperatorError"]


class SimOperatorError(ValueError):
    """An invalid operator profile, task, observation, tracker-noise file or node setting; the
    message names the offending value."""
