"""WE-Filter (work-energy filter) for filter-based shared autonomy, its baselines and metrics.

Pure numpy; no rclpy. See :mod:`we_filter.core` for the equations and their closed-form solution.
"""

from we_filter.baselines import MIGFilter, OCIPFilter, PassThrough
from we_filter.core import DEFAULT_TOLERANCE, FilterResult, WEFilter
from we_filter.errors import WEFilterError

__all__ = [
    "DEFAULT_TOLERANCE",
    "FilterResult",
    "MIGFilter",
    "OCIPFilter",
    "PassThrough",
    "WEFilter",
    "WEFilterError",
]
