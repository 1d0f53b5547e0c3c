"""Benchmark of the filter node's message path: session alone, and session plus rclpy (double).

Prints one JSON object per line, each with a ``name``:

* ``filter_node.session``: one human step (``FilterSession.on_robot_twist`` then
  ``on_human_twist``, mode ``we``): human steps per second and per-step latency median / p99
  (µs);
* ``filter_node.node``: a probe node publishes a robot twist and a human twist, the executor
  spins until the probe receives the filtered twist. ``messages_per_s`` counts human messages
  (each with its robot message, so twice as many inputs are handled); the latency runs from the
  human publish to the filtered twist's delivery, median / p99 (µs). Goal: over 5,000
  messages/s and p99 under 200 µs.

Each measurement runs ``REPEATS`` times and reports the fastest run: the machine is shared, and
the best run is the one least disturbed by other processes. Runs against real rclpy when it
imports, otherwise against the in-memory double (``tests/support/rclpy_double``). Missed goals
are reported with ``"pass": false``; the exit status is 1 only when the node published something
other than the filter's output.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

try:
    import rclpy
except ImportError:
    import rclpy_double

    rclpy_double.install()
    import rclpy

from geometry_msgs.msg import TwistStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from we_filter.factory import make_filter
from we_filter.parameters import SessionConfig
from we_filter.session import FilterSession, clamp_norm
from we_filter.stamped import StampedTwist
from we_filter.we_filter_node import WEFilterNode

SEED = 20240502
STEPS = 5000
WARMUP = 300
REPEATS = 3
FRAME = "panda_link0"


def emit(**fields: object) -> None:
    print(json.dumps(fields), flush=True)


def inputs(n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(SEED)
    return rng.normal(0.0, 0.1, (n, 6)), rng.normal(0.0, 0.1, (n, 6))


def summary(name: str, latencies_s: list[float], total_s: float) -> dict[str, object]:
    lat_us = np.array(latencies_s) * 1e6
    return {
        "name": name,
        "messages": len(latencies_s),
        "messages_per_s": round(len(latencies_s) / total_s, 1),
        "latency_median_us": round(float(np.median(lat_us)), 2),
        "latency_p99_us": round(float(np.percentile(lat_us, 99)), 2),
    }


def bench_session() -> dict[str, object]:
    hs, rs = inputs(STEPS + WARMUP)
    session = FilterSession(SessionConfig(max_linear=10.0, max_angular=20.0))
    t = 1_000_000_000_000
    lat = []
    start = time.perf_counter()
    for k in range(STEPS + WARMUP):
        t += 1_000_000
        if k == WARMUP:
            lat.clear()
            start = time.perf_counter()
        t0 = time.perf_counter()
        session.on_robot_twist(StampedTwist(t, FRAME, rs[k]), t)
        session.on_human_twist(StampedTwist(t, FRAME, hs[k]), t)
        lat.append(time.perf_counter() - t0)
    return summary("filter_node.session", lat, time.perf_counter() - start)


def twist_msg(node, vec) -> TwistStamped:
    msg = TwistStamped()
    msg.header.stamp = node.get_clock().now().to_msg()
    msg.header.frame_id = FRAME
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = (float(v) for v in vec[:3])
    msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z = (float(v) for v in vec[3:])
    return msg


def bench_node() -> dict[str, object]:
    hs, rs = inputs(STEPS + WARMUP)
    context = Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    # Messages are built before the timed loop, so their stamps must stay fresh through it.
    timeouts = [Parameter("human_timeout_s", value=10.0), Parameter("robot_timeout_s", value=10.0)]
    node = WEFilterNode(context=context, namespace="/teleop", parameter_overrides=timeouts)
    probe = rclpy.create_node("bench_probe", context=context, namespace="/teleop")
    try:
        executor.add_node(node)
        executor.add_node(probe)
        got: list[TwistStamped] = []
        probe.create_subscription(TwistStamped, "filtered_twist", got.append, 10)
        human = probe.create_publisher(TwistStamped, "human_twist", 10)
        robot = probe.create_publisher(TwistStamped, "robot_twist", 10)
        deadline = time.monotonic() + 10.0
        while human.get_subscription_count() == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        ref = make_filter("we", dof=6)
        robot_msgs = [twist_msg(probe, r) for r in rs]
        human_msgs = [twist_msg(probe, h) for h in hs]
        lat, outputs, wrong = [], [], 0
        start = time.perf_counter()
        for k in range(STEPS + WARMUP):
            if k == WARMUP:
                lat.clear()
                start = time.perf_counter()
            robot.publish(robot_msgs[k])
            executor.spin_once(timeout_sec=0.0)  # the robot twist: no output
            got.clear()
            t0 = time.perf_counter()
            human.publish(human_msgs[k])
            while not got:
                executor.spin_once(timeout_sec=0.001)
            lat.append(time.perf_counter() - t0)
            outputs.append(got[0].twist)
        total = time.perf_counter() - start
        for k, out in enumerate(outputs):
            expected = _clamped(ref.step(hs[k], rs[k]).u_con, node)
            vec = [out.linear.x, out.linear.y, out.linear.z, out.angular.x, out.angular.y,
                   out.angular.z]  # fmt: skip
            wrong += not np.allclose(vec, expected)
        result = summary("filter_node.node", lat, total)
        result["mismatched_outputs"] = wrong
        return result
    finally:
        executor.shutdown()
        probe.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _clamped(u: np.ndarray, node: WEFilterNode) -> np.ndarray:
    cfg = node.session.config
    return np.concatenate((clamp_norm(u[:3], cfg.max_linear), clamp_norm(u[3:], cfg.max_angular)))


def main() -> int:
    emit(**max((bench_session() for _ in range(REPEATS)), key=lambda r: r["messages_per_s"]))
    runs = [bench_node() for _ in range(REPEATS)]
    best = max(runs, key=lambda r: r["messages_per_s"])
    wrong = sum(r["mismatched_outputs"] for r in runs)
    emit(
        **best,
        backend="rclpy_double" if "rclpy_double" in sys.modules else "rclpy",
        goal_messages_per_s=5000,
        goal_p99_us=200,
        **{"pass": best["messages_per_s"] > 5000 and best["latency_p99_us"] < 200 and not wrong},
    )
    return 0 if wrong == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
