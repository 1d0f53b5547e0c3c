"""Frozen configuration of the pick-and-place planner (base frame ``panda_link0``).

Positions in metres, quaternions (x, y, z, w) as in ROS, speeds in m/s and rad/s, gains in 1/s,
times in seconds. The defaults are the scene's (``we_common.scene_layout``, which sim_robot builds):
the utensil's grasp point in the holder and the release point above the bin, with the gripper
pointing down (``GRIPPER_DOWN_XYZW`` is re-exported from there). :data:`RANGES` holds the
closed range of each tunable setting: the config refuses a value outside it and the node declares
it as the parameter's range (``robot_policy.parameters``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import partial
from types import MappingProxyType

import numpy as np
import numpy.typing as npt
from we_common.checks import finite_array, finite_number, finite_vector
from we_common.geometry import vector_norm
from we_common.scene_layout import GRIPPER_DOWN_XYZW, PICK_POSITION, PLACE_POSITION

from robot_policy.errors import PolicyError

__all__ = ["GRIPPER_DOWN_XYZW", "RANGES", "PlannerConfig", "as_unit_quaternion"]

RANGES: Mapping[str, tuple[float, float] | tuple[int, int]] = MappingProxyType(
    {
        "approach_height": (0.01, 0.5),
        "lift_height": (0.01, 0.6),
        "goal_noise": (0.0, 0.1),
        "seed": (0, 2**31 - 1),
        "k_position": (0.01, 50.0),
        "k_orientation": (0.01, 50.0),
        "k_gripper": (0.01, 100.0),
        "max_linear_speed": (0.001, 2.0),
        "max_approach_speed": (0.001, 2.0),
        "max_angular_speed": (0.001, 6.0),
        "max_gripper_speed": (0.001, 0.2),
        "position_tolerance": (1e-4, 0.1),
        "fine_position_tolerance": (1e-4, 0.1),
        "orientation_tolerance": (1e-4, 1.0),
    }
)

# Settings without a range of their own: only their sign is known.
_POSITIVE = (
    "open_width",
    "open_threshold",
    "grasp_settle_time",
    "stall_time",
    "stall_width",
    "release_time",
    "reach_radius",
)
_NON_NEGATIVE = ("closed_width", "tool_length", "min_goal_height")


def as_unit_quaternion(name: str, quaternion: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """``quaternion`` (x, y, z, w) normalised, or ``PolicyError`` naming ``name``."""
    q = finite_array(name, quaternion, (4,), PolicyError, "a finite quaternion (x, y, z, w)")
    norm = vector_norm(q)
    if norm < 1e-6:
        raise PolicyError(f"{name} must be a unit quaternion, got norm {norm:.3g}: {quaternion!r}")
    # Through the largest component first: q / norm would give zeros once the norm overflows.
    unit = q / float(np.max(np.abs(q)))
    return unit / vector_norm(unit)


_finite = partial(finite_number, error=PolicyError)
_vector = partial(finite_vector, error=PolicyError)


@dataclass(frozen=True)
class PlannerConfig:
    """Goals, noise, gains, limits and phase-switching tolerances of the planner.

    Waypoints: ``pick_position`` + ``approach_height`` (above the pick pose), the pick pose,
    ``lift_height`` above it, the same height above the place pose (carry), the place pose (above
    the bin). ``goal_noise`` is the half-width (m) of the uniform error drawn per axis, per
    episode from ``seed``, on the pick and the place positions: what the planner believes.
    ``reach_radius`` bounds the distance from ``reach_center`` (the shoulder) to the wrist, which
    is ``tool_length`` behind the tool centre point along the tool z axis; ``min_goal_height``
    keeps goals above the table.
    """

    pick_position: tuple[float, float, float] = PICK_POSITION
    pick_orientation: tuple[float, float, float, float] = GRIPPER_DOWN_XYZW
    place_position: tuple[float, float, float] = PLACE_POSITION
    place_orientation: tuple[float, float, float, float] = GRIPPER_DOWN_XYZW
    approach_height: float = 0.12
    lift_height: float = 0.20
    goal_noise: float = 0.02
    seed: int = 0
    k_position: float = 3.0
    k_orientation: float = 3.0
    k_gripper: float = 5.0
    max_linear_speed: float = 0.25
    max_approach_speed: float = 0.1
    max_angular_speed: float = 1.0
    max_gripper_speed: float = 0.08
    position_tolerance: float = 0.01
    fine_position_tolerance: float = 0.004
    orientation_tolerance: float = 0.05
    open_width: float = 0.08
    closed_width: float = 0.0
    open_threshold: float = 0.075
    grasp_settle_time: float = 0.3
    stall_time: float = 0.2
    stall_width: float = 0.0005
    release_time: float = 0.6
    reach_center: tuple[float, float, float] = (0.0, 0.0, 0.333)
    reach_radius: float = 0.855
    tool_length: float = 0.2104
    min_goal_height: float = 0.01

    def __post_init__(self) -> None:
        for name in ("pick_position", "place_position", "reach_center"):
            object.__setattr__(self, name, _vector(name, getattr(self, name), 3))
        for name in ("pick_orientation", "place_orientation"):
            quat = as_unit_quaternion(name, _vector(name, getattr(self, name), 4))
            object.__setattr__(self, name, tuple(float(v) for v in quat))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise PolicyError(f"seed must be an int, got {self.seed!r}")
        for name, (low, high) in RANGES.items():
            value = getattr(self, name)
            if name != "seed":
                value = _finite(name, value)
            if not low <= value <= high:
                raise PolicyError(f"{name} must be in [{low}, {high}], got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        for name in _POSITIVE:
            value = _finite(name, getattr(self, name))
            if value <= 0.0:
                raise PolicyError(f"{name} must be > 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        for name in _NON_NEGATIVE:
            value = _finite(name, getattr(self, name))
            if value < 0.0:
                raise PolicyError(f"{name} must be >= 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if not self.closed_width < self.open_threshold <= self.open_width:
            raise PolicyError(
                f"need closed_width < open_threshold <= open_width, got {self.closed_width}, "
                f"{self.open_threshold}, {self.open_width}"
            )
        if self.max_approach_speed > self.max_linear_speed:
            raise PolicyError(
                f"max_approach_speed {self.max_approach_speed} exceeds max_linear_speed "
                f"{self.max_linear_speed}"
            )
        for name, position, orientation in self.nominal_waypoints():
            self._check_reach(name, position, orientation)

    def nominal_waypoints(self) -> tuple[tuple[str, np.ndarray, tuple[float, ...]], ...]:
        """(name, position (3,), orientation) of every goal before the noise is drawn."""
        pick = np.asarray(self.pick_position)
        place = np.asarray(self.place_position)
        carry_z = pick[2] + self.lift_height
        return (
            (
                "above_pick",
                pick + np.array([0.0, 0.0, self.approach_height]),
                self.pick_orientation,
            ),
            ("pick", pick, self.pick_orientation),
            ("lift", pick + np.array([0.0, 0.0, self.lift_height]), self.pick_orientation),
            ("carry", np.array([place[0], place[1], carry_z]), self.place_orientation),
            ("place", place, self.place_orientation),
        )

    def _check_reach(self, name: str, position: np.ndarray, orientation: tuple[float, ...]) -> None:
        # The goal must stay reachable for every draw of the noise, hence the worst-case corner.
        slack = self.goal_noise * math.sqrt(3.0)
        x, y, z, w = orientation
        tool_z = np.array(
            [2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)]
        )
        wrist = position - self.tool_length * tool_z
        distance = float(np.linalg.norm(wrist - np.asarray(self.reach_center)))
        if distance + slack > self.reach_radius:
            raise PolicyError(
                f"{name} goal {position.round(3).tolist()} is out of reach: its wrist is "
                f"{distance:.3f} m (+{slack:.3f} m noise) from the shoulder "
                f"{list(self.reach_center)}, beyond reach_radius {self.reach_radius} m"
            )
        if position[2] - self.goal_noise < self.min_goal_height:
            raise PolicyError(
                f"{name} goal {position.round(3).tolist()} is below min_goal_height "
                f"{self.min_goal_height} m (with {self.goal_noise} m noise)"
            )
