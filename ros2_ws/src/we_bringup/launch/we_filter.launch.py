"""we_filter_node alone, in namespace /teleop, with config/we_filter.yaml.

Arguments (``we_bringup.pipeline.NODE_LAUNCHES``): ``namespace`` (/teleop), ``params_file``
(we_bringup's config/we_filter.yaml), ``mode`` (the filter), ``use_sim_time`` (false) and
``filtered_twist_topic`` (filtered_twist; e.g. /servo_node/delta_twist_cmds for MoveIt Servo).
An argument given overrides the file; one not given leaves the file's value.

    ros2 launch we_bringup we_filter.launch.py mode:=mda
"""

from we_bringup.launching import node_launch_description


def generate_launch_description():
    return node_launch_description("we_filter")
