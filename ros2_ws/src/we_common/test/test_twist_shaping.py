"""The hand tracker's output shaping: soft dead band per component, then the speed limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from we_common.twist_shaping import TwistShaping, dead_band, limit_norm

finite = st.floats(-10.0, 10.0, allow_nan=False)


def test_dead_band_zeroes_within_the_band_and_shifts_the_rest_towards_zero():
    np.testing.assert_allclose(
        dead_band([0.004, -0.01, 0.03, -0.05], 0.01), [0.0, 0.0, 0.02, -0.04], atol=1e-15
    )
    assert dead_band([0.004, -0.01], 0.01).tolist() == [0.0, 0.0]


@given(st.lists(finite, min_size=1, max_size=7), st.floats(0.0, 1.0))
def test_dead_band_never_grows_a_component_nor_flips_its_sign(x, width):
    out = dead_band(x, width)
    assert np.all(np.abs(out) <= np.abs(x))
    assert np.all(out * np.asarray(x) >= 0.0)


def test_limit_norm_keeps_the_direction_and_caps_the_norm():
    np.testing.assert_allclose(limit_norm(np.array([3.0, 4.0, 0.0]), 1.0), [0.6, 0.8, 0.0])
    short = np.array([0.1, 0.0, 0.0])
    assert limit_norm(short, 1.0) is short


def test_twist_applies_the_dead_bands_then_limits_the_norms():
    shaping = TwistShaping(dead_band_linear=0.01, dead_band_angular=0.05, max_linear_speed=0.1,
                           max_angular_speed=1.0)  # fmt: skip
    out = shaping.twist([0.005, 0.31, 0.0], [0.0, 0.0, 0.15])
    np.testing.assert_allclose(out, [0.0, 0.1, 0.0, 0.0, 0.0, 0.1])


def test_gripper_applies_the_dead_band_then_clips():
    shaping = TwistShaping(dead_band_gripper=0.005, max_gripper_speed=0.1)
    assert shaping.gripper(0.004) == 0.0
    assert shaping.gripper(-0.025) == pytest.approx(-0.02)
    assert shaping.gripper(1.0) == 0.1


@pytest.mark.parametrize(
    ("field", "value"), [("dead_band_linear", -0.1), ("max_linear_speed", float("nan")),
                         ("max_gripper_speed", True)]
)  # fmt: skip
def test_a_bad_value_is_refused_by_name(field, value):
    with pytest.raises(ValueError, match=field):
        TwistShaping(**{field: value})
