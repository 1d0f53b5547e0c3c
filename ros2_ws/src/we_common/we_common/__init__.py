"""we_common: the shared base of the WE-Filter packages (no node, no project dependency).

* :mod:`we_common.dds`: keep DDS traffic on this machine, in a private ROS domain.
* :mod:`we_common.testing`: pytest fixtures for node tests on real rclpy.
"""

__all__: list[str] = []
