"""The ``sim_operator`` node's parameters (ROS-free): a ``we_common.parameters.ParameterSpec`` each.

Defaults come from :class:`sim_operator.session.OperatorSessionConfig`, the profile choices from
:data:`sim_operator.profiles.PROFILES`, so the node, the library and the docs cannot drift apart.
All are read once at start-up (read-only).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from we_common.parameters import ParameterSpec, check_parameters

from sim_operator.errors import SimOperatorError
from sim_operator.profiles import PROFILES
from sim_operator.session import OperatorSessionConfig

__all__ = ["PARAMETERS", "RATE_RANGE_HZ", "SEED_RANGE", "settings_from_parameters"]

RATE_RANGE_HZ = (1.0, 240.0)
"""Inclusive range (Hz) of ``rate_hz``: up to the simulator's physics rate."""
SEED_RANGE = (0, 2**31 - 1)
"""Inclusive range of ``seed`` (the run's base seed: :mod:`we_common.episode_seeds`)."""

_DEFAULTS = OperatorSessionConfig()

PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec("profile", "string", _DEFAULTS.profile, "The simulated operator's profile "
                  "(sim_operator.profiles).", choices=tuple(PROFILES), read_only=True),
    ParameterSpec("seed", "integer", _DEFAULTS.seed, "Base seed of the run: the operator of "
                  "episode k (after k calls of ~/reset) draws from we_common.episode_seeds("
                  "seed, k), as the offline evaluation's episode k does.", bounds=SEED_RANGE,
                  read_only=True),
    ParameterSpec("adaptive", "bool", _DEFAULTS.adaptive, "The operator adapts to sustained "
                  "rejection, seen as the arm not following (backs out, retries, yields).",
                  read_only=True),
    ParameterSpec("rate_hz", "double", _DEFAULTS.rate_hz, "Rate (Hz) of human_twist, "
                  "human_gripper and hand_tracked (the hand tracker's camera rate), the "
                  "operator model's control rate.", bounds=RATE_RANGE_HZ, read_only=True),
)  # fmt: skip
"""Every parameter of the node, in the order of the docs."""


def settings_from_parameters(values: Mapping[str, Any]) -> OperatorSessionConfig:
    """The session's config from parameter values by name (a missing name takes its default),
    each checked as rclpy would (type, range, choices; unknown names refused), then by the
    config; every refusal is a ``SimOperatorError`` naming the value."""
    v = check_parameters(PARAMETERS, values, SimOperatorError)
    return OperatorSessionConfig(
        profile=v["profile"], seed=v["seed"], adaptive=v["adaptive"], rate_hz=v["rate_hz"]
    )
