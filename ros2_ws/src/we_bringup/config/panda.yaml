# Robot profile: Franka Emika Panda. The Cartesian limits of we_filter_node's output for a Panda
# behind MoveIt Servo (or any driver taking the filtered twist). Apply it after the node's own
# parameter file: ros2 launch we_bringup real_arm.launch.py robot_profile:=panda, or
# --params-file config/we_filter.yaml --params-file config/panda.yaml.
#
# Source: libfranka, include/franka/rate_limiting.h (frankaemika/libfranka, commit 1ba89c2),
# which states the Panda's Cartesian limits as the Franka datasheet does:
#   translation 1.7 m/s, 13 m/s^2, 6500 m/s^3; rotation 2.5 rad/s, 25 rad/s^2, 12500 rad/s^3
# (libfranka itself enforces 1.7 - 0.001 - 3 * 0.001 * 13 = 1.660 m/s and 2.424 rad/s, keeping room
# for 3 lost packets). Some libfranka versions allow 2.0 m/s; this profile stays below both.
# Margin: every value is 0.9 x the datasheet's (10 % below it, so also below libfranka's 1.660 m/s
# and 2.424 rad/s). These bound the filter's output only; the arm's joint limits, Servo's own
# smoothing and its collision and singularity checks still apply, and a step between two filter
# outputs (at 30-100 Hz) is a ramp only after Servo's smoothing at its publish_period.
/**/we_filter:
  ros__parameters:
    max_linear: 1.53  # m/s (0.9 x 1.7)
    max_angular: 2.25  # rad/s (0.9 x 2.5)
    max_linear_accel: 11.7  # m/s^2 (0.9 x 13)
    max_angular_accel: 22.5  # rad/s^2 (0.9 x 25)
    max_linear_jerk: 5850.0  # m/s^3 (0.9 x 6500)
    max_angular_jerk: 11250.0  # rad/s^3 (0.9 x 12500)
