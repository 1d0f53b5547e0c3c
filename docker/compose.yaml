# The WE-Filter pipeline on ROS 2 Jazzy, one node per service (each runs `ros2 run <pkg> <exe>`),
# all in namespace /teleop, headless. From the repository root:
#
#   docker compose -f docker/compose.yaml up --build        # hand input: the video media/hand.mp4
#   HAND_SOURCE=/media/other.mp4 docker compose -f docker/compose.yaml up
#   docker compose -f docker/compose.yaml -f docker/compose.webcam.yaml up   # hand input: /dev/video0
#   docker compose -f docker/compose.yaml run --rm test      # the test suite against real rclpy
#
# Settings (host environment): FILTER_MODE (we | mda | mda_per_dof | mda_scaled | ocip_robot | passthrough | we_numeric, default we),
# HAND_MEDIA_DIR (host folder mounted read-only at /media, default ../media, i.e. media/ in the
# repository), HAND_SOURCE (video file, image folder or device index as the hand tracker sees it,
# default /media/hand.mp4), HAND_SOURCE_LOOP (restart the video at its end, default true; a
# camera ignores it), USE_SIM_TIME (true: sim_robot publishes /clock, every node follows it),
# ROS_DOMAIN_ID (default 0).
name: we_filter

x-ros-node: &ros-node
  image: we_filter:jazzy
  build:
    context: ..
    dockerfile: docker/Dockerfile
  init: true
  restart: "no"
  environment: &ros-env
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}
    RCUTILS_COLORIZED_OUTPUT: "0"

services:
  sim_robot:
    <<: *ros-node
    command:
      - ros2
      - run
      - sim_robot
      - sim_robot_node
      - --ros-args
      - -r
      - __ns:=/teleop
      - --params-file
      - /opt/we_filter/ros2_ws/install/we_bringup/share/we_bringup/config/sim_robot.yaml
      - -p
      - publish_clock:=${USE_SIM_TIME:-false}

  robot_policy:
    <<: *ros-node
    command:
      - ros2
      - run
      - robot_policy
      - robot_policy_node
      - --ros-args
      - -r
      - __ns:=/teleop
      - --params-file
      - /opt/we_filter/ros2_ws/install/we_bringup/share/we_bringup/config/robot_policy.yaml
      - -p
      - use_sim_time:=${USE_SIM_TIME:-false}

  we_filter:
    <<: *ros-node
    command:
      - ros2
      - run
      - we_filter
      - we_filter_node
      - --ros-args
      - -r
      - __ns:=/teleop
      - --params-file
      - /opt/we_filter/ros2_ws/install/we_bringup/share/we_bringup/config/we_filter.yaml
      - -p
      - mode:=${FILTER_MODE:-we}
      - -p
      - use_sim_time:=${USE_SIM_TIME:-false}

  hand_tracker:
    <<: *ros-node
    environment:
      <<: *ros-env
      HAND_SOURCE: ${HAND_SOURCE:-/media/hand.mp4}
    volumes:
      - ${HAND_MEDIA_DIR:-../media}:/media:ro
    # A shell only to read HAND_SOURCE, which compose.webcam.yaml overrides; exec hands the process
    # over to `ros2 run`.
    command:
      - bash
      - -c
      - >-
        exec ros2 run hand_tracker hand_tracker_node --ros-args -r __ns:=/teleop
        --params-file /opt/we_filter/ros2_ws/install/we_bringup/share/we_bringup/config/hand_tracker.yaml
        -p source:="$${HAND_SOURCE}" -p source_loop:=${HAND_SOURCE_LOOP:-true}
        -p use_sim_time:=${USE_SIM_TIME:-false}

  test:
    <<: *ros-node
    profiles: [test]
    working_dir: /opt/we_filter
    command: [/opt/we_filter/docker/run_ros_tests.sh]
