"""Metrics (Eq. 7, Eq. 8, Eq. 5 flags), the zero-fallback MDA bound, and Table I statistics
against scipy and worked textbook values."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats
from we_common import action_metrics
from we_evaluation.errors import EvaluationError
from we_evaluation.metrics import (
    TrialRecord,
    action_acceptance,
    comparison_table,
    completion_time,
    geometric_mean,
    json_number,
    mean_cosine_distance,
    metric_summary,
    metric_tests,
    n1_chi_squared,
    per_dof_acceptance,
    student_t_test,
    success_rate,
    summarize_mode,
    welch_t_test,
    zero_fallback_slack,
)
from we_evaluation.scenarios import run_filter
from we_filter.factory import make_filter


def cosine_distance(u_h, u_con):
    """Eq. 7 per step, the one implementation (we_common.action_metrics), refusing as here."""
    return action_metrics.cosine_distance(u_h, u_con, error=EvaluationError)


def test_cosine_distance_of_eq_7_per_step():
    h = [[1.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 2.0]]
    c = [[2.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [1.0, 0.0]]
    np.testing.assert_allclose(cosine_distance(h, c), [0.0, 2.0, 1.0 - 1.0 / math.sqrt(2.0), 1.0])


def test_cosine_distance_zero_vectors():
    h = [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]
    c = [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]
    np.testing.assert_array_equal(cosine_distance(h, c), [0.0, 1.0, 1.0])


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(-5, 5, allow_subnormal=False), min_size=6, max_size=6),
    st.lists(st.floats(-5, 5, allow_subnormal=False), min_size=6, max_size=6),
)
def test_cosine_distance_matches_scipy_for_nonzero_vectors(a, b):
    if np.linalg.norm(a) < 1e-3 or np.linalg.norm(b) < 1e-3:
        return
    from scipy.spatial.distance import cosine

    assert cosine_distance(a, b)[0] == pytest.approx(cosine(a, b), abs=1e-9)


def test_mean_cosine_distance_averages_steps():
    assert mean_cosine_distance(
        [[1.0, 0.0], [1.0, 0.0]], [[1.0, 0.0], [0.0, 1.0]]
    ) == pytest.approx(0.5)


def test_mean_cosine_distance_of_an_empty_trial_is_nan():
    assert math.isnan(mean_cosine_distance(np.zeros((0, 3)), np.zeros((0, 3))))


def test_cosine_distance_shape_mismatch_raises():
    with pytest.raises(EvaluationError, match="differ"):
        cosine_distance(np.zeros((3, 2)), np.zeros((3, 3)))


def test_mean_cosine_distance_leaves_out_steps_without_an_operator():
    h = [[1.0, 0.0], [math.nan, math.nan], [1.0, 0.0]]
    c = [[1.0, 0.0], [5.0, 5.0], [0.0, 1.0]]
    assert mean_cosine_distance(h, c) == pytest.approx(0.5)


def test_mean_cosine_distance_refuses_a_partly_missing_action():
    with pytest.raises(EvaluationError, match="finite on the steps with an operator"):
        mean_cosine_distance([[1.0, math.nan]], [[1.0, 0.0]])


def test_action_acceptance_of_eq_8_is_the_share_of_steps_with_positive_product():
    h = [[1.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.5, 0.5]]
    c = [[2.0, 5.0], [1.0, -1.0], [-1.0, 0.0], [0.1, 0.0]]  # products 2, 0, -1, 0.05
    assert action_acceptance(h, c) == pytest.approx(0.5)


def test_action_acceptance_counts_an_idle_step_as_not_accepted():
    h = [[0.0, 0.0], [0.1, 0.0]]
    c = [[0.0, 0.0], [0.1, 0.0]]
    assert action_acceptance(h, c) == pytest.approx(0.5)
    assert per_dof_acceptance([[True, True], [True, True]], h) == 1.0  # Eq. 5 leaves it out


def test_action_acceptance_leaves_out_steps_without_an_operator():
    h = [[math.nan] * 2, [0.1, 0.0], [0.1, 0.0]]
    c = [[0.3, 0.0], [0.1, 0.0], [-0.1, 0.0]]
    assert action_acceptance(h, c) == pytest.approx(0.5)
    assert math.isnan(action_acceptance([[math.nan] * 2], [[0.3, 0.0]]))
    assert math.isnan(action_acceptance(np.zeros((0, 7)), np.zeros((0, 7))))


def test_action_acceptance_counts_a_step_the_we_filter_bounded_where_eq_5_does_not():
    # Eq. 6 keeps the operator's sign and shrinks the component: Eq. 5 flags the DOF rejected,
    # Eq. 8's product stays positive.
    h = [[0.2, 0.1]]
    c = [[0.05, 0.1]]
    assert action_acceptance(h, c) == 1.0
    assert per_dof_acceptance([[False, True]], h) == 0.5


def test_action_acceptance_refuses_a_non_finite_command_on_a_step_with_an_operator():
    with pytest.raises(EvaluationError, match="u_con must be finite"):
        action_acceptance([[0.1, 0.0]], [[math.inf, 0.0]])


def test_action_acceptance_shape_mismatch_raises():
    with pytest.raises(EvaluationError, match="differ"):
        action_acceptance(np.zeros((3, 2)), np.zeros((2, 2)))


def test_per_dof_acceptance_counts_dof_steps():
    acc = [[True, False, True], [True, True, True]]
    assert per_dof_acceptance(acc) == pytest.approx(5 / 6)
    assert per_dof_acceptance(acc, per="step") == pytest.approx(0.5)


def test_per_dof_acceptance_ignores_idle_steps():
    acc = [[False, False], [True, False], [False, False]]
    h = [[0.0, 0.0], [0.1, 0.0], [0.0, 0.0]]  # operator idle in steps 0 and 2
    assert per_dof_acceptance(acc, h) == pytest.approx(0.5)


def test_per_dof_acceptance_leaves_out_steps_without_an_operator():
    acc = [[False, False], [True, False]]
    h = [[math.nan, math.nan], [0.1, 0.0]]
    assert per_dof_acceptance(acc, h) == pytest.approx(0.5)


def test_per_dof_acceptance_of_an_all_idle_trial_is_nan():
    assert math.isnan(per_dof_acceptance([[True, True]], [[0.0, 0.0]]))


def test_per_dof_acceptance_bad_per_raises():
    with pytest.raises(EvaluationError, match="per"):
        per_dof_acceptance([[True]], per="trial")


# The zero-fallback MDA bound. One filter applying Eq. 1 to the whole action gives per step
# u_con = u_H (a = 1, D = 0) or u_con = 0 (a = 0; D = 1 when u_H != 0, D = 0 when idle), so
# D + a = 1 - [u_H = 0] and, over a run, Eq. 7 = 1 - Eq. 8 - (share of idle steps).

_COMPONENT = st.integers(-4, 4).map(lambda k: k / 4.0)  # exact zeros, no underflow
_STEP = st.one_of(st.just([0.0] * 7), st.lists(_COMPONENT, min_size=7, max_size=7))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(_STEP, _STEP), min_size=1, max_size=40))
def test_zero_fallback_mda_run_has_eq_7_equal_to_1_minus_eq_8_minus_its_idle_share(stream):
    u_h = np.array([h for h, _ in stream])
    u_r = np.array([r for _, r in stream])
    u_con = run_filter(make_filter("mda", dof=7), u_h, u_r).u_con
    eq7, eq8 = mean_cosine_distance(u_h, u_con), action_acceptance(u_h, u_con)
    idle = float(np.mean(~u_h.any(axis=1)))
    assert eq7 == pytest.approx(1.0 - eq8 - idle, abs=1e-12)
    assert zero_fallback_slack(eq7, eq8) >= -1e-12  # Eq. 7 <= 1 - Eq. 8


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 20), st.integers(0, 20), st.integers(1, 20)),
        min_size=2,
        max_size=12,
    )
)
def test_summaries_of_runs_within_the_bound_stay_within_it(runs):
    # Each run: `accepted`, `rejected` (D = 1) and `idle` (D = 0) step counts of a zero-fallback
    # MDA run; GM(D) <= AM(D) <= 1 - AM(a) <= 1 - GM(a), whichever summary of each.
    eq7 = [r / (a + r + i) for a, r, i in runs]
    eq8 = [a / (a + r + i) for a, r, i in runs]
    for d in (geometric_mean(eq7).mean, float(np.mean(eq7))):
        for a in (geometric_mean(eq8).mean, float(np.mean(eq8))):
            assert zero_fallback_slack(d, a) >= -1e-12


def test_the_papers_mda_pair_violates_the_zero_fallback_bound():
    # Table I: MDA cosine distance 0.589, acceptance ratio 0.681; 0.589 > 1 - 0.681 = 0.319.
    assert zero_fallback_slack(0.589, 0.681) == pytest.approx(-0.270)
    assert 0.589 > 1.0 - 0.681


def test_two_mda_filters_on_the_twist_and_the_gripper_can_break_the_bound():
    # The node's channels: the twist filter accepts, the gripper filter rejects its part.
    u_h = np.array([[0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1]])
    u_r = np.array([[0.1, 0.0, 0.0, 0.0, 0.0, 0.0, -0.1]])
    twist = run_filter(make_filter("mda", dof=6), u_h[:, :6], u_r[:, :6]).u_con
    gripper = run_filter(make_filter("mda", dof=1), u_h[:, 6:], u_r[:, 6:]).u_con
    u_con = np.hstack([twist, gripper])
    eq7, eq8 = mean_cosine_distance(u_h, u_con), action_acceptance(u_h, u_con)
    assert (eq8, eq7) == (1.0, pytest.approx(1.0 - 1.0 / math.sqrt(2.0)))
    assert zero_fallback_slack(eq7, eq8) < 0.0
    whole = run_filter(make_filter("mda", dof=7), u_h, u_r).u_con  # u_H·u_R = 0: rejected
    assert zero_fallback_slack(mean_cosine_distance(u_h, whole), action_acceptance(u_h, whole)) == 0


def test_success_rate_matches_sauro_lewis_worked_example():
    # 7 of 10 users: adjusted-Wald 95% interval 39% to 90% (Sauro & Lewis, ch. 3).
    p = success_rate(7, 10)
    assert p.laplace == pytest.approx(8 / 12)
    assert p.low == pytest.approx(0.392, abs=5e-4)
    assert p.high == pytest.approx(0.897, abs=5e-4)
    assert p.observed == pytest.approx(0.7)


def test_success_rate_from_booleans_and_clipping_at_one():
    p = success_rate([True] * 10)
    assert (p.successes, p.trials) == (10, 10)
    assert p.laplace == pytest.approx(11 / 12)
    assert p.high == 1.0
    z = stats.norm.ppf(0.975)
    pa = (10 + z * z / 2) / (10 + z * z)
    assert p.low == pytest.approx(pa - z * math.sqrt(pa * (1 - pa) / (10 + z * z)))


def test_success_rate_bad_counts_raise():
    with pytest.raises(EvaluationError, match="successes <= trials"):
        success_rate(11, 10)


def test_completion_time_geometric_mean_and_log_interval_match_scipy():
    t = [12.0, 15.5, 9.8, 30.2, 18.0, 14.1]
    g = completion_time(t)
    assert g.mean == pytest.approx(stats.gmean(t))
    logs = np.log(t)
    lo, hi = stats.t.interval(0.95, len(t) - 1, loc=logs.mean(), scale=stats.sem(logs))
    assert (g.low, g.high) == (pytest.approx(math.exp(lo)), pytest.approx(math.exp(hi)))
    assert g.low < g.mean < g.high


def test_completion_time_single_value_has_no_interval():
    g = completion_time([4.0])
    assert g.mean == pytest.approx(4.0)
    assert math.isnan(g.low)


def test_completion_time_rejects_non_positive():
    with pytest.raises(EvaluationError, match="> 0"):
        completion_time([1.0, 0.0])


def test_welch_t_test_matches_scipy():
    a, b = [10.1, 12.3, 9.8, 11.5, 13.0], [14.2, 15.9, 13.1, 18.4, 16.0, 17.7, 12.9]
    ours, ref = welch_t_test(a, b), stats.ttest_ind(a, b, equal_var=False)
    assert ours.statistic == pytest.approx(ref.statistic)
    assert ours.p_value == pytest.approx(ref.pvalue)


def test_welch_t_test_on_log_scale_matches_scipy_on_logs():
    a, b = [10.1, 12.3, 9.8, 11.5], [14.2, 25.9, 13.1, 48.4]
    ours = welch_t_test(a, b, log=True)
    ref = stats.ttest_ind(np.log(a), np.log(b), equal_var=False)
    assert ours.p_value == pytest.approx(ref.pvalue)
    assert ours.log_scale


def test_geometric_mean_and_its_log_interval_match_scipy():
    x = [0.2, 0.05, 0.4, 0.1]
    g = geometric_mean(x)
    assert g.mean == pytest.approx(stats.gmean(x))
    logs = np.log(x)
    lo, hi = stats.t.interval(0.95, len(x) - 1, loc=logs.mean(), scale=stats.sem(logs))
    assert (g.low, g.high) == (pytest.approx(math.exp(lo)), pytest.approx(math.exp(hi)))


def test_geometric_mean_clips_its_interval_at_the_upper_end_of_the_range():
    g = geometric_mean([0.99, 0.5, 1.0], upper=1.0)
    assert g.high == 1.0
    assert g.mean == pytest.approx(stats.gmean([0.99, 0.5, 1.0]))


def test_geometric_mean_with_a_zero_is_zero_without_an_interval():
    g = geometric_mean([0.0, 0.0, 0.3])
    assert (g.mean, g.zeros, g.n) == (0.0, 2, 3)
    assert math.isnan(g.low)
    assert math.isnan(g.high)


def test_geometric_mean_refuses_negative_values():
    with pytest.raises(EvaluationError, match=">= 0"):
        geometric_mean([0.1, -0.1])


def test_metric_summary_gives_the_papers_and_our_summary_without_nan_trials():
    m = metric_summary([0.2, math.nan, 0.4, 0.6], upper=1.0)
    assert m.n == 3
    assert m.mean == pytest.approx(0.4)
    assert m.sd == pytest.approx(0.2)
    half = stats.t.ppf(0.975, 2) * 0.2 / math.sqrt(3)
    assert 0.4 - half < 0.0
    assert (m.low, m.high) == (0.0, pytest.approx(0.4 + half))  # clipped to [0, 1]
    assert m.geometric.mean == pytest.approx(stats.gmean([0.2, 0.4, 0.6]))


def test_metric_summary_refuses_values_outside_the_range():
    with pytest.raises(EvaluationError, match=r"\[0, 1\]"):
        metric_summary([0.5, 1.5], upper=1.0)


def test_student_t_test_matches_scipy_with_equal_variances():
    a, b = [10.1, 12.3, 9.8, 11.5, 13.0], [14.2, 15.9, 13.1, 18.4, 16.0, 17.7, 12.9]
    ours, ref = student_t_test(a, b), stats.ttest_ind(a, b, equal_var=True)
    assert ours.statistic == pytest.approx(ref.statistic)
    assert ours.p_value == pytest.approx(ref.pvalue)
    assert ours.df == len(a) + len(b) - 2
    assert ours.pooled
    assert not welch_t_test(a, b).pooled


def test_student_t_test_of_constant_samples_has_no_statistic():
    assert math.isnan(student_t_test([1.0, 1.0], [1.0, 1.0]).p_value)


def test_metric_tests_leave_out_nan_and_need_two_values_per_sample():
    tests = metric_tests([0.1, math.nan, 0.3, 0.2], [0.5, 0.7, 0.6])
    ref = stats.ttest_ind([0.1, 0.3, 0.2], [0.5, 0.7, 0.6], equal_var=True)
    assert tests.student.p_value == pytest.approx(ref.pvalue)
    assert tests.welch.p_value == pytest.approx(
        stats.ttest_ind([0.1, 0.3, 0.2], [0.5, 0.7, 0.6], equal_var=False).pvalue
    )
    none = metric_tests([0.1, math.nan], [0.5, 0.7])
    assert (none.student, none.welch) == (None, None)


def test_welch_t_test_needs_two_values():
    with pytest.raises(EvaluationError, match="at least 2"):
        welch_t_test([1.0], [1.0, 2.0])


@pytest.mark.parametrize(("a", "n", "c", "m"), [(11, 12, 5, 10), (20, 25, 10, 25), (3, 8, 7, 9)])
def test_n1_chi_squared_is_pearson_times_n_minus_1_over_n(a, n, c, m):
    table = np.array([[a, n - a], [c, m - c]])
    pearson = stats.chi2_contingency(table, correction=False).statistic
    N = n + m
    res = n1_chi_squared(a, n, c, m)
    assert res.statistic == pytest.approx(pearson * (N - 1) / N)
    assert res.p_value == pytest.approx(stats.chi2.sf(pearson * (N - 1) / N, 1))


def test_n1_chi_squared_worked_value():
    # 11/12 vs 5/10: (11*5 - 1*5)^2 * 21 / (12*10*16*6) = 2500*21/11520
    assert n1_chi_squared(11, 12, 5, 10).statistic == pytest.approx(2500 * 21 / 11520)


def test_n1_chi_squared_without_failures_shows_no_difference():
    res = n1_chi_squared(10, 10, 8, 8)
    assert (res.statistic, res.p_value) == (0.0, 1.0)


def record(mode, success, t, acc=0.5, cos=0.1, eq5=0.4):
    return TrialRecord(mode, success, t if success else None, cos, acc, eq5)


def test_summary_uses_successful_trials_for_time():
    s = summarize_mode(
        "we", [record("we", True, 10.0), record("we", True, 40.0), record("we", False, None)]
    )
    assert s.success.successes == 2
    assert s.time.mean == pytest.approx(20.0)
    assert s.times == (10.0, 40.0)


def test_summary_has_both_summaries_of_each_trial_metric():
    s = summarize_mode(
        "we", [record("we", True, 10.0, acc=0.9, cos=0.1), record("we", False, None, acc=0.4)]
    )
    assert s.action_acceptance_eq8.mean == pytest.approx(0.65)
    assert s.action_acceptance_eq8.geometric.mean == pytest.approx(math.sqrt(0.9 * 0.4))
    assert s.cosine_distance_eq7.geometric.mean == pytest.approx(0.1)
    assert s.per_dof_acceptance_eq5.mean == pytest.approx(0.4)
    with pytest.raises(EvaluationError, match="unknown trial metric"):
        s.metric("acceptance_ratio")


def test_summary_refuses_trials_of_another_mode():
    with pytest.raises(EvaluationError, match="mda"):
        summarize_mode("we", [record("mda", True, 3.0)])


def table():
    return comparison_table(
        {
            "we": [record("we", True, t) for t in (10.0, 11.0, 12.0, 9.5)],
            "mda": [
                record("mda", s, t, acc=0.2)
                for s, t in ((True, 20.0), (True, 25.0), (False, 0), (False, 0))
            ],
        }
    )


def test_comparison_table_tests_against_the_reference():
    we, mda = table().rows
    assert we.success_test is None
    assert we.time_test is None
    assert mda.success_test.statistic == pytest.approx(n1_chi_squared(2, 4, 4, 4).statistic)
    expected = stats.ttest_ind(
        np.log([20.0, 25.0]), np.log([10.0, 11.0, 12.0, 9.5]), equal_var=False
    )
    assert mda.time_test.p_value == pytest.approx(expected.pvalue)
    student = stats.ttest_ind([20.0, 25.0], [10.0, 11.0, 12.0, 9.5], equal_var=True)
    assert mda.tests["completion_time"].student.p_value == pytest.approx(student.pvalue)
    assert we.tests == {}


def test_comparison_table_tests_each_trial_metric_both_ways():
    we, mda = table().rows
    eq8 = mda.tests["action_acceptance_eq8"]
    assert (eq8.student.pooled, eq8.welch.pooled) == (True, False)
    assert math.isnan(eq8.student.p_value)  # every trial at 0.2 against every one at 0.5
    assert mda.tests["cosine_distance_eq7"].welch is not None


def test_comparison_table_skips_the_time_test_with_one_success():
    t = comparison_table(
        {
            "we": [record("we", True, 10.0), record("we", True, 12.0)],
            "mig": [record("mig", True, 9.0)],
        }
    )
    assert t.rows[1].time_test is None
    assert t.rows[1].success_test is not None


def test_comparison_table_markdown_has_a_row_per_mode():
    md = table().to_markdown()
    lines = md.strip().splitlines()
    assert len(lines) == 4
    assert lines[2].startswith("| we | 4 | 0.83 [")
    assert "| mda | 4 | 0.50 [" in lines[3]


def test_comparison_table_csv_round_trips():
    rows = list(csv.DictReader(io.StringIO(table().to_csv())))
    assert [r["mode"] for r in rows] == ["we", "mda"]
    assert float(rows[1]["action_acceptance_eq8_mean"]) == pytest.approx(0.2)
    assert float(rows[1]["action_acceptance_eq8_geomean"]) == pytest.approx(0.2)
    assert float(rows[1]["per_dof_acceptance_eq5_mean"]) == pytest.approx(0.4)
    assert rows[0]["success_p_vs_ref"] == ""
    assert float(rows[0]["time_geomean_s"]) == pytest.approx(stats.gmean([10.0, 11.0, 12.0, 9.5]))


def test_comparison_table_needs_a_mode():
    with pytest.raises(EvaluationError, match="at least one mode"):
        comparison_table({})


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (None, None),
        (math.nan, None),
        (math.inf, None),
        (-math.inf, None),
        (np.float64(2.5), 2.5),
        (3, 3.0),
    ],
)
def test_json_number_turns_nan_inf_and_none_into_null_and_keeps_finite_values(value, expected):
    result = json_number(value)
    assert result == expected
    assert result is None or type(result) is float
