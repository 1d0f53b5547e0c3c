# Robot profile: generic (the default). Conservative Cartesian limits of we_filter_node's output
# for an arm this project knows nothing about. Apply it after the node's own parameter file:
# ros2 launch we_bringup real_arm.launch.py (robot_profile:=generic is the default), or
# --params-file config/we_filter.yaml --params-file config/generic.yaml.
#
# Speed: 0.25 m/s, the reduced speed of ISO 10218-1 for an operator near the arm, and 0.5 rad/s.
# Acceleration: a stop from full speed ramps down in 0.1 s (0.25 / 2.5, 0.5 / 5.0), within the
# filter's 0.15 s bound on a stop ramp. Jerk: full acceleration is reached in 25 ms
# (2.5 / 100, 5.0 / 200). Every value is at most the Panda profile's (panda.yaml). Raise them
# only for an arm whose limits you know.
/**/we_filter:
  ros__parameters:
    max_linear: 0.25  # m/s
    max_angular: 0.5  # rad/s
    max_linear_accel: 2.5  # m/s^2
    max_angular_accel: 5.0  # rad/s^2
    max_linear_jerk: 100.0  # m/s^3
    max_angular_jerk: 200.0  # rad/s^3
