"""The one exception type of the hand_tracker package."""

__all__ = ["HandTrackerError"]


class HandTrackerError(ValueError):
    """Bad input or configuration for the hand tracker (the message names the offending value)."""
