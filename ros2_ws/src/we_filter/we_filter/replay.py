"""``we_filter_replay``: the filter node run over a recorded rosbag2 bag, without ROS.

Usage::

    we_filter_replay INPUT_BAG OUTPUT_BAG [--ros-args -p NAME:=VALUE ... -r FROM:=TO ...
                                            --params-file FILE]

The recorded inputs (``human_twist``, ``robot_twist``, optional ``human_gripper`` and
``robot_gripper`` in namespace ``/teleop``) go through :class:`~we_filter.session.FilterSession`
in recorded order, with each message's recorded (receive) time as the node's clock. The node's
timers run on that clock too: the dead-man watchdog fires at the exact deadline (the node's fires
on its next 10 ms tick) and the diagnostics every second from the first message. After the last
message the clock runs on until the pending dead-man stop, so a recording that simply ends still
finishes with the zero command the node would send.

The outputs (``filtered_twist``, ``filtered_gripper``, ``filter_debug``, ``/diagnostics``) are
written, stamped with the recorded time, into a new rosbag2 mcap bag with Jazzy types. Parameters
are checked as the node checks them (exact types: ``1.0`` for a double); remapping follows ROS
rules (``__ns:=``, ``__node:=``, ``[node:]FROM:=TO`` on expanded names). Exit status: 0 on
success, 1 when the bag or a parameter is refused (message on stderr, no output bag), 2 for a
usage error.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from we_filter.bag_io import (
    DIAGNOSTIC_ARRAY,
    FLOAT64,
    FLOAT64_MULTI_ARRAY,
    TWIST,
    TWIST_STAMPED,
    BagWriter,
    debug_msg,
    diagnostics_msg,
    float64_msg,
    read_bag,
    twist_stamped_msg,
)
from we_filter.errors import WEFilterError
from we_filter.parameters import SessionConfig
from we_filter.session import FilterSession, SessionOutput, status_name
from we_filter.stamped import (
    NS_PER_S,
    scalar_from_float64,
    twist_from_msg,
    twist_from_twist_stamped,
)

__all__ = [
    "DEFAULT_NAMESPACE",
    "NODE_NAME",
    "ReplayOptions",
    "ReplayResult",
    "main",
    "parse_args",
    "replay",
]

NODE_NAME = "we_filter"
DEFAULT_NAMESPACE = "/teleop"
DIAGNOSTICS_PERIOD_NS = NS_PER_S

# node-relative name -> (role, message types)
INPUT_TOPICS = {
    "human_twist": (TWIST_STAMPED,),
    "robot_twist": (TWIST_STAMPED,),
    "human_gripper": (FLOAT64,),
    "robot_gripper": (FLOAT64,),
}
REQUIRED_INPUTS = ("human_twist", "robot_twist")
OUTPUT_TOPICS = {
    "filtered_twist": TWIST_STAMPED,
    "filtered_gripper": FLOAT64,
    "filter_debug": FLOAT64_MULTI_ARRAY,
    "/diagnostics": DIAGNOSTIC_ARRAY,
}
_FLOAT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")
# Accepted and ignored: the replay's clock is always the recorded time.
_IGNORED_PARAMETERS = ("use_sim_time",)


@dataclass
class ReplayOptions:
    """The parsed command line: bags, parameter values, remapping rules, node name and namespace."""

    input_bag: Path
    output_bag: Path
    parameters: dict[str, Any] = field(default_factory=dict)
    remaps: list[tuple[str, str, str]] = field(default_factory=list)  # (node or '', from, to)
    namespace: str = DEFAULT_NAMESPACE
    node_name: str = NODE_NAME

    def expand(self, name: str) -> str:
        """A node-relative, private (``~/``) or absolute name as a fully qualified name."""
        ns = self.namespace.rstrip("/")
        if name.startswith("/"):
            return name
        if name == "~" or name.startswith("~/"):
            return f"{ns}/{self.node_name}{name[1:]}"
        return f"{ns}/{name}"

    def resolve(self, name: str) -> str:
        """The topic name after remapping (first matching rule wins, as in rcl)."""
        full = self.expand(name)
        for node, src, dst in self.remaps:
            if node and node != self.node_name:
                continue
            if self.expand(src) == full:
                return self.expand(dst)
        return full


def _parse_value(name: str, text: str) -> Any:
    # ROS parses -p values as YAML: 1 is an integer, 1.0 a double, true a bool.
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise WEFilterError(f"parameter {name!r}: cannot parse value {text!r}: {err}") from err
    if value is None:
        return ""
    if isinstance(value, str) and _FLOAT.fullmatch(value):
        return float(value)  # PyYAML reads 1e-3 as a string; rcl reads it as a double
    return value


def _params_file(path: str, node_fqn: str, node_name: str) -> dict[str, Any]:
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise WEFilterError(f"cannot read parameter file {path!r}: {err}") from err
    values: dict[str, Any] = {}
    wanted = {"/**", node_fqn, node_fqn.lstrip("/"), node_name, f"/**/{node_name}"}

    def walk(prefix: str, node: Any) -> None:
        if not isinstance(node, dict):
            return
        for key, sub in node.items():
            if key == "ros__parameters" and isinstance(sub, dict):
                if prefix in wanted or f"/{prefix}" in wanted:
                    values.update(sub)
            else:
                walk(f"{prefix}/{key}" if prefix else str(key), sub)

    walk("", doc)
    return values


def parse_args(argv: Sequence[str]) -> ReplayOptions:
    """Parse ``INPUT_BAG OUTPUT_BAG [--ros-args ...]``; usage errors exit with status 2."""
    argv = list(argv)
    ros: list[str] = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros = argv[:i], argv[i + 1 :]
    parser = argparse.ArgumentParser(
        prog="we_filter_replay",
        description="Replay a rosbag2 bag through the WE-Filter session and record its outputs.",
        epilog="ROS arguments: --ros-args -p NAME:=VALUE ... -r FROM:=TO ... --params-file FILE",
    )
    parser.add_argument("input_bag", type=Path, help="rosbag2 directory (mcap or sqlite3)")
    parser.add_argument("output_bag", type=Path, help="new rosbag2 mcap directory to create")
    ns = parser.parse_args(argv)
    opts = ReplayOptions(ns.input_bag, ns.output_bag)

    files: list[str] = []
    params: list[tuple[str, str]] = []
    k = 0
    while k < len(ros):
        flag = ros[k]
        if flag == "--":
            break
        if flag in ("-p", "--param", "-r", "--remap", "--params-file"):
            if k + 1 >= len(ros):
                parser.error(f"{flag} needs an argument")
            arg = ros[k + 1]
            k += 2
            if flag == "--params-file":
                files.append(arg)
                continue
            if ":=" not in arg:
                parser.error(f"{flag} {arg!r}: expected NAME:=VALUE")
            lhs, rhs = arg.split(":=", 1)
            if flag in ("-p", "--param"):
                params.append((lhs, rhs))
            elif lhs == "__ns":
                opts.namespace = rhs if rhs.startswith("/") else f"/{rhs}"
            elif lhs in ("__node", "__name"):
                opts.node_name = rhs
            else:
                node, _, src = lhs.rpartition(":")
                opts.remaps.append((node, src, rhs))
        else:
            parser.error(f"unsupported ROS argument {flag!r} (supported: -p, -r, --params-file)")
    # Order as in rcl: parameter files first, then -p overrides.
    fqn = f"{opts.namespace.rstrip('/')}/{opts.node_name}"
    try:
        for path in files:
            opts.parameters.update(_params_file(path, fqn, opts.node_name))
        for name, text in params:
            opts.parameters[name] = _parse_value(name, text)
    except WEFilterError as err:
        parser.exit(1, f"we_filter_replay: error: {err}\n")
    return opts


def _config(parameters: Mapping[str, Any]) -> SessionConfig:
    values = {k: v for k, v in parameters.items() if k not in _IGNORED_PARAMETERS}
    return SessionConfig.from_parameters(values)


def _converter(role: str, msgtype: str) -> Callable[[Any, int], Any]:
    if role.endswith("gripper"):
        return scalar_from_float64
    if msgtype == TWIST:
        return lambda msg, now: twist_from_msg(msg, now, "")
    return lambda msg, _now: twist_from_twist_stamped(msg)


@dataclass
class ReplayResult:
    """Counts of what a replay wrote and the session's counters at the end."""

    written: dict[str, int]
    counters: dict[str, int]
    inputs: int


def replay(opts: ReplayOptions, log: Callable[[str], None] | None = None) -> ReplayResult:
    """Run the replay described by ``opts``; raises :class:`WEFilterError` on any refusal."""
    config = _config(opts.parameters)
    session = FilterSession(config)
    inputs = dict(INPUT_TOPICS)
    if not config.human_input_stamped:
        inputs["human_twist"] = (TWIST,)
    topic_of = {role: opts.resolve(role) for role in inputs}
    role_of = {topic: role for role, topic in topic_of.items()}
    if len(role_of) != len(topic_of):
        raise WEFilterError(f"remapping sends two inputs to one topic: {topic_of}")
    out = {name: opts.resolve(name) for name in OUTPUT_TOPICS}
    if set(out.values()) & set(role_of):
        raise WEFilterError(f"an output topic is remapped onto an input topic: {out}")
    records = read_bag(
        opts.input_bag,
        {topic_of[role]: types for role, types in inputs.items()},
        required=[topic_of[r] for r in REQUIRED_INPUTS],
    )
    logger = f"{opts.namespace.strip('/')}.{opts.node_name}".lstrip(".").replace("/", ".")
    n_inputs = 0
    with BagWriter(opts.output_bag, {out[n]: t for n, t in OUTPUT_TOPICS.items()}) as bag:

        def emit(result: SessionOutput, now: int) -> None:
            if result.twist is not None:
                bag.write(out["filtered_twist"], now, twist_stamped_msg(result.twist))
            if result.gripper is not None:
                bag.write(out["filtered_gripper"], now, float64_msg(result.gripper))
            if result.debug is not None:
                bag.write(out["filter_debug"], now, debug_msg(result.debug))
            if log is not None:
                for event in result.events:
                    stamp = f"{now / NS_PER_S:.9f}"
                    log(f"[{event.level.upper()}] [{stamp}] [{logger}]: {event.message}")

        clock = _TimerClock(session, emit, bag, out["/diagnostics"], status_name(opts.node_name))
        for rec in records:
            clock.advance_to(rec.log_time_ns)
            role = role_of[rec.topic]
            plain = _converter(role, rec.msgtype)(rec.msg, rec.log_time_ns)
            emit(session.handle(role, plain, rec.log_time_ns), rec.log_time_ns)
            n_inputs += 1
        while n_inputs and (deadline := session.deadline_ns()) is not None:
            clock.advance_to(deadline)
        written = dict(bag.counts)
    return ReplayResult(written=written, counters=session.counters, inputs=n_inputs)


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


def main(args: Sequence[str] | None = None) -> int:
    """Console script entry point; returns the exit status."""
    argv = list(sys.argv[1:] if args is None else args)
    opts = parse_args(argv)
    try:
        result = replay(opts, log=lambda line: print(line, file=sys.stderr))
    except WEFilterError as err:
        print(f"we_filter_replay: error: {err}", file=sys.stderr)
        return 1
    summary = ", ".join(f"{topic}: {n}" for topic, n in result.written.items())
    print(f"we_filter_replay: {result.inputs} input messages -> {opts.output_bag} ({summary})")
    dropped = {k: v for k, v in result.counters.items() if v and not k.endswith("steps")}
    if dropped:
        print(f"we_filter_replay: safety counters: {dropped}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
