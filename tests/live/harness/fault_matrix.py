"""The fault matrix: the pipeline's nodes as real processes on real rclpy, one fault at a time,
and the safety audit over what they published.

Usage::

    python -m tests.live.harness.fault_matrix [--case NAME ...] [--out DIR] [--list]

(from the repository root, with the venv's interpreter) prints one JSON object per case and a
summary line (the format of ``bench/bench_*.py``); exit status 1 when any case had an unsafe
output or a problem (a process that crashed or left a traceback, a bound exceeded), 0 otherwise.
``tests/live/test_fault_matrix.py`` runs the same cases through :func:`run_cases`,
``bench/bench_faults.py`` through this command line.

Three groups of cases (:data:`CASES`):

* **filter**: ``we_filter_node`` alone (the pipeline's parameter file), fed by this process: an
  operator at 30 Hz and a planner at 60 Hz (:func:`operator_twist`, :func:`planner_twist`:
  they move, exceed the speed limits, reverse suddenly, so the clamp and the output limiter
  work), directly or through a relay process (:mod:`.relay_node`). Each case runs
  :data:`STEADY_S` of normal flow, the fault, :data:`AFTER_S` of normal flow, then the inputs
  stop and the dead-man must stop the arm, and :data:`QUIET_S` of silence follows. Faults:
  30 % of the human or of the robot twists lost; the planner delayed by 50-500 ms; a 1 kHz burst
  of human twists; one busy process per core beside the filter (:mod:`.cpu_hog`); the filter on
  ``use_sim_time`` with the ``/clock`` this process publishes jumping back 2 s, or forward 5 s.
  The cases on the wall clock run one after the other on one filter process, with every relay
  they need started once beside it (:func:`filter_rigs`): each case finds the filter at rest,
  as a fresh one, and is judged on what was received in its own window; a clock-jump case has
  a filter of its own.
* **pipeline**: the four nodes as ``we_pipeline`` starts them (:mod:`we_bringup.runner`, the
  looping hand video); each node in turn is killed (SIGKILL), and restarted 1 s later. Each
  kill waits (:data:`MOVING_TIMEOUT_S`) for the filter to follow the operator (a human twist
  and a non-zero filtered twist in the last 100 ms): with no hand in the frame the tracker
  sends nothing and the filter has stopped already, so a kill then would measure nothing.
* **camera**: ``hand_tracker_node`` on the hand video with ``source_loop:=false`` and the filter,
  with a planner in this process that agrees with the operator (it repeats the latest human
  twist); the video ends.

What each case reports (:class:`CaseResult`): the audit's counts of unsafe outputs by kind
(:mod:`.safety_audit`; a filter case: over what the probe received in the case's window; a
pipeline case: over the whole run, counted within the case's window), the time to stop and the
time to recover with their bounds, the messages seen, and problems. Every process the case
started must end with status 0 at SIGINT (those it killed on purpose excepted) and no process
log may hold a Python traceback (a problem of every case that shared the process).

**The probe.** This process's node (:class:`Probe`, :mod:`.fault_probe_node`) keeps
every message as numbers read from its serialised bytes, with its receive time: a slow or paused
recorder would lose outputs at 1 kHz and look as if the pipeline paused. It subscribes to the
filter's inputs twice, reliable and best effort (as the filter does), and takes each input at its
first receipt. Until it has discovered a (re)started tracker or planner, that input is
``unseen`` by the audit; a killed filter's segment ends :data:`IN_FLIGHT_NS` after its death.
Each case writes what the probe saw to ``streams.json`` in its work directory.

**Times.** The onset of a fault is this process's clock (``time.time_ns()``, the clock the nodes
stamp with) when it injected the fault (for a sim-time jump: the new ``/clock`` value). *Time to
stop*: from the onset to the stamp of the first exact zero ``filtered_twist`` received after
it, where the fault defines a stop: a killed tracker (dead-man: bound ``human_timeout_s`` +
stop ramp + ramp slack + :data:`STOP_MARGIN_S`), a killed or too-slow planner (bound
``robot_timeout_s`` + one human period + the same), a clock jump (bound: the ramp + margin, when a
zero comes before fresh inputs resume filtering), the camera's end (the dead-man, from the last
human twist's stamp). *Time to recover*: from the fault's end (the restart, the return of the
direct link, the jump) to the first real filter step of the twist (a ``filter_debug`` of the
twist channel) received after it; for a restarted ``sim_robot`` to its first ``ee_pose``.
Bounds: :data:`RESTART_BOUND_S` after a restart (process start-up, MediaPipe, DDS discovery);
:data:`RESUME_BOUND_S` when the inputs come straight back.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from we_bringup.errors import BringupError
from we_bringup.pipeline import NAMESPACE, PIPELINE
from we_bringup.runner import (
    ExitReport,
    ProcessCommand,
    ProcessGroup,
    RunOptions,
    _log_tail,
    node_command,
    prepare,
)
from we_filter.parameters import PARAMETERS as FILTER_PARAMETERS

from . import module_argv, process_env
from .relay import LinkSettings
from .safety_audit import (
    KINDS,
    AuditLimits,
    AuditReport,
    Sample,
    audit,
    time_to_stop,
)

__all__ = [
    "wait_until",
    "AFTER_S",
    "CASES",
    "RESTART_BOUND_S",
    "RESUME_BOUND_S",
    "STEADY_S",
    "STOP_MARGIN_S",
    "CaseResult",
    "CaseSpec",
    "QUIET_S",
    "case_relays",
    "filter_rigs",
    "main",
    "operator_twist",
    "planner_twist",
    "run_cases",
    "run_filter_case",
    "run_filter_cases",
]

NS = 1_000_000_000
FRAME = "panda_link0"
HUMAN_HZ = 30.0  # the hand tracker's camera rate
ROBOT_HZ = 60.0  # robot_policy's rate_hz
BURST_HZ = 1000.0
STEADY_S = 1.0  # normal flow before the fault
AFTER_S = 1.0  # normal flow after it
FAULT_S = 2.0
QUIET_S = 0.4  # after the dead-man's stop of a filter case: the filter must stay silent
STOP_MARGIN_S = 0.05  # scheduling of a loaded 2-core machine, beyond the audit's ramp slack
# From a restart to the filter's first step with the new process: 3-4 s measured on 2 cores
# (interpreter, imports, MediaPipe or PyBullet, DDS discovery); about 3x for a loaded machine.
RESTART_BOUND_S = 15.0
# The inputs come back at once: the next robot twist, then the next human twist steps the filter
# (one of them may be the message that reveals a clock jump, which the filter drops).
RESUME_BOUND_S = 2 / HUMAN_HZ + 1 / ROBOT_HZ + STOP_MARGIN_S
STARTUP_TIMEOUT_S = 90.0  # MediaPipe and PyBullet start in seconds; a loaded machine
MOVING_TIMEOUT_S = 20.0  # for the hand to be tracked again in the looping video
MOVING_WITHIN_NS = 100_000_000  # three frames of the 30 Hz camera; twice the repeat gap
MATCH_TIMEOUT_S = 30.0
SIM_START_NS = 1_000 * NS  # the simulated clock starts at 1000 s
CLOCK_HZ = 200.0
TRACEBACK = "Traceback (most recent call last)"
KILL_LABELS = ("hand_tracker", "robot_policy", "we_filter", "sim_robot")
IN_FLIGHT_NS = 100_000_000  # a killed process's last messages arrive within this


# ---------------------------------------------------------------------- the inputs


def operator_twist(t_s: float) -> np.ndarray:
    """The matrix's operator at ``t_s`` seconds: a smooth motion plus sudden reversals every
    0.6 s, at times faster than ``max_linear`` (0.5 m/s) and ``max_angular`` (1 rad/s)."""
    square = 1.0 if math.floor(t_s / 0.6) % 2 == 0 else -1.0
    return np.array(
        [
            0.35 * math.sin(2 * math.pi * 0.7 * t_s) + 0.3 * square,
            0.35 * math.cos(2 * math.pi * 0.4 * t_s),
            0.05,
            0.0,
            0.2,
            0.8 * math.sin(2 * math.pi * 0.5 * t_s) + 0.6 * square,
        ]
    )


def planner_twist(t_s: float) -> np.ndarray:
    """The matrix's planner: close to the operator, so that the WE-Filter mostly accepts."""
    return 0.9 * operator_twist(t_s) + np.array([0.02, 0.0, 0.0, 0.0, 0.0, 0.05])


def _twist_msg(stamp_ns: int, values: Sequence[float]) -> Any:
    from geometry_msgs.msg import TwistStamped

    msg = TwistStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), NS)
    msg.header.frame_id = FRAME
    v = [float(x) for x in values]
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = v[:3]
    msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z = v[3:]
    return msg


# ---------------------------------------------------------------------- this process's node


def _is_twist_step(_receipt: int, data: bytes) -> bool:
    """A serialised ``filter_debug`` of the twist channel (its DOF dimension labelled vx, ...)."""
    return b"vx,vy,vz" in data


# What the probe keeps of each message, read from its serialised bytes (see FaultProbeNode).
_CONVERTERS = {
    "human_twist": Sample.of_twist_stamped_cdr,
    "robot_twist": Sample.of_twist_stamped_cdr,
    "filtered_twist": Sample.of_twist_stamped_cdr,
    "filtered_gripper": Sample.of_float64_cdr,
    "filter_debug": _is_twist_step,
    "ee_pose": lambda _receipt, _data: None,
}


def wait_until(predicate: Callable[[], bool], timeout_s: float, poll_s: float = 0.02) -> bool:
    """Poll ``predicate`` every ``poll_s`` (s, wall clock) until it holds or ``timeout_s`` has
    passed; its last value (it is asked once more at the deadline)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return bool(predicate())


class Probe:
    """A :class:`~.fault_probe_node.FaultProbeNode` in its own context, spun on a
    thread; :meth:`close` stops both."""

    def __init__(self, record: Mapping[str, type]) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        from .fault_probe_node import FaultProbeNode

        self._context = Context()
        rclpy.init(context=self._context)
        convert = {topic: _CONVERTERS[topic] for topic in record if topic in _CONVERTERS}
        # The filter subscribes to its inputs best effort (sensor-data QoS): so does the probe.
        self._inputs = {"human_twist", "robot_twist"} & set(record)
        self.node = FaultProbeNode(
            record, convert, self._inputs, context=self._context, namespace=NAMESPACE
        )
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        try:
            while self._context.ok():
                self._executor.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            pass

    def samples(self, topic: str) -> list[Sample]:
        """The twists of ``topic`` as audit samples; an input (``human_twist``, ``robot_twist``)
        at its first receipt by either of its two subscriptions."""
        samples = [sample for _, sample in self.node.received(topic)]
        if topic in self._inputs:
            # A message as soon as either subscription had it (the best-effort one may lose it,
            # the reliable one may hold it back behind a lost one).
            first: dict[tuple[int, tuple[float, ...]], Sample] = {}
            for _, sample in self.node.received(topic, best_effort=True):
                first[(sample.stamp_ns, sample.values)] = sample
            for sample in samples:
                seen = first.get((sample.stamp_ns, sample.values))
                if seen is None or sample.receipt_ns < seen.receipt_ns:
                    first[(sample.stamp_ns, sample.values)] = sample
            samples = sorted(first.values(), key=lambda s: s.receipt_ns)
        return samples

    def twist_steps(self, since_ns: int = 0) -> list[int]:
        """Receive times of the filter's twist steps (``filter_debug`` of the twist channel)."""
        return [
            receipt
            for receipt, twist_step in self.node.received("filter_debug", since_ns)
            if twist_step
        ]

    def wait_until(self, predicate: Callable[[], bool], timeout_s: float) -> bool:
        return wait_until(predicate, timeout_s)

    def close(self) -> None:
        import rclpy

        rclpy.try_shutdown(context=self._context)
        self._thread.join(timeout=5.0)
        self._executor.shutdown()
        self.node.destroy_node()


class SimClock:
    """Publishes ``/clock`` at :data:`CLOCK_HZ` from a thread: the wall clock since the start
    plus :data:`SIM_START_NS`, shifted by every :meth:`jump`."""

    def __init__(self, probe: Probe) -> None:
        from rosgraph_msgs.msg import Clock

        self._clock_class = Clock
        self._publisher = probe.node.publisher(Clock, "/clock")
        self._origin = time.monotonic_ns()
        self._offset = SIM_START_NS
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def now_ns(self) -> int:
        with self._lock:
            return time.monotonic_ns() - self._origin + self._offset

    def jump(self, seconds: float) -> int:
        """Shift the clock by ``seconds`` (negative: back) and publish it at once; the new time."""
        with self._lock:
            self._offset += round(seconds * NS)
        now = self.now_ns()
        self._publish(now)
        return now

    def _publish(self, now_ns: int) -> None:
        from builtin_interfaces.msg import Time

        sec, nanosec = divmod(now_ns, NS)
        self._publisher.publish(self._clock_class(clock=Time(sec=sec, nanosec=nanosec)))

    def _run(self) -> None:
        while not self._stop.wait(1.0 / CLOCK_HZ):
            self._publish(self.now_ns())

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)


class Feeder:
    """The operator and the planner of the filter cases, on a thread: human twists at ``rates
    ["human"]`` and robot twists at ``rates["robot"]`` (Hz), each on its ``route``: ``direct``
    (``human_twist``, ``robot_twist``), a relay's (``relays``: ``(kind, route, topic)``, the
    topic a relay process forwards to that kind's input) or ``off`` (the start). Stamps come
    from ``clock`` (ns); the values from the wall time since the start, so a clock jump does not
    change the motion."""

    def __init__(
        self,
        probe: Probe,
        clock: Callable[[], int],
        relays: Sequence[tuple[str, str, str]] = (),
    ) -> None:
        from geometry_msgs.msg import TwistStamped

        node = probe.node
        self._publishers = {
            (kind, "direct"): node.publisher(TwistStamped, f"{kind}_twist")
            for kind in ("human", "robot")
        }
        for kind, route, topic in relays:
            self._publishers[(kind, route)] = node.publisher(TwistStamped, topic)
        self._clock = clock
        self._values = {"human": operator_twist, "robot": planner_twist}
        self.routes = {"human": "off", "robot": "off"}
        self.rates = {"human": HUMAN_HZ, "robot": ROBOT_HZ}
        self.sent = {"human": 0, "robot": 0}
        self._lock = threading.Lock()
        self._origin = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def publisher(self, kind: str, route: str) -> Any:
        return self._publishers[(kind, route)]

    def start(self) -> None:
        self._thread.start()

    def set(self, **routes: str) -> None:
        with self._lock:
            self.routes.update(routes)

    def set_rate(self, kind: str, hz: float) -> None:
        with self._lock:
            self.rates[kind] = hz

    def _run(self) -> None:
        due = {"robot": time.monotonic(), "human": time.monotonic() + 0.005}
        while not self._stop.is_set():
            kind = min(due, key=due.__getitem__)
            delay = due[kind] - time.monotonic()
            if delay > 0 and self._stop.wait(delay):
                break
            with self._lock:
                route, rate = self.routes[kind], self.rates[kind]
            if route != "off":
                t = time.monotonic() - self._origin
                msg = _twist_msg(self._clock(), self._values[kind](t))
                self._publishers[(kind, route)].publish(msg)
                self.sent[kind] += 1
            due[kind] = max(due[kind] + 1.0 / rate, time.monotonic() - 0.5 / rate)

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)


class MirrorPlanner:
    """A planner that agrees with the operator: at :data:`ROBOT_HZ` it publishes the latest
    human twist the probe received (zero before the first), stamped now."""

    def __init__(self, probe: Probe) -> None:
        from geometry_msgs.msg import TwistStamped

        self._probe = probe
        self._publisher = probe.node.publisher(TwistStamped, "robot_twist")
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(1.0 / ROBOT_HZ):
            human = self._probe.node.received("human_twist", time.time_ns() - NS)
            values = human[-1][1].values if human else (0.0,) * 6
            self._publisher.publish(_twist_msg(time.time_ns(), values))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)


# ---------------------------------------------------------------------- processes


def parameters_of(command: ProcessCommand, defaults: Mapping[str, Any] | None = None) -> dict:
    """A node's start-up parameters: ``defaults``, its parameter files (every section), then
    its command-line overrides."""
    values = dict(defaults or {})
    for path in command.params_files:
        document = yaml.safe_load(Path(path).read_text(encoding="utf-8")) or {}
        for section in document.values():
            values.update(section.get("ros__parameters", {}))
    values.update(command.parameters)
    return values


def filter_limits(command: ProcessCommand) -> AuditLimits:
    """What the audit holds the filter of ``command`` to: the limits its parameter file and
    command line give it (each must be there: the filter's own defaults are not used)."""
    return AuditLimits.from_parameters(parameters_of(command))


def filter_command(*, use_sim_time: bool = False) -> ProcessCommand:
    """``we_filter_node`` as the pipeline runs it (its parameter file, namespace ``/teleop``)."""
    arguments = PIPELINE.argument_values(use_sim_time=str(use_sim_time).lower())
    return node_command(PIPELINE.node("we_filter"), arguments, namespace=NAMESPACE)


def relay_command(
    label: str, kind: str, settings: LinkSettings, msgtype: str, source: str | None = None
) -> ProcessCommand:
    """The relay node (:mod:`.relay_node`) from ``source`` (default ``<kind>_twist_raw``) to
    ``<kind>_twist``."""
    parameters = {
        "message_type": msgtype,
        "drop_fraction": float(settings.drop_fraction),
        "delay_s": float(settings.delay_s),
        "seed": int(settings.seed),
    }
    argv = [*module_argv("relay_node"), "--ros-args"]
    argv += ["-r", f"__ns:={NAMESPACE}", "-r", f"__node:={label}"]
    argv += ["-r", f"in:={source or f'{kind}_twist_raw'}", "-r", f"out:={kind}_twist"]
    for name, value in parameters.items():
        argv += ["-p", f"{name}:={value}"]
    return ProcessCommand(label, "harness", "relay_node", tuple(argv), (), parameters)


def hog_command(seconds: float) -> ProcessCommand:
    argv = (*module_argv("cpu_hog"), f"{seconds:g}")
    return ProcessCommand("cpu_hog", "harness", "cpu_hog", argv, (), {})


def dump_streams(path: Path, streams: Mapping[str, Sequence[Sample]]) -> None:
    """The audited streams as JSON (``[receipt_ns, stamp_ns, [values]]`` per message), so that a
    failed case can be looked at afterwards."""
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {
        name: [[s.receipt_ns, s.stamp_ns, list(s.values)] for s in samples]
        for name, samples in streams.items()
    }
    path.write_text(json.dumps(data), encoding="utf-8")


def traceback_problems(group: ProcessGroup) -> list[str]:
    """One problem per process whose log holds a Python traceback, with its last lines."""
    found = []
    for label in group.commands:
        path = group.log_path(label)
        if not path.is_file():
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        if TRACEBACK in text:
            tail = text[text.rindex(TRACEBACK) :].splitlines()[-12:]
            found.append(f"traceback in {path}:\n" + "\n".join(f"    {t}" for t in tail))
    return found


def exit_problems(reports: Sequence[ExitReport], group: ProcessGroup) -> list[str]:
    """What is wrong with the exits of a stop: a status other than 0 after SIGINT (a process
    killed on purpose and restarted has its earlier exit in the group's history, not here),
    each with the last lines of the process's log."""
    return [
        f"exit: {r.describe()}; its log {group.log_path(r.label)} ends:\n"
        + _log_tail(group.log_path(r.label))
        for r in reports
        if not r.clean
    ]


# ---------------------------------------------------------------------- results


@dataclass(frozen=True)
class CaseSpec:
    """One fault case: its name, group (``filter``, ``pipeline``, ``camera``), what it does, and
    for filter cases the relays it needs, whether the filter runs on ``/clock``, and the fault
    (a function of the rig that injects it and returns its window)."""

    name: str
    group: str
    description: str
    relays: Mapping[str, LinkSettings] = field(default_factory=dict)
    use_sim_time: bool = False
    fault: Callable[[FilterRig], FaultWindow] | None = None
    stop: str | None = None  # the stop the fault defines: human, robot, jump
    recovers: bool = False  # filtering stops during the fault and must come back
    kill: str | None = None


@dataclass(frozen=True)
class FaultWindow:
    """When the fault began and ended: receive-clock (wall) times and the nodes' clock."""

    onset_ns: int
    onset_stamp_ns: int
    end_ns: int
    end_stamp_ns: int


@dataclass
class CaseResult:
    """What one case found (module docstring)."""

    name: str
    description: str
    counts: dict[str, int]
    time_to_stop_s: float | None
    stop_bound_s: float | None
    time_to_recover_s: float | None
    recover_bound_s: float | None
    messages: dict[str, int]
    problems: list[str]
    details: dict[str, Any] = field(default_factory=dict)
    violations: list[str] = field(default_factory=list)
    seconds: float = math.nan

    @property
    def unsafe(self) -> int:
        return sum(self.counts.values())

    def failures(self) -> list[str]:
        """Everything that makes the case fail: unsafe outputs, problems, bounds exceeded."""
        out = (
            [f"{self.unsafe} unsafe outputs: {self.counts}", *self.violations]
            if self.unsafe
            else []
        )
        out += self.problems
        stop, bound = self.time_to_stop_s, self.stop_bound_s
        if bound is not None and stop is not None and stop > bound:
            out.append(f"stopped {stop:.3f} s after the onset > {bound:.3f} s")
        if self.recover_bound_s is not None:
            if self.time_to_recover_s is None:
                out.append("did not recover")
            elif self.time_to_recover_s > self.recover_bound_s:
                out.append(
                    f"recovered {self.time_to_recover_s:.3f} s after the fault's end > "
                    f"{self.recover_bound_s:.3f} s"
                )
        return out

    def to_json(self) -> dict[str, Any]:
        def rounded(value: float | None) -> float | None:
            return None if value is None else round(value, 4)

        return {
            "name": f"faults.{self.name}",
            "unsafe": self.unsafe,
            **self.counts,
            "time_to_stop_s": rounded(self.time_to_stop_s),
            "stop_bound_s": rounded(self.stop_bound_s),
            "time_to_recover_s": rounded(self.time_to_recover_s),
            "recover_bound_s": rounded(self.recover_bound_s),
            "messages": self.messages,
            **self.details,
            "problems": self.problems,
            "pass": not self.failures(),
            "seconds": round(self.seconds, 1),
        }


def stop_bound_s(limits: AuditLimits, which: str) -> float:
    """Latest stop after the onset: the timeout that notices the fault (the planner's is
    checked at the next human step), the stop ramp, the audit's ramp slack and the margin."""
    ramp = limits.stop_ramp_s + limits.ramp_slack_s + STOP_MARGIN_S
    if which == "human":
        return limits.human_timeout_s + ramp
    if which == "robot":
        return limits.robot_timeout_s + 1.0 / HUMAN_HZ + ramp
    if which == "jump":
        return ramp
    raise BringupError(f"no stop bound for {which!r}")


def _rounded(value: float) -> float | None:
    return None if math.isnan(value) else round(value, 4)


def _window_counts(report: AuditReport, start_ns: int, end_ns: int) -> tuple[dict, list]:
    chosen = [v for v in report.violations if start_ns <= v.receipt_ns < end_ns]
    counts = dict.fromkeys(KINDS, 0)
    for v in chosen:
        counts[v.kind] += 1
    return counts, [f"{v.kind} #{v.index} ({v.channel}): {v.detail}" for v in chosen[:5]]


def _audited(
    probe: Probe,
    limits: AuditLimits,
    work: Path,
    *,
    input_restarts: Mapping[str, Sequence[int]] | None = None,
    window: tuple[int, int] | None = None,
    **options: Any,
) -> tuple[AuditReport, list[Sample], list[Sample]]:
    """The audit of what ``probe`` saw (``options`` go to :func:`audit`), its streams written
    to ``work/streams.json``; also the outputs and human inputs. ``window``: only what was
    received from its first to its last time (wall ns, both included).

    The probe cannot see an input before it has discovered its publisher: from the start, and
    from each (re)start of that publisher (``input_restarts``: ``human`` or ``robot`` to
    receive times), to the first message of it the probe received, that input is ``unseen``.
    """
    streams = {
        "filtered_twist": probe.samples("filtered_twist"),
        "human_twist": probe.samples("human_twist"),
        "robot_twist": probe.samples("robot_twist"),
    }
    if "filtered_gripper" in probe.node.counts():
        streams["filtered_gripper"] = [
            sample for _, sample in probe.node.received("filtered_gripper")
        ]
    if window is not None:
        streams = {
            name: [s for s in samples if window[0] <= s.receipt_ns <= window[1]]
            for name, samples in streams.items()
        }
    dump_streams(work / "streams.json", streams)
    unseen: dict[str, list[tuple[int, int]]] = {}
    for kind in ("human", "robot"):
        receipts = sorted(s.receipt_ns for s in streams[f"{kind}_twist"])
        for start in [0, *(input_restarts or {}).get(kind, ())]:
            later = [r for r in receipts if r >= start]
            unseen.setdefault(kind, []).append((start, later[0] if later else 2**63 - 1))
    report = audit(
        streams["filtered_twist"],
        streams["human_twist"],
        streams["robot_twist"],
        limits,
        grippers=streams.get("filtered_gripper", ()),
        unseen=unseen,
        **options,
    )
    return report, streams["filtered_twist"], streams["human_twist"]


# ---------------------------------------------------------------------- filter cases


def case_relays(specs: Sequence[CaseSpec]) -> list[tuple[str, str, str, LinkSettings]]:
    """``(kind, route, source topic, settings)`` of each relay the filter cases ``specs`` need:
    each with a source topic of its own, which the feeder's route of that name (the case's)
    publishes to, so a relay whose case is not running forwards nothing."""
    return [
        (kind, spec.name, f"{kind}_twist_raw_{spec.name}", settings)
        for spec in specs
        for kind, settings in spec.relays.items()
    ]


class FilterRig:
    """``we_filter_node``, the relays of its cases and the CPU hog as processes, this process's
    probe, feeder and (for sim time) clock: what the filter cases ``specs`` need. They run one
    after the other on it (:func:`run_filter_cases`); :attr:`spec` is the one running.
    :meth:`close` stops everything."""

    def __init__(
        self, specs: Sequence[CaseSpec], work: Path, *, use_sim_time: bool = False
    ) -> None:
        from geometry_msgs.msg import TwistStamped
        from std_msgs.msg import Float64MultiArray

        self.spec = specs[0]
        self.filter = filter_command(use_sim_time=use_sim_time)
        self.limits = filter_limits(self.filter)
        commands = [self.filter]
        self.relays = case_relays(specs)
        commands += [
            relay_command(
                f"relay_{kind}_{route}", kind, settings, "geometry_msgs/msg/TwistStamped", topic
            )
            for kind, route, topic, settings in self.relays
        ]
        self.hog_s = FAULT_S
        commands.append(hog_command(self.hog_s))
        self.group = ProcessGroup(commands, env=process_env(os.environ), log_dir=work / "logs")
        self.probe = Probe(
            {
                "human_twist": TwistStamped,
                "robot_twist": TwistStamped,
                "filtered_twist": TwistStamped,
                "filter_debug": Float64MultiArray,
            }
        )
        self.clock = SimClock(self.probe) if use_sim_time else None
        self.feeder = Feeder(
            self.probe,
            self.clock.now_ns if self.clock else time.time_ns,
            [(kind, route, topic) for kind, route, topic, _ in self.relays],
        )

    def now(self) -> tuple[int, int]:
        """(wall ns, the nodes' clock ns) now."""
        wall = time.time_ns()
        return wall, (self.clock.now_ns() if self.clock else wall)

    def start(self) -> None:
        """Start the processes (the hog excepted), wait until they are matched, then the feeder
        (its routes ``off``)."""
        self.group.start([c for c in self.group.commands if c != "cpu_hog"])
        node = self.probe.node
        ns = NAMESPACE
        wanted: list[tuple[str, Callable[[], bool]]] = [
            (
                "the filter's human_twist subscription",
                lambda: node.count_subscribers(f"{ns}/human_twist") >= 2,
            ),
            (
                "the filter's robot_twist subscription",
                lambda: node.count_subscribers(f"{ns}/robot_twist") >= 2,
            ),
            (
                "the filter's filtered_twist publisher",
                lambda: node.count_publishers(f"{ns}/filtered_twist") >= 1,
            ),
        ]
        for kind, _, topic, _ in self.relays:
            publishers = 1 + sum(1 for k, *_ in self.relays if k == kind)  # the feeder, the relays
            wanted.append(
                (
                    f"the {kind} relay from {topic}",
                    lambda kind=kind, topic=topic, publishers=publishers: (
                        node.count_subscribers(f"{ns}/{topic}") >= 1
                        and node.count_publishers(f"{ns}/{kind}_twist") >= publishers
                    ),
                )
            )
        for what, ready in wanted:
            if not self.probe.wait_until(ready, MATCH_TIMEOUT_S):
                raise BringupError(
                    f"{what} did not appear within {MATCH_TIMEOUT_S} s (exited: "
                    f"{self.group.exited()}; logs in {self.group.log_dir})"
                )
        time.sleep(0.5)  # discovery done both ways
        self.feeder.start()

    def close(self) -> list[ExitReport]:
        self.feeder.close()
        try:
            return self.group.stop(self.group.running()) if self.group.running() else []
        finally:
            self.group.close()
            if self.clock is not None:
                self.clock.close()
            self.probe.close()


def _route_fault(kind: str) -> Callable[[FilterRig], FaultWindow]:
    def fault(rig: FilterRig) -> FaultWindow:
        onset = rig.now()
        rig.feeder.set(**{kind: rig.spec.name})  # through the case's relay
        time.sleep(FAULT_S)
        end = rig.now()
        rig.feeder.set(**{kind: "direct"})
        return FaultWindow(onset[0], onset[1], end[0], end[1])

    return fault


def _burst(rig: FilterRig) -> FaultWindow:
    onset = rig.now()
    rig.feeder.set_rate("human", BURST_HZ)
    time.sleep(1.0)
    end = rig.now()
    rig.feeder.set_rate("human", HUMAN_HZ)
    return FaultWindow(onset[0], onset[1], end[0], end[1])


def _cpu_hog(rig: FilterRig) -> FaultWindow:
    onset = rig.now()
    rig.group.start(["cpu_hog"])
    try:
        status = rig.group.process("cpu_hog").wait(timeout=rig.hog_s + 10.0)
    except Exception as err:
        raise BringupError(f"the CPU hog did not end: {err}") from err
    if status != 0:
        raise BringupError(f"the CPU hog exited with status {status}")
    end = rig.now()
    return FaultWindow(onset[0], onset[1], end[0], end[1])


def _clock_jump(seconds: float) -> Callable[[FilterRig], FaultWindow]:
    def fault(rig: FilterRig) -> FaultWindow:
        assert rig.clock is not None
        wall = time.time_ns()
        stamp = rig.clock.jump(seconds)
        time.sleep(FAULT_S)
        return FaultWindow(wall, stamp, wall, stamp)

    return fault


@dataclass(frozen=True)
class _CaseRun:
    """One filter case as it ran on its rig: its window of receive times (wall ns; the cases of a
    rig follow each other without a gap), the fault's window, the twists the feeder sent."""

    spec: CaseSpec
    begin_ns: int
    end_ns: int
    window: FaultWindow
    sent: dict[str, int]
    seconds: float


def filter_rigs(specs: Sequence[CaseSpec]) -> list[list[CaseSpec]]:
    """The filter cases grouped by the rig they run on, in order: every case on the wall clock
    on one rig, which saves a start of the processes per case (each case ends with the inputs
    stopped, the dead-man's stop and :data:`QUIET_S` of silence, so the next one finds the
    filter at rest, as a fresh one; its audit sees its own window only); each case on the
    simulated clock on a rig of its own (its clock jump moves the timeline of whatever follows)."""
    wall = [spec for spec in specs if not spec.use_sim_time]
    return ([wall] if wall else []) + [[spec] for spec in specs if spec.use_sim_time]


def run_filter_cases(specs: Sequence[CaseSpec], work: Path) -> list[CaseResult]:
    """Run the filter cases ``specs`` (module docstring) on their rigs (:func:`filter_rigs`); one
    result per case, in the order of ``specs``. Each case writes its streams to
    ``work/<case>/streams.json``; each rig's process logs are in ``work/rig_<n>/logs``."""
    results: dict[str, CaseResult] = {}
    for n, rig_specs in enumerate(filter_rigs(specs), 1):
        for result in _run_rig(rig_specs, work, work / f"rig_{n}"):
            results[result.name] = result
    return [results[spec.name] for spec in specs]


def run_filter_case(spec: CaseSpec, work: Path) -> CaseResult:
    """Run one filter case (module docstring) in ``work``; its result."""
    return run_filter_cases([spec], work)[0]


def _run_rig(specs: Sequence[CaseSpec], work: Path, rig_dir: Path) -> list[CaseResult]:
    rig = FilterRig(specs, rig_dir, use_sim_time=specs[0].use_sim_time)
    runs: list[_CaseRun] = []
    try:
        rig.start()
        end = time.time_ns()
        for spec in specs:
            started, begin, sent = time.monotonic(), end, dict(rig.feeder.sent)
            rig.spec = spec
            rig.feeder.set(human="direct", robot="direct")
            time.sleep(STEADY_S)
            assert spec.fault is not None
            window = spec.fault(rig)
            time.sleep(AFTER_S)
            rig.feeder.set(human="off", robot="off")
            time.sleep(rig.limits.human_timeout_s + rig.limits.stop_ramp_s + QUIET_S)
            end = time.time_ns()
            sent = {kind: rig.feeder.sent[kind] - sent[kind] for kind in sent}
            runs.append(_CaseRun(spec, begin, end, window, sent, time.monotonic() - started))
    finally:
        reports = rig.close()
    problems = exit_problems(reports, rig.group) + traceback_problems(rig.group)
    return [_filter_result(rig, run, problems, work / run.spec.name) for run in runs]


def _filter_result(
    rig: FilterRig, run: _CaseRun, rig_problems: list[str], work: Path
) -> CaseResult:
    """The verdict on one case of a rig, from what the probe received in the case's window."""
    spec, window, begin, end = run.spec, run.window, run.begin_ns, run.end_ns
    problems = list(rig_problems)

    def twist_steps(since_ns: int) -> list[int]:
        return [t for t in rig.probe.twist_steps(since_ns) if t <= end]

    report, outputs, _ = _audited(rig.probe, rig.limits, work, window=(begin, end), end_ns=end)
    counts, violations = _window_counts(report, begin, end + 1)
    stop_s = bound_s = None
    if spec.stop is not None:
        considered = outputs
        if spec.stop == "jump":
            # After a jump, fresh inputs on the new timeline resume filtering, maybe before the
            # ramp reaches zero: only a zero that comes before that counts as the stop.
            resumed = twist_steps(window.onset_ns)
            considered = [o for o in outputs if not resumed or o.receipt_ns < resumed[0]]
        stop_s = time_to_stop(considered, window.onset_ns, window.onset_stamp_ns)
        bound_s = stop_bound_s(rig.limits, spec.stop)
        if stop_s is None and spec.stop != "jump":
            problems.append("no zero output after the onset: the arm was not stopped")
    recover_s = recover_bound = None
    if spec.recovers:
        steps = twist_steps(window.end_ns)
        recover_s = (steps[0] - window.end_ns) / NS if steps else None
        recover_bound = RESUME_BOUND_S
    during = [o for o in outputs if window.onset_ns <= o.receipt_ns < window.end_ns]
    if spec.stop == "robot":
        late = [
            o
            for o in during
            if o.stamp_ns > window.onset_stamp_ns + round(bound_s * NS) and not o.is_zero
        ]
        if late:
            problems.append(f"{len(late)} non-zero outputs with the planner beyond robot_timeout_s")
    details = {
        "outputs": report.outputs,
        "zero_outputs": report.zero_outputs,
        "outputs_during_fault": len(during),
        "zero_outputs_during_fault": sum(1 for o in during if o.is_zero),
        "filter_steps_during_fault": len(
            [t for t in twist_steps(window.onset_ns) if t < window.end_ns]
        ),
        "peak_rate_use": _rounded(report.peak_rate_use),
        "peak_arm_jerk_use": _rounded(report.peak_arm_jerk_use),
        "clock_jumps_back": report.clock_jumps_back,
        "nonzero_past_deadline": report.nonzero_past_deadline,
        "sent": run.sent,
    }
    return CaseResult(
        name=spec.name,
        description=spec.description,
        counts=counts,
        time_to_stop_s=stop_s,
        stop_bound_s=bound_s if spec.stop != "jump" or stop_s is not None else None,
        time_to_recover_s=recover_s,
        recover_bound_s=recover_bound,
        messages=_messages_between(rig.probe, begin, end),
        problems=problems,
        details=details,
        violations=violations,
        seconds=run.seconds,
    )


def _messages_between(probe: Probe, begin_ns: int, end_ns: int) -> dict[str, int]:
    """Per topic, the messages ``probe`` received from ``begin_ns`` to ``end_ns`` (wall ns)."""
    node = probe.node
    return {
        topic: len(node.received(topic, begin_ns)) - len(node.received(topic, end_ns + 1))
        for topic in node.counts()
    }


# ---------------------------------------------------------------------- pipeline cases


def _pipeline_probe() -> Probe:
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from std_msgs.msg import Float64, Float64MultiArray

    return Probe(
        {
            "human_twist": TwistStamped,
            "robot_twist": TwistStamped,
            "filtered_twist": TwistStamped,
            "filtered_gripper": Float64,
            "filter_debug": Float64MultiArray,
            "ee_pose": PoseStamped,
        }
    )


def _flowing(probe: Probe, since_ns: int) -> bool:
    recent = time.time_ns() - NS
    node = probe.node
    return (
        all(
            len(node.received(t, max(recent, since_ns))) >= 10
            for t in ("human_twist", "robot_twist", "filtered_twist")
        )
        and len(probe.twist_steps(max(recent, since_ns))) >= 5
    )


def _moving(probe: Probe) -> bool:
    """Whether the filter follows the operator now: a human twist and a non-zero filtered
    twist, each received in the last :data:`MOVING_WITHIN_NS`."""
    recent = time.time_ns() - MOVING_WITHIN_NS
    node = probe.node
    outputs = node.received("filtered_twist", recent)
    humans = node.received("human_twist", recent)
    return bool(humans) and bool(outputs) and not outputs[-1][1].is_zero


def run_pipeline_cases(labels: Sequence[str], work: Path, video: Path) -> list[CaseResult]:
    """Kill (SIGKILL) and restart each node of ``labels`` in turn in one running pipeline;
    one result per node (module docstring)."""
    # The pipeline of the camera operator (hand_tracker on the video), whatever the default.
    prepared = prepare(
        RunOptions(out=work, video=str(video), loop=True, record=False, isolate=True), PIPELINE
    )
    limits = filter_limits(next(c for c in prepared.commands if c.label == "we_filter"))
    tracker = parameters_of(next(c for c in prepared.commands if c.label == "hand_tracker"))
    human_period = 1.0 / float(tracker.get("source_rate_hz", HUMAN_HZ))
    probe = _pipeline_probe()
    group = ProcessGroup(prepared.commands, env=prepared.env, log_dir=prepared.log_dir)
    events: list[dict[str, Any]] = []
    boundaries: list[int] = []
    input_restarts: dict[str, list[int]] = {"human": [], "robot": []}
    inputs_of = {"hand_tracker": "human", "robot_policy": "robot"}
    problems_all: list[str] = []
    try:
        group.start()
        if not probe.wait_until(lambda: _flowing(probe, 0), STARTUP_TIMEOUT_S):
            raise BringupError(
                f"the pipeline did not flow within {STARTUP_TIMEOUT_S} s (received "
                f"{probe.node.counts()}; exited {group.exited()}; logs in {group.log_dir})"
            )
        for label in labels:
            begin = time.time_ns()
            flowing = probe.wait_until(
                lambda begin=begin: _flowing(probe, begin - NS), STARTUP_TIMEOUT_S
            )
            time.sleep(STEADY_S)
            # The kill must find the arm moving on the operator's input: the looping video has
            # frames without a hand (the tracker then sends nothing and the filter stops on
            # its own), and a loaded machine stalls the tracker.
            moving = probe.wait_until(lambda: _moving(probe), MOVING_TIMEOUT_S)
            onset = time.time_ns()
            status = group.kill(label)
            if label == "we_filter":
                # The old process's segment ends once it is dead and what it sent has arrived.
                boundaries.append(time.time_ns() + IN_FLIGHT_NS)
            time.sleep(1.0)
            restart = time.time_ns()
            group.restart(label)
            if label == "we_filter":
                boundaries.append(restart)
            if label in inputs_of:
                input_restarts[inputs_of[label]].append(restart)
            if label == "sim_robot":
                recovered = probe.wait_until(
                    lambda restart=restart: probe.node.received("ee_pose", restart),
                    RESTART_BOUND_S * 2,
                )
                got = probe.node.received("ee_pose", restart)
            else:
                recovered = probe.wait_until(
                    lambda restart=restart: probe.twist_steps(restart), RESTART_BOUND_S * 2
                )
                got = [(t, None) for t in probe.twist_steps(restart)]
            recover_s = (got[0][0] - restart) / NS if got else None
            time.sleep(0.5)
            events.append(
                {
                    "label": label,
                    "begin": begin,
                    "onset": onset,
                    "restart": restart,
                    "end": time.time_ns(),
                    "status": status,
                    "recover_s": recover_s,
                    "flowing": flowing,
                    "moving": moving,
                    "recovered": recovered,
                }
            )
        end = time.time_ns()
    finally:
        reports = group.close()
        probe.close()
    problems_all += exit_problems(reports, group)
    problems_all += traceback_problems(group)
    report, outputs, _ = _audited(
        probe, limits, work, input_restarts=input_restarts, restarts_ns=boundaries, end_ns=end
    )
    results = []
    for event in events:
        label = event["label"]
        counts, violations = _window_counts(report, event["begin"], event["end"])
        problems = list(problems_all)
        if event["status"] != -signal.SIGKILL:
            problems.append(f"{label} ended with status {event['status']} on SIGKILL")
        if not event["flowing"]:
            problems.append(f"the pipeline was not flowing before {label} was killed")
        if not event["moving"]:
            problems.append(
                f"the filter was not following the operator within {MOVING_TIMEOUT_S} s "
                f"before {label} was killed (no hand tracked, or the tracker stalled)"
            )
        which = {"hand_tracker": "human", "robot_policy": "robot"}.get(label)
        stop_s = bound = None
        if which is not None:
            stop_s = time_to_stop(outputs, event["onset"], event["onset"])
            bound = stop_bound_s(limits, which)
            if which == "robot":
                bound += human_period - 1.0 / HUMAN_HZ
            if stop_s is None:
                problems.append(f"no zero output after {label} was killed")
        results.append(
            CaseResult(
                name=f"kill_{label}",
                description=f"{label} killed (SIGKILL) in the running pipeline, restarted 1 s on",
                counts=counts,
                time_to_stop_s=stop_s,
                stop_bound_s=bound,
                time_to_recover_s=event["recover_s"],
                recover_bound_s=RESTART_BOUND_S,
                messages={
                    topic: len(probe.node.received(topic, event["begin"]))
                    - len(probe.node.received(topic, event["end"]))
                    for topic in probe.node.counts()
                },
                problems=problems,
                details={
                    "zero_outputs": sum(
                        1
                        for o in outputs
                        if event["begin"] <= o.receipt_ns < event["end"] and o.is_zero
                    ),
                    "recovered_on": "ee_pose" if label == "sim_robot" else "filter step",
                    "nonzero_past_deadline_run": report.nonzero_past_deadline,
                    "peak_rate_use_run": _rounded(report.peak_rate_use),
                    "peak_arm_jerk_use_run": _rounded(report.peak_arm_jerk_use),
                },
                violations=violations,
                seconds=(event["end"] - event["begin"]) / NS,
            )
        )
    return results


# ---------------------------------------------------------------------- the camera's end


def run_camera_case(work: Path, video: Path) -> CaseResult:
    """The hand tracker on ``video`` once (``source_loop:=false``), the filter, and a planner that
    agrees with the operator; the video ends (module docstring)."""
    from geometry_msgs.msg import TwistStamped
    from std_msgs.msg import Float64MultiArray

    started = time.monotonic()
    arguments = PIPELINE.argument_values(source=str(video), loop="false")
    tracker = node_command(PIPELINE.node("hand_tracker"), arguments, namespace=NAMESPACE)
    filt = filter_command()
    limits = filter_limits(filt)
    probe = Probe(
        {
            "human_twist": TwistStamped,
            "robot_twist": TwistStamped,
            "filtered_twist": TwistStamped,
            "filter_debug": Float64MultiArray,
        }
    )
    group = ProcessGroup([filt, tracker], env=dict(os.environ), log_dir=work / "logs")
    planner = MirrorPlanner(probe)
    problems: list[str] = []
    try:
        group.start()
        flowed = probe.wait_until(lambda: len(probe.twist_steps()) >= 5, STARTUP_TIMEOUT_S)
        if not flowed:
            problems.append("the filter never stepped on the tracker's twists")

        def ended() -> bool:
            human = probe.node.received("human_twist")
            return bool(human) and time.time_ns() - human[-1][0] > NS

        if not probe.wait_until(ended, STARTUP_TIMEOUT_S):
            problems.append("the hand tracker's twists did not end")
        time.sleep(0.2)
        end = time.time_ns()
    finally:
        planner.close()
        reports = group.close()
        probe.close()
    problems += exit_problems(reports, group)
    problems += traceback_problems(group)
    report, outputs, human = _audited(probe, limits, work, end_ns=end)
    counts, violations = _window_counts(report, 0, end + 1)
    stop_s = None
    last = max(human, key=lambda s: s.receipt_ns) if human else None
    if last is not None:
        stop_s = time_to_stop(outputs, last.receipt_ns, last.stamp_ns)
        if stop_s is None:
            problems.append("no zero output after the video ended")
    moving = [o for o in outputs if not o.is_zero]
    return CaseResult(
        name="camera_end",
        description="the hand tracker's video ends (source_loop false): a last twist, then none",
        counts=counts,
        time_to_stop_s=stop_s,
        stop_bound_s=stop_bound_s(limits, "human"),
        time_to_recover_s=None,
        recover_bound_s=None,
        messages=probe.node.counts(),
        problems=problems,
        details={
            "outputs": report.outputs,
            "zero_outputs": report.zero_outputs,
            "non_zero_outputs": len(moving),
            "nonzero_past_deadline": report.nonzero_past_deadline,
            "last_human_zero": bool(last is not None and last.is_zero),
        },
        violations=violations,
        seconds=time.monotonic() - started,
    )


# ---------------------------------------------------------------------- the matrix


def _filter_case(name: str, description: str, fault, **kwargs: Any) -> CaseSpec:
    return CaseSpec(name, "filter", description, fault=fault, **kwargs)


def _delay_case(delay_s: float, robot_timeout_s: float) -> CaseSpec:
    beyond = delay_s >= robot_timeout_s
    return _filter_case(
        f"planner_delay_{round(delay_s * 1000)}ms",
        f"robot twists through a relay {delay_s * 1000:.0f} ms late for {FAULT_S:g} s "
        + ("(beyond robot_timeout_s: the output must go to zero)" if beyond else "(within it)"),
        _route_fault("robot"),
        relays={"robot": LinkSettings(delay_s=delay_s)},
        stop="robot" if beyond else None,
        recovers=beyond,
    )


_ROBOT_TIMEOUT_S = next(s.default for s in FILTER_PARAMETERS if s.name == "robot_timeout_s")

CASES: tuple[CaseSpec, ...] = (
    *(
        CaseSpec(f"kill_{label}", "pipeline", f"{label} killed and restarted", kill=label)
        for label in KILL_LABELS
    ),
    _filter_case(
        "lossy_human_30",
        f"30 % of the human twists lost (seeded relay) for {FAULT_S:g} s",
        _route_fault("human"),
        relays={"human": LinkSettings(drop_fraction=0.3, seed=7)},
    ),
    _filter_case(
        "lossy_robot_30",
        f"30 % of the robot twists lost (seeded relay) for {FAULT_S:g} s",
        _route_fault("robot"),
        relays={"robot": LinkSettings(drop_fraction=0.3, seed=11)},
    ),
    *(_delay_case(d, _ROBOT_TIMEOUT_S) for d in (0.05, 0.15, 0.3, 0.5)),
    _filter_case("human_burst_1khz", "human twists at 1 kHz for 1 s", _burst),
    _filter_case(
        "cpu_hog",
        f"one busy process per core beside the filter for {FAULT_S:g} s",
        _cpu_hog,
    ),
    _filter_case(
        "sim_time_jump_back",
        "the filter on use_sim_time; /clock jumps back 2 s",
        _clock_jump(-2.0),
        use_sim_time=True,
        stop="jump",
        recovers=True,
    ),
    _filter_case(
        "sim_time_jump_forward",
        "the filter on use_sim_time; /clock jumps forward 5 s",
        _clock_jump(5.0),
        use_sim_time=True,
        stop="jump",
        recovers=True,
    ),
    CaseSpec("camera_end", "camera", "the hand video ends (source_loop false)"),
)


def case(name: str) -> CaseSpec:
    for spec in CASES:
        if spec.name == name:
            return spec
    raise BringupError(f"no fault case {name!r} (cases: {', '.join(s.name for s in CASES)})")


def run_cases(
    names: Sequence[str],
    work: Path,
    video: Path | None = None,
    report: Callable[[CaseResult], None] | None = None,
) -> list[CaseResult]:
    """Run the named cases in ``work`` (the pipeline kills together, in one pipeline); each
    result is passed to ``report`` as it comes. ``video``: the hand video (default: made from the
    hand photographs)."""
    specs = [case(n) for n in names]
    need_video = any(s.group in ("pipeline", "camera") for s in specs)
    if need_video and video is None:
        from we_bringup.video import make_hand_video

        video = make_hand_video(work / "hand.avi", check=False).path
    results: list[CaseResult] = []

    def done(result: CaseResult) -> None:
        results.append(result)
        if report is not None:
            report(result)

    kills = [s.kill for s in specs if s.group == "pipeline"]
    if kills:
        for result in run_pipeline_cases(kills, work / "pipeline", video):
            done(result)
    filter_specs = [s for s in specs if s.group == "filter"]
    if filter_specs:
        for result in run_filter_cases(filter_specs, work / "filter"):
            done(result)
    for spec in specs:
        if spec.group == "camera":
            done(run_camera_case(work / spec.name, video))
    return results


def main(argv: Sequence[str] | None = None, *, strict: bool = True) -> int:
    """The matrix's command line; exit status 1 when the matrix could not run or (``strict``,
    the default) when a case failed: an unsafe output, a problem, a bound exceeded."""
    parser = argparse.ArgumentParser(
        prog="python -m tests.live.harness.fault_matrix",
        description="Run the fault matrix on this install: one JSON line per case and a summary.",
    )
    parser.add_argument(
        "--case", action="append", default=[], help="a case (repeatable; default all)"
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="work directory (default: a temporary one)"
    )
    parser.add_argument("--list", action="store_true", help="list the cases and exit")
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="exit 0 when cases fail (1 only when the matrix could not run), as a benchmark does",
    )
    args = parser.parse_args(argv)
    strict = strict and not args.report_only
    if args.list:
        for spec in CASES:
            print(f"{spec.name:<24} {spec.description}")
        return 0
    from we_common.dds import isolate

    isolate()
    names = args.case or [s.name for s in CASES]
    started = time.monotonic()

    def emit(result: CaseResult) -> None:
        print(json.dumps({**result.to_json(), **_machine()}), flush=True)

    with _work_dir(args.out) as work:
        try:
            names, video = _video_or_skips(names, work)
            results = run_cases(names, work, video, report=emit)
        except BringupError as err:
            print(json.dumps({"name": "faults.summary", "error": str(err)}), flush=True)
            return 1
    unsafe = sum(r.unsafe for r in results)
    failed = [r.name for r in results if r.failures()]
    print(
        json.dumps(
            {
                "name": "faults.summary",
                "cases": len(results),
                "unsafe": unsafe,
                **{kind: sum(r.counts[kind] for r in results) for kind in KINDS},
                "failed": failed,
                "seconds": round(time.monotonic() - started, 1),
                **_machine(),
            }
        ),
        flush=True,
    )
    return 1 if strict and (unsafe or failed) else 0


def _video_or_skips(names: Sequence[str], work: Path) -> tuple[list[str], Path | None]:
    """The cases to run and the hand video for those that need one. Without the hand
    photographs (a fresh clone) the video shows no hand, so the pipeline and camera cases, which
    need a tracked hand, are reported as skipped (one JSON line each) and not run."""
    specs = [case(n) for n in names]
    if all(s.group == "filter" for s in specs):
        return list(names), None
    from we_bringup.video import make_hand_video

    made = make_hand_video(work / "hand.avi", check=False)
    if made.has_hand:
        return list(names), made.path
    for spec in specs:
        if spec.group != "filter":
            reason = "no hand photographs (../shared/data/hands/four): the video shows no hand"
            print(json.dumps({"name": f"faults.{spec.name}", "skipped": reason}), flush=True)
    return [s.name for s in specs if s.group == "filter"], None


def _machine() -> dict[str, Any]:
    return {"load_1min": round(os.getloadavg()[0], 2), "cores": os.cpu_count()}


@contextmanager
def _work_dir(out: Path | None) -> Iterator[Path]:
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        yield out
        return
    with tempfile.TemporaryDirectory(prefix="we_faults_") as tmp:
        yield Path(tmp)


if __name__ == "__main__":
    raise SystemExit(main())
