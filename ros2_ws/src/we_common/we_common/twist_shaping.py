"""The hand tracker's output shaping: a soft dead band per component, then speed limits.

Applied to a command already in the robot frame (m/s, rad/s, gripper m/s), by the hand tracker
after its axis map and gains (``hand_tracker.mapping.TwistMapping``) and by the simulated
operator's tracker-noise profile (``sim_operator``), which publishes as the tracker would: one
implementation for both.

Dead band: each component shrinks towards zero by its dead band (soft threshold
``sign(x) max(|x| - d, 0)``), so jitter below the band gives exactly zero and the command stays
continuous above it. Limits: the linear and angular parts are then scaled down (direction kept)
so that their norms do not exceed the maximum speeds; the gripper velocity is clipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
import numpy.typing as npt

__all__ = ["TwistShaping", "dead_band", "limit_norm"]

FloatArray = npt.NDArray[np.float64]


def dead_band(x: npt.ArrayLike, width: float) -> FloatArray:
    """Soft threshold: components within `width` of zero become 0, the rest move `width` closer."""
    x = np.asarray(x, dtype=np.float64)
    return np.sign(x) * np.maximum(np.abs(x) - width, 0.0)


def limit_norm(x: FloatArray, max_norm: float) -> FloatArray:
    """`x` scaled down to the norm `max_norm` when it is longer (direction kept)."""
    norm = float(np.linalg.norm(x))
    return x * (max_norm / norm) if norm > max_norm else x


@dataclass(frozen=True)
class TwistShaping:
    """Dead bands and limits of a robot-frame command; the hand tracker's defaults.

    dead_band_linear (m/s), dead_band_angular (rad/s), dead_band_gripper (m/s): soft thresholds.
    max_linear_speed (m/s), max_angular_speed (rad/s): limits on the norms of the linear and
    angular parts; max_gripper_speed (m/s): limit on the gripper velocity. All finite, >= 0
    (``ValueError`` names the field otherwise).
    """

    dead_band_linear: float = 0.01
    dead_band_angular: float = 0.05
    dead_band_gripper: float = 0.005
    max_linear_speed: float = 0.25
    max_angular_speed: float = 1.0
    max_gripper_speed: float = 0.1

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{f.name} must be a number, got {value!r}")
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{f.name} must be finite and >= 0, got {value!r}")

    def twist(self, linear: npt.ArrayLike, angular: npt.ArrayLike) -> FloatArray:
        """The shaped twist (6,) [vx, vy, vz (m/s), wx, wy, wz (rad/s)]."""
        v = limit_norm(dead_band(linear, self.dead_band_linear), self.max_linear_speed)
        w = limit_norm(dead_band(angular, self.dead_band_angular), self.max_angular_speed)
        return np.concatenate([v, w])

    def gripper(self, velocity: float) -> float:
        """The shaped gripper velocity (m/s, positive opens)."""
        g = dead_band(np.array([velocity]), self.dead_band_gripper)[0]
        return float(np.clip(g, -self.max_gripper_speed, self.max_gripper_speed))
