# The real-ROS tests: build the ROS 2 Jazzy image (docker/Dockerfile) and run, inside it, every
# package's tests through colcon against real rclpy plus tests/ (the launch_testing replay and
# teleop_sim smoke tests). See docs/ros.md.
name: ROS 2 Jazzy (Docker)

on:
  push:
  pull_request:
  workflow_dispatch:

permissions:
  contents: read

jobs:
  ros-jazzy:
    runs-on: ubuntu-24.04
    timeout-minutes: 90
    steps:
      - uses: actions/checkout@v4
      - name: Check the compose file
        run: docker compose -f docker/compose.yaml config --quiet
      - name: Build the image
        run: docker compose -f docker/compose.yaml build test
      - name: Test against real rclpy
        run: docker compose -f docker/compose.yaml run --rm test
