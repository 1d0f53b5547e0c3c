"""Fixtures of the we_filter tests: the rclpy node-test fixtures of we_common.testing."""

from we_common.testing import *  # noqa: F403
