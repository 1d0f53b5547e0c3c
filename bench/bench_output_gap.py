"""Benchmark of the filter node's continuous output on the wall clock (issue 18, "Done when").

``we_filter_node`` runs as a process with the pipeline's parameter file and ``use_sim_time``
false (the wall clock, as on a real arm); this process publishes a robot twist and a human twist
at 30 Hz (the camera's rate) for :data:`HUMAN_STEPS` steps, then one of two endings:

* ``human_stops``: the operator falls silent while the planner keeps publishing for one second
  (the dead-man's path);
* ``both_stop``: both inputs fall silent at once (the robot input's deadline and the dead-man).

From the first filtered twist until the final zero of the stop, it measures the gaps between
consecutive filtered twists as received here (``time.time_ns()`` at the subscription callback):
the largest, the 99th percentile and the number over :data:`GAP_BOUND_MS` (the node's default
``max_output_gap_s`` of 50 ms plus one 10 ms watchdog tick: MoveIt Servo's default
``incoming_command_timeout`` of 0.1 s is never reached), the time from the last human twist to
the final zero, and the zeros sent after the motion (goal: at least 3, then silence). One JSON
object per ending and run (``filter_node.output_gap.<ending>``), with the 1-minute load average;
a missed goal gives ``"pass": false``, the exit status is 1 only when the node did not start or
send anything. ``--quick``: :data:`QUICK_HUMAN_STEPS` steps, each ending once (about 10 s);
the full run: each ending twice.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from we_common.dds import isolate

DDS = isolate()  # before rclpy reads the environment: no packet leaves this machine

import rclpy  # noqa: E402
from bench_filter_node import BUILDER, FRAME, NodeProcess, filter_argv  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from we_filter.stamped import StampedTwist  # noqa: E402

RATE_HZ = 30.0
HUMAN_STEPS = 90
QUICK_HUMAN_STEPS = 30
GAP_BOUND_MS = 60.0
FINAL_ZEROS = 3
COMMAND = np.array([0.1, 0.05, 0.0, 0.0, 0.0, 0.1])  # m/s, rad/s: well inside every limit
START_BOUND_S = 20.0


def _moving(msg: TwistStamped) -> bool:
    lin, ang = msg.twist.linear, msg.twist.angular
    return any(v != 0.0 for v in (lin.x, lin.y, lin.z, ang.x, ang.y, ang.z))


def _twist(stamp_ns: int) -> TwistStamped:
    return BUILDER.twist_stamped(StampedTwist(stamp_ns, FRAME, COMMAND))


def measure(ns: str, ending: str, steps: int, log_dir: Path) -> dict[str, object] | None:
    """One run of ``ending`` against a fresh node in namespace ``ns``; None when it sent nothing."""
    proc = NodeProcess(f"filter{ns.replace('/', '_')}", filter_argv(ns), log_dir)
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node("bench_output_gap", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    got: list[tuple[int, bool]] = []
    node.create_subscription(
        TwistStamped,
        f"{ns}/filtered_twist",
        lambda m: got.append((time.time_ns(), _moving(m))),
        1000,
    )
    human = node.create_publisher(TwistStamped, f"{ns}/human_twist", 10)
    robot = node.create_publisher(TwistStamped, f"{ns}/robot_twist", 10)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        deadline = time.monotonic() + START_BOUND_S
        while not (
            human.get_subscription_count() > 0 and node.count_publishers(f"{ns}/filtered_twist")
        ):
            if time.monotonic() > deadline:
                return None
            time.sleep(0.02)
        time.sleep(0.5)  # discovery both ways
        period = 1.0 / RATE_HZ
        total = steps + (int(RATE_HZ) if ending == "human_stops" else 0)
        last_human = 0
        start = time.perf_counter()
        for k in range(total):
            while (lag := start + k * period - time.perf_counter()) > 0:
                time.sleep(lag)
            robot.publish(_twist(time.time_ns()))
            if k < steps:
                last_human = time.time_ns()
                human.publish(_twist(last_human))
        time.sleep(1.0)
    finally:
        stop.set()
        thread.join(timeout=5.0)
        proc.stop()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    moving = [i for i, (_, m) in enumerate(got) if m]
    if not moving:
        return None
    first, last = moving[0], moving[-1]
    final = next((i for i in range(last + 1, len(got)) if not got[i][1]), None)
    if final is None:
        return {"name": f"filter_node.output_gap.{ending}", "final_zero": False, "pass": False}
    gaps = np.diff([t for t, _ in got[first : final + 1]]) / 1e6
    zeros = len(got) - final  # everything after the final zero's first copy
    over = int((gaps > GAP_BOUND_MS).sum())
    return {
        "name": f"filter_node.output_gap.{ending}",
        "outputs_until_final_zero": final - first + 1,
        "max_gap_ms": round(float(gaps.max()), 2),
        "p99_gap_ms": round(float(np.percentile(gaps, 99)), 2),
        "gaps_over_bound": over,
        "gap_bound_ms": GAP_BOUND_MS,
        "last_human_to_final_zero_ms": round((got[final][0] - last_human) / 1e6, 1),
        "zeros_at_the_end": zeros,
        "zeros_all_zero": all(not m for _, m in got[final:]),
        "load_1min": round(os.getloadavg()[0], 2),
        "cores": os.cpu_count(),
        "pass": over == 0 and zeros >= FINAL_ZEROS and all(not m for _, m in got[final:]),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="each ending once, 1 s of input")
    args = parser.parse_args()
    endings = ["human_stops", "both_stop"] * (1 if args.quick else 2)
    steps = QUICK_HUMAN_STEPS if args.quick else HUMAN_STEPS
    ok = True
    with tempfile.TemporaryDirectory(prefix="bench_output_gap_") as tmp:
        for k, ending in enumerate(endings):
            row = measure(f"/bench_gap{k}", ending, steps, Path(tmp))
            if row is None:
                error = "the node did not start or sent nothing"
                print(json.dumps({"name": f"filter_node.output_gap.{ending}", "error": error}))
                ok = False
            else:
                print(json.dumps(row), flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
