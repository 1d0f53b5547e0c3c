"""``we_filter_replay``: the filter node run over a recorded rosbag2 bag, without ROS.

Usage::

    we_filter_replay INPUT_BAG OUTPUT_BAG [--ros-args -p NAME:=VALUE ... -r FROM:=TO ...
                                            --params-file FILE]

The recorded inputs (``human_twist``, ``robot_twist``, optional ``human_gripper``,
``robot_gripper`` and ``hand_tracked`` (std_msgs/Bool, the operator's presence, to
:meth:`~we_filter.session.FilterSession.on_hand_tracked` as in the node) in namespace
``/teleop``) go through :class:`~we_filter.session.FilterSession` in recorded order, with each
message's recorded (receive) time as the node's clock. The node's timers run on that clock too:
the dead-man watchdog fires at the exact deadline (the node's fires on its next 10 ms tick) and
the diagnostics every second from the first message. After the last
message the clock runs on until the pending dead-man stop, so a recording that simply ends still
finishes with the zero command the node would send.

The outputs (``filtered_twist``, ``filtered_gripper``, ``filter_debug``, ``/diagnostics``) are
written, stamped with the recorded time, into a new rosbag2 mcap bag with Jazzy types. The ROS
arguments are rcl's: a private rclpy context is initialised with them and a node declares the
filter's parameters (the one :data:`~we_filter.parameters.PARAMETERS`), so ``-p``, parameter files,
``__ns:=``, ``__node:=`` and ``[node:]FROM:=TO`` remaps mean exactly what they mean to
``we_filter_node``, and a refused parameter ends with the node's own line (``[FATAL] ...
refusing to start: ...``, status 1). ``use_sim_time`` is accepted and ignored: the clock is the
recorded time.

Before anything is written the input bag is verified (:func:`~we_bags.bag_io.verify_bag`: the
storage's own CRCs and counts against metadata.yaml; topics of types unknown here are counted and
listed as not decoded, never called corrupt), and after the last message the number of
messages read must equal metadata.yaml's: a bag that reads incomplete is refused, never replayed
in part. A replay in which a channel with human input made no filter step (every input refused,
say a bag in another frame) is refused as well, naming the counters.

A replay that succeeds prints its summary on stdout: the messages written per topic, what the
verification checked, the refused inputs and the safety counters; in mode ``we_numeric`` also the
numeric solver's counts over the replay (rejected DOF-steps solved by SLSQP, and how many of them
converged, returned the initial value ``x0 = u_R`` and violate ``|e_c| <= e_b``, with their shares
of the solves). The ``/diagnostics`` written carry the same counts (``numeric_*`` keys).

Exit status (on any status but 0 no output bag exists, nor any temporary directory, and stderr
ends with one line saying why):

* 0: the output bag is written;
* 1: refused: the input bag (missing, corrupt, inconsistent counts, a log time past 2038), a
  parameter, or the output (exists, cannot be created or written, full disk);
* 2: usage error (also ROS arguments that rcl cannot parse, as for the node);
* 3: nothing filtered: a channel with human input made no filter step (every input refused,
  counted by reason), or the bag holds no human input;
* 128 + N: interrupted by signal N (130 SIGINT, 143 SIGTERM, 129 SIGHUP).
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import signal
import sys
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from we_common.interfaces import (
    DEFAULT_NAMESPACE,
    DIAGNOSTICS,
    FILTER_DEBUG,
    FILTERED_GRIPPER,
    FILTERED_TWIST,
    HAND_TRACKED,
    HUMAN_GRIPPER,
    HUMAN_TWIST,
    ROBOT_GRIPPER,
    ROBOT_TWIST,
)
from we_common.parameters import declare_parameters
from we_filter.errors import WEFilterError
from we_filter.messages import NODE_NAME, OUTPUT_TYPES, input_types, reader
from we_filter.numeric import NumericStats
from we_filter.parameters import PARAMETERS, FilterSessionConfig
from we_filter.session import FilterSession, SessionOutput, status_name
from we_filter.stamped import NS_PER_S

from we_bags.bag_io import (
    LATEST_STAMP_NS,
    BagIntegrity,
    BagWriter,
    debug_msg,
    diagnostics_msg,
    float64_msg,
    read_bag,
    twist_stamped_msg,
    verify_bag,
)
from we_bags.errors import WEBagsError

__all__ = [
    "DEFAULT_NAMESPACE",
    "EXIT_NOTHING_FILTERED",
    "EXIT_REFUSED",
    "EXIT_USAGE",
    "NODE_NAME",
    "ReplayOptions",
    "ReplayResult",
    "main",
    "parse_args",
    "replay",
]

DIAGNOSTICS_PERIOD_NS = NS_PER_S

REQUIRED_INPUTS = (HUMAN_TWIST, ROBOT_TWIST)
_BOOL = "std_msgs/msg/Bool"  # hand_tracked
# Accepted and ignored: the replay's clock is always the recorded time.
_IGNORED_PARAMETERS = ("use_sim_time",)
EXIT_REFUSED, EXIT_USAGE, EXIT_NOTHING_FILTERED = 1, 2, 3
_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
# The session counters that mean "this input message was dropped", with the reason to tell.
_REFUSALS = {
    "frame_refused": "frame",
    "dropped_nonfinite": "non-finite values",
    "dropped_out_of_order": "stamps older than the previous one",
    "dropped_future_stamp": "stamps ahead of the recorded clock by more than the timeout",
    "stale_human": "older than human_timeout_s on arrival",
    "clock_jumps": "the recorded clock jumped back",
}
# channel -> (human input, robot input, counter of its filter steps)
_CHANNELS = {
    "twist": (HUMAN_TWIST, ROBOT_TWIST, "twist_steps"),
    "gripper": (HUMAN_GRIPPER, ROBOT_GRIPPER, "gripper_steps"),
}


@dataclass
class ReplayOptions:
    """The parsed command line: bags, the parameters the arguments set, node name and namespace,
    and the names the node's topics resolve to (after remapping)."""

    input_bag: Path
    output_bag: Path
    parameters: dict[str, Any] = field(default_factory=dict)
    namespace: str = DEFAULT_NAMESPACE
    node_name: str = NODE_NAME
    topics: dict[str, str] = field(default_factory=dict)  # node-relative name -> resolved

    def expand(self, name: str) -> str:
        """A node-relative, private (``~/``) or absolute name as a fully qualified name."""
        ns = self.namespace.rstrip("/")
        if name.startswith("/"):
            return name
        if name == "~" or name.startswith("~/"):
            return f"{ns}/{self.node_name}{name[1:]}"
        return f"{ns}/{name}"

    def resolve(self, name: str) -> str:
        """The topic name as rcl resolved it from the arguments (remapped), else expanded."""
        return self.topics.get(name) or self.expand(name)


# The names the replay resolves through rcl: the node's inputs (either human twist type), outputs
# and services.
_NODE_NAMES = (*input_types(), HAND_TRACKED, *OUTPUT_TYPES, "~/reset", "~/pause")


class _RosArgumentsError(Exception):
    """Arguments rcl cannot parse (exit status 2) or parameters the node refuses (1), with the
    one line the node prints for them."""

    def __init__(self, status: int, line: str) -> None:
        super().__init__(line)
        self.status, self.line = status, line


def _read_ros_arguments(argv: Sequence[str]) -> ReplayOptions:
    """The ROS arguments read by rcl, as the node reads them: a private context initialised with
    ``argv``, a node (``we_filter`` in ``/teleop`` unless remapped) that declares the filter's
    parameters from :data:`~we_filter.parameters.PARAMETERS` with their descriptors (overrides
    and parameter files as for every node), and a second one that declares whatever the
    arguments set (so that an unknown name is refused, not ignored). The bags are filled in by
    the caller."""
    context = Context()
    try:
        # No log files: the replay logs to stderr alone (and runs where ~/.ros is not writable).
        rclpy.init(
            args=["we_filter_replay", "--ros-args", "--disable-external-lib-logs", "--", *argv],
            context=context,
            signal_handler_options=SignalHandlerOptions.NO,
        )
    except Exception as err:  # rcl's argument parser raises RCLError (not importable as such)
        raise _RosArgumentsError(EXIT_USAGE, f"we_filter_replay: cannot start: {err}") from err
    nodes: list[Node] = []
    try:
        try:
            for auto in (True, False):
                nodes.append(
                    Node(
                        NODE_NAME, namespace=DEFAULT_NAMESPACE, context=context,
                        enable_rosout=False, start_parameter_services=False,
                        automatically_declare_parameters_from_overrides=auto,
                    )
                )  # fmt: skip
        except Exception as err:  # rcl refuses the node's arguments (RCLInvalidROSArgsError)
            raise _RosArgumentsError(EXIT_USAGE, f"we_filter_replay: cannot start: {err}") from err
        given, node = nodes
        logger = node.get_logger().name
        rclpy_own = set(node.get_parameters_by_prefix(""))  # use_sim_time and the like
        set_by_arguments = {
            name: p.value
            for name, p in given.get_parameters_by_prefix("").items()
            if name not in rclpy_own
        }
        try:
            declared = declare_parameters(node, PARAMETERS)
            parameters = {n: declared.get(n, v) for n, v in set_by_arguments.items()}
            FilterSessionConfig.from_parameters(parameters)
        except (
            InvalidParameterTypeException,
            InvalidParameterValueException,
            WEFilterError,
        ) as err:
            stamp = f"{time.time():.9f}"
            line = f"[FATAL] [{stamp}] [{logger}]: refusing to start: {err}"
            raise _RosArgumentsError(EXIT_REFUSED, line) from err
        return ReplayOptions(
            Path(),
            Path(),
            parameters=parameters,
            namespace=node.get_namespace(),
            node_name=node.get_name(),
            topics={name: node.resolve_topic_name(name) for name in _NODE_NAMES},
        )
    finally:
        for each in nodes:
            each.destroy_node()
        context.try_shutdown()


def parse_args(argv: Sequence[str]) -> ReplayOptions:
    """Parse ``INPUT_BAG OUTPUT_BAG [--ros-args ...]``; ROS arguments that rcl cannot parse exit
    with status 2, parameters the node would refuse with status 1, each with the node's line."""
    argv = list(argv)
    parser = argparse.ArgumentParser(
        prog="we_filter_replay",
        description="Replay a rosbag2 bag through the WE-Filter session and record its outputs.",
        epilog="ROS arguments: --ros-args -p NAME:=VALUE ... -r FROM:=TO ... --params-file FILE",
    )
    parser.add_argument("input_bag", type=Path, help="rosbag2 directory (mcap or sqlite3)")
    parser.add_argument("output_bag", type=Path, help="new rosbag2 mcap directory to create")
    try:
        opts = _read_ros_arguments(argv)  # first: rcl's refusal of the arguments, as the node's
    except _RosArgumentsError as err:
        print(err.line, file=sys.stderr)
        raise SystemExit(err.status) from None
    ns = parser.parse_args(remove_ros_args(["we_filter_replay", *argv])[1:])
    opts.input_bag, opts.output_bag = ns.input_bag, ns.output_bag
    return opts


def _config(parameters: Mapping[str, Any]) -> FilterSessionConfig:
    values = {k: v for k, v in parameters.items() if k not in _IGNORED_PARAMETERS}
    return FilterSessionConfig.from_parameters(values)


@dataclass
class ReplayResult:
    """Counts of what a replay wrote, the session's counters at the end, the input messages read
    and refused (per input topic), what the input bag's verification checked, and in mode
    ``we_numeric`` the numeric solver's counts over the replay (``solver``; None otherwise)."""

    written: dict[str, int]
    counters: dict[str, int]
    inputs: int
    refused: dict[str, int] = field(default_factory=dict)
    integrity: BagIntegrity | None = None
    solver: NumericStats | None = None


class _NothingFilteredError(WEBagsError):
    """The replay ran, but a channel with human input made no filter step: exit status 3."""


class _Interrupted(BaseException):
    """SIGINT, SIGTERM or SIGHUP, raised in the main thread so that the writer cleans up."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


@dataclass
class _InputTally:
    """Per input (role): messages received, refused by session counter; frames of refused twists."""

    received: Counter[str] = field(default_factory=Counter)
    refused: defaultdict[str, Counter[str]] = field(default_factory=lambda: defaultdict(Counter))
    frames: defaultdict[str, Counter[str]] = field(default_factory=lambda: defaultdict(Counter))

    def add(
        self, role: str, before: Mapping[str, int], after: Mapping[str, int], frame: str
    ) -> None:
        self.received[role] += 1
        for name in _REFUSALS:
            if after[name] > before[name]:
                self.refused[role][name] += 1
                if name == "frame_refused":
                    self.frames[role][frame] += 1
                return

    def nothing_filtered(
        self, counters: Mapping[str, int], expected_frame: str, topic_of: Mapping[str, str]
    ) -> str | None:
        """Why the replay filtered nothing, or None: a channel with human input and no step, or
        no human input at all."""
        problems = [
            self._explain(channel, counters, expected_frame, topic_of)
            for channel, (human, _robot, steps) in _CHANNELS.items()
            if self.received[human] and not counters[steps]
        ]
        if not problems and not any(counters[steps] for _h, _r, steps in _CHANNELS.values()):
            held = ", ".join(f"{topic_of[r]} {self.received[r]}" for r in topic_of)
            problems.append(f"no filter step: the bag holds no human input (messages: {held})")
        return "; ".join(problems) or None

    def _explain(
        self,
        channel: str,
        counters: Mapping[str, int],
        expected_frame: str,
        topic_of: Mapping[str, str],
    ) -> str:
        human, robot, _steps = _CHANNELS[channel]
        roles = [r for r in (human, robot) if r in topic_of]
        merged: Counter[str] = Counter()
        for role in roles:
            merged.update(self.refused[role])
        reasons = [
            self._frame_reason(roles, expected_frame) if name == "frame_refused" else reason
            for name, reason in _REFUSALS.items()
            if merged[name]
        ]
        per_input = [
            f"{topic_of[r]} {self.refused[r].total()} of {self.received[r]}"
            + "".join(f", {name} {n}" for name, n in self.refused[r].items())
            for r in roles
        ]
        n_in = sum(self.received[r] for r in roles)
        message = f"no filtered {channel}: {merged.total()} of {n_in} {channel} inputs refused"
        if reasons:
            message += ": " + "; ".join(reasons)
        message += f" ({'; '.join(per_input)})"
        answered = self.received[human] - self.refused[human].total()
        if answered:
            message += (
                f"; the other {answered} {topic_of[human]} input(s) got zero: {topic_of[robot]} "
                f"missing or stale (stale_robot {counters['stale_robot']}, filter_errors "
                f"{counters['filter_errors']})"
            )
        return message

    def _frame_reason(self, roles: Sequence[str], expected: str) -> str:
        frames: Counter[str] = Counter()
        for role in roles:
            frames.update(self.frames[role])
        parts = []
        named = [repr(f) for f in frames if f]
        if named:
            parts.append(f"frame {' and '.join(named)} is not {expected!r}")
        if "" in frames:
            parts.append("empty frame_id and the frame_id parameter is empty")
        return "; ".join(parts)


def _check_stamp(topic: str, log_time_ns: int) -> None:
    if log_time_ns <= LATEST_STAMP_NS:
        return
    when = datetime.datetime.fromtimestamp(log_time_ns // NS_PER_S, datetime.UTC)
    raise WEBagsError(
        f"{topic} message at log time {log_time_ns / NS_PER_S:.3f} s ({when:%Y-%m-%dT%H:%M:%SZ}) "
        "is after 2038-01-19T03:14:07Z: a ROS 2 stamp (int32 seconds) cannot hold the outputs' "
        "stamps"
    )


def replay(opts: ReplayOptions, log: Callable[[str], None] | None = None) -> ReplayResult:
    """Run the replay described by ``opts``; raises :class:`~we_bags.errors.WEBagsError` (or
    :class:`~we_filter.errors.WEFilterError` for a parameter the session refuses) on any refusal."""
    config = _config(opts.parameters)
    session = FilterSession(config)
    # Each input topic is the session's input of that name (as in the node).
    inputs = {**input_types(config.human_input_stamped), HAND_TRACKED: _BOOL}
    topic_of = {role: opts.resolve(role) for role in inputs}
    role_of = {topic: role for role, topic in topic_of.items()}
    if len(role_of) != len(topic_of):
        raise WEBagsError(f"remapping sends two inputs to one topic: {topic_of}")
    out = {name: opts.resolve(name) for name in OUTPUT_TYPES}
    if set(out.values()) & set(role_of):
        raise WEBagsError(f"an output topic is remapped onto an input topic: {out}")
    integrity = verify_bag(opts.input_bag)
    records = read_bag(
        opts.input_bag,
        {topic_of[role]: msgtype for role, msgtype in inputs.items()},
        required=[topic_of[r] for r in REQUIRED_INPUTS],
        verify=False,
    )
    tally = _InputTally()
    logger = f"{opts.namespace.strip('/')}.{opts.node_name}".lstrip(".").replace("/", ".")
    n_inputs = 0
    with BagWriter(opts.output_bag, {out[n]: t for n, t in OUTPUT_TYPES.items()}) as bag:

        def emit(result: SessionOutput, now: int) -> None:
            if result.twist is not None:
                bag.write(out[FILTERED_TWIST], now, twist_stamped_msg(result.twist))
            if result.gripper is not None:
                bag.write(out[FILTERED_GRIPPER], now, float64_msg(result.gripper))
            if result.debug is not None:
                bag.write(out[FILTER_DEBUG], now, debug_msg(result.debug))
            if log is not None:
                for event in result.events:
                    stamp = f"{now / NS_PER_S:.9f}"
                    log(f"[{event.level.upper()}] [{stamp}] [{logger}]: {event.message}")

        clock = _TimerClock(session, emit, bag, out[DIAGNOSTICS], status_name(opts.node_name))
        for rec in records:
            _check_stamp(rec.topic, rec.log_time_ns)
            clock.advance_to(rec.log_time_ns)
            role = role_of[rec.topic]
            before = session.counters
            if role == HAND_TRACKED:  # as the node's subscription: presence, not a filter input
                emit(session.on_hand_tracked(bool(rec.msg.data), rec.log_time_ns), rec.log_time_ns)
                tally.add(role, before, session.counters, "")
            else:
                plain = reader(rec.msgtype)(rec.msg, rec.log_time_ns)
                emit(session.handle(role, plain, rec.log_time_ns), rec.log_time_ns)
                tally.add(role, before, session.counters, getattr(plain, "frame_id", ""))
            n_inputs += 1
        while n_inputs and (deadline := session.deadline_ns()) is not None:
            clock.advance_to(deadline)
        problem = tally.nothing_filtered(session.counters, session.frame_id, topic_of)
        if problem is not None:
            raise _NothingFilteredError(problem)
        written = dict(bag.counts)
    return ReplayResult(
        written=written,
        counters=session.counters,
        inputs=n_inputs,
        refused={topic_of[r]: c.total() for r, c in tally.refused.items()},
        integrity=integrity,
        solver=session.solver_stats(),
    )


class _TimerClock:
    """The node's two timers on recorded time: dead-man deadlines and 1 Hz diagnostics."""

    def __init__(
        self,
        session: FilterSession,
        emit: Callable[[SessionOutput, int], None],
        bag: BagWriter,
        topic: str,
        status_name: str,
    ) -> None:
        self._session, self._emit, self._bag = session, emit, bag
        self._topic, self._name = topic, status_name
        self._next_diag: int | None = None

    def advance_to(self, now: int) -> None:
        """Fire every timer due at or before ``now``, in time order."""
        if self._next_diag is None:
            self._next_diag = now + DIAGNOSTICS_PERIOD_NS
        while True:
            deadline = self._session.deadline_ns()
            if deadline is not None and deadline <= now and deadline <= self._next_diag:
                self._emit(self._session.tick(deadline), deadline)
            elif self._next_diag <= now:
                t = self._next_diag
                report = self._session.diagnostics(t)
                self._bag.write(self._topic, t, diagnostics_msg(report, self._name))
                self._next_diag = t + DIAGNOSTICS_PERIOD_NS
            else:
                return


@contextlib.contextmanager
def _signals_unwind() -> Iterator[None]:
    """SIGINT, SIGTERM and SIGHUP raise :class:`_Interrupted` (once: later ones are ignored, so
    that the clean-up runs to its end); the previous handlers come back afterwards."""

    def handler(signum: int, _frame: object) -> None:
        for sig in _SIGNALS:
            signal.signal(sig, signal.SIG_IGN)
        raise _Interrupted(signum)

    try:
        previous = {sig: signal.signal(sig, handler) for sig in _SIGNALS}
    except ValueError:  # not the main thread: signals stay with the caller
        previous = {}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def _report(result: ReplayResult, output: Path) -> None:
    summary = ", ".join(f"{topic}: {n}" for topic, n in result.written.items())
    print(f"we_filter_replay: {result.inputs} input messages -> {output} ({summary})")
    if result.integrity is not None:
        print(f"we_filter_replay: input verified: {', '.join(result.integrity.verified)}")
        if result.integrity.unverified:
            print(f"we_filter_replay: not verifiable: {', '.join(result.integrity.unverified)}")
        if result.integrity.undecoded:
            kinds = ", ".join(f"{t} [{m}]" for t, m in result.integrity.undecoded.items())
            print(f"we_filter_replay: not decoded (types unknown here; counted): {kinds}")
    refused = {topic: n for topic, n in result.refused.items() if n}
    if refused:
        print(f"we_filter_replay: refused inputs: {refused}")
    dropped = {k: v for k, v in result.counters.items() if v and not k.endswith("steps")}
    if dropped:
        print(f"we_filter_replay: safety counters: {dropped}")
    if result.solver is not None:
        print(f"we_filter_replay: {_solver_summary(result.solver)}")


def _solver_summary(stats: NumericStats) -> str:
    """One line on the numeric solver (mode ``we_numeric``): the rejected DOF-steps it solved, and
    how many of them converged, returned the initial value ``x0 = u_R`` and violate
    ``|e_c| <= e_b``, each with its share of the solves."""

    def share(n: int) -> str:
        return f"{n / stats.solved:.1%}" if stats.solved else "n/a"

    return (
        f"numeric solver (we_numeric): {stats.solved} DOF-steps solved, "
        f"{stats.converged} converged ({share(stats.converged)}), "
        f"{stats.returned_x0} returned x0 = u_R ({share(stats.returned_x0)}), "
        f"{stats.violated} violate |e_c| <= e_b ({share(stats.violated)})"
    )


def main(args: Sequence[str] | None = None) -> int:
    """Console script entry point; returns the exit status (see the module docstring)."""
    argv = list(sys.argv[1:] if args is None else args)
    try:
        opts = parse_args(argv)
    except SystemExit as exc:  # usage (2), rcl's refusal of the arguments (2), a parameter (1)
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    existed = opts.output_bag.exists()
    try:
        with _signals_unwind():
            result = replay(opts, log=lambda line: print(line, file=sys.stderr))
            _report(result, opts.output_bag)
    except (_Interrupted, KeyboardInterrupt) as err:
        signum = err.signum if isinstance(err, _Interrupted) else int(signal.SIGINT)
        done = not existed and opts.output_bag.exists()
        outcome = (
            f"the output bag {str(opts.output_bag)!r} was complete" if done else "no output bag"
        )
        print(
            f"we_filter_replay: interrupted by {signal.Signals(signum).name}; {outcome}",
            file=sys.stderr,
        )
        return 128 + signum
    except _NothingFilteredError as err:
        print(f"we_filter_replay: error: {err}; no output bag", file=sys.stderr)
        return EXIT_NOTHING_FILTERED
    except (WEFilterError, OSError) as err:  # OSError: stdout or stderr gone (a closed pipe)
        print(f"we_filter_replay: error: {err}", file=sys.stderr)
        return EXIT_REFUSED
    return 0


if __name__ == "__main__":
    sys.exit(main())
