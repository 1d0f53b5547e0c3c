"""The task as the simulated operator knows it: the true geometry it steers by.

:func:`scene_task` is the task of the scene of ``we_common.scene_layout`` (the scene sim_robot
builds and the planner's nominal goals), seen from the object's and the bin's true positions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from we_common.geometry import vector_norm
from we_common.scene_layout import GRIPPER_DOWN_XYZW, PICK_POSITION, PLACE_POSITION

from sim_operator.errors import SimOperatorError

__all__ = ["APPROACH_HEIGHT", "LIFT_HEIGHT", "OperatorTask", "scene_task"]

FloatArray = npt.NDArray[np.float64]

APPROACH_HEIGHT = 0.10
"""A person's approach point (m) above the grasp point (not the planner's waypoint)."""
LIFT_HEIGHT = 0.20
"""How far (m) a person lifts the object above the grasp point: clear of the 7 cm holder."""


@dataclass(frozen=True)
class OperatorTask:
    """The true task geometry the operator steers by (base frame ``panda_link0``, m).

    Attributes:
        grasp_offset: End-effector grasp point minus object position (m).
        approach_height: Height (m) above the grasp point of the pre-grasp waypoint.
        lift_height: Height (m) above the grasp point to lift the object to.
        place_offset: End-effector release point minus bin position (m).
        grasp_quaternion: The planner's nominal grasp orientation, quaternion ``[x, y, z, w]``.
        closed_opening: Finger opening (m) below which the operator considers the hand closed.
        open_opening: Finger opening (m) above which the operator considers the hand open.
        grasp_hold: Distance (m) between object and grasp point beyond which the object is seen
            as not held.
    """

    grasp_offset: FloatArray
    approach_height: float
    lift_height: float
    place_offset: FloatArray
    grasp_quaternion: FloatArray
    closed_opening: float = 0.03
    open_opening: float = 0.07
    grasp_hold: float = 0.05

    def __post_init__(self) -> None:
        for name, shape in (("grasp_offset", 3), ("place_offset", 3), ("grasp_quaternion", 4)):
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            if arr.shape != (shape,) or not np.all(np.isfinite(arr)):
                raise SimOperatorError(
                    f"operator task {name}={arr!r} must be {shape} finite values"
                )
            object.__setattr__(self, name, arr)
        norm = vector_norm(self.grasp_quaternion)
        if norm < 1e-9:
            raise SimOperatorError("operator task grasp_quaternion must not be zero")
        object.__setattr__(self, "grasp_quaternion", self.grasp_quaternion / norm)
        for name in ("approach_height", "lift_height", "grasp_hold"):
            if not math.isfinite(getattr(self, name)) or getattr(self, name) <= 0.0:
                raise SimOperatorError(f"operator task {name}={getattr(self, name)!r} must be > 0")
        if not 0.0 <= self.closed_opening < self.open_opening:
            raise SimOperatorError(
                f"operator task needs 0 <= closed_opening ({self.closed_opening!r}) "
                f"< open_opening ({self.open_opening!r})"
            )


def scene_task(object_position: npt.ArrayLike, bin_position: npt.ArrayLike) -> OperatorTask:
    """The true task geometry, from the object's and the bin's true positions at the start
    (m, base frame ``panda_link0``).

    The grasp point is the scene's (``we_common.scene_layout.PICK_POSITION``) relative to the
    object's position; the release point is the scene's ``PLACE_POSITION`` relative to the bin's.
    Approach and lift heights are a person's (:data:`APPROACH_HEIGHT`, :data:`LIFT_HEIGHT`), then
    straight over the bin; the grasp orientation is the scene's (gripper pointing down).
    """
    return OperatorTask(
        grasp_offset=np.asarray(PICK_POSITION) - np.asarray(object_position, dtype=np.float64),
        approach_height=APPROACH_HEIGHT,
        lift_height=LIFT_HEIGHT,
        place_offset=np.asarray(PLACE_POSITION) - np.asarray(bin_position, dtype=np.float64),
        grasp_quaternion=np.asarray(GRIPPER_DOWN_XYZW, dtype=np.float64),
    )
