"""Camera-to-robot mapping: axis maps, pseudovector rule, dead band, limits, gripper."""

import numpy as np
import pytest
from hand_tracker.errors import HandTrackerError
from hand_tracker.mapping import TwistMapping, dead_band, parse_axis_map
from hypothesis import given, settings
from hypothesis import strategies as st

vec = st.lists(st.floats(-5.0, 5.0, allow_nan=False), min_size=3, max_size=3)
NO_BANDS = {
    "dead_band_linear": 0.0,
    "dead_band_angular": 0.0,
    "max_linear_speed": 100.0,
    "max_angular_speed": 100.0,
}


def test_default_axis_map_is_a_proper_rotation():
    M = parse_axis_map("-z,x,-y")
    np.testing.assert_array_equal(M, [[0, 0, -1], [1, 0, 0], [0, -1, 0]])
    assert np.linalg.det(M) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("camera_motion", "robot_axis", "sign"),
    [
        ([0, 0, -1], 0, +1),  # towards the camera: forward
        ([1, 0, 0], 1, +1),  # image right (operator's left): left
        ([0, -1, 0], 2, +1),  # up in the image: up
    ],
)
def test_default_map_moves_the_robot_as_documented(camera_motion, robot_axis, sign):
    twist = TwistMapping(**NO_BANDS).twist(np.array(camera_motion, float) * 0.1, np.zeros(3))
    expected = np.zeros(6)
    expected[robot_axis] = sign * 0.1
    np.testing.assert_allclose(twist, expected)


@settings(max_examples=50, deadline=None)
@given(vec, vec)
def test_proper_map_rotates_linear_and_angular_alike(v, w):
    mapping = TwistMapping(axis_map="-z,x,-y", **NO_BANDS)
    M = mapping.matrix
    np.testing.assert_allclose(mapping.twist(v, w), np.concatenate([M @ v, M @ w]), atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(vec, vec)
def test_mirroring_map_flips_the_angular_pseudovector(v, w):
    mapping = TwistMapping(axis_map="-x,y,z", **NO_BANDS)
    twist = mapping.twist(v, w)
    np.testing.assert_allclose(twist[:3], [-v[0], v[1], v[2]], atol=1e-12)
    np.testing.assert_allclose(twist[3:], [w[0], -w[1], -w[2]], atol=1e-12)


@pytest.mark.parametrize("spec", ["x,y", "x,x,y", "x,y,q", "--x,y,z", "", "x,y,z,x"])
def test_bad_axis_maps_are_refused(spec):
    with pytest.raises(HandTrackerError, match="axis map"):
        parse_axis_map(spec)


def test_gains_scale_linear_and_angular_parts():
    mapping = TwistMapping(axis_map="x,y,z", linear_gain=2.0, angular_gain=0.5, **NO_BANDS)
    np.testing.assert_allclose(mapping.twist([0.1, 0, 0], [0, 0, 1.0]), [0.2, 0, 0, 0, 0, 0.5])


@settings(max_examples=50, deadline=None)
@given(vec, st.floats(0.0, 2.0))
def test_dead_band_zeroes_small_components_and_shrinks_the_rest(x, width):
    y = dead_band(np.array(x), width)
    for xi, yi in zip(x, y, strict=True):
        if abs(xi) <= width:
            assert yi == 0.0
        else:
            assert yi == pytest.approx(xi - np.sign(xi) * width)


def test_speed_limit_keeps_the_direction():
    mapping = TwistMapping(axis_map="x,y,z", dead_band_linear=0.0, max_linear_speed=0.25)
    twist = mapping.twist([3.0, 4.0, 0.0], np.zeros(3))
    np.testing.assert_allclose(twist[:3], [0.15, 0.2, 0.0])


def test_gripper_velocity_is_gain_times_aperture_rate_within_limits():
    mapping = TwistMapping(gripper_gain=0.08, dead_band_gripper=0.0, max_gripper_speed=0.1)
    assert mapping.gripper_velocity(0.5) == pytest.approx(0.04)
    assert mapping.gripper_velocity(-10.0) == pytest.approx(-0.1)
    assert TwistMapping(dead_band_gripper=0.005).gripper_velocity(0.05) == 0.0


@pytest.mark.parametrize("name", ["linear_gain", "dead_band_angular", "max_gripper_speed"])
@pytest.mark.parametrize("value", [-1.0, float("nan")])
def test_bad_mapping_parameters_are_refused(name, value):
    with pytest.raises(HandTrackerError, match=name):
        TwistMapping(**{name: value})
