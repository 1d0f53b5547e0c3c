# Parameters of we_filter_node, at their defaults (see docs/we_filter_node.md).
# Launch: ros2 launch we_bringup we_filter.launch.py params_file:=<this file>
# Replay: we_filter_replay IN OUT --ros-args --params-file <this file>
/**/we_filter:
  ros__parameters:
    # Filter: we (WE-Filter), mda (OCIP, zero post-rejection of the whole twist), mda_per_dof (OCIP's sign check and zero per DOF), mda_scaled (mda on the twist in fractions of the default speed limits 0.5 m/s, 1 rad/s), ocip_robot (OCIP, robot post-rejection), passthrough (human action unchanged), we_numeric (Eq. 6 by SLSQP; slower). Changing it resets the state. (one of we, mda, mda_per_dof, mda_scaled, ocip_robot, passthrough, we_numeric)
    mode: "we"
    # Robot mass m_R of the impact model (kg). (in [0.001, 1000.0])
    m_r: 0.5
    # Human (operator) mass m_H of the impact model (effort only). (in [0.0, 1000.0])
    m_h: 0.5
    # Bound on the coefficient of restitution e_R for an admissible human action. (in [0.0, 1000.0])
    e_bound: 1.0
    # Tolerance tol of Eq. 2 (m/s, rad/s): the disagreement that counts as noise. (in [0.0, 1.0])
    tolerance: 0.01
    # A robot twist (or gripper) input this old (s) is stale: the output is zero by then (the twist's ramp at the max_*_accel rates begins early enough to end there). (in [0.01, 10.0])
    robot_timeout_s: 0.2
    # Dead-man: when a human input is this old (s) the arm has stopped (a ramp at the max_*_accel rates that ends there, one zero with them off) and the node holds. At most 1 s. (in [0.01, 1.0])
    human_timeout_s: 0.2
    # Limit on the norm of the output linear velocity (m/s); direction is preserved. At most 3 m/s (libfranka: FR3 3.0, Panda 2.0 m/s). (in [0.0, 3.0])
    max_linear: 0.5
    # Limit on the norm of the output angular velocity (rad/s); direction is preserved. At most 2 pi rad/s (one turn per second; libfranka 2.5 rad/s). (in [0.0, 6.283185307179586])
    max_angular: 1.0
    # Limit on the magnitude of the output gripper opening velocity (m/s). (in [0.0, 1.0])
    max_gripper: 0.1
    # Limit on the rate of change of the output linear velocity (m/s^2): per step, the norm of the change is at most this times the time since the previous command (direction of the change kept); every stop ramps down at this rate. 0: off. At most twice libfranka's Panda 13 m/s^2. (in [0.0, 26.0])
    max_linear_accel: 5.0
    # Limit on the rate of change of the output angular velocity (rad/s^2), as max_linear_accel. 0: off. At most twice libfranka's Panda 25 rad/s^2. (in [0.0, 50.0])
    max_angular_accel: 10.0
    # Limit on the rate of change of the output linear acceleration (m/s^3); a stop follows an S-curve. Needs max_linear_accel > 0. 0: off. (in [0.0, 13000.0])
    max_linear_jerk: 0.0
    # Limit on the rate of change of the output angular acceleration (rad/s^3), as max_linear_jerk. 0: off. (in [0.0, 25000.0])
    max_angular_jerk: 0.0
    # Expected frame of both twist inputs; given to inputs with an empty frame_id. Empty: take the first frame seen.
    frame_id: ""
    # Stamp of the filtered twist: now (node clock at publication, as MoveIt Servo needs) or human (the human input's stamp). (one of now, human)
    output_stamp: "now"
    # human_twist is geometry_msgs/TwistStamped; false: plain geometry_msgs/Twist (teleop_twist_joy, spacenav), stamped on arrival with an empty frame. (read-only: start-up only)
    human_input_stamped: true
    # Continuous output: never silent longer than this (s) from the first filtered twist until the final zero of a stop; the current command is repeated with a fresh stamp. Half of MoveIt Servo's default incoming_command_timeout (0.1 s). (in [0.01, 1.0])
    max_output_gap_s: 0.05
    # Start paused: nothing moves the arm until ~/pause is called with false. (read-only: start-up only)
    start_paused: false
    # QoS of filtered_twist and filtered_gripper: true reliable (KEEP_LAST 10), false best effort. (read-only: start-up only)
    output_reliable: true
    # Number of recent filter steps over which diagnostics report the acceptance ratio. (in [1, 100000])
    diagnostics_window: 100
