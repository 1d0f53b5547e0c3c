"""The whole shared-control pipeline on the simulated arm, in namespace /teleop.

    hand_tracker --human_twist, human_gripper--> we_filter --filtered_twist, filtered_gripper-->
    robot_policy --robot_twist, robot_gripper--^            sim_robot --ee_pose, gripper_opening-->
    robot_policy (closing the loop)

It lives in sim_robot, the package at the top of the dependency graph (sim_robot depends on
we_filter, robot_policy and hand_tracker; none of them depends on it).

Each node reads its own parameter file (``<package>/config/<node>.yaml``); the launch arguments
below override single parameters on top of it.

    ros2 launch sim_robot teleop_sim.launch.py                              # webcam 0, headless
    ros2 launch sim_robot teleop_sim.launch.py source:=/path/to/hand.mp4 loop:=true mode:=mda
    ros2 launch sim_robot teleop_sim.launch.py source:=/path/to/images/ gui:=true use_sim_time:=true
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

NAMESPACE = "teleop"
FILTER_MODES = ["we", "mda", "ocip_robot", "passthrough"]


def _config(package: str, filename: str) -> PathJoinSubstitution:
    return PathJoinSubstitution([FindPackageShare(package), "config", filename])


def generate_launch_description() -> LaunchDescription:
    mode = LaunchConfiguration("mode")
    source = LaunchConfiguration("source")
    loop = LaunchConfiguration("loop")
    gui = LaunchConfiguration("gui")
    use_sim_time = LaunchConfiguration("use_sim_time")
    # Typed explicitly: launch would read "0" as an int and "true" as a bool, and a parameter
    # declared as a string or a bool refuses the other type.
    sim_time = {"use_sim_time": ParameterValue(use_sim_time, value_type=bool)}

    arguments = [
        DeclareLaunchArgument(
            "mode",
            default_value="we",
            choices=FILTER_MODES,
            description="Shared-control filter of we_filter_node",
        ),
        DeclareLaunchArgument(
            "source",
            default_value="0",
            description="Hand video: a camera device index, a video file, or a folder of images",
        ),
        DeclareLaunchArgument(
            "loop",
            default_value="false",
            choices=["true", "false"],
            description="Restart a video file or image folder when it ends",
        ),
        DeclareLaunchArgument(
            "gui",
            default_value="false",
            choices=["true", "false"],
            description="Open the PyBullet window (false: headless DIRECT mode)",
        ),
        DeclareLaunchArgument(
            "use_sim_time",
            default_value="false",
            choices=["true", "false"],
            description="Run every node on the simulator's /clock (published by sim_robot)",
        ),
    ]

    nodes = [
        Node(
            package="sim_robot",
            executable="sim_robot_node",
            name="sim_robot",
            namespace=NAMESPACE,
            output="screen",
            # The clock source: it publishes /clock and stamps with the simulated time itself, so
            # it does not follow /clock (use_sim_time) like the others.
            parameters=[
                _config("sim_robot", "sim_robot.yaml"),
                {
                    "gui": ParameterValue(gui, value_type=bool),
                    "publish_clock": ParameterValue(use_sim_time, value_type=bool),
                },
            ],
        ),
        Node(
            package="robot_policy",
            executable="robot_policy_node",
            name="robot_policy",
            namespace=NAMESPACE,
            output="screen",
            parameters=[_config("robot_policy", "robot_policy.yaml"), sim_time],
        ),
        Node(
            package="we_filter",
            executable="we_filter_node",
            name="we_filter",
            namespace=NAMESPACE,
            output="screen",
            parameters=[
                _config("we_filter", "we_filter.yaml"),
                {"mode": ParameterValue(mode, value_type=str)},
                sim_time,
            ],
        ),
        Node(
            package="hand_tracker",
            executable="hand_tracker_node",
            name="hand_tracker",
            namespace=NAMESPACE,
            output="screen",
            parameters=[
                _config("hand_tracker", "hand_tracker.yaml"),
                {
                    "source": ParameterValue(source, value_type=str),
                    "source_loop": ParameterValue(loop, value_type=bool),
                },
                sim_time,
            ],
        ),
    ]
    return LaunchDescription(arguments + nodes)
