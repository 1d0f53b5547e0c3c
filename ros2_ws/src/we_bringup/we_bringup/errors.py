"""The single exception type of the we_bringup package."""

__all__ = ["BringupError"]


class BringupError(ValueError):
    """A pipeline that cannot be described, started, recorded or summarised as asked.

    The message names the offending value (a launch argument, an executable, a file, a bag).
    """
