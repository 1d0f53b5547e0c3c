"""The ``robot_policy`` node's parameters (ROS-free): a ``we_common.parameters.ParameterSpec`` each.

Defaults come from ``PlannerConfig`` and ``PolicySessionConfig``, ranges of planner settings from
``robot_policy.config.RANGES`` (which ``PlannerConfig`` enforces), so the node, the library and
the docs cannot drift apart. The kind follows the default: a tuple is a ``double_array`` of its
length (positions 3, quaternions 4), an int an ``integer``, else a ``double``. All are read once
at start-up (read-only). Parameter names follow the naming rule of docs/conventions.md; where a
name differs from its config field (:data:`FIELD_OF`), the field's name is the parameter's former
name, refused at start-up naming the new one.
"""

from __future__ import annotations

import array
from collections.abc import Mapping
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Any

from we_common.parameters import ParameterSpec, check_parameters

from robot_policy.config import RANGES, PlannerConfig
from robot_policy.errors import PolicyError
from robot_policy.session import PolicySessionConfig

__all__ = ["FIELD_OF", "PARAMETERS", "PolicyNodeSettings", "settings_from_parameters"]


def _spec(
    name: str,
    default: Any,
    description: str,
    bounds: tuple[float, float] | None = None,
    former: str | None = None,
) -> ParameterSpec:
    if isinstance(default, tuple):
        kind, length = "double_array", len(default)
    else:
        kind, length = ("integer" if isinstance(default, int) else "double"), None
    options = {"read_only": True, "length": length, "former_names": (former,) if former else ()}
    return ParameterSpec(name, kind, default, description, bounds, **options)


_PARAMETER_OF_FIELD = {
    "state_timeout": "state_timeout_s",
    "pick_position": "pick_position_m",
    "place_position": "place_position_m",
    "approach_height": "approach_height_m",
    "lift_height": "lift_height_m",
    "goal_noise": "goal_noise_m",
    "max_linear_speed": "max_linear",
    "max_approach_speed": "max_approach_linear",
    "max_angular_speed": "max_angular",
    "max_gripper_speed": "max_gripper",
    "position_tolerance": "position_tolerance_m",
    "fine_position_tolerance": "fine_position_tolerance_m",
    "orientation_tolerance": "orientation_tolerance_rad",
}
"""Config field to parameter name, where the parameter was renamed to the naming rule."""


def _parameter(field: str) -> str:
    return _PARAMETER_OF_FIELD.get(field, field)


_PLANNER = PlannerConfig()
_DESCRIPTIONS = {
    "pick_position": "Grasp point [x, y, z] (m, panda_link0) of the object.",
    "pick_orientation": "Tool quaternion [x, y, z, w] at the grasp (default: pointing down).",
    "place_position": "Release point [x, y, z] (m) above the bin.",
    "place_orientation": "Tool quaternion [x, y, z, w] at the release.",
    "approach_height": "Height (m) above the pick pose of the approach waypoint.",
    "lift_height": "Height (m) above the pick pose to lift to and carry at.",
    "goal_noise": "Half-width (m) of the uniform per-axis error on the pick and place positions "
    "(what the planner believes).",
    "seed": "Base seed of the run: episode k (after k calls of ~/reset) draws its goal noise "
    "from we_common.episode_seeds(seed, k), as the offline evaluation's episode k does.",
    "k_position": "Proportional gain K_p (1/s) on the position error.",
    "k_orientation": "Proportional gain K_R (1/s) on the orientation error.",
    "k_gripper": "Proportional gain K_g (1/s) on the opening error.",
    "max_linear_speed": "Limit (m/s) on the norm of the linear velocity.",
    "max_approach_speed": "Limit (m/s) while descending, lifting and lowering into the bin.",
    "max_angular_speed": "Limit (rad/s) on the norm of the angular velocity.",
    "max_gripper_speed": "Limit (m/s) on the gripper opening velocity.",
    "position_tolerance": "Distance (m) at which a waypoint counts as reached.",
    "fine_position_tolerance": "Distance (m) at which the pick pose counts as reached.",
    "orientation_tolerance": "Angle (rad) at which an orientation counts as reached.",
}
_PLANNER_PARAMETERS = tuple(f.name for f in fields(PlannerConfig) if f.name in _DESCRIPTIONS)

PARAMETERS: tuple[ParameterSpec, ...] = (
    _spec("rate_hz", 60.0, "Rate (Hz) at which robot_twist and robot_gripper are published.",
          (1.0, 500.0)),
    _spec("state_timeout_s", PolicySessionConfig().state_timeout, "Pose or opening older than "
          "this (s) makes the output zero.", (0.01, 10.0), former="state_timeout"),
    *(
        _spec(_parameter(name), getattr(_PLANNER, name), _DESCRIPTIONS[name], RANGES.get(name),
              former=name if _parameter(name) != name else None)
        for name in _PLANNER_PARAMETERS
    ),
)  # fmt: skip

FIELD_OF: Mapping[str, str] = MappingProxyType(
    {_parameter(name): name for name in ("state_timeout", *_PLANNER_PARAMETERS)}
)
"""Parameter name to the name of the config field it sets (``rate_hz`` is the node's own)."""


@dataclass(frozen=True)
class PolicyNodeSettings:
    """The node's validated settings."""

    planner: PlannerConfig
    session: PolicySessionConfig
    rate_hz: float


def settings_from_parameters(values: Mapping[str, Any]) -> PolicyNodeSettings:
    """Settings from parameter values (missing names take their defaults), each checked against
    its spec (type, length, range; unknown names refused), then by the library (e.g. goals out of
    reach); every refusal is a ``PolicyError``."""
    # rclpy's get_parameter() holds a DOUBLE_ARRAY as array.array('d').
    plain = {k: tuple(v) if isinstance(v, array.array) else v for k, v in values.items()}
    v = check_parameters(PARAMETERS, plain, PolicyError)
    planner = PlannerConfig(**{name: v[_parameter(name)] for name in _PLANNER_PARAMETERS})
    session = PolicySessionConfig(state_timeout=v["state_timeout_s"])
    return PolicyNodeSettings(planner, session, v["rate_hz"])
