"""we_common.checks: values refused with the caller's exception type, naming the value."""

from __future__ import annotations

import math

import pytest
from we_common.checks import finite_number, finite_vector, non_negative_number, positive_number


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
