"""Life cycle as on Jazzy: init returns None, contexts, spin ends on external shutdown."""

import threading

import pytest
import rclpy
from rclpy.context import Context
from rclpy.exceptions import NotInitializedException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Float64


def test_init_returns_none_so_with_statement_fails():
    context = Context()
    with pytest.raises((TypeError, AttributeError)), rclpy.init(context=context):
        pass
    rclpy.try_shutdown(context=context)


def test_init_twice_on_one_context_raises():
    context = Context()
    rclpy.init(context=context)
    with pytest.raises(RuntimeError, match="only be called once"):
        rclpy.init(context=context)
    rclpy.shutdown(context=context)


def test_node_before_init_raises_not_initialized():
    with pytest.raises(NotInitializedException):
        Node("n", context=Context())


def test_spin_raises_external_shutdown_when_context_shuts_down(rclpy_context):
    node = Node("n", context=rclpy_context)
    stopper = threading.Timer(0.05, rclpy_context.shutdown)
    stopper.start()
    executor = SingleThreadedExecutor(context=rclpy_context)
    with pytest.raises(ExternalShutdownException):
        rclpy.spin(node, executor=executor)
    stopper.join()


def test_ok_follows_init_and_shutdown():
    context = Context()
    assert not rclpy.ok(context=context)
    rclpy.init(context=context)
    assert rclpy.ok(context=context)
    rclpy.shutdown(context=context)
    assert not rclpy.ok(context=context)
    rclpy.try_shutdown(context=context)


def test_executor_spinning_in_thread_receives_from_main_thread(rclpy_context):
    node = Node("listener", context=rclpy_context)
    talker = Node("talker", context=rclpy_context)
    received = []
    got_three = threading.Event()

    def on_msg(msg):
        received.append(msg.data)
        if len(received) == 3:
            got_three.set()

    node.create_subscription(Float64, "chatter", on_msg, 10)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    publisher = talker.create_publisher(Float64, "chatter", 10)
    for value in (1.0, 2.0, 3.0):
        publisher.publish(Float64(data=value))
    assert got_three.wait(timeout=5.0)
    executor.shutdown()
    spinner.join(timeout=5.0)
    assert not spinner.is_alive()
    assert received == [1.0, 2.0, 3.0]
    node.destroy_node()
    talker.destroy_node()


def test_jazzy_main_shape_returns_after_shutdown_from_another_thread():
    import rclpy_double

    if not rclpy_double.installed():
        pytest.skip("rclpy.init() from a worker thread is only exercised against the double")
    started = threading.Event()
    finished = threading.Event()
    destroyed = []

    def main(args=None):
        rclpy.init(args=args)
        node = None
        try:
            node = Node("main_shape")
            started.set()
            rclpy.spin(node)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            if node is not None:
                node.destroy_node()
                destroyed.append(True)
            rclpy.try_shutdown()
            finished.set()

    worker = threading.Thread(target=main, kwargs={"args": ["prog", "--ros-args", "-p", "a:=1"]})
    worker.start()
    assert started.wait(timeout=5.0)
    rclpy.shutdown()
    assert finished.wait(timeout=5.0)
    worker.join(timeout=5.0)
    assert destroyed == [True]
