# MoveIt Servo overlay for we_filter_node's output (ROS 2 Jazzy, moveit_servo's ServoNode).
# Load it after your robot's Servo parameters (the last file wins), e.g.
#   ros2 run moveit_servo servo_node --ros-args <your parameters> \
#       --params-file install/we_bringup/share/we_bringup/config/servo_overlay.yaml
# or put it last in the parameters=[...] of your Servo launch file. ServoNode reads its parameters
# under the prefix moveit_servo (moveit_servo's demo_ros_api.launch.py), as nested here.
# Names, types and defaults: moveit2, moveit_ros/moveit_servo/config/servo_parameters.yaml
# (tests/test_servo_recipe.py keeps the list it is checked against).
#
# There is no robot_link_command_frame in Jazzy's Servo (it was the old Servo's): Servo takes each
# command's header.frame_id and transforms it into its planning frame. we_filter_node stamps its
# output with the operator's frame (hand_tracker's robot_frame, panda_link0; real_arm.launch.py's
# frame_id), so keep that frame one Servo knows.
/**/servo_node:
  ros__parameters:
    moveit_servo:
      # m/s and rad/s, what we_filter_node publishes (the default "unitless" reads [-1, 1]).
      command_in_type: "speed_units"
      # Where real_arm.launch.py sends filtered_twist: /servo_node/delta_twist_cmds.
      cartesian_command_in_topic: "~/delta_twist_cmds"
      # A command older than this (s) halts Servo. we_filter_node repeats its command at least
      # every max_output_gap_s (0.05 s) until the final zero of a stop, so 0.1 s tolerates one
      # lost repeat and still halts the arm 0.1 s after the filter falls silent or dies.
      incoming_command_timeout: 0.1
      # Servo's own cycle (s): 100 Hz, smoothing each filter output into a ramp at this rate.
      publish_period: 0.01
      # "Max linear [angular] velocity in m/s [rad/s] if using speed units" (servo_parameters.yaml):
      # the Panda profile's limits (config/panda.yaml), so that we_filter's own clamp is the one
      # that acts; lower both for another arm.
      scale:
        linear: 1.53
        rotational: 2.25
