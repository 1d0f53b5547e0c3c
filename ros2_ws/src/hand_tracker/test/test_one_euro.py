"""One Euro filter: pass-through start, bounded output, steady state, adaptivity, bad input."""

import math

import numpy as np
import pytest
from hand_tracker.errors import HandTrackerError
from hand_tracker.one_euro import OneEuroFilter, smoothing_factor
from hypothesis import given, settings
from hypothesis import strategies as st

finite = st.floats(-100.0, 100.0, allow_nan=False)
params = st.tuples(st.floats(0.01, 20.0), st.floats(0.0, 10.0), st.floats(0.01, 20.0))


def test_first_sample_passes_through_unchanged():
    f = OneEuroFilter(1.0, 0.5, 1.0)
    np.testing.assert_array_equal(f([1.5, -2.0], 0.0), [1.5, -2.0])


@settings(max_examples=50, deadline=None)
@given(params, st.lists(finite, min_size=2, max_size=30), st.floats(0.001, 0.2))
def test_output_stays_within_the_range_of_the_inputs(p, xs, dt):
    f = OneEuroFilter(*p)
    for k, x in enumerate(xs):
        y = f([x], k * dt)[0]
        assert min(xs[: k + 1]) - 1e-9 <= y <= max(xs[: k + 1]) + 1e-9


@settings(max_examples=30, deadline=None)
@given(params, finite)
def test_constant_input_gives_that_constant(p, c):
    f = OneEuroFilter(*p)
    for k in range(20):
        y = f([c, -c], k / 30)
    np.testing.assert_allclose(y, [c, -c], atol=1e-9)


def test_step_response_converges_to_the_new_value():
    f = OneEuroFilter(min_cutoff=1.0, beta=0.0, d_cutoff=1.0)
    f([0.0], 0.0)
    ys = [f([1.0], k / 100)[0] for k in range(1, 300)]
    assert np.all(np.diff(ys) > 0)
    assert ys[-1] == pytest.approx(1.0, abs=1e-3)


def test_cutoff_rises_by_beta_times_the_filtered_speed():
    f = OneEuroFilter(min_cutoff=2.0, beta=5.0, d_cutoff=1.0)
    f([0.0], 0.0)
    f([0.0], 0.01)  # still: derivative estimate zero
    dx_hat = smoothing_factor(1.0, 0.01) * (1.0 - 0.0) / 0.01
    expected = smoothing_factor(2.0 + 5.0 * dx_hat, 0.01) * 1.0
    assert f([1.0], 0.02)[0] == pytest.approx(expected)


def test_higher_beta_lags_less_on_a_ramp():
    lags = []
    for beta in (0.0, 1.0):
        f = OneEuroFilter(min_cutoff=1.0, beta=beta, d_cutoff=1.0)
        for k in range(100):
            y = f([0.5 * k / 30], k / 30)[0]
        lags.append(0.5 * 99 / 30 - y)
    assert lags[1] < 0.5 * lags[0]


def test_smoothing_factor_matches_the_first_order_formula():
    tau = 1 / (2 * math.pi * 3.0)
    assert smoothing_factor(3.0, 0.02) == pytest.approx(1 / (1 + tau / 0.02))


def test_reset_forgets_the_history():
    f = OneEuroFilter()
    f([0.0], 0.0)
    f([0.0], 0.1)
    f.reset()
    assert f.value is None
    np.testing.assert_array_equal(f([7.0], 0.0), [7.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"min_cutoff": 0.0}, "min_cutoff"),
        ({"d_cutoff": -1.0}, "d_cutoff"),
        ({"beta": -0.1}, "beta"),
        ({"min_cutoff": math.nan}, "min_cutoff"),
    ],
)
def test_bad_parameters_are_refused(kwargs, match):
    with pytest.raises(HandTrackerError, match=match):
        OneEuroFilter(**kwargs)


def test_time_must_increase():
    f = OneEuroFilter()
    f([0.0], 1.0)
    with pytest.raises(HandTrackerError, match="time must increase"):
        f([0.0], 1.0)


def test_shape_change_is_refused():
    f = OneEuroFilter()
    f([0.0, 1.0], 0.0)
    with pytest.raises(HandTrackerError, match="shape"):
        f([0.0], 0.1)


def test_non_finite_input_is_refused_and_state_kept():
    f = OneEuroFilter()
    f([1.0], 0.0)
    with pytest.raises(HandTrackerError, match="finite"):
        f([math.inf], 0.1)
    np.testing.assert_array_equal(f.value, [1.0])
