"""Paired statistics: McNemar's exact test, Wilcoxon, the paired log t-test, the bootstrap."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats
from we_evaluation.errors import EvaluationError
from we_evaluation.paired import (
    mcnemar_exact,
    paired_t_log,
    stratified_bootstrap,
    wilcoxon_signed_rank,
)

pairs_of_bools = st.lists(st.tuples(st.booleans(), st.booleans()), min_size=1, max_size=60)


def test_mcnemar_counts_discordant_pairs_and_matches_a_hand_computed_p():
    # 1 pair where only a succeeds, 6 where only b does, 3 concordant:
    # p = 2 * P[Bin(7, 1/2) <= 1] = 2 * 8/128 = 0.125.
    a = [True, False, False, False, False, False, False, True, True, False]
    b = [False, True, True, True, True, True, True, True, True, False]
    test = mcnemar_exact(a, b)
    assert (test.pairs, test.only_a, test.only_b) == (10, 1, 6)
    assert test.p_value == pytest.approx(0.125)


def test_mcnemar_without_discordant_pairs_is_one():
    assert mcnemar_exact([True, False], [True, False]).p_value == 1.0


@given(pairs_of_bools)
def test_mcnemar_equals_scipys_binomial_test_and_is_symmetric(pairs):
    a, b = (np.array(x) for x in zip(*pairs, strict=True))
    test = mcnemar_exact(a, b)
    n = test.only_a + test.only_b
    expected = 1.0 if n == 0 else stats.binomtest(test.only_a, n, 0.5).pvalue
    assert test.p_value == pytest.approx(expected, rel=1e-9)
    assert mcnemar_exact(b, a).p_value == pytest.approx(test.p_value, rel=1e-12)
    assert 0.0 < test.p_value <= 1.0


def test_mcnemar_refuses_unequal_lengths():
    with pytest.raises(EvaluationError, match="differ in length: 2 and 1"):
        mcnemar_exact([True, False], [True])


def test_wilcoxon_of_five_positive_differences_is_the_exact_two_over_32():
    # All five differences positive, no ties: the exact two-sided p is 2 / 2^5.
    test = wilcoxon_signed_rank([2.0, 3.0, 4.0, 5.0, 6.0], [1.0, 1.0, 1.0, 1.0, 1.0])
    assert (test.n, test.statistic) == (5, 0.0)
    assert test.p_value == pytest.approx(0.0625)


def test_wilcoxon_drops_pairs_with_a_nan_and_gives_one_for_identical_samples():
    test = wilcoxon_signed_rank([1.0, math.nan, 2.0], [1.0, 3.0, 2.0])
    assert (test.n, test.dropped, test.p_value) == (2, 1, 1.0)
    assert wilcoxon_signed_rank([math.nan], [1.0]) is None


@settings(max_examples=50)
@given(st.lists(st.floats(-5, 5, allow_nan=False), min_size=2, max_size=40))
def test_wilcoxon_matches_scipy_on_the_differences(d):
    d = np.array(d)
    test = wilcoxon_signed_rank(d + 1.0, np.ones_like(d))
    diff = (d + 1.0) - 1.0
    if not np.any(diff != 0):
        assert test.p_value == 1.0
    else:
        assert test.p_value == pytest.approx(stats.wilcoxon(diff).pvalue, rel=1e-9)


def test_paired_t_log_is_the_paired_t_test_of_the_logarithms_without_zeros():
    a = np.array([0.2, 0.4, 0.0, 0.3, 0.5])
    b = np.array([0.1, 0.3, 0.2, 0.2, 0.2])
    test = paired_t_log(a, b)
    keep = a > 0
    expected = stats.ttest_rel(np.log(a[keep]), np.log(b[keep]))
    assert (test.n, test.dropped) == (4, 1)
    assert test.p_value == pytest.approx(expected.pvalue)
    assert test.statistic == pytest.approx(expected.statistic)


def test_paired_t_log_of_a_constant_ratio_is_exact():
    assert paired_t_log([2.0, 4.0], [1.0, 2.0]).p_value == 0.0
    assert paired_t_log([1.0, 2.0], [1.0, 2.0]).p_value == 1.0
    assert paired_t_log([1.0], [2.0]) is None


def test_bootstrap_of_a_constant_has_a_zero_width_interval():
    interval = stratified_bootstrap([0.3] * 6, ["a", "b"] * 3)
    assert (interval.estimate, interval.low, interval.high, interval.n) == (0.3, 0.3, 0.3, 6)


def test_bootstrap_is_reproducible_and_covers_the_mean():
    rng = np.random.default_rng(1)
    x = rng.normal(1.0, 1.0, 90)
    strata = ["careful", "aggressive", "grasp"] * 30
    first = stratified_bootstrap(x, strata)
    assert first == stratified_bootstrap(x, strata)
    assert first.low < x.mean() < first.high
    # About the t interval's width for a mean of 90 normal values (sd 1): 2 * 1.99 / sqrt(90).
    t_width = 2 * 1.987 * x.std(ddof=1) / math.sqrt(90)
    assert first.high - first.low == pytest.approx(t_width, rel=0.2)


def test_bootstrap_keeps_each_strata_size():
    # Stratum "a" is always 0 and "b" always 1: every resample keeps 2 of each, mean exactly 0.5.
    interval = stratified_bootstrap([0, 0, 1, 1], ["a", "a", "b", "b"])
    assert (interval.low, interval.high) == (0.5, 0.5)


def test_bootstrap_leaves_nan_out_and_refuses_mismatched_strata():
    interval = stratified_bootstrap([1.0, math.nan, 3.0], ["a", "a", "a"])
    assert (interval.n, interval.estimate) == (2, 2.0)
    assert math.isnan(stratified_bootstrap([math.nan], ["a"]).estimate)
    with pytest.raises(EvaluationError, match="2 values but 1 strata"):
        stratified_bootstrap([1.0, 2.0], ["a"])
