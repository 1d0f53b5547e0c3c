#!/bin/bash
# Source ROS 2 Jazzy and the project's overlay, then run the given command (a `ros2 ...` line).
set -e
# shellcheck disable=SC1090,SC1091
source "/opt/ros/${ROS_DISTRO:-jazzy}/setup.bash"
# shellcheck disable=SC1091
source "${WE_FILTER_ROOT:-/opt/we_filter}/ros2_ws/install/setup.bash"
exec "$@"
