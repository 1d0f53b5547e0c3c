"""A plain rclpy relay, ``human_twist`` to ``filtered_twist``: the floor any Python node here sets.

One subscription (sensor-data QoS, as the filter's inputs), one publisher (depth 10, as the
filter's output), ``rclpy.spin`` (a single-threaded executor, as every node of the pipeline).
The benchmarks run it as a process beside the node they measure, in a namespace of their choice:
``python bench/plain_relay.py --ros-args -r __ns:=/bench_relay``. Not a benchmark itself.
"""

import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.executors import ExternalShutdownException
from rclpy.qos import qos_profile_sensor_data

if __name__ == "__main__":
    rclpy.init()
    node = rclpy.create_node("relay")
    pub = node.create_publisher(TwistStamped, "filtered_twist", 10)
    node.create_subscription(TwistStamped, "human_twist", pub.publish, qos_profile_sensor_data)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
