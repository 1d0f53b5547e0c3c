from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64


class Doubler(Node):
    def __init__(self, **kwargs):
        super().__init__("doubler", **kwargs)
        self.declare_parameter("gain", 2.0)
        self.pub = self.create_publisher(Float64, "out", 10)
        self.create_subscription(Float64, "in", self.on_in, 10)

    def on_in(self, msg):
        self.pub.publish(Float64(data=msg.data * self.get_parameter("gain").value))


def test_doubler_scales_input_by_gain(make_node, spin_until):
    make_node(Doubler, namespace="/teleop", parameter_overrides=[Parameter("gain", value=3.0)])
    probe = make_node("probe", namespace="/teleop")
    got = []
    probe.create_subscription(Float64, "out", lambda m: got.append(m.data), 10)
    probe.create_publisher(Float64, "in", 10).publish(Float64(data=1.5))
    assert spin_until(lambda: got)
    assert got == [4.5]
