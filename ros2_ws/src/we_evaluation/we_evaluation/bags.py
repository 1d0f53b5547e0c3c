"""One recorded episode as a rosbag2 (mcap) bag with the topics of the ROS pipeline.

Written through :mod:`we_bags.bag_io` (Jazzy typestore, atomic writer), under the names the
nodes use (:mod:`we_common.interfaces`, namespace ``DEFAULT_NAMESPACE`` = ``/teleop``), so the bag
opens in Foxglove or PlotJuggler and replays with ``ros2 bag play`` (with ``--clock`` or the
recorded ``/clock``). The messages are the nodes' own conversions built from the typestore's
classes: the filter side by :mod:`we_bags.bag_io`, the simulator side by
:class:`sim_robot.messages.MessageBuilder` (frames ``BASE_FRAME`` and ``SIM_CAMERA_FRAME``).
Stamps and log times are simulated time plus :data:`TIME_ORIGIN` (1 s): the nodes stamp with
``use_sim_time``, and the origin keeps every message off time 0, where the rosbags mcap reader
skips a whole chunk (it takes a chunk starting at 0 for an empty one).

Per control tick ``t``: ``human_twist``/``human_gripper`` (operator), ``robot_twist``/
``robot_gripper`` (planner) and ``filtered_twist``/``filtered_gripper`` (filter output) at ``t``;
``filter_debug`` (the filter session's step over the 7 DOF of the action, the node's labelled
layout) at ``t``; ``ee_pose``,
``gripper_opening``, ``/joint_states``, ``task_status`` and ``/clock`` after the tick at
``t + 1/rate``; ``/diagnostics`` at 1 Hz and ``camera/image_raw`` at 2 Hz. Mode ``autonomy`` has
no operator or filter topics: the planner's command goes to the arm directly.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
from sim_robot.errors import SimRobotError
from sim_robot.messages import OUTPUT_TYPES as SIM_OUTPUT_TYPES
from sim_robot.messages import MessageBuilder as SimMessageBuilder
from we_bags.bag_io import (
    TYPESTORE,
    BagWriter,
    debug_msg,
    diagnostics_msg,
    float64_msg,
    twist_stamped_msg,
)
from we_common.interfaces import (
    BASE_FRAME,
    CAMERA_IMAGE,
    CLOCK,
    DEFAULT_NAMESPACE,
    DIAGNOSTICS,
    EE_POSE,
    FILTER_DEBUG,
    FILTERED_GRIPPER,
    FILTERED_TWIST,
    GRIPPER_OPENING,
    HUMAN_GRIPPER,
    HUMAN_TWIST,
    JOINT_STATES,
    OBJECT_POSE,
    ROBOT_GRIPPER,
    ROBOT_TWIST,
    TASK_STATUS,
)
from we_filter.errors import WEFilterError
from we_filter.messages import OUTPUT_TYPES as FILTER_OUTPUT_TYPES
from we_filter.messages import input_types as filter_input_types
from we_filter.stamped import NS_PER_S, StampedTwist

from we_evaluation.episode import EpisodeResult
from we_evaluation.errors import EvaluationError

__all__ = ["BAG_TOPICS", "write_episode_bag"]

#: Bag time (s) of the episode's start.
TIME_ORIGIN = 1.0


def _recorded(topic: str) -> str:
    """A topic of :mod:`we_common.interfaces` as recorded: global ones as they are."""
    return topic if topic.startswith("/") else f"{DEFAULT_NAMESPACE}/{topic}"


_NODE_TOPICS = {**filter_input_types(), **FILTER_OUTPUT_TYPES, **SIM_OUTPUT_TYPES}
#: Topic (as recorded) to Jazzy message type: the filter's inputs and outputs, the simulator's.
BAG_TOPICS: dict[str, str] = {_recorded(topic): kind for topic, kind in _NODE_TOPICS.items()}
_TOPIC = {topic: _recorded(topic) for topic in _NODE_TOPICS}
_OPERATOR_TOPICS = frozenset(
    _TOPIC[t] for t in (HUMAN_TWIST, HUMAN_GRIPPER, FILTERED_TWIST, FILTERED_GRIPPER, FILTER_DEBUG)
)
_SIM = SimMessageBuilder.for_typestore(TYPESTORE)
_FILTER_STATUS_NAME = "we_filter: filter"


def _ns(t: float) -> int:
    return round((TIME_ORIGIN + t) * NS_PER_S)


def _twist(stamp: int, vec: np.ndarray) -> Any:
    return twist_stamped_msg(StampedTwist(stamp, BASE_FRAME, np.asarray(vec[:6], dtype=float)))


def write_episode_bag(result: EpisodeResult, path: str | Path) -> Path:
    """Write the recorded episode ``result`` as an mcap bag directory at ``path``.

    An existing bag at ``path`` is replaced only after the new one is complete.

    Raises:
        EvaluationError: ``result`` carries no trace, or the bag cannot be written.
    """
    trace = result.trace
    if trace is None:
        raise EvaluationError(f"episode {result.mode} #{result.index} was not recorded: no trace")
    path = Path(path)
    staging = path.with_name(f"{path.name}.new")
    _remove(staging)
    with_operator = result.mode != "autonomy"
    topics = {
        name: kind
        for name, kind in BAG_TOPICS.items()
        if with_operator or name not in _OPERATOR_TOPICS
    }
    if not trace.diagnostics:
        topics.pop(_TOPIC[DIAGNOSTICS])
    dt = float(trace.t[1] - trace.t[0]) if len(trace.t) > 1 else 0.0
    messages: list[tuple[int, str, Any]] = []
    for k, t in enumerate(trace.t):
        now, after = _ns(t), _ns(t + dt)
        # Robot before human, as the episode fed the filter: a replay then gives the same output.
        messages.append((now, _TOPIC[ROBOT_TWIST], _twist(now, trace.u_r[k])))
        messages.append((now, _TOPIC[ROBOT_GRIPPER], float64_msg(float(trace.u_r[k, 6]))))
        if with_operator:
            messages.append((now, _TOPIC[HUMAN_TWIST], _twist(now, trace.u_h[k])))
            messages.append((now, _TOPIC[HUMAN_GRIPPER], float64_msg(float(trace.u_h[k, 6]))))
        if with_operator:
            messages.append((now, _TOPIC[FILTERED_TWIST], _twist(now, trace.u_con[k])))
            messages.append((now, _TOPIC[FILTERED_GRIPPER], float64_msg(float(trace.u_con[k, 6]))))
            messages.append((now, _TOPIC[FILTER_DEBUG], debug_msg(trace.debug[k])))
        pose = _SIM.ee_pose(trace.ee_position[k], trace.ee_orientation[k], after)
        obj = _SIM.object_pose(trace.object_position[k], trace.object_orientation[k], after)
        joints = _SIM.joint_state(
            trace.joint_names, trace.joint_positions[k], trace.joint_velocities[k], after
        )
        messages += [
            (after, _TOPIC[CLOCK], _SIM.clock(after)),
            (after, _TOPIC[EE_POSE], pose),
            (after, _TOPIC[OBJECT_POSE], obj),
            (after, _TOPIC[GRIPPER_OPENING], _SIM.gripper_opening(trace.gripper_opening[k])),
            (after, _TOPIC[JOINT_STATES], joints),
            (after, _TOPIC[TASK_STATUS], _SIM.task_status(trace.status[k])),
        ]
    for report in trace.diagnostics:
        stamp = report.stamp_ns + _ns(0.0)
        report = dataclasses.replace(report, stamp_ns=stamp)
        messages.append((stamp, _TOPIC[DIAGNOSTICS], diagnostics_msg(report, _FILTER_STATUS_NAME)))
    try:
        messages += [
            (_ns(t), _TOPIC[CAMERA_IMAGE], _SIM.camera_image(rgb, _ns(t)))
            for t, rgb in trace.images
        ]
    except SimRobotError as err:
        raise EvaluationError(
            f"cannot record the camera of episode {result.mode} #{result.index}: {err}"
        ) from err
    messages.sort(key=lambda m: m[0])  # stable: within a stamp, the order of the pipeline
    try:
        with BagWriter(staging, topics) as bag:
            for stamp, topic, msg in messages:
                bag.write(topic, stamp, msg)
    except WEFilterError as err:
        _remove(staging)
        raise EvaluationError(f"cannot write bag {str(path)!r}: {err}") from err
    _remove(path)
    try:
        staging.rename(path)
    except OSError as err:
        raise EvaluationError(f"cannot move bag {str(staging)!r} to {str(path)!r}: {err}") from err
    return path


def _remove(path: Path) -> None:
    """Delete a bag directory this module wrote (only its files and the directory itself)."""
    if not path.exists():
        return
    if not path.is_dir():
        raise EvaluationError(f"{str(path)!r} is in the way of a bag and is not a directory")
    for child in path.iterdir():
        if child.is_dir():
            raise EvaluationError(
                f"{str(path)!r} does not look like a bag (has folder {child.name})"
            )
    try:
        for child in path.iterdir():
            child.unlink()
        path.rmdir()
    except OSError as err:
        raise EvaluationError(f"cannot remove the old bag {str(path)!r}: {err}") from err
