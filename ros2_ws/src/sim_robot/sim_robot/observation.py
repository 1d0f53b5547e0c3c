"""What the simulated arm reports after each control tick (base frame ``panda_link0``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ["Observation"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Observation:
    """State of the arm and of the scene at simulated time ``sim_time`` (s since the reset).

    ``ee_position`` (3,) m and ``ee_orientation`` (4,) unit quaternion x, y, z, w of the tool
    centre point ``panda_grasptarget``; ``ee_twist`` (6,) its measured linear (m/s) and angular
    (rad/s) velocity; ``gripper_opening`` (m) the distance between the fingers; ``joint_names``,
    ``joint_positions`` and ``joint_velocities`` the 7 arm joints then the 2 finger joints (rad,
    rad/s, m, m/s). ``object_*`` and ``bin_*`` are the true poses, known to the simulator (and to
    a simulated operator) but not to the planner.
    """

    sim_time: float
    ee_position: FloatArray
    ee_orientation: FloatArray
    ee_twist: FloatArray
    gripper_opening: float
    joint_names: tuple[str, ...]
    joint_positions: FloatArray
    joint_velocities: FloatArray
    object_position: FloatArray
    object_orientation: FloatArray
    bin_position: FloatArray
    bin_orientation: FloatArray
