"""Eq. 7 and Eq. 8 of the one implementation the evaluation and the live pipeline share."""

from __future__ import annotations

import math

import numpy as np
import pytest
from we_common.action_metrics import action_acceptance, cosine_distance, mean_cosine_distance


class _CallersError(ValueError):
    pass


def test_opposite_actions_are_at_cosine_distance_two():
    assert cosine_distance([1.0, 0.0], [-2.0, 0.0]).tolist() == [2.0]


def test_zero_vectors_are_at_distance_zero_together_and_one_alone():
    d = cosine_distance([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    assert d.tolist() == [0.0, 1.0, 1.0]


def test_steps_without_an_operator_are_left_out_of_both_trial_metrics():
    h = np.array([[1.0, 0.0], [np.nan, np.nan], [0.0, 1.0]])
    c = np.array([[1.0, 0.0], [5.0, 5.0], [0.0, -1.0]])
    assert mean_cosine_distance(h, c) == pytest.approx(1.0)
    assert action_acceptance(h, c) == pytest.approx(0.5)


def test_an_idle_operator_step_is_not_accepted_by_eq8():
    assert action_acceptance([[0.0, 0.0], [1.0, 1.0]], [[1.0, 0.0], [1.0, 0.0]]) == 0.5


def test_a_trial_without_operator_steps_has_nan_metrics():
    h = np.full((2, 3), np.nan)
    assert math.isnan(mean_cosine_distance(h, np.zeros((2, 3))))
    assert math.isnan(action_acceptance(h, np.zeros((2, 3))))


def test_errors_are_of_the_callers_type_and_name_the_shapes():
    with pytest.raises(_CallersError, match=r"\(1, 2\).*\(1, 3\) differ"):
        action_acceptance([1.0, 0.0], [1.0, 0.0, 0.0], error=_CallersError)
