"""What ``we_record`` records, without ROS: topic selection, subscription QoS, type checks.

The node hands :meth:`TopicTracker.update` the graph it sees (topic name to the publishers on it,
as plain :class:`PublisherInfo`) every poll, and gets back what to subscribe or re-subscribe and
what to warn about. A topic is recorded when

* it was named with ``--topic`` (relative names resolve under the recorder's namespace), or, with
  no ``--topic`` at all, it lies in the recorder's namespace or is one of :data:`GLOBAL_TOPICS`
  (never :data:`IGNORED_TOPICS` nor hidden names, a segment starting with ``_``);
* it has at least one publisher (a topic with subscribers only has nothing to record yet);
* its type is one the bag can describe and the node can subscribe to (``type_problem`` returns
  ``None``). Otherwise it is skipped with one warning, and never retried.

One type per topic: the first seen. Publishers of another type on the same topic are not recorded
(one warning). The QoS follows the publishers as ``ros2 bag record`` adapts it: reliable only when
every publisher is reliable (a reliable reader does not match a best-effort writer), transient
local only when every publisher is (so latched messages published before the recorder started
arrive too). A change of publishers that changes that choice re-subscribes the topic.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from we_bringup.errors import BringupError

__all__ = [
    "DEFAULT_NAMESPACE",
    "GLOBAL_TOPICS",
    "IGNORED_TOPICS",
    "PublisherInfo",
    "QosChoice",
    "Subscribe",
    "TopicTracker",
    "TrackerUpdate",
    "resolve_topic",
    "subscription_qos",
]

DEFAULT_NAMESPACE = "/teleop"
GLOBAL_TOPICS = ("/clock", "/diagnostics", "/joint_states")
IGNORED_TOPICS = ("/rosout", "/parameter_events")


@dataclass(frozen=True, slots=True)
class PublisherInfo:
    """One publisher on a topic: its type and the two QoS policies the recorder adapts to."""

    msgtype: str
    reliable: bool = True
    transient_local: bool = False


@dataclass(frozen=True, slots=True)
class QosChoice:
    """The recorder's subscription QoS for one topic."""

    reliable: bool
    transient_local: bool

    def describe(self) -> str:
        reliability = "reliable" if self.reliable else "best effort"
        return f"{reliability}, {'transient local' if self.transient_local else 'volatile'}"


@dataclass(frozen=True, slots=True)
class Subscribe:
    """Subscribe to ``topic`` (first time: ``new``; else replace the subscription's QoS)."""

    topic: str
    msgtype: str
    qos: QosChoice
    new: bool


@dataclass(frozen=True, slots=True)
class TrackerUpdate:
    """What one poll of the graph asks of the node."""

    subscribe: tuple[Subscribe, ...] = ()
    warnings: tuple[str, ...] = ()


def subscription_qos(publishers: Sequence[PublisherInfo]) -> QosChoice:
    """The QoS that matches every publisher in ``publishers`` (see the module docstring)."""
    return QosChoice(
        reliable=bool(publishers) and all(p.reliable for p in publishers),
        transient_local=bool(publishers) and all(p.transient_local for p in publishers),
    )


def _valid_name(name: str) -> bool:
    parts = name.strip("/").split("/")
    return all(p and (p[0].isalpha() or p[0] == "_") for p in parts) and all(
        c.isalnum() or c in "_/" for c in name.strip("/")
    )


def resolve_topic(name: str, namespace: str) -> str:
    """``name`` as an absolute topic name: relative names go under ``namespace``."""
    if name.startswith("~") or not name.strip("/") or not _valid_name(name):
        raise BringupError(f"topic name {name!r} is not a valid absolute or relative ROS name")
    if name.startswith("/"):
        return name
    return f"{namespace.rstrip('/')}/{name}"


def _hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/") if part)


@dataclass
class TopicTracker:
    """Decides, poll after poll, what the recorder subscribes to (see the module docstring).

    ``type_problem(msgtype)`` returns why a type cannot be recorded (not in the Jazzy typestore,
    no Python message class) or ``None``; ``explicit`` are the ``--topic`` names (empty: record
    the namespace and :data:`GLOBAL_TOPICS`).
    """

    namespace: str
    type_problem: Callable[[str], str | None]
    explicit: Sequence[str] = ()
    _explicit: frozenset[str] = field(init=False)
    _recorded: dict[str, tuple[str, QosChoice]] = field(init=False, default_factory=dict)
    _skipped: set[str] = field(init=False, default_factory=set)
    _warned_types: set[tuple[str, str]] = field(init=False, default_factory=set)

    def __post_init__(self) -> None:
        if not self.namespace.startswith("/"):
            raise BringupError(f"namespace {self.namespace!r} is not absolute")
        self._explicit = frozenset(resolve_topic(n, self.namespace) for n in self.explicit)

    @property
    def recorded(self) -> dict[str, str]:
        """Topic to type of everything subscribed so far."""
        return {topic: msgtype for topic, (msgtype, _qos) in self._recorded.items()}

    def wanted(self, topic: str) -> bool:
        """Whether ``topic`` is one to record, by its name alone."""
        if self._explicit:
            return topic in self._explicit
        if topic in IGNORED_TOPICS or _hidden(topic):
            return False
        if topic in GLOBAL_TOPICS:
            return True
        ns = self.namespace.rstrip("/")
        return topic.startswith(f"{ns}/")

    def update(self, graph: Mapping[str, Sequence[PublisherInfo]]) -> TrackerUpdate:
        """One poll: ``graph`` maps topics (unwanted ones are ignored) to their publishers."""
        subscribe: list[Subscribe] = []
        warnings: list[str] = []
        for topic in sorted(graph):
            publishers = list(graph[topic])
            if topic in self._skipped or not publishers or not self.wanted(topic):
                continue
            if topic in self._recorded:
                msgtype, old_qos = self._recorded[topic]
            else:
                msgtype, old_qos = publishers[0].msgtype, None
                problem = self.type_problem(msgtype)
                if problem is not None:
                    self._skipped.add(topic)
                    warnings.append(f"not recording {topic} [{msgtype}]: {problem}")
                    continue
            same_type = [p for p in publishers if p.msgtype == msgtype]
            for other in sorted({p.msgtype for p in publishers} - {msgtype}):
                if (topic, other) not in self._warned_types:
                    self._warned_types.add((topic, other))
                    warnings.append(
                        f"topic {topic} also has publishers of type {other}: only {msgtype} "
                        "is recorded"
                    )
            if not same_type:
                continue
            qos = subscription_qos(same_type)
            if qos != old_qos:
                self._recorded[topic] = (msgtype, qos)
                subscribe.append(Subscribe(topic, msgtype, qos, new=old_qos is None))
        return TrackerUpdate(tuple(subscribe), tuple(warnings))

    def missing_explicit(self) -> list[str]:
        """``--topic`` names not recorded (yet): not seen with a publisher, or skipped."""
        return sorted(self._explicit - set(self._recorded))
