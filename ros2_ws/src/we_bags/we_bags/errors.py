"""The single exception type of the we_bags package."""

from we_filter.errors import WEFilterError

__all__ = ["WEBagsError"]


class WEBagsError(WEFilterError):
    """A bag that is missing, corrupt or inconsistent, an output bag that cannot be written, or a
    replay that is refused. The message names the file (and the byte offset or topic).

    A :class:`~we_bags.errors.WEBagsError` (so a ``ValueError``) too: the replay refuses a
    bad filter parameter and a bad bag alike, and callers that catch the filter's error keep
    catching the bag tools'. ``except WEBagsError`` catches the bag problems alone.
    """
