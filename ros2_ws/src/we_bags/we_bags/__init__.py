"""rosbag2 bags of the WE-Filter pipeline, without ROS: reading, writing, integrity, replay.

:mod:`we_bags.bag_io` reads and writes bags (Jazzy message types), :mod:`we_bags.bag_integrity`
checks their storage files, :mod:`we_bags.replay` is ``we_filter_replay`` (the filter session run
over a recorded bag). The package sits above we_filter in the data flow; we_filter itself holds
no bag code.
"""

from we_bags.errors import WEBagsError

__all__ = ["WEBagsError"]
