"""Benchmark of the pipeline on real DDS: separate processes, Fast DDS, this machine's cores.

Prints one JSON object per line, each with a ``name``:

* ``pipeline.filter_node.60hz`` and ``pipeline.filter_node.1khz``: ``we_filter_node`` alone as a
  process (the pipeline's parameter file, ``output_stamp:=human``); this process publishes a
  robot twist then a human twist stamped with the time of publication, at 60 Hz (a camera) and at
  1 kHz (a joystick or a real-arm loop), and receives the filtered twists on another thread. The
  latency is a filtered twist's receive time minus its stamp, i.e. human publish to filtered
  receive, p50 / p99 / max (ms), with the share of human twists answered. Goal at 60 Hz:
  p99 <= 1 ms.
* ``pipeline.relay_node.60hz``: the same at 60 Hz through a node that only forwards
  ``human_twist`` to ``filtered_twist`` (rclpy's SingleThreadedExecutor, as every node here): the
  floor that rclpy and Fast DDS set, so the filter's own share is the difference.
* ``pipeline.camera_to_filtered``: the four nodes and the recorder as ``we_pipeline`` runs them
  (:mod:`we_bringup.runner`, the hand video made from the hand photographs, ``output_stamp:=human``
  so that each filtered twist carries its camera frame's stamp); latency = filtered twist
  received here minus that stamp: frame read, MediaPipe, the hop to the filter, its step, the hop
  here. Goal: p99 <= 40 ms.
* ``pipeline.sim_real_time_factor``: in the same run, control ticks of ``sim_robot`` (one
  ``ee_pose`` each, 60 Hz of simulated time) per wall-clock second over the window, divided by 60;
  with each process's CPU share over the window (``cpu_percent``, from /proc). Goal: >= 0.99.

Every figure depends on what else runs: the lines carry the 1-minute load average and the number
of cores. Missed goals are reported with ``"pass": false``; the exit status is 1 only when a
process failed (did not start, or exited with a status other than 0 after SIGINT).
"""

from __future__ import annotations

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
from geometry_msgs.msg import PoseStamped, TwistStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from we_bringup.pipeline import NAMESPACE, PIPELINE  # noqa: E402
from we_bringup.runner import (  # noqa: E402
    ProcessCommand,
    ProcessGroup,
    RunOptions,
    node_command,
    prepare,
)

FRAME = "panda_link0"
SEED = 20240613
CONTROL_HZ = 60.0  # sim_robot.yaml: one ee_pose per control tick
FILTER_RUNS = ((60.0, 600, "60hz"), (1000.0, 3000, "1khz"))  # (rate, human twists, label)
WARMUP_MESSAGES = 50
PIPELINE_WARMUP_S = 6.0  # after the first filtered twist: discovery done, MediaPipe warm
PIPELINE_WINDOW_S = 20.0
STARTUP_TIMEOUT_S = 60.0


def wait_until(predicate, timeout_s: float) -> bool:
    """Poll ``predicate`` every 20 ms until it holds or ``timeout_s`` passed; its last value."""
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.02)
    return bool(predicate())


def emit(**fields: object) -> None:
    print(json.dumps(fields), flush=True)


def machine() -> dict[str, object]:
    return {"load_1min": round(os.getloadavg()[0], 2), "cores": os.cpu_count()}


def latency_stats(latencies_ns: list[int]) -> dict[str, float]:
    ms = np.asarray(latencies_ns, dtype=float) / 1e6
    if ms.size == 0:
        return {"p50_ms": float("nan"), "p99_ms": float("nan"), "max_ms": float("nan")}
    return {
        "p50_ms": round(float(np.percentile(ms, 50)), 3),
        "p99_ms": round(float(np.percentile(ms, 99)), 3),
        "max_ms": round(float(ms.max()), 3),
    }


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class Probe:
    """A node of this process in its own context, spun on a thread."""

    def __init__(self, name: str) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context, namespace=NAMESPACE)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=5.0)


# ---------------------------------------------------------------------- one node in the path

# A node that only forwards human_twist to filtered_twist, spun like every node of the pipeline
# (SingleThreadedExecutor): the floor that rclpy and Fast DDS set for one node in the path.
RELAY_SCRIPT = """
import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
rclpy.init()
node = Node("relay", namespace="NAMESPACE")
pub = node.create_publisher(TwistStamped, "filtered_twist", 10)
node.create_subscription(TwistStamped, "human_twist", pub.publish, qos_profile_sensor_data)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
finally:
    node.destroy_node()
    rclpy.try_shutdown()
""".replace("NAMESPACE", NAMESPACE)


def twist(vec: np.ndarray, stamp: int) -> TwistStamped:
    msg = TwistStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
    msg.header.frame_id = FRAME
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = (float(v) for v in vec[:3])
    msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z = (float(v) for v in vec[3:])
    return msg


def filter_command() -> ProcessCommand:
    """The pipeline's we_filter_node command, with ``output_stamp:=human``."""
    return node_command(
        PIPELINE.node("we_filter"),
        PIPELINE.argument_values(),
        namespace=NAMESPACE,
        extra_parameters={"output_stamp": "human"},
    )


def relay_command() -> ProcessCommand:
    argv = (sys.executable, "-c", RELAY_SCRIPT)
    return ProcessCommand("relay", "bench", "relay", argv, (), {})


def bench_one_node(work: Path, name: str, command: ProcessCommand, runs, goal_ms=None) -> bool:
    """Publish human (and robot) twists at each ``(rate, count, label)`` of ``runs`` into the
    node of ``command``; one line per run: human publish to filtered receive."""
    with ProcessGroup([command], env=dict(os.environ), log_dir=work / f"{name}_logs") as group:
        group.start()
        probe = Probe("bench_node_probe")
        try:
            received: list[tuple[int, int]] = []  # (stamp, receive time)
            probe.node.create_subscription(
                TwistStamped,
                "filtered_twist",
                lambda msg: received.append((stamp_ns(msg), time.time_ns())),
                1000,
            )
            human = probe.node.create_publisher(TwistStamped, "human_twist", 10)
            robot = probe.node.create_publisher(TwistStamped, "robot_twist", 10)
            matched = wait_until(
                lambda: human.get_subscription_count() > 0
                and probe.node.count_publishers(f"{NAMESPACE}/filtered_twist") > 0,
                STARTUP_TIMEOUT_S,
            )
            if not matched:
                emit(name=name, error="the node never matched", **machine())
                return False
            time.sleep(0.5)  # the filtered_twist subscription matched too
            rng = np.random.default_rng(SEED)
            for rate, count, label in runs:
                received.clear()
                period = 1.0 / rate
                sent: list[int] = []
                start = time.perf_counter()
                for k in range(WARMUP_MESSAGES + count):
                    due = start + k * period
                    while (lag := due - time.perf_counter()) > 0:
                        time.sleep(lag)
                    h, r = rng.normal(0.0, 0.05, 6), rng.normal(0.0, 0.05, 6)
                    robot.publish(twist(r, time.time_ns()))
                    now = time.time_ns()
                    human.publish(twist(h, now))
                    if k >= WARMUP_MESSAGES:
                        sent.append(now)
                total = WARMUP_MESSAGES + count
                wait_until(lambda total=total: len(received) >= total, 2.0)
                by_stamp = dict(received)
                latencies = [by_stamp[s] - s for s in sent if s in by_stamp]
                stats = latency_stats(latencies)
                result = {
                    "name": f"{name}.{label}",
                    "input_hz": rate,
                    "human_twists": len(sent),
                    "answered": round(len(latencies) / len(sent), 4),
                    **stats,
                    **machine(),
                }
                if goal_ms is not None and label == "60hz":
                    result["goal_p99_ms"] = goal_ms
                    result["pass"] = bool(stats["p99_ms"] <= goal_ms)
                emit(**result)
        finally:
            probe.close()
            reports = group.stop(report=lambda line: print(line, file=sys.stderr))
    failed = [r for r in reports if not r.clean]
    if failed:
        emit(name=name, error="; ".join(r.describe() for r in failed))
    return not failed


def bench_nodes(work: Path) -> bool:
    ok = bench_one_node(work, "pipeline.filter_node", filter_command(), FILTER_RUNS, goal_ms=1.0)
    # Where the time goes: the same path through a node that does nothing but forward.
    relay = ((60.0, 300, "60hz"),)
    return bench_one_node(work, "pipeline.relay_node", relay_command(), relay) and ok


# ---------------------------------------------------------------------- the whole pipeline


def cpu_seconds(pid: int) -> float | None:
    """User plus system CPU time of process ``pid`` (s), None when it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def bench_pipeline(work: Path) -> bool:
    options = RunOptions(out=work / "pipeline", parameters={"we_filter": {"output_stamp": "human"}})
    prepared = prepare(options)
    latencies: list[int] = []
    ticks: list[float] = []
    measuring = threading.Event()

    def on_filtered(msg: TwistStamped) -> None:
        if measuring.is_set():
            latencies.append(time.time_ns() - stamp_ns(msg))

    def on_pose(_msg: PoseStamped) -> None:
        if measuring.is_set():
            ticks.append(time.monotonic())

    seen_filtered = threading.Event()
    with ProcessGroup(prepared.commands, env=prepared.env, log_dir=prepared.log_dir) as group:
        probe = Probe("bench_pipeline_probe")
        try:
            probe.node.create_subscription(
                TwistStamped,
                "filtered_twist",
                lambda msg: (seen_filtered.set(), on_filtered(msg)),
                100,
            )
            probe.node.create_subscription(PoseStamped, "ee_pose", on_pose, 100)
            group.start()
            if not seen_filtered.wait(STARTUP_TIMEOUT_S):
                emit(name="pipeline.camera_to_filtered", error="no filtered twist", **machine())
                return False
            time.sleep(PIPELINE_WARMUP_S)
            pids = {label: group.process(label).pid for label in group.running()}
            cpu0 = {label: cpu_seconds(pid) for label, pid in pids.items()}
            wall0 = time.monotonic()
            measuring.set()
            time.sleep(PIPELINE_WINDOW_S)
            measuring.clear()
            wall = time.monotonic() - wall0
            cpu1 = {label: cpu_seconds(pid) for label, pid in pids.items()}
        finally:
            probe.close()
            reports = group.stop(
                prepared.node_labels, report=lambda line: print(line, file=sys.stderr)
            )
            if prepared.recorder_label is not None:
                reports += group.stop([prepared.recorder_label])
    cpu = {
        label: round(100.0 * (cpu1[label] - cpu0[label]) / wall, 1)
        for label in pids
        if cpu0[label] is not None and cpu1[label] is not None
    }
    stats = latency_stats(latencies)
    emit(
        name="pipeline.camera_to_filtered",
        filtered_twists=len(latencies),
        window_s=round(wall, 2),
        **stats,
        goal_p99_ms=40.0,
        **machine(),
        **{"pass": bool(stats["p99_ms"] <= 40.0)},
    )
    factor = len(ticks) / CONTROL_HZ / wall
    emit(
        name="pipeline.sim_real_time_factor",
        value=round(factor, 3),
        ticks=len(ticks),
        window_s=round(wall, 2),
        cpu_percent=cpu,
        goal=0.99,
        **machine(),
        **{"pass": bool(factor >= 0.99)},
    )
    failed = [r for r in reports if not r.clean]
    if failed:
        emit(name="pipeline.processes", error="; ".join(r.describe() for r in failed))
    return not failed


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="bench_pipeline_") as tmp:
        work = Path(tmp)
        ok = bench_nodes(work)
        ok = bench_pipeline(work) and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
