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
* ``pipeline.live.model`` and ``pipeline.live.hand``: ``we_pipeline`` as ``make demo`` runs it
  (the runner, the recorder, the episode supervisor, sim_robot's 320x240 camera at 10 Hz for the
  episode video), with the model operator for 2 episodes (``--quick``: 1) and with the hand
  tracker on the generated hand video for 40 s (``--quick``: not run), then from its bag and
  logs: ``sim_real_time_factor`` (simulated seconds per wall second over the running part of
  each episode: from the supervisor's episode records with the model operator, whose nodes run
  on the simulation's clock, from ``task_status`` against the recorder's receive times with the
  hand tracker; goal >= 0.99),
  ``fell_behind_warnings`` (sim_robot's log; goal 0), ``operator_rate_hz`` (``hand_tracked``,
  one per operator step, on the run's clock; goal >= 0.95 x 30 Hz) and ``answered_share`` (human
  twists the filter answered, from the bag summary's pairs; goal 1.0), with the receive latency
  p99.

Every figure depends on what else runs: the lines carry the 1-minute load average and the number
of cores. Missed goals are reported with ``"pass": false``; the exit status is 1 only when a
process failed (did not start, or exited with a status other than 0 after SIGINT). ``--quick``
runs the model operator's single episode only, without rendering ``episodes.mp4`` from the bag
afterwards (a third of the run's time; no figure depends on it): about 30 s on a quiet machine.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from we_common.dds import isolate

DDS = isolate()  # before rclpy reads the environment: no packet leaves this machine

import rclpy  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from we_bringup.pipeline import NAMESPACE, PIPELINE  # noqa: E402
from we_bringup.runner import (  # noqa: E402
    ProcessCommand,
    ProcessGroup,
    node_command,
)
from we_filter.messages import MessageBuilder  # noqa: E402
from we_filter.stamped import StampedTwist  # noqa: E402

FRAME = "panda_link0"
BUILDER = MessageBuilder.for_rclpy()
SEED = 20240613
CONTROL_HZ = 60.0  # sim_robot.yaml: one ee_pose per control tick
FILTER_RUNS = ((60.0, 600, "60hz"), (1000.0, 3000, "1khz"))  # (rate, human twists, label)
WARMUP_MESSAGES = 50
PIPELINE_WARMUP_S = 6.0  # after the first filtered twist: discovery done, MediaPipe warm
PIPELINE_WINDOW_S = 20.0
STARTUP_TIMEOUT_S = 60.0
LIVE_TIMEOUT_S = 600.0
OPERATOR_HZ = 30.0  # hand_tracker's source_rate_hz and sim_operator's rate_hz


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

# A node that only forwards human_twist to filtered_twist (bench/plain_relay.py), spun like every
# node of the pipeline: the floor that rclpy and Fast DDS set for one node in the path.
RELAY_SCRIPT = Path(__file__).with_name("plain_relay.py")


def twist(vec: np.ndarray, stamp: int) -> TwistStamped:
    # The node's own builder: the bench publishes exactly what the pipeline's nodes do.
    return BUILDER.twist_stamped(StampedTwist(stamp, FRAME, np.asarray(vec, dtype=float)))


def filter_command() -> ProcessCommand:
    """The pipeline's we_filter_node command, with ``output_stamp:=human``."""
    return node_command(
        PIPELINE.node("we_filter"),
        PIPELINE.argument_values(),
        namespace=NAMESPACE,
        extra_parameters={"output_stamp": "human"},
    )


def relay_command() -> ProcessCommand:
    argv = (sys.executable, str(RELAY_SCRIPT), "--ros-args", "-r", f"__ns:={NAMESPACE}")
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


def bag_rates(out: Path, operator: str) -> dict[str, object]:
    """The rates of a ``we_pipeline`` run from its bag and logs (see the module docstring)."""
    from we_bags.bag_io import bag_topics, read_bag
    from we_bringup.summary import summarize_bag

    bag = out / "bag"
    summary = summarize_bag(bag)
    status_topic = f"{NAMESPACE}/task_status"
    spans: dict[
        int, list[float]
    ] = {}  # episode -> [first log s, first elapsed, last log s, last elapsed]
    types = bag_topics(bag)
    for record in read_bag(bag, {status_topic: types[status_topic]}):
        status = json.loads(record.msg.data)
        t, elapsed = record.log_time_ns / 1e9, float(status["elapsed"])
        span = spans.setdefault(int(status["episode"]), [t, elapsed, t, elapsed])
        if not (status.get("success") or status.get("failed")):
            span[2], span[3] = t, elapsed
    simulated = sum(s[3] - s[1] for s in spans.values())
    wall = sum(s[2] - s[0] for s in spans.values())
    ended = [
        e for e in json.loads((out / "summary.json").read_text())["episodes"] if e.get("wall_s")
    ]
    clock = "sim" if operator == "model" else "wall"
    if clock == "sim":  # the bag's log times are simulated: the supervisor's wall time instead
        simulated = sum(e["duration_s"] for e in ended)
        wall = sum(e["wall_s"] for e in ended)
    log = (out / "logs" / "sim_robot.log").read_text(errors="replace")
    human = summary.topic("human_twist")
    tracked = summary.topic("hand_tracked")
    return {
        "clock": clock,
        "sim_real_time_factor": round(simulated / wall, 3) if wall > 0 else None,
        "fell_behind_warnings": log.count("fell "),
        "operator_rate_hz": round(tracked.rate_hz, 2) if tracked else None,
        "human_twist_rate_hz": round(human.rate_hz, 2) if human else None,
        "human_twists": summary.human_twists,
        "answered_share": round(1.0 - summary.unpaired_human / summary.human_twists, 4)
        if summary.human_twists
        else None,
        "receive_latency_p99_ms": round(summary.receive_latency.p99_ms, 2),
    }


def bench_live(work: Path, operator: str, quick: bool) -> bool:
    """``we_pipeline`` as ``make demo`` runs it (the model operator: episodes; the hand
    tracker: a duration on the generated hand video), then its rates."""
    out = work / f"live_{operator}"
    argv = [str(Path(sys.executable).parent / "we_pipeline"), "--out", str(out), "--seed", "0"]
    if quick:  # the video is rendered from the bag after the run: it changes none of the rates
        argv += ["--no-scene-video"]
    if operator == "model":
        argv += ["--episodes", "1" if quick else "2"]
    else:
        argv += ["--operator", "hand", "--duration", "15" if quick else "40"]
    started = time.monotonic()
    load0 = os.getloadavg()[0]
    try:
        result = subprocess.run(
            argv, capture_output=True, text=True, timeout=LIVE_TIMEOUT_S, check=False
        )
    except subprocess.TimeoutExpired:
        emit(name=f"pipeline.live.{operator}", error=f"no end in {LIVE_TIMEOUT_S:g} s", **machine())
        return False
    wall = time.monotonic() - started
    if result.returncode != 0 or not (out / "bag").is_dir():
        tail = (result.stderr or result.stdout).strip().splitlines()[-3:]
        emit(name=f"pipeline.live.{operator}", error=f"status {result.returncode}: {tail}")
        return False
    rates = bag_rates(out, operator)
    checks = {
        "sim": (rates["sim_real_time_factor"] or 0.0) >= 0.99,
        "no_fell_behind": rates["fell_behind_warnings"] == 0,
        "operator": (rates["operator_rate_hz"] or 0.0) >= 0.95 * OPERATOR_HZ,
        "filter_answers_all": rates["answered_share"] == 1.0,
    }
    episodes = [x for x in result.stdout.splitlines() if re.match(r"we_pipeline: episode \d+/", x)]
    emit(
        name=f"pipeline.live.{operator}",
        wall_s=round(wall, 1),
        **rates,
        operator_goal_hz=OPERATOR_HZ,
        episodes=[line.split(": ", 1)[1] for line in episodes],
        checks=checks,
        load_1min_before=round(load0, 2),
        **machine(),
        **{"pass": all(checks.values())},
    )
    return True


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a tiny run (about 30 s)")
    parser.add_argument(
        "--operator",
        choices=("model", "hand", "both"),
        default="both",
        help="the operators of the live runs (default both)",
    )
    args = parser.parse_args()
    operators = ("model", "hand") if args.operator == "both" else (args.operator,)
    with tempfile.TemporaryDirectory(prefix="bench_pipeline_") as tmp:
        work = Path(tmp)
        ok = True
        if not args.quick:
            ok = bench_nodes(work)
        for operator in operators if not args.quick else operators[:1]:
            ok = bench_live(work, operator, args.quick) and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
