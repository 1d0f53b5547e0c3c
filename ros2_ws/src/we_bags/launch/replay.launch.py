"""Play a recorded bag's filter inputs into a live we_filter_node and record what it publishes.

    ros2 launch we_bags replay.launch.py bag:=/path/to/input_bag
    ros2 launch we_bags replay.launch.py bag:=in output:=out mode:=mda rate:=0.5
    ros2 launch we_bags replay.launch.py bag:=in topics:="human_twist robot_twist"

Only the node's inputs in namespace /teleop are played (``human_twist``, ``robot_twist``,
``human_gripper``, ``robot_gripper``, ``hand_tracked``; :data:`we_bags.play_topics.
DEFAULT_PLAY_TOPICS`), whatever else the bag holds: never its recorded ``/clock``, its
``/diagnostics`` or the filter's recorded outputs. ``topics`` (space- or comma-separated; names
without ``/`` are in /teleop) changes the list; the clock and the outputs are refused there too.
``ros2 bag play --clock`` publishes the bag's time on /clock and the node runs on it
(``use_sim_time``), so its timeouts see the recorded timing. ``params_file`` (optional) is the
node's parameter file; ``mode``, when given, overrides it. The outputs are recorded to ``output``
(mcap); the launch ends a moment after the bag has played, and the recorder then closes the bag.
The offline ``we_filter_replay`` computes the same outputs without ROS.
"""

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    ExecuteProcess,
    OpaqueFunction,
    RegisterEventHandler,
    TimerAction,
)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from we_bags.play_topics import DEFAULT_PLAY_TOPICS, FILTER_OUTPUTS, play_command, play_topics
from we_filter.parameters import NODE_MODES

NAMESPACE = "teleop"
RECORDED_TOPICS = [*FILTER_OUTPUTS, "/diagnostics"]


def _node_and_player(context):
    """The node (its parameter file, then the arguments given) and the player of the topics."""
    value = context.perform_substitution
    mode = value(LaunchConfiguration("mode"))
    if mode and mode not in NODE_MODES:
        raise ValueError(f"mode {mode!r} is not one of {', '.join(NODE_MODES)}")
    params_file = value(LaunchConfiguration("params_file"))
    overrides = {"use_sim_time": True, **({"mode": mode} if mode else {})}
    node = Node(
        package="we_filter",
        executable="we_filter_node",
        name="we_filter",
        namespace=NAMESPACE,
        output="screen",
        parameters=[*([params_file] if params_file else []), overrides],
    )
    play = ExecuteProcess(
        cmd=play_command(
            value(LaunchConfiguration("bag")),
            play_topics(value(LaunchConfiguration("topics"))),
            value(LaunchConfiguration("rate")),
            value(LaunchConfiguration("start_delay")),
        ),
        output="screen",
    )
    actions = [node, play]
    if value(LaunchConfiguration("stop_when_played")) == "true":
        # Let the last outputs reach the recorder before shutting down (SIGINT closes the bag).
        shutdown = EmitEvent(event=Shutdown(reason="the bag has played"))
        actions.append(
            RegisterEventHandler(
                OnProcessExit(
                    target_action=play, on_exit=[TimerAction(period=1.0, actions=[shutdown])]
                )
            )
        )
    return actions


def generate_launch_description() -> LaunchDescription:
    bag = LaunchConfiguration("bag")
    arguments = [
        DeclareLaunchArgument("bag", description="Input bag (directory) to play"),
        DeclareLaunchArgument(
            "output",
            default_value=[bag, "_filtered"],
            description="Bag directory to record the filter's outputs into (must not exist)",
        ),
        DeclareLaunchArgument(
            "topics",
            default_value=" ".join(DEFAULT_PLAY_TOPICS),
            description="Topics of the bag to play (space- or comma-separated; without a leading "
            "/ in /teleop); never /clock, /diagnostics or the filter's outputs",
        ),
        DeclareLaunchArgument(
            "mode",
            default_value="",
            choices=["", *NODE_MODES],
            description="Filter mode (empty: the parameter file's, else the node's default)",
        ),
        DeclareLaunchArgument(
            "params_file", default_value="", description="Parameter file of the node (optional)"
        ),
        DeclareLaunchArgument("rate", default_value="1.0", description="Playback rate factor"),
        DeclareLaunchArgument(
            "start_delay",
            default_value="2.0",
            description="Seconds before playback starts, so that the node and the recorder "
            "have discovered each other",
        ),
        DeclareLaunchArgument(
            "stop_when_played",
            default_value="true",
            choices=["true", "false"],
            description="End the launch (and close the recorded bag) once the bag has played",
        ),
    ]
    record = ExecuteProcess(
        cmd=[
            "ros2", "bag", "record", "--storage", "mcap",
            "--output", LaunchConfiguration("output"),
            *RECORDED_TOPICS,
        ],
        output="screen",
    )  # fmt: skip
    return LaunchDescription([*arguments, record, OpaqueFunction(function=_node_and_player)])
