"""Robot profiles: config/panda.yaml and config/generic.yaml set we_filter's output limits.

Each profile holds exactly the six limits of the motion-limit family (docs/conventions.md), under
the filter's key; every name is one the node declares (``we_filter.parameters.PARAMETERS``) and
the values pass the node's own checks (ranges, the stop-ramp bound). The Panda profile stays
below both published sources of the Panda's Cartesian limits by the margin its comment states;
the generic profile is nowhere above the Panda's.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from we_filter.parameters import PARAMETERS, FilterSessionConfig

CONFIG = Path(__file__).resolve().parents[1] / "config"
PROFILES = ("generic", "panda")
LIMITS = (
    "max_linear",
    "max_angular",
    "max_linear_accel",
    "max_angular_accel",
    "max_linear_jerk",
    "max_angular_jerk",
)
# The Panda's Cartesian limits (m/s, rad/s and their derivatives). The Franka datasheet and
# libfranka's include/franka/rate_limiting.h (frankaemika/libfranka, commit 1ba89c2) give the
# first column; other libfranka versions allow 2.0 m/s (the second).
PANDA_SOURCES = {
    "max_linear": (1.7, 2.0),
    "max_angular": (2.5, 2.5),
    "max_linear_accel": (13.0, 13.0),
    "max_angular_accel": (25.0, 25.0),
    "max_linear_jerk": (6500.0, 6500.0),
    "max_angular_jerk": (12500.0, 12500.0),
}
PANDA_MARGIN = 0.10  # panda.yaml: every value is 0.9 x the lower source
ISO_10218_REDUCED_SPEED = 0.25  # m/s


def _document(profile: str) -> dict:
    return yaml.safe_load((CONFIG / f"{profile}.yaml").read_text(encoding="utf-8"))


def _limits(profile: str) -> dict:
    return _document(profile)["/**/we_filter"]["ros__parameters"]


@pytest.mark.parametrize("profile", PROFILES)
def test_the_profile_sets_exactly_the_six_limits_of_the_filter(profile):
    document = _document(profile)
    assert list(document) == ["/**/we_filter"]
    assert list(document["/**/we_filter"]) == ["ros__parameters"]
    assert sorted(_limits(profile)) == sorted(LIMITS)


@pytest.mark.parametrize("profile", PROFILES)
def test_every_limit_of_the_profile_is_a_parameter_the_filter_declares(profile):
    declared = {spec.name for spec in PARAMETERS}
    missing = sorted(set(_limits(profile)) - declared)
    assert not missing, f"{profile}.yaml sets {missing}, which we_filter does not declare"


@pytest.mark.parametrize("profile", PROFILES)
def test_every_limit_is_a_double(profile):
    assert {name: type(v) for name, v in _limits(profile).items()} == dict.fromkeys(LIMITS, float)


@pytest.mark.parametrize("profile", PROFILES)
def test_the_profile_passes_the_filters_checks(profile):
    config = FilterSessionConfig.from_parameters(_limits(profile))  # WEFilterError names a refusal
    for name, value in _limits(profile).items():
        assert getattr(config, name) == value, name


@pytest.mark.parametrize("name", LIMITS)
def test_the_panda_profile_stays_below_both_sources_by_its_margin(name):
    lowest = min(PANDA_SOURCES[name])
    assert _limits("panda")[name] <= (1.0 - PANDA_MARGIN) * lowest * (1.0 + 1e-12), name


def test_the_panda_profile_cites_its_source():
    text = (CONFIG / "panda.yaml").read_text(encoding="utf-8")
    assert "include/franka/rate_limiting.h" in text
    assert "1.7 m/s" in text


@pytest.mark.parametrize("name", LIMITS)
def test_the_generic_profile_is_at_most_the_pandas(name):
    assert 0.0 < _limits("generic")[name] <= _limits("panda")[name]


def test_the_generic_speed_is_at_most_the_iso_reduced_speed():
    assert _limits("generic")["max_linear"] <= ISO_10218_REDUCED_SPEED
