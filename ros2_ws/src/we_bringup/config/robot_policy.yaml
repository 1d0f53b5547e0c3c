# robot_policy node parameters (defaults). Every one is read once at start-up.
# DOUBLE parameters need a decimal point. Ranges in brackets; see docs/robot_policy.md.
# The goals are in panda_link0 and match the sim_robot scene; place them for your own cell.
/**/robot_policy:
  ros__parameters:
    # Rate (Hz) at which robot_twist and robot_gripper are published.  [1.0, 500.0]
    rate_hz: 60.0
    # Pose or opening older than this (s) makes the output zero.  [0.01, 10.0]
    state_timeout_s: 0.5
    # Grasp point [x, y, z] (m, panda_link0) of the object.
    pick_position_m: [0.55, -0.15, 0.16]
    # Tool quaternion [x, y, z, w] at the grasp (default: pointing down).
    pick_orientation: [1.0, 0.0, 0.0, 0.0]
    # Release point [x, y, z] (m) above the bin.
    place_position_m: [0.45, 0.3, 0.3]
    # Tool quaternion [x, y, z, w] at the release.
    place_orientation: [1.0, 0.0, 0.0, 0.0]
    # Height (m) above the pick pose of the approach waypoint.  [0.01, 0.5]
    approach_height_m: 0.12
    # Height (m) above the pick pose to lift to and carry at.  [0.01, 0.6]
    lift_height_m: 0.2
    # Half-width (m) of the uniform per-axis error on the pick and place positions (what the planner believes).  [0.0, 0.1]
    goal_noise_m: 0.02
    # Base seed of the run: episode k draws its goal noise from we_common.episode_seeds(seed, k), as the offline evaluation's episode k does.  [0, 2147483647]
    seed: 0
    # Proportional gain K_p (1/s) on the position error.  [0.01, 50.0]
    k_position: 3.0
    # Proportional gain K_R (1/s) on the orientation error.  [0.01, 50.0]
    k_orientation: 3.0
    # Proportional gain K_g (1/s) on the opening error.  [0.01, 100.0]
    k_gripper: 5.0
    # Limit (m/s) on the norm of the linear velocity.  [0.001, 2.0]
    max_linear: 0.25
    # Limit (m/s) while descending, lifting and lowering into the bin.  [0.001, 2.0]
    max_approach_linear: 0.1
    # Limit (rad/s) on the norm of the angular velocity.  [0.001, 6.0]
    max_angular: 1.0
    # Limit (m/s) on the gripper opening velocity.  [0.001, 0.2]
    max_gripper: 0.08
    # Distance (m) at which a waypoint counts as reached.  [0.0001, 0.1]
    position_tolerance_m: 0.01
    # Distance (m) at which the pick pose counts as reached.  [0.0001, 0.1]
    fine_position_tolerance_m: 0.004
    # Angle (rad) at which an orientation counts as reached.  [0.0001, 1.0]
    orientation_tolerance_rad: 0.05
