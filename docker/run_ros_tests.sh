#!/bin/bash
# The test suite against real ROS 2 Jazzy, inside the image (compose service `test`):
# each package's tests through colcon (the node tests with we_common's fixtures), then the
# cross-package and real-ROS tests in tests/ (launch_testing: replay through the live node and the
# teleop_sim.launch.py smoke test). Exits non-zero on any failure; pytest's summary line is last.
set -euo pipefail
root="${WE_FILTER_ROOT:-/opt/we_filter}"
cd "${root}/ros2_ws"
colcon test --event-handlers console_cohesion+ --return-code-on-test-failure
colcon test-result --verbose
cd "${root}"
exec python3 -m pytest tests -p no:cacheprovider "$@"
