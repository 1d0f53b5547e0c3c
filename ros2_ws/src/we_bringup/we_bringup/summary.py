"""The summary of a pipeline bag, without ROS (read with rosbags): rates, latency, task outcome.

:func:`summarize_bag` reads a rosbag2 bag (mcap or sqlite3, e.g. the one ``we_record`` writes
during ``we_pipeline``) and gives

* per topic: message count, first/last log time, rate (``(count - 1) / (last - first)``);
* the latency from human twist to filtered twist (p50, p99, max, in ms) over the pairs of
  :func:`we_bringup.pairing.pair_twists` (the live episode supervisor's rule too): the filter
  steps once per human twist, in frame order, within ``human_timeout_s`` of the frame, and
  stamps its output when it received the human twist, so the pairs are the order-preserving
  matching of the two topics whose filtered stamps lie closest to the recorder's receive times
  of the human twists. Two figures per pair:

  - **stamp latency**: ``header.stamp`` of the filtered twist minus ``header.stamp`` of its
    human twist. The hand tracker stamps a frame when it reads it, before MediaPipe runs; the
    filter (``output_stamp: now``, the default) when it steps. So it covers frame read to
    filter step (MediaPipe, the hop to the filter, its queue), not the filter's publication
    nor the hop to the arm; it is 0 with ``output_stamp: human``.
  - **receive latency**: log time of the filtered twist minus log time of its human twist,
    both the recorder's receive times: the filter's step and publication and the hop to the
    recorder, i.e. in effect human twist received to filtered twist received. The recorder's
    own scheduling adds to it or takes from it (a few ms; at worst tens on a loaded machine).

  Stamps and log times need one clock for the nodes and the recorder (the system clock, or
  ``/clock`` for all). Human twists without output are counted only while both topics were
  recorded (between the first and the last recorded filtered twist), since the recorder
  subscribes to each topic when it appears.
* the task outcome: the last ``task_status`` (std_msgs/String, a JSON object from sim_robot) of
  each episode seen;
* how far the end effector moved (``ee_pose``): straight-line distance and path length;
* the topics whose message type the bag tools do not know (test_msgs, a service's events):
  their messages are counted like any other and the types listed as not decoded
  (:attr:`we_bags.bag_io.BagIntegrity.undecoded`); such a bag is valid, not corrupt.

Topic names are looked up under ``namespace`` (default ``/teleop``).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from we_bags.bag_io import bag_topics, read_bag, verify_bag
from we_filter.errors import WEFilterError

from we_bringup.errors import BringupError
from we_bringup.pairing import MAX_LATENCY_NS, NS_PER_S, pair_outputs_with_inputs, pair_twists
from we_bringup.pipeline import NAMESPACE

__all__ = [
    "BagSummary",
    "EpisodeOutcome",
    "LatencyStats",
    "TopicStats",
    "format_summary",
    "pair_outputs_with_inputs",
    "summarize_bag",
]


@dataclass(frozen=True, slots=True)
class TopicStats:
    """One topic of the bag; times are log times in seconds since the bag's first message."""

    topic: str
    msgtype: str
    count: int
    first_s: float
    last_s: float

    @property
    def rate_hz(self) -> float:
        """``(count - 1) / (last - first)``; NaN with fewer than two messages."""
        span = self.last_s - self.first_s
        return (self.count - 1) / span if self.count > 1 and span > 0 else math.nan


@dataclass(frozen=True, slots=True)
class LatencyStats:
    """Latencies (ms) of the paired messages: count, p50, p99, max (NaN when no pair)."""

    pairs: int
    p50_ms: float
    p99_ms: float
    max_ms: float

    @classmethod
    def of(cls, latencies_ns: Sequence[int]) -> LatencyStats:
        if not latencies_ns:
            return cls(0, math.nan, math.nan, math.nan)
        ms = np.asarray(latencies_ns, dtype=np.float64) / 1e6
        p50, p99 = np.percentile(ms, [50, 99])
        return cls(len(ms), float(p50), float(p99), float(ms.max()))


@dataclass(frozen=True, slots=True)
class EpisodeOutcome:
    """The last ``task_status`` of one episode (``elapsed``: simulated seconds). ``grasped`` and
    ``lifted`` are latched by sim_robot's monitor: the object was held (lifted) at some time in
    the episode, so a success, which ends with the object released in the bin, has both."""

    episode: int
    success: bool
    failed: bool
    failure_reason: str
    elapsed_s: float
    completion_time_s: float | None
    grasped: bool
    lifted: bool
    in_bin: bool
    knocked_over: bool

    @property
    def state(self) -> str:
        if self.success:
            return "succeeded"
        return "failed" if self.failed else "running"


@dataclass(frozen=True, slots=True)
class BagSummary:
    """What :func:`summarize_bag` finds (see the module docstring)."""

    path: str
    namespace: str
    duration_s: float
    messages: int
    topics: tuple[TopicStats, ...]
    human_twists: int
    filtered_twists: int
    unpaired_human: int  # human twists with no filtered twist (dropped, or output lost)
    unpaired_filtered: int  # filtered twists with no human twist (dead-man or clock-jump zeros)
    unreadable_status: int  # task_status messages that are not a JSON object
    receive_latency: LatencyStats
    stamp_latency: LatencyStats
    episodes: tuple[EpisodeOutcome, ...]
    ee_distance_m: float
    ee_path_m: float
    undecoded: dict[str, str] = field(default_factory=dict)  # topic to a type not known here

    def topic(self, name: str) -> TopicStats | None:
        """The stats of ``name`` (relative names resolve under the namespace), or None."""
        full = name if name.startswith("/") else f"{self.namespace.rstrip('/')}/{name}"
        return next((t for t in self.topics if t.topic == full), None)

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        for topic, stats in zip(data["topics"], self.topics, strict=True):
            topic["rate_hz"] = stats.rate_hz
        return data


def _stamp_ns(msg: Any) -> int:
    return int(msg.header.stamp.sec) * NS_PER_S + int(msg.header.stamp.nanosec)


def _episode(status: dict[str, Any], fallback: int) -> EpisodeOutcome:
    completion = status.get("completion_time")
    return EpisodeOutcome(
        episode=int(status.get("episode", fallback)),
        success=bool(status.get("success", False)),
        failed=bool(status.get("failed", False)),
        failure_reason=str(status.get("failure_reason", "")),
        elapsed_s=float(status.get("elapsed", math.nan)),
        completion_time_s=None if completion is None else float(completion),
        grasped=bool(status.get("grasped", False)),
        lifted=bool(status.get("lifted", False)),
        in_bin=bool(status.get("in_bin", False)),
        knocked_over=bool(status.get("knocked_over", False)),
    )


def summarize_bag(
    path: str | os.PathLike[str],
    namespace: str = NAMESPACE,
    *,
    human_timeout_s: float = MAX_LATENCY_NS / NS_PER_S,
) -> BagSummary:
    """The summary of the bag at ``path``; :class:`BringupError` if it cannot be read.

    ``human_timeout_s`` is the filter's (it bounds the latency of a pair).
    """
    max_latency_ns = round(human_timeout_s * NS_PER_S)
    ns = namespace.rstrip("/")
    human_topic, filtered_topic = f"{ns}/human_twist", f"{ns}/filtered_twist"
    status_topic, pose_topic = f"{ns}/task_status", f"{ns}/ee_pose"
    try:
        undecoded = verify_bag(path).undecoded
        types = bag_topics(path)
        times: dict[str, list[int]] = {topic: [] for topic in types}
        human: list[tuple[int, int]] = []  # (log time, stamp)
        filtered: list[tuple[int, int]] = []
        statuses: dict[int, dict[str, Any]] = {}
        bad_status = 0
        positions: list[tuple[float, float, float]] = []
        for record in read_bag(path, types, verify=False):
            times[record.topic].append(record.log_time_ns)
            if not record.decoded:  # counted; its fields are unknown here
                continue
            if record.topic == human_topic:
                human.append((record.log_time_ns, _stamp_ns(record.msg)))
            elif record.topic == filtered_topic:
                filtered.append((record.log_time_ns, _stamp_ns(record.msg)))
            elif record.topic == status_topic:
                try:
                    status = json.loads(record.msg.data)
                except (ValueError, AttributeError):
                    status = None
                if isinstance(status, dict):
                    statuses[int(status.get("episode", 0))] = status
                else:
                    bad_status += 1
            elif record.topic == pose_topic:
                p = record.msg.pose.position
                positions.append((float(p.x), float(p.y), float(p.z)))
    except WEFilterError as err:
        raise BringupError(str(err)) from err
    every = [t for stamps in times.values() for t in stamps]
    start = min(every) if every else 0
    end = max(every) if every else 0
    topics = tuple(
        TopicStats(
            topic,
            types[topic],
            len(stamps),
            (min(stamps) - start) / NS_PER_S if stamps else math.nan,
            (max(stamps) - start) / NS_PER_S if stamps else math.nan,
        )
        for topic, stamps in sorted(times.items())
    )
    pairing = pair_twists(
        [(stamp, logged) for logged, stamp in human],
        [(stamp, logged) for logged, stamp in filtered],
        max_latency_ns,
    )
    pairs = pairing.pairs
    receive = [filtered[j][0] - human[i][0] for i, j in pairs]
    stamp = [filtered[j][1] - human[i][1] for i, j in pairs]
    xyz = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    distance = float(np.linalg.norm(xyz[-1] - xyz[0])) if len(xyz) > 1 else 0.0
    path_length = float(np.linalg.norm(np.diff(xyz, axis=0), axis=1).sum()) if len(xyz) > 1 else 0.0
    return BagSummary(
        path=str(path),
        namespace=namespace,
        duration_s=(end - start) / NS_PER_S,
        messages=len(every),
        topics=topics,
        human_twists=len(human),
        filtered_twists=len(filtered),
        unpaired_human=pairing.unanswered,
        unpaired_filtered=pairing.unpaired_filtered,
        unreadable_status=bad_status,
        receive_latency=LatencyStats.of(receive),
        stamp_latency=LatencyStats.of(stamp),
        episodes=tuple(_episode(statuses[k], k) for k in sorted(statuses)),
        ee_distance_m=distance,
        ee_path_m=path_length,
        undecoded=undecoded,
    )


def _latency_line(name: str, stats: LatencyStats) -> str:
    if not stats.pairs:
        return f"  {name}: no pairs"
    return (
        f"  {name}: p50 {stats.p50_ms:.1f} ms, p99 {stats.p99_ms:.1f} ms, max "
        f"{stats.max_ms:.1f} ms ({stats.pairs} pairs)"
    )


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def format_summary(summary: BagSummary) -> str:
    """The summary as text (what ``we_pipeline`` prints)."""
    lines = [
        f"bag {summary.path}: {summary.messages} messages on {len(summary.topics)} topics over "
        f"{summary.duration_s:.1f} s",
        f"  {'topic':<40} {'type':<36} {'count':>7} {'rate (Hz)':>10}",
    ]
    for t in summary.topics:
        rate = "-" if math.isnan(t.rate_hz) else f"{t.rate_hz:.1f}"
        lines.append(f"  {t.topic:<40} {t.msgtype:<36} {t.count:>7} {rate:>10}")
    if summary.undecoded:
        kinds = ", ".join(f"{t} [{m}]" for t, m in sorted(summary.undecoded.items()))
        lines.append(f"not decoded (types unknown here; counted): {kinds}")
    lines.append(
        f"human twist -> filtered twist: {summary.human_twists} human, {summary.filtered_twists} "
        f"filtered, {summary.receive_latency.pairs} paired; {summary.unpaired_human} human "
        f"without output, {summary.unpaired_filtered} filtered without input (dead-man zeros, "
        "or inputs not recorded)"
    )
    lines.append(_latency_line("latency, recorder receive times", summary.receive_latency))
    lines.append(_latency_line("latency, frame stamp to filtered stamp", summary.stamp_latency))
    if not summary.episodes:
        lines.append("task: no task_status recorded")
    if summary.unreadable_status:
        lines.append(f"task: {summary.unreadable_status} task_status messages are not JSON objects")
    for e in summary.episodes:
        if e.success:
            outcome = f"succeeded in {e.completion_time_s or e.elapsed_s:.1f} s"
        elif e.failed:
            outcome = f"failed after {e.elapsed_s:.1f} s: {e.failure_reason or 'no reason given'}"
        else:
            outcome = f"still running after {e.elapsed_s:.1f} s (simulated)"
        lines.append(
            f"task: episode {e.episode} {outcome}; grasped {_yes(e.grasped)}, lifted "
            f"{_yes(e.lifted)}, in bin {_yes(e.in_bin)}, knocked over {_yes(e.knocked_over)}"
        )
    lines.append(
        f"end effector: moved {summary.ee_distance_m * 100:.1f} cm (start to end), path "
        f"{summary.ee_path_m * 100:.1f} cm"
    )
    return "\n".join(lines)
