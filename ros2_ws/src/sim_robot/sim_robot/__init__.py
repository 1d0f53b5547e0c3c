"""sim_robot: a PyBullet Franka Panda stand-in for the arm, with its task monitor, and its node.

``PandaSim`` runs one pick-and-place episode (twist + gripper velocity in, ``Observation`` and
``TaskStatus`` out); ``SimSession`` (``sim_robot.session``) holds the node's rules on top of it
(frame checks, refusal, per-input timeouts, clamping, clock, camera rate) as plain data, for the
node and for callers without ROS; ``sim_robot.messages`` converts that plain data to and from the
node's messages.
"""

from sim_robot.config import BASE_FRAME, GRIPPER_DOWN_XYZW, CameraConfig, SceneLayout, SimConfig
from sim_robot.errors import SimRobotError
from sim_robot.monitor import TaskStatus
from sim_robot.observation import Observation
from sim_robot.session import SimSession, SimSessionConfig
from sim_robot.sim import AppliedCommand, PandaSim

__all__ = [
    "BASE_FRAME",
    "GRIPPER_DOWN_XYZW",
    "AppliedCommand",
    "CameraConfig",
    "Observation",
    "PandaSim",
    "SceneLayout",
    "SimSessionConfig",
    "SimConfig",
    "SimRobotError",
    "SimSession",
    "TaskStatus",
]
