# sim_robot node parameters (defaults). Every one is read once at start-up.
# DOUBLE parameters need a decimal point (60.0, not 60). Ranges in brackets; see docs/sim_robot.md.
/**/sim_robot:
  ros__parameters:
    # Base seed of the run: episode k takes its scene (object yaw, arm jitter) from we_common.episode_seeds(seed, k), as the offline evaluation's episode k does.  [0, 2147483647]
    seed: 0
    # Open the PyBullet GUI instead of headless DIRECT mode.
    gui: false
    # Control rate (Hz): commands are applied and state published once per tick; must divide 240.  [1.0, 240.0]
    control_rate_hz: 60.0
    # Simulated seconds per wall-clock second (the tick timer runs at control_rate_hz x this).  [0.01, 100.0]
    real_time_factor: 1.0
    # Publish /clock and stamp every message with the simulated time (run the other nodes with use_sim_time:=true).
    publish_clock: false
    # A twist or gripper input silent this long (s, simulated) is zeroed.  [0.01, 5.0]
    command_timeout_s: 0.25
    # Limit (m/s) on the norm of the tool's linear velocity; beyond it commands are scaled down.  [0.01, 2.0]
    max_linear: 0.5
    # Limit (rad/s) on the norm of the tool's angular velocity.  [0.01, 6.0]
    max_angular: 1.5
    # Limit (m/s) on the finger opening velocity.  [0.001, 0.2]
    max_gripper: 0.1
    # A command above this multiple of a limit is refused (zero twist) instead of clamped.  [1.0, 100.0]
    refuse_factor: 5.0
    # Damping lambda of the damped least squares (m): larger is steadier near singularities, less exact.  [0.001, 1.0]
    dls_damping_m: 0.03
    # Tilt (rad) from upright at which an ungrasped object counts as knocked over.  [0.05, 1.5]
    tilt_threshold_rad: 0.5
    # Simulated seconds after which an episode fails with a timeout.  [1.0, 3600.0]
    time_limit_s: 60.0
    # Camera images per simulated second on camera/image_raw (0 disables it).  [0.0, 30.0]
    camera_rate_hz: 5.0
    # Camera image width (px).  [8, 1024]
    camera_width: 160
    # Camera image height (px).  [8, 1024]
    camera_height: 120
    # Holder centre x (m, panda_link0).  [0.2, 0.8]
    holder_x_m: 0.55
    # Holder centre y (m).  [-0.6, 0.6]
    holder_y_m: -0.15
    # Bin centre x (m).  [0.2, 0.8]
    bin_x_m: 0.45
    # Bin centre y (m).  [-0.6, 0.6]
    bin_y_m: 0.3
    # Half-width (rad) of the seeded random yaw of the object in the holder.  [0.0, 3.14]
    object_yaw_jitter_rad: 0.3
