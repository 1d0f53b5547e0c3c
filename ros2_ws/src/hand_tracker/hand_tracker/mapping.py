"""Camera-to-robot mapping of the hand's velocity: axis mapping, gains, dead band, limits.

The axis map is a signed permutation written robot axis by robot axis, e.g. "-z,x,-y" means
robot x = -camera z, robot y = camera x, robot z = -camera y. Camera axes are the optical frame
(x right in the image, y down, z away from the camera); robot axes are those of `panda_link0`
(x forward, y left, z up). The default "-z,x,-y" suits a camera in front of the operator looking
back at them, the operator facing the same way as the robot: hand towards the camera moves the
end effector forward, hand to the operator's left (image right) moves it left, hand up moves it up.

Linear velocity is a vector: v_R = k_v M v_C. Angular velocity is a pseudovector, so under a
mirroring map (det M = -1) it also flips: w_R = k_w det(M) M w_C; a mirrored map thus moves the
robot like the mirror image of the hand.

Dead band and limits, after the gains: ``we_common.twist_shaping`` (each component shrinks
towards zero by its dead band, then the linear and angular norms are limited), the one shaping
the simulated operator's tracker-noise profile applies too; the defaults are its defaults.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np
import numpy.typing as npt
from we_common.twist_shaping import TwistShaping, dead_band

from .errors import HandTrackerError
from .ranges import NON_NEGATIVE, Bounds, check_ranges

__all__ = ["DEFAULT_AXIS_MAP", "TwistMapping", "dead_band", "parse_axis_map"]

DEFAULT_AXIS_MAP = "-z,x,-y"
_AXES = {"x": 0, "y": 1, "z": 2}


def parse_axis_map(spec: str) -> npt.NDArray[np.float64]:
    """The 3x3 signed permutation matrix M (robot = M camera) of an axis map such as "-z,x,-y"."""
    parts = [p.strip().lower() for p in str(spec).split(",")]
    matrix = np.zeros((3, 3))
    used: set[str] = set()
    if len(parts) != 3:
        raise HandTrackerError(f"axis map needs three comma-separated axes, got {spec!r}")
    for row, part in enumerate(parts):
        sign = -1.0 if part.startswith("-") else 1.0
        axis = part.lstrip("+-")
        if axis not in _AXES or axis in used or part.count("-") + part.count("+") > 1:
            raise HandTrackerError(
                f"axis map {spec!r}: each of x, y, z once, optionally signed; bad entry {part!r}"
            )
        used.add(axis)
        matrix[row, _AXES[axis]] = sign
    return matrix


_SHAPING = TwistShaping()


@dataclass(frozen=True)
class TwistMapping:
    """Maps the hand's camera-frame velocity to the robot command.

    axis_map: see the module docstring. linear_gain, angular_gain: robot m/s per hand m/s and
    robot rad/s per hand rad/s. gripper_gain: gripper opening (m) per unit of aperture, so the
    gripper velocity (m/s) is gripper_gain * d(aperture)/dt. dead_band_linear (m/s),
    dead_band_angular (rad/s), dead_band_gripper (m/s): soft thresholds after the gains.
    max_linear_speed (m/s), max_angular_speed (rad/s), max_gripper_speed (m/s): limits.
    """

    axis_map: str = DEFAULT_AXIS_MAP
    linear_gain: float = 1.0
    angular_gain: float = 1.0
    gripper_gain: float = 0.08
    dead_band_linear: float = _SHAPING.dead_band_linear
    dead_band_angular: float = _SHAPING.dead_band_angular
    dead_band_gripper: float = _SHAPING.dead_band_gripper
    max_linear_speed: float = _SHAPING.max_linear_speed
    max_angular_speed: float = _SHAPING.max_angular_speed
    max_gripper_speed: float = _SHAPING.max_gripper_speed

    RANGES: ClassVar[Mapping[str, Bounds]] = {
        name: NON_NEGATIVE
        for name in (
            "linear_gain",
            "angular_gain",
            "gripper_gain",
            "dead_band_linear",
            "dead_band_angular",
            "dead_band_gripper",
            "max_linear_speed",
            "max_angular_speed",
            "max_gripper_speed",
        )
    }

    def __post_init__(self) -> None:
        check_ranges(self, self.RANGES)
        object.__setattr__(self, "_matrix", parse_axis_map(self.axis_map))
        shaping = TwistShaping(**{f.name: getattr(self, f.name) for f in fields(TwistShaping)})
        object.__setattr__(self, "_shaping", shaping)

    @property
    def shaping(self) -> TwistShaping:
        """The dead bands and limits applied after the gains."""
        return self._shaping  # type: ignore[attr-defined]

    @property
    def matrix(self) -> npt.NDArray[np.float64]:
        """M, robot = M camera."""
        return self._matrix.copy()  # type: ignore[attr-defined]

    def twist(self, v_cam: npt.ArrayLike, w_cam: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Robot twist (6,) [vx, vy, vz (m/s), wx, wy, wz (rad/s)] from camera-frame velocities."""
        M = self._matrix  # type: ignore[attr-defined]
        v_r = self.linear_gain * (M @ np.asarray(v_cam, dtype=np.float64))
        w_r = self.angular_gain * np.linalg.det(M) * (M @ np.asarray(w_cam, dtype=np.float64))
        return self.shaping.twist(v_r, w_r)

    def gripper_velocity(self, aperture_rate: float) -> float:
        """Gripper opening velocity (m/s, positive opens) from d(aperture)/dt (1/s)."""
        return self.shaping.gripper(self.gripper_gain * aperture_rate)
