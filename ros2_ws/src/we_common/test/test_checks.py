"""we_common.checks: values refused with the caller's exception type, naming the value."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from we_common.checks import (
    finite_array,
    finite_number,
    finite_vector,
    instance_of,
    int_at_least,
    non_negative_number,
    positive_number,
)


class _Error(ValueError):
    pass


@pytest.mark.parametrize("value", [math.nan, math.inf, "x", None])
def test_finite_number_refuses_with_the_callers_type_and_name(value):
    with pytest.raises(_Error, match="speed"):
        finite_number("speed", value, _Error)


def test_positive_and_non_negative_differ_at_zero():
    assert non_negative_number("n", 0.0) == 0.0
    with pytest.raises(ValueError, match=r"n must be > 0, got 0"):
        positive_number("n", 0)


def test_finite_vector_names_the_offending_element():
    assert finite_vector("p", [1, 2.5, 3], 3) == (1.0, 2.5, 3.0)
    with pytest.raises(_Error, match=r"p\[1\] must be finite"):
        finite_vector("p", [0.0, math.nan, 1.0], 3, _Error)
    with pytest.raises(_Error, match="must have 3 entries, got 2"):
        finite_vector("p", [0.0, 1.0], 3, _Error)


def test_a_verdict_is_accepted_without_a_reason_or_refused_with_one():
    from we_common.checks import Verdict

    assert Verdict(True) == Verdict(accepted=True, reason="")
    refused = Verdict(False, "frame_id 'map' is not 'panda_link0'")
    assert not refused.accepted
    assert "map" in refused.reason


@pytest.mark.parametrize("value", [[1.0, 2.0], [1.0, math.nan, 0.0], "abc", None])
def test_finite_array_refuses_a_wrong_shape_or_a_non_finite_entry(value):
    with pytest.raises(_Error, match=r"goal must be 3 finite numbers, got"):
        finite_array("goal", value, (3,), _Error)


def test_finite_array_returns_a_float_array_and_says_what_was_wanted():
    array = finite_array("q", (0, 0, 0, 1), (4,), _Error, what="a quaternion (x, y, z, w)")
    assert array.dtype == np.float64
    assert array.tolist() == [0.0, 0.0, 0.0, 1.0]
    with pytest.raises(_Error, match=r"q must be a quaternion \(x, y, z, w\), got \[0, 1\]"):
        finite_array("q", [0, 1], (4,), _Error, what="a quaternion (x, y, z, w)")


@pytest.mark.parametrize("value", [-1, True, 1.0, "3", None])
def test_int_at_least_refuses_bools_floats_and_values_below_the_bound(value):
    with pytest.raises(_Error, match=r"seed must be an int >= 0, got"):
        int_at_least("seed", value, 0, _Error)


def test_int_at_least_takes_numpy_integers_as_plain_ints():
    value = int_at_least("seed", np.int64(7), 0, _Error)
    assert value == 7
    assert type(value) is int
    assert int_at_least("frames", 2, 2) == 2


@dataclass(frozen=True)
class _Config:
    rate: float = 1.0


def test_instance_of_gives_the_default_for_none_and_refuses_another_type():
    assert instance_of("config", None, _Config, _Error, default=_Config) == _Config()
    given = _Config(rate=2.0)
    assert instance_of("config", given, _Config, _Error, default=_Config) is given
    with pytest.raises(_Error, match="config must be a _Config, got dict"):
        instance_of("config", {"rate": 2.0}, _Config, _Error, default=_Config)
    with pytest.raises(_Error, match="config must be a _Config, got NoneType"):
        instance_of("config", None, _Config, _Error)
