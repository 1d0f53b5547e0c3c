"""The operator's hand, the planner and the filter for a real arm behind MoveIt Servo (/teleop).

    hand_tracker --human_twist, hand_tracked--> we_filter --filtered_twist-->
    robot_policy --robot_twist------------------^            /servo_node/delta_twist_cmds
    (robot_policy's ee_pose and gripper_opening come from your arm's drivers)

Start MoveIt Servo first with your robot's MoveIt configuration and we_bringup's
config/servo_overlay.yaml after Servo's own parameters (speed units, the command topic and
timeout), switch it to twist commands, then this file. The nodes, their files and arguments come
from ``we_bringup.real_arm``; the launch description is built by
:func:`we_bringup.launching.real_arm_launch_description`. we_filter's parameters, lowest first:
config/we_filter.yaml, the defaults of the arguments you did not give, the robot profile
(config/<robot_profile>.yaml; generic by default, the conservative one), your params_file, the
arguments you gave. See docs/ros.md, "Drop-in on a real arm with MoveIt Servo".

    ros2 launch we_bringup real_arm.launch.py robot_profile:=panda
    ros2 launch we_bringup real_arm.launch.py robot_profile:=panda source:=2 mode:=mda
    ros2 launch we_bringup real_arm.launch.py params_file:=$HOME/my_filter.yaml frame_id:=base_link
"""

from we_bringup.launching import real_arm_launch_description


def generate_launch_description():
    return real_arm_launch_description()
