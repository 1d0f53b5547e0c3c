"""Fixtures of the we_common tests: its own node-test fixtures, used as every package uses them."""

from we_common.testing import *  # noqa: F403
