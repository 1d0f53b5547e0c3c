"""What ``replay.launch.py`` plays into a live graph: the filter node's inputs, never its outputs.

A bag recorded around the pipeline (``ros2 bag record -a``) holds ``/clock``, the node's recorded
outputs and topics of every other node. Played whole into a live ``we_filter_node``, the recorded
``/clock`` would fight the player's own (``--clock``) and the recorded ``filtered_twist`` would
reach the arm beside the live one. So the launch file plays only :data:`DEFAULT_PLAY_TOPICS` (the
inputs ``we_filter_node`` subscribes to), and its ``topics`` argument changes that list; the
clock and the filter's outputs are refused there too. Plain data: the launch file is imported only
where ``launch`` is installed, this module anywhere (its tests run without ROS).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from we_common.interfaces import CLOCK, DEFAULT_NAMESPACE, DIAGNOSTICS, HAND_TRACKED
from we_filter.messages import OUTPUT_TYPES, input_types

from we_bags.errors import WEBagsError

__all__ = [
    "DEFAULT_PLAY_TOPICS",
    "FILTER_OUTPUTS",
    "play_command",
    "play_topics",
]


def _in_namespace(name: str) -> str:
    return name if name.startswith("/") else f"{DEFAULT_NAMESPACE}/{name}"


# The inputs of we_filter_node in /teleop (we_filter.messages lists them), as the pipeline
# records them.
DEFAULT_PLAY_TOPICS = tuple(_in_namespace(t) for t in (*input_types(), HAND_TRACKED))
# What the live node publishes in /teleop (and the launch file records): never played from the
# bag. Its /diagnostics is refused below with its own reason.
FILTER_OUTPUTS = tuple(_in_namespace(t) for t in OUTPUT_TYPES if t != DIAGNOSTICS)
_REFUSED = {
    CLOCK: "the player publishes its own /clock (--clock); a recorded one would make time jump",
    DIAGNOSTICS: "the live node publishes its own diagnostics",
    **{
        t: "an output of the live filter node; the recorded one would reach the arm too"
        for t in FILTER_OUTPUTS
    },
}
_NAME = re.compile(r"^/?[A-Za-z_~][\w/~]*$")


def play_topics(text: str) -> list[str]:
    """The topics the launch argument ``topics`` names (separated by spaces or commas; a name
    without a leading ``/`` is taken in ``/teleop``); empty means :data:`DEFAULT_PLAY_TOPICS`.
    A malformed name, ``/clock``, ``/diagnostics`` or an output of the filter raises."""
    names = [w for w in re.split(r"[\s,]+", text.strip()) if w]
    if not names:
        return list(DEFAULT_PLAY_TOPICS)
    topics = []
    for name in names:
        if not _NAME.match(name) or "//" in name or name.endswith("/"):
            raise WEBagsError(f"topics: {name!r} is not a topic name")
        topic = _in_namespace(name)
        if topic in _REFUSED:
            raise WEBagsError(f"topics: {topic} is not played: {_REFUSED[topic]}")
        if topic not in topics:
            topics.append(topic)
    return topics


def play_command(bag: str, topics: Sequence[str], rate: str, start_delay: str) -> list[str]:
    """``ros2 bag play`` of ``topics`` of ``bag`` on the player's own clock (``--clock 200``:
    published at 200 Hz), at ``rate`` after ``start_delay`` seconds."""
    return [
        "ros2", "bag", "play", bag,
        "--topics", *topics,
        "--clock", "200",
        "--rate", rate,
        "--delay", start_delay,
    ]  # fmt: skip
