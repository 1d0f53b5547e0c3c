"""Task monitor of the pick-and-place episode: grasped, lifted, in the bin, knocked over, done.

Plain data in (the object's pose and contacts at a simulated time), a frozen ``TaskStatus`` out;
no simulator here. Definitions, all in the base frame:

- holding: now, both fingers touch the object with the gripper open by at least half the
  object's thinner side (closed fingers pushing it are not a grasp). For the failures below a
  hold lost for less than ``grasp_hold_time`` still counts, so contact flicker is not mistaken
  for a release.
- grasped (latched): holding at some time during the episode. A successful episode ends with the
  object released in the bin, so holding is false then while grasped stays true.
- lifted (latched): holding with the object's bottom above the holder's rim.
- in the bin: the object's centre inside the bin's footprint, below its rim plus half the
  object's length, and no part of the robot touching it.
- knocked over (failure): before it was lifted, the object not held and either tilted more
  than ``tilt_threshold`` from upright or out of the holder.
- dropped (failure): after it was lifted, released outside the bin and come to rest (or off the
  table).
- success: in the bin and at rest for ``settle_time``.
- timeout (failure): ``time_limit`` reached first.
Once succeeded or failed, the status is frozen until ``reset``.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass

import numpy as np
import numpy.typing as npt

from sim_robot.config import SceneLayout
from sim_robot.errors import SimRobotError

__all__ = ["ObjectState", "TaskMonitor", "TaskStatus", "tilt_of"]

_FLOOR_MARGIN = 0.05  # m below the table top: the object has fallen off the table
_HOLDER_TOLERANCE = 0.01  # m of slack around the holder's inner walls and rim


def tilt_of(orientation_xyzw: npt.ArrayLike) -> float:
    """Angle (rad) between a body's z axis and the base z axis (unit quaternion x, y, z, w)."""
    x, y, _, _ = np.asarray(orientation_xyzw, dtype=float)
    cos_tilt = 1.0 - 2.0 * (x * x + y * y)  # R[2, 2]
    return math.acos(max(-1.0, min(1.0, cos_tilt)))


def _z_axis(orientation_xyzw: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    x, y, z, w = orientation_xyzw
    return np.array([2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)])


@dataclass(frozen=True)
class ObjectState:
    """The object at one instant: pose (m, unit quaternion x, y, z, w), speed (m/s), contacts
    with each finger and with any part of the robot, and the gripper opening (m)."""

    position: npt.NDArray[np.float64]
    orientation: npt.NDArray[np.float64]
    speed: float
    left_finger_contact: bool
    right_finger_contact: bool
    robot_contact: bool
    gripper_opening: float


@dataclass(frozen=True)
class TaskStatus:
    """Where the episode stands. ``elapsed`` is simulated time (s) since the reset; ``grasped``
    is latched (held at some time in the episode), ``holding`` is now (the module docstring)."""

    elapsed: float = 0.0
    grasped: bool = False
    holding: bool = False
    lifted: bool = False
    in_bin: bool = False
    knocked_over: bool = False
    dropped: bool = False
    success: bool = False
    failed: bool = False
    failure_reason: str = ""
    tilt: float = 0.0
    completion_time: float | None = None

    @property
    def done(self) -> bool:
        """True once the episode has succeeded or failed."""
        return self.success or self.failed

    def to_dict(self) -> dict[str, object]:
        """The status as a JSON-ready dict (with ``done``)."""
        data = asdict(self)
        data["done"] = self.done
        return data

    def to_json(self) -> str:
        """The status as a compact JSON object (the ``task_status`` message)."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))


class TaskMonitor:
    """Judges the episode from successive ``ObjectState`` samples (see the module docstring)."""

    def __init__(
        self,
        layout: SceneLayout,
        tilt_threshold: float,
        time_limit: float,
        grasp_hold_time: float = 0.2,
        rest_speed: float = 0.05,
        settle_time: float = 0.2,
    ) -> None:
        for name, value in (
            ("tilt_threshold", tilt_threshold),
            ("time_limit", time_limit),
            ("grasp_hold_time", grasp_hold_time),
            ("rest_speed", rest_speed),
            ("settle_time", settle_time),
        ):
            if not (math.isfinite(value) and value > 0.0):
                raise SimRobotError(f"{name} must be finite and > 0, got {value!r}")
        self._layout = layout
        self._tilt_threshold = float(tilt_threshold)
        self._time_limit = float(time_limit)
        self._grasp_hold_time = float(grasp_hold_time)
        self._rest_speed = float(rest_speed)
        self._settle_time = float(settle_time)
        self._min_grasp_opening = 0.5 * min(layout.object_size[:2])
        self.reset()

    def reset(self) -> None:
        """Back to a fresh episode at simulated time 0."""
        self._status = TaskStatus()
        self._last_grasp_time = -math.inf
        self._rest_in_bin_since: float | None = None

    @property
    def status(self) -> TaskStatus:
        """The latest status."""
        return self._status

    def update(self, t: float, state: ObjectState) -> TaskStatus:
        """Status at simulated time ``t`` (s since reset) given the object's ``state``."""
        if self._status.done:
            return self._status
        layout = self._layout
        position = np.asarray(state.position, dtype=float)
        orientation = np.asarray(state.orientation, dtype=float)
        if position.shape != (3,) or orientation.shape != (4,):
            raise SimRobotError(
                f"object position (3,) and orientation (4,) expected, got {position.shape}, "
                f"{orientation.shape}"
            )
        half_length = layout.object_size[2] / 2.0
        tilt = tilt_of(orientation)
        bottom = position - half_length * _z_axis(orientation)

        holding = (
            state.left_finger_contact
            and state.right_finger_contact
            and state.gripper_opening >= self._min_grasp_opening
        )
        if holding:
            self._last_grasp_time = t
        held = t - self._last_grasp_time <= self._grasp_hold_time
        holder_xy = np.asarray(layout.holder_position)
        in_holder = (
            float(np.max(np.abs(bottom[:2] - holder_xy)))
            <= layout.holder_inner_width / 2.0 + _HOLDER_TOLERANCE
            and bottom[2] <= layout.holder_height + _HOLDER_TOLERANCE
        )
        lifted = self._status.lifted or (
            holding and bottom[2] > layout.holder_height + _HOLDER_TOLERANCE
        )
        bin_xy = np.asarray(layout.bin_position)
        in_bin = (
            float(np.max(np.abs(position[:2] - bin_xy))) <= layout.bin_half_width
            and position[2] <= layout.bin_rim_height + half_length
            and not state.robot_contact
        )
        at_rest = state.speed < self._rest_speed and not state.robot_contact
        off_table = position[2] < -_FLOOR_MARGIN

        knocked_over = not lifted and not held and (tilt > self._tilt_threshold or not in_holder)
        dropped = lifted and not held and not in_bin and (at_rest or off_table)
        if in_bin and at_rest:
            if self._rest_in_bin_since is None:
                self._rest_in_bin_since = t
        else:
            self._rest_in_bin_since = None
        success = (
            self._rest_in_bin_since is not None and t - self._rest_in_bin_since >= self._settle_time
        )
        reason = ""
        if not success:
            if knocked_over:
                reason = "knocked_over"
            elif dropped:
                reason = "dropped"
            elif t >= self._time_limit:
                reason = "timeout"
        self._status = TaskStatus(
            elapsed=float(t),
            grasped=bool(self._status.grasped or holding),
            holding=bool(holding),
            lifted=bool(lifted),
            in_bin=bool(in_bin),
            knocked_over=bool(knocked_over),
            dropped=bool(dropped),
            success=bool(success),
            failed=bool(reason),
            failure_reason=reason,
            tilt=float(tilt),
            completion_time=float(t) if success else None,
        )
        return self._status
