"""rclpy.qos (Jazzy): QoSProfile, the policy enums and the preset profiles.

The double honours history/depth (KEEP_LAST keeps the newest ``depth`` messages per
subscription), reliability and durability compatibility (a BEST_EFFORT publisher does not reach
a RELIABLE subscription; a TRANSIENT_LOCAL subscription gets the last ``depth`` messages of a
TRANSIENT_LOCAL publisher on joining). SYSTEM_DEFAULT behaves as KEEP_LAST (depth at least 1),
RELIABLE and VOLATILE, as the DDS defaults do. Deadline, lifespan and liveliness are stored only.
"""

# ruff: noqa: N818  (rclpy's own exception names)

from __future__ import annotations

from enum import Enum, IntEnum

from .duration import Duration
from .unimplemented import mark_unimplemented, module_getattr

__all__ = [
    "DurabilityPolicy",
    "HistoryPolicy",
    "InvalidQoSProfileException",
    "LivelinessPolicy",
    "QoSPresetProfiles",
    "QoSProfile",
    "ReliabilityPolicy",
    "qos_profile_action_status_default",
    "qos_profile_parameter_events",
    "qos_profile_parameters",
    "qos_profile_sensor_data",
    "qos_profile_services_default",
    "qos_profile_system_default",
    "qos_profile_unknown",
]


class InvalidQoSProfileException(Exception):
    """Raised when constructing a QoSProfile with invalid arguments."""

    def __init__(self, *args) -> None:
        Exception.__init__(self, "Invalid QoSProfile", *args)


class QoSPolicyEnum(IntEnum):
    """Base for the QoS policy enums (``short_key``/``get_from_short_key`` as in rclpy)."""

    @classmethod
    def short_keys(cls) -> list[str]:
        return [m.name.lower() for m in cls]

    @classmethod
    def get_from_short_key(cls, name: str) -> int:
        return cls[name.upper()].value

    @property
    def short_key(self) -> str:
        return self.name.lower()


class HistoryPolicy(QoSPolicyEnum):
    SYSTEM_DEFAULT = 0
    KEEP_LAST = 1
    KEEP_ALL = 2
    UNKNOWN = 3


class ReliabilityPolicy(QoSPolicyEnum):
    SYSTEM_DEFAULT = 0
    RELIABLE = 1
    BEST_EFFORT = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class DurabilityPolicy(QoSPolicyEnum):
    SYSTEM_DEFAULT = 0
    TRANSIENT_LOCAL = 1
    VOLATILE = 2
    UNKNOWN = 3
    BEST_AVAILABLE = 4


class LivelinessPolicy(QoSPolicyEnum):
    SYSTEM_DEFAULT = 0
    AUTOMATIC = 1
    MANUAL_BY_TOPIC = 3
    UNKNOWN = 4
    BEST_AVAILABLE = 5


# Aliases with the old names, kept by rclpy for retrocompatibility.
QoSHistoryPolicy = HistoryPolicy
QoSReliabilityPolicy = ReliabilityPolicy
QoSDurabilityPolicy = DurabilityPolicy
QoSLivelinessPolicy = LivelinessPolicy

_DEFAULTS = {
    "history": HistoryPolicy.KEEP_LAST,
    "depth": 10,
    "reliability": ReliabilityPolicy.RELIABLE,
    "durability": DurabilityPolicy.VOLATILE,
    "lifespan": Duration(),
    "deadline": Duration(),
    "liveliness": LivelinessPolicy.SYSTEM_DEFAULT,
    "liveliness_lease_duration": Duration(),
    "avoid_ros_namespace_conventions": False,
}
_ENUMS = {
    "history": HistoryPolicy,
    "reliability": ReliabilityPolicy,
    "durability": DurabilityPolicy,
    "liveliness": LivelinessPolicy,
}


class QoSProfile:
    """``QoSProfile(**kwargs)``: ``history`` and/or ``depth`` are required (depth → KEEP_LAST)."""

    __slots__ = tuple("_" + key for key in _DEFAULTS)

    def __init__(self, **kwargs) -> None:
        unknown = [k for k in kwargs if k not in _DEFAULTS]
        if unknown:
            raise AssertionError(
                "Invalid arguments passed to constructor: " + ", ".join(sorted(unknown))
            )
        if "history" not in kwargs:
            if "depth" not in kwargs:
                raise InvalidQoSProfileException("History and/or depth settings are required.")
            kwargs["history"] = HistoryPolicy.KEEP_LAST
        for key, default in _DEFAULTS.items():
            setattr(self, key, kwargs.get(key, default))

    def _get(self, key):
        return object.__getattribute__(self, "_" + key)

    def _set_enum(self, key, value) -> None:
        object.__setattr__(self, "_" + key, _ENUMS[key](value))

    def _set_duration(self, key, value) -> None:
        if not isinstance(value, Duration):
            raise TypeError(f"QoSProfile.{key} must be a Duration, got {value!r}")
        object.__setattr__(self, "_" + key, value)

    history = property(lambda s: s._get("history"), lambda s, v: s._set_enum("history", v))
    reliability = property(
        lambda s: s._get("reliability"), lambda s, v: s._set_enum("reliability", v)
    )
    durability = property(lambda s: s._get("durability"), lambda s, v: s._set_enum("durability", v))
    liveliness = property(lambda s: s._get("liveliness"), lambda s, v: s._set_enum("liveliness", v))
    lifespan = property(lambda s: s._get("lifespan"), lambda s, v: s._set_duration("lifespan", v))
    deadline = property(lambda s: s._get("deadline"), lambda s, v: s._set_duration("deadline", v))
    liveliness_lease_duration = property(
        lambda s: s._get("liveliness_lease_duration"),
        lambda s, v: s._set_duration("liveliness_lease_duration", v),
    )

    @property
    def depth(self) -> int:
        return self._get("depth")

    @depth.setter
    def depth(self, value: int) -> None:
        if not isinstance(value, int) or value < 0:
            raise AssertionError(f"depth must be a non-negative int, got {value!r}")
        object.__setattr__(self, "_depth", value)

    @property
    def avoid_ros_namespace_conventions(self) -> bool:
        return self._get("avoid_ros_namespace_conventions")

    @avoid_ros_namespace_conventions.setter
    def avoid_ros_namespace_conventions(self, value: bool) -> None:
        object.__setattr__(self, "_avoid_ros_namespace_conventions", bool(value))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, QoSProfile):
            return False
        return all(getattr(self, k) == getattr(other, k) for k in _DEFAULTS)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={getattr(self, k)!r}" for k in _DEFAULTS)
        return f"QoSProfile({fields})"

    # -- what the double's transport uses ---------------------------------------------------
    def _effective_depth(self) -> int | None:
        """Queue length for delivery: None means unbounded (KEEP_ALL)."""
        if self.history is HistoryPolicy.KEEP_ALL:
            return None
        return max(1, self.depth)

    def _is_best_effort(self) -> bool:
        return self.reliability is ReliabilityPolicy.BEST_EFFORT

    def _is_transient_local(self) -> bool:
        return self.durability is DurabilityPolicy.TRANSIENT_LOCAL


def _compatible(publisher: QoSProfile, subscription: QoSProfile) -> bool:
    """DDS request/offered matching for reliability and durability."""
    if publisher._is_best_effort() and subscription.reliability is ReliabilityPolicy.RELIABLE:
        return False
    return not (subscription._is_transient_local() and not publisher._is_transient_local())


mark_unimplemented(QoSProfile, ["get_c_qos_profile"], owner="rclpy.qos.QoSProfile")

qos_profile_default = QoSProfile(depth=10)
qos_profile_system_default = QoSProfile(
    history=HistoryPolicy.SYSTEM_DEFAULT,
    depth=0,
    reliability=ReliabilityPolicy.SYSTEM_DEFAULT,
    durability=DurabilityPolicy.SYSTEM_DEFAULT,
)
qos_profile_sensor_data = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=5,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
qos_profile_services_default = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
qos_profile_parameters = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
qos_profile_parameter_events = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
qos_profile_action_status_default = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
qos_profile_unknown = QoSProfile(
    history=HistoryPolicy.UNKNOWN,
    depth=0,
    reliability=ReliabilityPolicy.UNKNOWN,
    durability=DurabilityPolicy.UNKNOWN,
    liveliness=LivelinessPolicy.UNKNOWN,
)


class QoSPresetProfiles(Enum):
    UNKNOWN = qos_profile_unknown
    DEFAULT = qos_profile_default
    SYSTEM_DEFAULT = qos_profile_system_default
    SENSOR_DATA = qos_profile_sensor_data
    SERVICES_DEFAULT = qos_profile_services_default
    PARAMETERS = qos_profile_parameters
    PARAMETER_EVENTS = qos_profile_parameter_events
    ACTION_STATUS_DEFAULT = qos_profile_action_status_default

    @classmethod
    def short_keys(cls) -> list[str]:
        return [m.name.lower() for m in cls]

    @classmethod
    def get_from_short_key(cls, name: str) -> QoSProfile:
        return cls[name.upper()].value


__getattr__ = module_getattr(
    "rclpy.qos", ["QoSCompatibility", "qos_check_compatible", "QoSPolicyKind"]
)
