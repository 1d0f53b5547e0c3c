# Parameters of the hand_tracker node (docs/hand_tracker.md explains each one).
# The key matches the node in any namespace (the launch files use /teleop).
/**/hand_tracker:
  ros__parameters:
    # input (source: '' reads the hand_camera/image_raw topic)
    source_rate_hz: 30.0
    robot_frame: panda_link0
    camera_frame: hand_camera_optical_frame
    publish_image: false
    use_depth: false
    depth_scale: 0.001
    depth_max_age_s: 0.05
    # MediaPipe (tracking mode)
    model_complexity: 1
    min_detection_confidence: 0.5
    min_tracking_confidence: 0.5
    detection_width: 0
    # palm model
    horizontal_fov_deg: 60.0
    palm_size_m: 0.08
    aperture_closed_ratio: 0.5
    aperture_open_ratio: 1.2
    # One Euro smoothing
    min_cutoff_hz: 1.5
    beta: 0.5
    d_cutoff_hz: 1.0
    # camera-to-robot mapping: robot x, y, z as signed camera optical axes
    axis_map: "-z,x,-y"
    linear_gain: 1.0
    angular_gain: 1.0
    gripper_gain: 0.08
    dead_band_linear: 0.01
    dead_band_angular: 0.05
    dead_band_gripper: 0.005
    max_linear: 0.25
    max_angular: 1.0
    max_gripper: 0.1
    # clutch
    max_frame_gap_s: 0.5
    max_hand_linear: 3.0
    engage_frames: 5
