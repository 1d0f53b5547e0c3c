"""spin_node under SIGINT during traffic, live over DDS: the node processes exit 0, never hang.

Each test starts its own node processes (a small echo node run by spin_node, in private namespaces
of the test's ROS domain), keeps messages flowing through them, signals them and waits a bounded
time; it kills only the processes it started, and only when one outlived its bound. Every bound
is a liveness bound for a loaded 2-core machine, not a speed target.
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time

from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Float64
from we_common.node_main import CLEANUP_TIMEOUT_S

# One process imports rclpy once and forks the echo nodes (ping -> pong, plus a 100 Hz timer, as
# busy as a filter node between messages): each child then runs spin_node from rclpy.init to its
# exit, as a node executable does, without paying the imports again (50 starts stay fast). It
# prints the children's pids, waits for them and prints each one's exit status and stderr.
SPAWNER = """
import json, os, sys, traceback
from rclpy.node import Node
from std_msgs.msg import Float64
from we_common.node_main import spin_node

class Echo(Node):
    def __init__(self):
        # No parameter services and no rosout: fewer endpoints for DDS to discover per start.
        super().__init__("echo", start_parameter_services=False, enable_rosout=False)
        pong = self.create_publisher(Float64, "pong", 10)
        self.create_subscription(Float64, "ping", pong.publish, 10)
        tick = self.create_publisher(Float64, "tick", 10)
        self.create_timer(0.01, lambda: tick.publish(Float64(data=1.0)))

log_dir, namespaces = sys.argv[1], sys.argv[2:]
pids = {}
for ns in namespaces:
    pid = os.fork()
    if pid == 0:
        out = os.open(os.path.join(log_dir, ns), os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
        os.dup2(out, 1)
        os.dup2(out, 2)
        try:
            status = spin_node(Echo, name="echo", args=["echo", "--ros-args", "-r", f"__ns:=/{ns}"])
        except BaseException:
            traceback.print_exc()
            status = 70
        sys.exit(status)  # the interpreter's normal exit, as a node executable's
    pids[ns] = pid
print(json.dumps(pids), flush=True)
statuses = {ns: os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) for ns, pid in pids.items()}
print(json.dumps(statuses), flush=True)
"""
PARALLEL = 10  # node processes per round
ROUNDS = 5  # PARALLEL * ROUNDS = 50 SIGINTs
STARTUP_BOUND_S = 60.0  # all of a round's nodes answering a ping (a loaded 2-core machine)
# After the signal, for a round's processes to be gone. A hung cleanup shows as the watchdog's
# "did not finish" line (CLEANUP_TIMEOUT_S), checked below; this bound only keeps the test finite.
EXIT_BOUND_S = CLEANUP_TIMEOUT_S + 55.0


class Traffic:
    """Pings on every namespace at 200 Hz from the test's node (spun on a thread); counts pongs."""

    def __init__(self, make_node, executor, namespaces: list[str]) -> None:
        node = make_node("signal_traffic")
        self.pongs = dict.fromkeys(namespaces, 0)
        self._pings = [node.create_publisher(Float64, f"/{ns}/ping", 10) for ns in namespaces]
        for ns in namespaces:
            node.create_subscription(
                Float64, f"/{ns}/pong", lambda _msg, ns=ns: self._pong(ns), qos_profile_sensor_data
            )
        node.create_timer(0.005, self._ping)
        self._executor = executor
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _pong(self, ns: str) -> None:
        self.pongs[ns] += 1

    def _ping(self) -> None:
        for ping in self._pings:
            ping.publish(Float64(data=2.0))

    def _spin(self) -> None:
        while not self._stop.is_set():
            self._executor.spin_once(timeout_sec=0.05)

    def reset(self) -> None:
        for ns in self.pongs:
            self.pongs[ns] = 0

    def all_answered(self) -> bool:
        return all(count > 0 for count in self.pongs.values())

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)


class Spawner:
    """The SPAWNER process and its children (the only processes a test signals or kills)."""

    def __init__(self, log_dir, namespaces: list[str]) -> None:
        self.log_dir = log_dir
        self.proc = subprocess.Popen(
            [sys.executable, "-c", SPAWNER, str(log_dir), *namespaces],
            stdout=subprocess.PIPE,
            text=True,
        )
        assert self.proc.stdout is not None
        self.pids: dict[str, int] = json.loads(self.proc.stdout.readline())

    def signal(self, signum: int) -> None:
        for pid in self.pids.values():
            with contextlib.suppress(ProcessLookupError):  # already gone
                os.kill(pid, signum)

    def statuses(self, bound_s: float) -> dict[str, int] | None:
        """Each child's exit status, or None when they did not all exit within ``bound_s``."""
        try:
            out, _ = self.proc.communicate(timeout=bound_s)
        except subprocess.TimeoutExpired:
            return None
        return json.loads(out)

    def stderr(self, ns: str) -> str:
        return (self.log_dir / ns).read_text(errors="replace")

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.signal(signal.SIGKILL)
            self.proc.kill()
            self.proc.wait()


def _wait(predicate, bound_s: float) -> bool:
    deadline = time.monotonic() + bound_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def _signal_during_traffic(
    make_node, rclpy_executor, tmp_path, rounds: int, parallel: int, second: bool
):
    """``rounds`` rounds of ``parallel`` node processes signalled while messages flow: per
    process, its exit status (None: it outlived its bound and was killed) and its stderr."""
    namespaces = [f"sigint_{os.getpid()}_{k}" for k in range(parallel)]
    traffic = Traffic(make_node, rclpy_executor, namespaces)
    rng = random.Random(20261222)
    outcomes: list[tuple[int | None, str]] = []
    spawner = None
    try:
        for _ in range(rounds):
            traffic.reset()
            spawner = Spawner(tmp_path, namespaces)
            assert _wait(traffic.all_answered, STARTUP_BOUND_S), f"pongs {traffic.pongs}"
            time.sleep(rng.uniform(0.0, 0.2))  # messages keep flowing in both directions
            spawner.signal(signal.SIGINT)
            if second:  # Ctrl-C twice, or a supervisor's SIGTERM right behind it
                time.sleep(rng.uniform(0.0, 0.03))
                spawner.signal(rng.choice([signal.SIGINT, signal.SIGTERM]))
            statuses = spawner.statuses(EXIT_BOUND_S)
            if statuses is None:
                spawner.kill()
            outcomes += [
                (None if statuses is None else statuses[ns], spawner.stderr(ns))
                for ns in namespaces
            ]
    finally:
        if spawner is not None:
            spawner.kill()
        traffic.close()
    return outcomes


def test_fifty_sigints_during_traffic_all_exit_0_without_hanging(
    make_node, rclpy_executor, tmp_path
):
    outcomes = _signal_during_traffic(
        make_node, rclpy_executor, tmp_path, ROUNDS, PARALLEL, second=False
    )
    assert len(outcomes) == 50
    failed = [(status, err[-2000:]) for status, err in outcomes if status != 0]
    assert not failed, failed
    assert not [err for _, err in outcomes if "did not finish" in err or "Traceback" in err]


def test_a_second_signal_during_the_cleanup_changes_nothing(make_node, rclpy_executor, tmp_path):
    outcomes = _signal_during_traffic(make_node, rclpy_executor, tmp_path, 1, 10, second=True)
    assert len(outcomes) == 10
    failed = [(status, err[-2000:]) for status, err in outcomes if status != 0]
    assert not failed, failed  # before the fix: KeyboardInterrupt out of destroy_node, status -2
    assert not [err for _, err in outcomes if "Traceback" in err]
