# `make test` on a fresh Ubuntu runner with python3, pip and make only: lint, Dockerfile lint,
# colcon build + colcon test of ros2_ws (real rclpy: the ros-jazzy-* wheels that `make setup`
# installs), pytest over tests/.
name: make test

on:
  push:
  pull_request:
  workflow_dispatch:

permissions:
  contents: read

jobs:
  make-test:
    runs-on: ubuntu-24.04
    timeout-minutes: 45
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Set up the venv (pinned dependencies)
        run: make setup
      - name: Lint and test
        run: make test
