"""sim_robot: a PyBullet Franka Panda stand-in for the arm, with its task monitor.

``PandaSim`` runs one pick-and-place episode (twist + gripper velocity in, ``Observation`` and
``TaskStatus`` out); ``sim_robot.session`` holds the ROS-free message handling of the node.
"""

from sim_robot.config import BASE_FRAME, GRIPPER_DOWN_XYZW, CameraConfig, SceneLayout, SimConfig
from sim_robot.errors import SimRobotError
from sim_robot.monitor import TaskStatus
from sim_robot.observation import Observation
from sim_robot.sim import AppliedCommand, PandaSim

__all__ = [
    "BASE_FRAME",
    "GRIPPER_DOWN_XYZW",
    "AppliedCommand",
    "CameraConfig",
    "Observation",
    "PandaSim",
    "SceneLayout",
    "SimConfig",
    "SimRobotError",
    "TaskStatus",
]
