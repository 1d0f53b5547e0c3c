"""The single exception type of the we_filter package."""

__all__ = ["WEFilterError"]


class WEFilterError(ValueError):
    """Bad configuration or bad input to a filter, a metric or a tool of this package.

    A ``ValueError`` so that callers that already catch ``ValueError`` keep working. The message
    names the offending value. A filter that raises it leaves its previous-step state unchanged.
    """
