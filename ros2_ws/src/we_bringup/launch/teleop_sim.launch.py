"""The whole shared-control pipeline on the simulated arm, in namespace /teleop.

    operator --human_twist, human_gripper--> we_filter --filtered_twist, filtered_gripper-->
    robot_policy --robot_twist, robot_gripper--^         sim_robot --ee_pose, gripper_opening-->
    robot_policy and the operator (closing the loop)

The operator is ``operator:=model`` (the default, as ``we_pipeline``'s: sim_operator, the
evaluation's operator model) or ``operator:=hand`` (hand_tracker on ``source``). The nodes, their
parameter files (we_bringup's ``config/<node>.yaml``), the namespace, remaps and which parameter
takes which launch argument come from ``we_bringup.pipeline.OPERATORS``, the descriptions
``we_pipeline --operator`` (the runner for installs without ``ros2 launch``) reads too; the
launch description is built by :func:`we_bringup.launching.pipeline_launch_description`. A launch
argument given on the command line overrides its parameter on top of each node's file; one not
given only fills in what the file leaves unset (its default is below the file).

    ros2 launch we_bringup teleop_sim.launch.py                  # the simulated operator, headless
    ros2 launch we_bringup teleop_sim.launch.py operator:=hand   # hand_tracker on webcam 0
    ros2 launch we_bringup teleop_sim.launch.py operator:=hand source:=/path/to/hand.mp4 loop:=true
    ros2 launch we_bringup teleop_sim.launch.py mode:=mda gui:=true use_sim_time:=true
"""

from we_bringup.launching import pipeline_launch_description


def generate_launch_description():
    return pipeline_launch_description()
