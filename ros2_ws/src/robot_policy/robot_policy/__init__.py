"""robot_policy: the autonomous pick-and-place planner proposing the robot's action u_R.

ROS-free and simulator-free: ``Planner.step`` maps the tool pose and gripper opening to the 7-D
action ``[vx, vy, vz, wx, wy, wz, g]`` (base frame ``panda_link0``).
"""

from robot_policy.config import GRIPPER_DOWN_XYZW, PlannerConfig
from robot_policy.errors import PolicyError
from robot_policy.planner import Phase, Planner, PlannerOutput

__all__ = ["GRIPPER_DOWN_XYZW", "Phase", "Planner", "PlannerConfig", "PlannerOutput", "PolicyError"]
