"""The node's parameter specifications: defaults and ranges are the library's, settings built."""

import math

import pytest
from hand_tracker.detector import DetectorConfig
from hand_tracker.errors import HandTrackerError
from hand_tracker.mapping import TwistMapping
from hand_tracker.palm import PalmModel
from hand_tracker.parameters import (
    DYNAMICALLY_TYPED,
    FIELD_OF,
    PARAMETERS,
    VALIDATED_BY,
    HandTrackerSettings,
    settings_from_parameters,
)
from hand_tracker.session import TrackerSessionConfig
from hand_tracker.source import InputConfig
from hand_tracker.tracker import Clutch, Smoothing
from we_common.interfaces import BASE_FRAME, HAND_CAMERA_FRAME
from we_common.parameters import check_parameter

BY_NAME = {spec.name: spec for spec in PARAMETERS}


class Script:
    def detect(self, frame_rgb):
        return None


def _outside(bound, side):
    """A value just beyond `bound` (side -1: below, +1: above), well past rclpy's tolerance."""
    if isinstance(bound, int):
        return bound + side
    return bound + side * (abs(bound) * 1e-3 if bound else 1e-3)


def _bounds_cases(include):
    cases = []
    for spec in PARAMETERS:
        if spec.bounds is None:
            continue
        for side, bound in zip((-1, 1), spec.bounds, strict=True):
            if math.isfinite(bound) and include(spec.name, side):
                cases.append(pytest.param(spec, side, bound, id=f"{spec.name}-{side:+d}"))
    return cases


def test_names_are_unique_and_each_is_a_field_of_its_config():
    assert len(BY_NAME) == len(PARAMETERS)
    for name, config in VALIDATED_BY.items():
        assert hasattr(config(), FIELD_OF[name]), name
    assert set(VALIDATED_BY) == set(BY_NAME) == set(FIELD_OF)


@pytest.mark.parametrize("spec", PARAMETERS, ids=lambda spec: spec.name)
def test_every_default_passes_its_own_check_and_is_the_library_default(spec):
    assert check_parameter(spec, spec.default, HandTrackerError) == spec.default
    assert spec.default == getattr(VALIDATED_BY[spec.name](), FIELD_OF[spec.name])
    assert spec.read_only


def test_the_defaults_build_the_library_default_configs():
    assert settings_from_parameters({}) == HandTrackerSettings(
        input=InputConfig(),
        session=TrackerSessionConfig(),
        detector=DetectorConfig(),
        palm=PalmModel(),
        smoothing=Smoothing(),
        mapping=TwistMapping(),
        clutch=Clutch(),
    )


def test_the_frame_defaults_are_the_interface_frames():
    assert BY_NAME["robot_frame"].default == BASE_FRAME
    assert BY_NAME["camera_frame"].default == HAND_CAMERA_FRAME


@pytest.mark.parametrize("spec", PARAMETERS, ids=lambda spec: spec.name)
def test_every_range_is_the_range_its_config_checks(spec):
    assert spec.bounds == VALIDATED_BY[spec.name].RANGES.get(FIELD_OF[spec.name])


@pytest.mark.parametrize(("spec", "side", "bound"), _bounds_cases(lambda name, side: True))
def test_a_value_just_outside_a_bound_is_refused_by_the_spec_and_the_library(spec, side, bound):
    value = _outside(bound, side)
    with pytest.raises(HandTrackerError, match=spec.name):
        check_parameter(spec, value, HandTrackerError)
    with pytest.raises(HandTrackerError, match=FIELD_OF[spec.name]):
        VALIDATED_BY[spec.name](**{FIELD_OF[spec.name]: value})


# An open ratio of 0 is below every closed ratio (>= 0): the config refuses the pair.
@pytest.mark.parametrize(
    ("spec", "side", "bound"),
    _bounds_cases(lambda name, side: (name, side) != ("aperture_open_ratio", -1)),
)
def test_a_value_at_a_bound_is_taken_by_the_spec_and_the_library(spec, side, bound):
    assert check_parameter(spec, bound, HandTrackerError) == bound
    field = FIELD_OF[spec.name]
    assert getattr(VALIDATED_BY[spec.name](**{field: bound}), field) == bound


@pytest.mark.parametrize(
    "spec",
    [s for s in PARAMETERS if s.bounds is not None and s.bounds[1] == math.inf],
    ids=lambda spec: spec.name,
)
def test_an_infinite_value_is_refused_by_the_spec_and_the_library(spec):
    with pytest.raises(HandTrackerError, match=spec.name):
        check_parameter(spec, math.inf, HandTrackerError)
    with pytest.raises(HandTrackerError, match=FIELD_OF[spec.name]):
        VALIDATED_BY[spec.name](**{FIELD_OF[spec.name]: math.inf})


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({"source_rate_hz": 30}, "source_rate_hz.*decimal point"),
        ({"source_fps": 30.0}, "'source_fps' was renamed 'source_rate_hz'"),
        ({"max_linear_speed": 0.25}, "'max_linear_speed' was renamed 'max_linear'"),
        ({"palm_size_m": 0.0}, "palm_size_m"),
        ({"axis_map": "x,x,z"}, "axis map"),
        ({"robot_frame": " "}, "robot_frame"),
        ({"aperture_closed_ratio": 2.0}, "aperture_closed_ratio"),
        ({"no_such_parameter": 1.0}, "no_such_parameter"),
        ({"source": 1.5}, "source"),
    ],
)
def test_bad_values_are_refused_naming_the_parameter(values, match):
    with pytest.raises(HandTrackerError, match=match):
        settings_from_parameters(values)


def test_an_integer_source_names_that_camera_device():
    assert "source" in DYNAMICALLY_TYPED
    assert settings_from_parameters({"source": 0}).input.source == "0"


def test_the_settings_tracker_takes_every_config():
    settings = settings_from_parameters(
        {"linear_gain": 2.5, "engage_frames": 7, "palm_size_m": 0.1, "beta": 0.0}
    )
    tracker = settings.tracker(Script())
    assert tracker.mapping.linear_gain == 2.5
    assert tracker.clutch.engage_frames == 7
    assert tracker.palm.palm_size_m == 0.1
    assert tracker.smoothing.beta == 0.0
