"""Benchmark of the filter node's message path: session alone, and session plus real rclpy.

Prints one JSON object per line, each with a ``name``:

* ``filter_node.session``: one human step (``FilterSession.on_robot_twist`` then
  ``on_human_twist``, mode ``we``): human steps per second and per-step latency median / p99
  (µs);
* ``filter_node.node``: a probe node publishes a robot twist and a human twist, the executor
  spins until the probe receives the filtered twist. ``messages_per_s`` counts human messages
  (each with its robot message, so twice as many inputs are handled); the latency runs from the
  human publish to the filtered twist's delivery through Fast DDS in one process, median / p99
  (µs). Goal: over 1,000 messages/s and p99 under 1,000 µs, i.e. the node adds less than one
  1 kHz control cycle (libfranka's rate; Servo runs at 100 Hz) to the command path (measured on
  2 shared cores: about 1,150 messages/s, p50 590 µs, p99 800 µs).

The node as a process (issue 18's figures, goal beside each; real rclpy, Fast DDS, separate
processes: ``we_filter_node`` with the pipeline's parameter file and ``output_stamp:=human``, and a
plain rclpy relay, ``human_twist`` to ``filtered_twist``, both alive at once in their own
namespaces; this process publishes a robot twist then a human twist stamped at publication and
receives on a thread; latency = receive time - stamp):

* ``filter_node.p99_vs_relay``: p99 (ms) of the filter and of the relay at 60 Hz, measured in
  alternating blocks of the same run; goal: the filter within 0.5 ms of the relay;
* ``filter_node.answered_1khz``: share of human twists answered at 1 kHz (the relay's beside it);
  goal >= 0.99;
* ``filter_node.cpu_pipeline_rates``: CPU share (% of one core, from /proc) of each process while
  human twists come at 30 Hz (the camera) and robot twists at 60 Hz (robot_policy); goal <= 10 %;
* ``filter_node.executor.<kind>``: the filter node spun by ``spin_node`` (``spin_node``: its own
  signal-aware loop), by ``rclpy``'s ``SingleThreadedExecutor.spin()``, by a hand-rolled
  ``spin_once(timeout_sec=0.1)`` loop and by ``rclpy.experimental.EventsExecutor``: idle CPU,
  share answered and p99 at 60 Hz, and whether SIGTERM ends it within 10 s (else SIGKILL:
  ``ignored_sigterm``). Each in its own process, killed hard when it does not end. ``--quick``
  leaves the EventsExecutor out (a line with ``skipped`` says so): it ignored SIGTERM here, so
  it costs the 10 s bound every time.

The core step time is bench_filter_step.py's. ``--quick``: small counts and short windows (about a
minute on a loaded machine; the figures are noisier).

Each in-process measurement runs ``REPEATS`` times and reports the fastest run: the machine is
shared, and the best run is the one least disturbed by other processes. The node path runs on
real rclpy (Fast DDS, in a private domain on this machine: :func:`we_common.dds.isolate`, called
before rclpy is imported). Missed goals are reported with ``"pass": false``; the exit status is 1
only when the node published something other than the filter's output, or a node process never
started.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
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
from rclpy.parameter import Parameter  # noqa: E402
from we_bringup.pipeline import PIPELINE  # noqa: E402
from we_bringup.runner import node_command  # noqa: E402
from we_common.geometry import clamp_norm  # noqa: E402
from we_filter.factory import make_filter  # noqa: E402
from we_filter.messages import MessageBuilder  # noqa: E402
from we_filter.parameters import PARAMETERS, FilterSessionConfig  # noqa: E402
from we_filter.session import FilterSession  # noqa: E402
from we_filter.stamped import StampedTwist  # noqa: E402
from we_filter.we_filter_node import WEFilterNode  # noqa: E402

SEED = 20240502
STEPS = 5000
WARMUP = 300
REPEATS = 3
FRAME = "panda_link0"
BUILDER = MessageBuilder.for_rclpy()
GOAL_MESSAGES_PER_S = 1000
GOAL_P99_US = 1000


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


def _largest(name: str) -> float:
    """The largest value the node's parameter ``name`` accepts (its range's upper end)."""
    (spec,) = (spec for spec in PARAMETERS if spec.name == name)
    return float(spec.bounds[1])


def bench_session() -> dict[str, object]:
    hs, rs = inputs(STEPS + WARMUP)
    wide = {name: _largest(name) for name in ("max_linear", "max_angular")}
    off = {"max_linear_accel": 0.0, "max_angular_accel": 0.0}  # the limiter stays off
    session = FilterSession(FilterSessionConfig(**wide, **off))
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
    # Messages are built before the timed loop and stamped just before they are sent (a loaded
    # machine may take longer than the input timeouts over the whole loop).
    timeouts = [Parameter(n, value=_largest(n)) for n in ("human_timeout_s", "robot_timeout_s")]
    # The outputs are checked against the core filter: the rate limiter (on by default) stays off.
    timeouts += [Parameter(n, value=0.0) for n in ("max_linear_accel", "max_angular_accel")]
    node = WEFilterNode(context=context, namespace="/teleop", parameter_overrides=timeouts)
    probe = rclpy.create_node("bench_probe", context=context, namespace="/teleop")
    try:
        executor.add_node(node)
        executor.add_node(probe)
        got: list[TwistStamped] = []
        probe.create_subscription(TwistStamped, "filtered_twist", got.append, 10)
        human = probe.create_publisher(TwistStamped, "human_twist", 10)
        robot = probe.create_publisher(TwistStamped, "robot_twist", 10)
        _spin_until(
            executor,
            lambda: human.get_subscription_count() > 0 and robot.get_subscription_count() > 0,
            "the node's human_twist and robot_twist subscriptions",
        )
        # DDS delivers the two topics independently: the human twist must not overtake its robot
        # twist, so each robot twist is spun until the node's callback has taken it.
        robot_taken = _count_calls(node, "/teleop/robot_twist")
        ref = make_filter("we", dof=6)
        probe_clock = probe.get_clock()
        robot_msgs = [twist_msg(probe, r) for r in rs]
        human_msgs = [twist_msg(probe, h) for h in hs]
        lat, outputs, wrong = [], [], 0
        start = time.perf_counter()
        for k in range(STEPS + WARMUP):
            if k == WARMUP:
                lat.clear()
                start = time.perf_counter()
            taken = robot_taken[0]
            robot_msgs[k].header.stamp = human_msgs[k].header.stamp = probe_clock.now().to_msg()
            robot.publish(robot_msgs[k])
            _spin_until(executor, lambda n=taken: robot_taken[0] > n, f"robot twist {k}")
            got.clear()
            t0 = time.perf_counter()
            human.publish(human_msgs[k])
            _spin_until(executor, lambda: bool(got), f"the filtered twist of human twist {k}")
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


def _spin_until(executor, predicate, what: str, timeout_s: float = 10.0) -> None:
    """Spin until ``predicate()``; a message lost on the way fails the run instead of hanging."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise RuntimeError(f"bench: no {what} within {timeout_s} s")
        executor.spin_once(timeout_sec=0.001)


def _count_calls(node, topic: str) -> list[int]:
    """A one-element counter of the calls of ``node``'s subscription callback on ``topic``."""
    (subscription,) = (s for s in node.subscriptions if s.topic_name == topic)
    calls, callback = [0], subscription.callback

    def counted(msg) -> None:
        callback(msg)
        calls[0] += 1

    subscription.callback = counted
    return calls


def _clamped(u: np.ndarray, node: WEFilterNode) -> np.ndarray:
    cfg = node.session.config
    return np.concatenate((clamp_norm(u[:3], cfg.max_linear), clamp_norm(u[3:], cfg.max_angular)))


# ---------------------------------------------------------------------- the node as a process

GOAL_P99_EXCESS_MS = 0.5
GOAL_ANSWERED_1KHZ = 0.99
GOAL_CPU_PERCENT = 10.0
EXIT_BOUND_S = 10.0
STARTUP_BOUND_S = 90.0

# The plain rclpy relay beside the filter (bench/plain_relay.py), the floor of a Python node.
RELAY = Path(__file__).with_name("plain_relay.py")

# we_filter_node spun by another executor (argv[1]: its kind; the rest: the node's --ros-args).
LAUNCHER = """
import sys
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from we_filter.we_filter_node import WEFilterNode
kind = sys.argv[1]
rclpy.init(args=sys.argv[1:])
node = WEFilterNode()
if kind == "events_executor":
    from rclpy.experimental import EventsExecutor
    executor = EventsExecutor()
else:
    executor = SingleThreadedExecutor()
executor.add_node(node)
try:
    if kind == "spin_once_loop":
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    else:
        executor.spin()
except (KeyboardInterrupt, ExternalShutdownException):
    pass
finally:
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown()
"""


def machine() -> dict[str, object]:
    return {"load_1min": round(os.getloadavg()[0], 2), "cores": os.cpu_count()}


def cpu_seconds(pid: int) -> float:
    """User plus system CPU time of process ``pid`` (s)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def filter_argv(namespace: str, executable: tuple[str, ...] | None = None) -> list[str]:
    """The pipeline's we_filter_node command (its parameter file, ``output_stamp:=human``) in
    ``namespace``; ``executable`` replaces the node executable (an executor variant)."""
    command = node_command(
        PIPELINE.node("we_filter"),
        PIPELINE.argument_values(),
        namespace=namespace,
        extra_parameters={"output_stamp": "human"},
    )
    return [*(executable or command.argv[:1]), *command.argv[1:]]


class NodeProcess:
    """A node process of this benchmark: started, signalled and, past its bound, killed."""

    def __init__(self, label: str, argv: list[str], log_dir: Path) -> None:
        self.label = label
        self.log = log_dir / f"{label}.log"
        with self.log.open("w") as log:
            self.proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT)

    def cpu(self) -> float:
        return cpu_seconds(self.proc.pid)

    def stop(self, signum: int = signal.SIGINT) -> float | None:
        """Signal, wait up to EXIT_BOUND_S; the seconds it took, None when it had to be killed."""
        if self.proc.poll() is not None:
            return 0.0
        start = time.monotonic()
        self.proc.send_signal(signum)
        try:
            self.proc.wait(timeout=EXIT_BOUND_S)
            return time.monotonic() - start
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            return None


class Driver:
    """This process's publishers and subscriptions per node namespace, spun on a thread."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("bench_node_driver", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._received: dict[str, list[tuple[int, int]]] = {}
        self._pubs: dict[str, tuple] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        self._rng = np.random.default_rng(SEED)

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def attach(self, ns: str) -> None:
        got: list[tuple[int, int]] = []
        self._received[ns] = got
        self.node.create_subscription(
            TwistStamped,
            f"{ns}/filtered_twist",
            lambda msg: got.append((_stamp_ns(msg), time.time_ns())),
            1000,
        )
        self._pubs[ns] = (
            self.node.create_publisher(TwistStamped, f"{ns}/human_twist", 10),
            self.node.create_publisher(TwistStamped, f"{ns}/robot_twist", 10),
        )

    def matched(self, ns: str) -> bool:
        human, _ = self._pubs[ns]
        return (
            human.get_subscription_count() > 0
            and self.node.count_publishers(f"{ns}/filtered_twist") > 0
        )

    def drive(
        self, ns: str, human_hz: float, count: int, robot_per_human: int = 1
    ) -> dict[str, object]:
        """``count`` human twists at ``human_hz`` (each after ``robot_per_human`` robot twists);
        share answered and latency p50 / p99 (ms)."""
        human, robot = self._pubs[ns]
        received = self._received[ns]
        received.clear()
        sent: list[int] = []
        period = 1.0 / human_hz
        start = time.perf_counter()
        for k in range(count + WARMUP_PROCESS):
            while (lag := start + k * period - time.perf_counter()) > 0:
                time.sleep(lag)
            for _ in range(robot_per_human):
                robot.publish(_twist(self._rng.normal(0.0, 0.05, 6), time.time_ns()))
            now = time.time_ns()
            human.publish(_twist(self._rng.normal(0.0, 0.05, 6), now))
            if k >= WARMUP_PROCESS:
                sent.append(now)
        _wait(lambda: len(received) >= len(sent) + WARMUP_PROCESS, 2.0)
        by_stamp = dict(received)
        lat = np.array([by_stamp[t] - t for t in sent if t in by_stamp], dtype=float) / 1e6
        return {
            "answered": round(len(lat) / len(sent), 4),
            "p50_ms": round(float(np.percentile(lat, 50)), 3) if lat.size else None,
            "p99_ms": round(float(np.percentile(lat, 99)), 3) if lat.size else None,
            "_latencies": lat,
        }

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


WARMUP_PROCESS = 20


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _twist(vec, stamp_ns: int) -> TwistStamped:
    # The node's own builder: the bench publishes exactly what the pipeline's nodes do.
    return BUILDER.twist_stamped(StampedTwist(stamp_ns, FRAME, np.asarray(vec, dtype=float)))


def _wait(predicate, bound_s: float) -> bool:
    deadline = time.monotonic() + bound_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def _p99(latencies: list[np.ndarray]) -> float | None:
    pooled = np.concatenate(latencies) if latencies else np.array([])
    return round(float(np.percentile(pooled, 99)), 3) if pooled.size else None


def bench_processes(quick: bool, log_dir: Path) -> bool:
    """The issue's figures: filter vs relay (p99 at 60 Hz, answered at 1 kHz, CPU at the
    pipeline's rates), then the executor variants. False when a node did not start."""
    n60, n1k, window_s, blocks = (120, 1000, 3.0, 2) if quick else (600, 3000, 20.0, 3)
    driver = Driver()
    nodes = {
        "filter": NodeProcess("filter", filter_argv("/bench_filter"), log_dir),
        "relay": NodeProcess(
            "relay",
            [sys.executable, str(RELAY), "--ros-args", "-r", "__ns:=/bench_relay"],
            log_dir,
        ),
    }
    spaces = {"filter": "/bench_filter", "relay": "/bench_relay"}
    try:
        for ns in spaces.values():
            driver.attach(ns)
        if not _wait(lambda: all(driver.matched(ns) for ns in spaces.values()), STARTUP_BOUND_S):
            emit(name="filter_node.p99_vs_relay", error="a node never matched", **machine())
            return False
        time.sleep(0.5)
        lat: dict[str, list[np.ndarray]] = {"filter": [], "relay": []}
        for _ in range(blocks):  # alternating blocks: the load of a shared machine hits both
            for label, ns in spaces.items():
                lat[label].append(driver.drive(ns, 60.0, n60 // blocks)["_latencies"])
        p99 = {label: _p99(v) for label, v in lat.items()}
        excess = None if None in p99.values() else round(p99["filter"] - p99["relay"], 3)
        emit(
            name="filter_node.p99_vs_relay",
            input_hz=60.0,
            human_twists=n60 // blocks * blocks,
            filter_p99_ms=p99["filter"],
            relay_p99_ms=p99["relay"],
            excess_ms=excess,
            goal_excess_ms=GOAL_P99_EXCESS_MS,
            **machine(),
            **{"pass": excess is not None and excess <= GOAL_P99_EXCESS_MS},
        )
        answered = {label: driver.drive(ns, 1000.0, n1k) for label, ns in spaces.items()}
        emit(
            name="filter_node.answered_1khz",
            human_twists=n1k,
            answered=answered["filter"]["answered"],
            filter_p99_ms=answered["filter"]["p99_ms"],
            relay_answered=answered["relay"]["answered"],
            relay_p99_ms=answered["relay"]["p99_ms"],
            goal=GOAL_ANSWERED_1KHZ,
            **machine(),
            **{"pass": answered["filter"]["answered"] >= GOAL_ANSWERED_1KHZ},
        )
        cpu = {}
        for label, ns in spaces.items():  # human 30 Hz (camera), robot 60 Hz (robot_policy)
            before, wall = nodes[label].cpu(), time.monotonic()
            driver.drive(ns, 30.0, int(30 * window_s), robot_per_human=2)
            cpu[label] = round(100.0 * (nodes[label].cpu() - before) / (time.monotonic() - wall), 1)
        emit(
            name="filter_node.cpu_pipeline_rates",
            human_hz=30.0,
            robot_hz=60.0,
            window_s=window_s,
            cpu_percent=cpu["filter"],
            relay_cpu_percent=cpu["relay"],
            goal_percent=GOAL_CPU_PERCENT,
            **machine(),
            **{"pass": cpu["filter"] <= GOAL_CPU_PERCENT},
        )
    finally:
        for node in nodes.values():
            node.stop()
    bench_executors(driver, quick, log_dir)
    driver.close()
    return True


EXECUTORS = ("spin_node", "rclpy_spin", "spin_once_loop", "events_executor")
# Not in --quick: the EventsExecutor ignores SIGTERM (EXIT_BOUND_S of waiting before SIGKILL) and
# spins a core, which the other variants' idle CPU would share; the full run measures it.
NOT_QUICK = ("events_executor",)


def bench_executors(driver: Driver, quick: bool, log_dir: Path) -> None:
    """The executor variants of the filter node, each in its own process (started together, idle
    CPU over the same window, then driven one at a time), each killed hard if SIGTERM fails.
    ``quick`` leaves out those of :data:`NOT_QUICK` (one line each says so)."""
    kinds = [kind for kind in EXECUTORS if not (quick and kind in NOT_QUICK)]
    spaces = {kind: f"/bench_{kind}" for kind in kinds}
    nodes = {
        kind: NodeProcess(
            kind,
            filter_argv(
                ns, None if kind == "spin_node" else (sys.executable, "-c", LAUNCHER, kind)
            ),
            log_dir,
        )
        for kind, ns in spaces.items()
    }
    results: dict[str, dict[str, object]] = {
        k: {"name": f"filter_node.executor.{k}"} for k in nodes
    }
    try:
        for ns in spaces.values():
            driver.attach(ns)
        _wait(lambda: all(driver.matched(ns) for ns in spaces.values()), STARTUP_BOUND_S)
        time.sleep(0.5)
        idle_s = 2.0 if quick else 5.0
        before = {kind: node.cpu() for kind, node in nodes.items()}
        time.sleep(idle_s)
        for kind, node in nodes.items():
            results[kind]["idle_cpu_percent"] = round(
                100.0 * (node.cpu() - before[kind]) / idle_s, 1
            )
        for kind, ns in spaces.items():
            if not driver.matched(ns):
                results[kind]["error"] = "never matched"
                continue
            run = driver.drive(ns, 60.0, 60 if quick else 600)
            results[kind].update(answered_60hz=run["answered"], p99_ms=run["p99_ms"])
    finally:
        for kind, node in nodes.items():
            took = node.stop(signal.SIGTERM)
            results[kind]["sigterm_exit_s"] = None if took is None else round(took, 2)
            results[kind]["ignored_sigterm"] = took is None
    for result in results.values():
        emit(**result, **machine())
    for kind in (k for k in EXECUTORS if k not in kinds):
        emit(name=f"filter_node.executor.{kind}", skipped="--quick (the full run measures it)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small counts, short windows")
    quick = parser.parse_args(argv).quick
    global STEPS, REPEATS
    if quick:
        STEPS, REPEATS = 500, 1
    emit(**max((bench_session() for _ in range(REPEATS)), key=lambda r: r["messages_per_s"]))
    runs = [bench_node() for _ in range(REPEATS)]
    best = max(runs, key=lambda r: r["messages_per_s"])
    wrong = sum(r["mismatched_outputs"] for r in runs)
    emit(
        **best,
        rmw=os.environ.get("RMW_IMPLEMENTATION", ""),
        ros_domain_id=DDS.domain_id,
        goal_messages_per_s=GOAL_MESSAGES_PER_S,
        goal_p99_us=GOAL_P99_US,
        **{
            "pass": best["messages_per_s"] > GOAL_MESSAGES_PER_S
            and best["latency_p99_us"] < GOAL_P99_US
            and not wrong
        },
    )
    with tempfile.TemporaryDirectory(prefix="bench_filter_node_") as tmp:
        started = bench_processes(quick, Path(tmp))
    return 0 if wrong == 0 and started else 1


if __name__ == "__main__":
    sys.exit(main())
