"""The ``robot_policy`` node's parameters (ROS-free): name, default, range, meaning.

Defaults come from ``PlannerConfig`` and ``PolicySessionConfig``, so the node, the library and
the docs cannot drift apart. Numbers are DOUBLE unless the default is an int; positions and
quaternions are DOUBLE_ARRAY. All are read once at start-up (read-only).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from robot_policy.config import PlannerConfig
from robot_policy.errors import PolicyError
from robot_policy.session import PolicySessionConfig

__all__ = ["PARAMETERS", "PolicyNodeSettings", "PolicyParameter", "settings_from_parameters"]


@dataclass(frozen=True)
class PolicyParameter:
    """One parameter; ``bounds`` is the inclusive range of a number (None for arrays)."""

    name: str
    default: Any
    description: str
    bounds: tuple[float, float] | None = None


_PLANNER = PlannerConfig()
_DESCRIPTIONS: dict[str, tuple[str, tuple[float, float] | None]] = {
    "pick_position": ("Grasp point [x, y, z] (m, panda_link0) of the object.", None),
    "pick_orientation": ("Tool quaternion [x, y, z, w] at the grasp (default: pointing down).",
                         None),
    "place_position": ("Release point [x, y, z] (m) above the bin.", None),
    "place_orientation": ("Tool quaternion [x, y, z, w] at the release.", None),
    "approach_height": ("Height (m) above the pick pose of the approach waypoint.", (0.01, 0.5)),
    "lift_height": ("Height (m) above the pick pose to lift to and carry at.", (0.01, 0.6)),
    "goal_noise": ("Half-width (m) of the uniform per-axis error on the pick and place positions "
                   "(what the planner believes).", (0.0, 0.1)),
    "seed": ("Seed of the goal noise of the first episode; episode k uses seed + k.",
             (0, 2**31 - 1)),
    "k_position": ("Proportional gain K_p (1/s) on the position error.", (0.01, 50.0)),
    "k_orientation": ("Proportional gain K_R (1/s) on the orientation error.", (0.01, 50.0)),
    "k_gripper": ("Proportional gain K_g (1/s) on the opening error.", (0.01, 100.0)),
    "max_linear_speed": ("Limit (m/s) on the norm of the linear velocity.", (0.001, 2.0)),
    "max_approach_speed": ("Limit (m/s) while descending, lifting and lowering into the bin.",
                           (0.001, 2.0)),
    "max_angular_speed": ("Limit (rad/s) on the norm of the angular velocity.", (0.001, 6.0)),
    "max_gripper_speed": ("Limit (m/s) on the gripper opening velocity.", (0.001, 0.2)),
    "position_tolerance": ("Distance (m) at which a waypoint counts as reached.", (1e-4, 0.1)),
    "fine_position_tolerance": ("Distance (m) at which the pick pose counts as reached.",
                                (1e-4, 0.1)),
    "orientation_tolerance": ("Angle (rad) at which an orientation counts as reached.",
                              (1e-4, 1.0)),
}  # fmt: skip

PARAMETERS: tuple[PolicyParameter, ...] = (
    PolicyParameter("rate_hz", 60.0, "Rate (Hz) at which robot_twist and robot_gripper are "
                    "published.", (1.0, 500.0)),
    PolicyParameter("state_timeout", PolicySessionConfig().state_timeout, "Pose or opening "
                    "older than this (s) makes the output zero.", (0.01, 10.0)),
    *(
        PolicyParameter(
            f.name,
            list(getattr(_PLANNER, f.name))
            if isinstance(getattr(_PLANNER, f.name), tuple)
            else getattr(_PLANNER, f.name),
            *_DESCRIPTIONS[f.name],
        )
        for f in fields(PlannerConfig)
        if f.name in _DESCRIPTIONS
    ),
)  # fmt: skip


@dataclass(frozen=True)
class PolicyNodeSettings:
    """The node's validated settings."""

    planner: PlannerConfig
    session: PolicySessionConfig
    rate_hz: float


def settings_from_parameters(values: Mapping[str, Any]) -> PolicyNodeSettings:
    """Settings from parameter values (missing names take their defaults); refuses bad goals."""
    known = {spec.name for spec in PARAMETERS}
    unknown = set(values) - known
    if unknown:
        raise PolicyError(f"unknown robot_policy parameters: {sorted(unknown)}")
    v = {spec.name: spec.default for spec in PARAMETERS} | dict(values)
    planner_fields = {f.name for f in fields(PlannerConfig)} & known
    # rclpy hands DOUBLE_ARRAY values over as list or array.array('d').
    planner = PlannerConfig(
        **{
            name: v[name] if isinstance(v[name], int | float | str) else tuple(v[name])
            for name in planner_fields
        }
    )
    session = PolicySessionConfig(state_timeout=v["state_timeout"])
    rate = float(v["rate_hz"])
    if not rate > 0.0:
        raise PolicyError(f"rate_hz must be > 0, got {v['rate_hz']!r}")
    return PolicyNodeSettings(planner, session, rate)
