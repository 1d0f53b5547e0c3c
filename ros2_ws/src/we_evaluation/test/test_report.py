"""summary.json, table.md and the bar chart, checked against figures computed by hand."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy import stats
from we_evaluation.episode import EpisodeResult
from we_evaluation.experiment import ExperimentConfig, ExperimentResult
from we_evaluation.report import SUMMARY_SCHEMA, summary, table_markdown, write_report

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _result(mode, index, *, time=None, cos=0.1, acc=0.9, eq5=None, reason="timeout",
            knocked=False, step=0.0):  # fmt: skip
    success = time is not None
    return EpisodeResult(
        mode=mode, index=index, seed=0, profile="careful", success=success,
        failure_reason="" if success else reason, knocked_over=knocked, completion_time=time,
        duration=time or 60.0, steps=100, cosine_distance_eq7=cos, action_acceptance_eq8=acc,
        per_dof_acceptance_eq5=None if acc is None else (acc - 0.1 if eq5 is None else eq5),
        regrasps=0, stalls=0, clamped_steps=0, max_linear_step=step,
        max_angular_step=2 * step, max_gripper_step=step / 10,
    )  # fmt: skip


@pytest.fixture
def experiment() -> ExperimentResult:
    we = [
        _result("we", 0, time=10.0, cos=0.1, acc=1.0),
        _result("we", 1, time=20.0, cos=0.2, acc=0.9),
        _result("we", 2, time=40.0, cos=0.3, acc=0.8, step=0.25),
        _result("we", 3, cos=0.4, acc=0.7),
    ]
    mda = [
        _result("mda", 0, time=30.0, cos=0.5, acc=0.5),
        _result("mda", 1, cos=0.6, acc=0.4, reason="knocked_over", knocked=True),
        _result("mda", 2, cos=0.7, acc=0.3),
        _result("mda", 3, cos=0.8, acc=0.2),
    ]
    autonomy = [_result("autonomy", i, time=12.0, cos=None, acc=None) for i in range(4)]
    config = ExperimentConfig(modes=("we", "mda", "autonomy"), episodes=4)
    return ExperimentResult(config, {"we": we, "mda": mda, "autonomy": autonomy})


def test_success_rate_is_the_laplace_estimate_with_its_interval(experiment):
    rate = summary(experiment)["modes"]["we"]["success_rate"]
    assert rate["observed"] == pytest.approx(3 / 4)
    assert rate["laplace"] == pytest.approx((3 + 1) / (4 + 2))
    z = 1.959963984540054  # adjusted Wald: p' = (s + z²/2) / (n + z²)
    p = (3 + z * z / 2) / (4 + z * z)
    half = z * math.sqrt(p * (1 - p) / (4 + z * z))
    assert rate["low"] == pytest.approx(p - half)
    assert rate["high"] == pytest.approx(min(1.0, p + half))


def test_completion_time_is_the_geometric_mean_of_successes(experiment):
    time = summary(experiment)["modes"]["we"]["completion_time_s"]
    assert time["n"] == 3
    assert time["geometric_mean"] == pytest.approx((10 * 20 * 40) ** (1 / 3))
    logs = np.log([10.0, 20.0, 40.0])
    half = 4.302652729911275 * logs.std(ddof=1) / math.sqrt(3)  # t(0.975, 2)
    assert time["low"] == pytest.approx(math.exp(logs.mean() - half))
    assert time["high"] == pytest.approx(math.exp(logs.mean() + half))


def test_cosine_distance_and_acceptance_are_means_over_episodes(experiment):
    modes = summary(experiment)["modes"]
    cos = modes["we"]["cosine_distance_eq7"]["arithmetic"]
    assert cos["mean"] == pytest.approx(0.25)
    assert cos["sd"] == pytest.approx(np.std([0.1, 0.2, 0.3, 0.4], ddof=1))
    half = 3.182446305284263 * cos["sd"] / 2.0  # t(0.975, 3) sd / sqrt(4)
    assert cos["low"] == pytest.approx(0.25 - half)
    assert modes["we"]["action_acceptance_eq8"]["arithmetic"]["mean"] == pytest.approx(0.85)
    assert modes["we"]["per_dof_acceptance_eq5"]["arithmetic"]["mean"] == pytest.approx(0.75)
    assert modes["mda"]["action_acceptance_eq8"]["arithmetic"]["high"] <= 1.0
    assert modes["autonomy"]["cosine_distance_eq7"]["arithmetic"]["mean"] is None
    assert modes["autonomy"]["cosine_distance_eq7"]["n"] == 0


def test_eq_7_and_eq_8_carry_the_papers_geometric_mean_with_its_log_interval(experiment):
    modes = summary(experiment)["modes"]
    geo = modes["we"]["action_acceptance_eq8"]["geometric"]
    x = [1.0, 0.9, 0.8, 0.7]
    assert geo["mean"] == pytest.approx(stats.gmean(x))
    logs = np.log(x)
    half = 3.182446305284263 * logs.std(ddof=1) / 2.0
    assert geo["low"] == pytest.approx(math.exp(logs.mean() - half))
    assert geo["high"] == 1.0  # exp(mean + half) > 1, clipped to the ratio's range
    cos = modes["mda"]["cosine_distance_eq7"]["geometric"]
    assert cos["mean"] == pytest.approx(stats.gmean([0.5, 0.6, 0.7, 0.8]))
    assert cos["zeros"] == 0


def test_tests_against_we_are_the_papers_student_t_and_our_welch_t(experiment):
    tests = summary(experiment)["modes"]["mda"]["tests_vs_we"]
    a, b = [0.5, 0.4, 0.3, 0.2], [1.0, 0.9, 0.8, 0.7]
    student = tests["action_acceptance_eq8"]["student"]
    assert student["p"] == pytest.approx(stats.ttest_ind(a, b, equal_var=True).pvalue)
    assert student["df"] == 6
    welch = tests["action_acceptance_eq8"]["welch"]
    assert welch["p"] == pytest.approx(stats.ttest_ind(a, b, equal_var=False).pvalue)
    assert tests["completion_time"] == {"student": None, "welch": None}  # one success in mda


def test_the_slack_of_eq_7_and_eq_8_is_reported_per_mode_and_for_the_paper(experiment):
    data = summary(experiment)
    mda = data["modes"]["mda"]["zero_fallback_slack"]  # 1 - acc - cos: 0, 0, 0, 0
    assert mda == {"n": 4, "min": pytest.approx(0.0, abs=1e-12), "negative_episodes": 0}
    we = data["modes"]["we"]["zero_fallback_slack"]  # -0.1 in every episode
    assert (we["min"], we["negative_episodes"]) == (pytest.approx(-0.1), 4)
    assert data["paper_table_i"]["mda"]["zero_fallback_slack"] == pytest.approx(-0.270)
    assert data["paper_table_i"]["we"]["zero_fallback_slack"] == pytest.approx(-0.179)
    assert data["modes"]["autonomy"]["zero_fallback_slack"]["min"] is None


def test_success_test_against_we_is_the_n_minus_1_chi_squared(experiment):
    tests = summary(experiment)["modes"]["mda"]["tests_vs_we"]
    # 2x2 table [[1, 3], [3, 1]]: chi2 = (ad - bc)^2 (N - 1) / (m n r s) = 64 * 7 / 256
    assert tests["success"]["chi2"] == pytest.approx(1.75)
    assert tests["completion_time"]["welch"] is None  # one success in mda: no t-test
    assert tests["cosine_distance_eq7"]["welch"]["p"] < 0.01


def test_knock_overs_and_outcomes_are_counted(experiment):
    mda = summary(experiment)["modes"]["mda"]
    assert mda["knock_overs"] == 1
    assert mda["outcomes"] == {"knocked_over": 1, "success": 1, "timeout": 2}
    assert summary(experiment)["modes"]["we"]["tests_vs_we"] is None
    assert mda["by_profile"] == {"careful": {"episodes": 4, "successes": 1, "knock_overs": 1}}


def test_table_has_table_i_rows_and_the_paper_columns(experiment):
    text = table_markdown(summary(experiment))
    header = next(line for line in text.splitlines() if line.startswith("| |"))
    assert header == "| | we | mda | autonomy | paper WE | paper MDA |"
    success = next(line for line in text.splitlines() if line.startswith("| Success rate"))
    assert "0.67 [" in success
    assert "| 0.64 | 0.39 |" in success
    assert "| Knock-overs | 0 | 1 | 0 |" in text


def test_table_labels_both_acceptance_metrics_and_puts_the_paper_in_its_summarys_rows(
    experiment,
):
    lines = table_markdown(summary(experiment)).splitlines()

    def row(prefix):
        return next(line for line in lines if line.startswith(prefix))

    eq8_paper = row("| Action acceptance (Eq. 8: u_H·u_con > 0), geo. mean (paper's summary")
    assert eq8_paper.endswith("| 0.973 | 0.681 |")
    assert f"| {stats.gmean([1.0, 0.9, 0.8, 0.7]):.3f} [" in eq8_paper
    assert row("| Action acceptance (Eq. 8), mean (ours").endswith("| | |")
    assert "| 0.850 [" in row("| Action acceptance (Eq. 8), mean (ours")
    eq7_paper = row("| Cosine distance (Eq. 7), geo. mean (paper's summary")
    assert eq7_paper.endswith("| 0.206 | 0.589 |")
    eq5 = row("| Per-DOF acceptance (Eq. 5 flags), mean (ours, not in the paper")
    assert "| 0.750 [" in eq5
    assert eq5.endswith("| | |")
    slack = row("| Slack 1 − Eq. 8 − Eq. 7")
    assert "| -0.100 (4/4 < 0) |" in slack
    assert slack.endswith("| ≤ -0.179 | ≤ -0.270 |")
    assert not any("Acceptance ratio" in line for line in lines)


def test_report_files_are_written_and_well_formed(tmp_path, experiment):
    written = write_report(experiment, tmp_path / "out", bags=False)
    names = sorted(p.name for p in written.paths)
    assert names == ["episodes.csv", "figures_per_mode.png", "summary.json", "table.md"]
    data = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert data["schema"] == SUMMARY_SCHEMA
    assert set(data["modes"]) == {"we", "mda", "autonomy"}
    assert len(data["episodes"]) == 12
    assert data["paper_table_i"]["we"]["success_rate"] == 0.64
    for mode in data["modes"].values():
        assert {"episodes", "success_rate", "completion_time_s", "cosine_distance_eq7",
                "action_acceptance_eq8", "per_dof_acceptance_eq5", "zero_fallback_slack",
                "knock_overs", "tests_vs_we"} <= set(mode)  # fmt: skip
    assert {"cosine_distance_eq7", "action_acceptance_eq8", "per_dof_acceptance_eq5"} <= set(
        data["episodes"][0]
    )
    assert "acceptance_ratio" not in (tmp_path / "out" / "summary.json").read_text()
    assert (tmp_path / "out" / "figures_per_mode.png").read_bytes()[:8] == PNG_SIGNATURE
    assert (tmp_path / "out" / "table.md").read_text() == written.table_text


def test_summary_json_has_no_nan(tmp_path, experiment):
    write_report(experiment, tmp_path, plots=False, bags=False)
    text = (tmp_path / "summary.json").read_text()
    assert "NaN" not in text
    assert "Infinity" not in text


def test_largest_step_per_mode_is_the_largest_over_its_episodes(experiment):
    data = summary(experiment)
    assert data["modes"]["we"]["largest_step"] == {
        "linear_m_s": 0.25,
        "angular_rad_s": 0.5,
        "gripper_m_s": 0.025,
    }
    assert data["modes"]["mda"]["largest_step"]["linear_m_s"] == 0.0
    text = table_markdown(data)
    assert "| Largest step, linear (m/s per tick) | 0.250 | 0.000 | 0.000 | | |" in text
    assert "| Largest step, angular (rad/s per tick) | 0.500 |" in text


def test_summary_states_the_output_limiter_and_the_table_says_when_it_was_on(experiment):
    data = summary(experiment)
    assert data["config"]["output_limiter"] == {"max_linear_accel": 0.0, "max_angular_accel": 0.0}
    assert "Output limiter on" not in table_markdown(data)
    data["config"]["output_limiter"] = {"max_linear_accel": 5.0, "max_angular_accel": 10.0}
    assert "Output limiter on (max_linear_accel 5 m/s², max_angular_accel 10 rad/s²)" in (
        table_markdown(data)
    )


def _numeric(mode, index, solved, converged, returned_x0, violated):
    return dataclasses.replace(
        _result(mode, index), numeric_solved=solved, numeric_converged=converged,
        numeric_returned_x0=returned_x0, numeric_violated=violated,
    )  # fmt: skip


@pytest.fixture
def with_numeric(experiment) -> ExperimentResult:
    numeric = [_numeric("we_numeric", 0, 100, 10, 85, 88), _numeric("we_numeric", 1, 60, 6, 50, 51)]
    config = ExperimentConfig(modes=("we", "we_numeric"), episodes=2)
    return ExperimentResult(config, {"we": experiment.episodes["we"][:2], "we_numeric": numeric})


def test_summary_totals_the_numeric_solver_counts_with_their_shares_of_the_solves(with_numeric):
    data = summary(with_numeric)
    assert data["modes"]["we_numeric"]["numeric_solver"] == {
        "episodes": 2, "solved": 160, "converged": 16, "returned_x0": 135, "violated": 139,
        "converged_share": pytest.approx(0.1), "returned_x0_share": pytest.approx(135 / 160),
        "violated_share": pytest.approx(139 / 160),
    }  # fmt: skip
    assert data["modes"]["we"]["numeric_solver"] is None
    assert data["episodes"][2]["numeric_solved"] == 100
    assert data["episodes"][0]["numeric_solved"] is None


def test_numeric_solver_shares_are_null_without_any_solve():
    config = ExperimentConfig(modes=("we_numeric",), episodes=1)
    result = ExperimentResult(config, {"we_numeric": [_numeric("we_numeric", 0, 0, 0, 0, 0)]})
    solver = summary(result)["modes"]["we_numeric"]["numeric_solver"]
    assert solver["solved"] == 0
    assert (solver["converged_share"], solver["returned_x0_share"]) == (None, None)
    assert solver["violated_share"] is None


def test_table_shows_the_numeric_solver_row_only_when_a_mode_has_one(experiment, with_numeric):
    assert "Numeric solver" not in table_markdown(summary(experiment))
    row = next(line for line in table_markdown(summary(with_numeric)).splitlines()
               if line.startswith("| Numeric solver"))  # fmt: skip
    assert row.endswith("| n/a | 0.100 / 0.844 / 0.869 of 160 | | |")


def test_success_is_compared_by_mcnemars_exact_test_on_the_paired_episodes(experiment):
    # we succeeds in episodes 0-2, mda in 0 only: 2 discordant pairs, both for we:
    # p = 2 * P[Bin(2, 1/2) <= 0] = 0.5.
    paired = summary(experiment)["modes"]["mda"]["paired_vs_we"]
    success = paired["success"]
    assert (success["pairs"], success["mode_only"], success["reference_only"]) == (4, 0, 2)
    assert success["mcnemar_p"] == pytest.approx(0.5)
    assert success["difference"]["mean"] == pytest.approx(-0.5)
    knocked = paired["knocked_over"]
    assert (knocked["mode_only"], knocked["reference_only"], knocked["mcnemar_p"]) == (1, 0, 1.0)


def test_continuous_figures_carry_wilcoxon_and_the_paired_t_test_on_logs(experiment):
    eq7 = summary(experiment)["modes"]["mda"]["paired_vs_we"]["cosine_distance_eq7"]
    we, mda = np.array([0.1, 0.2, 0.3, 0.4]), np.array([0.5, 0.6, 0.7, 0.8])
    assert eq7["pairs"] == 4
    assert eq7["difference"]["mean"] == pytest.approx(0.4)
    assert eq7["wilcoxon_p"] == pytest.approx(stats.wilcoxon(mda - we).pvalue)
    assert eq7["paired_t_log_p"] == pytest.approx(stats.ttest_rel(np.log(mda), np.log(we)).pvalue)
    # Completion time pairs only the episodes where both succeeded (episode 0).
    time = summary(experiment)["modes"]["mda"]["paired_vs_we"]["completion_time"]
    assert time["pairs"] == 1
    assert time["difference"]["mean"] == pytest.approx(20.0)
    assert time["paired_t_log_p"] is None  # one pair: no test


def test_the_reference_mode_has_no_paired_comparison(experiment):
    modes = summary(experiment)["modes"]
    assert modes["we"]["paired_vs_we"] is None
    assert modes["autonomy"]["paired_vs_we"]["cosine_distance_eq7"]["pairs"] == 0


def test_intervals_are_bootstrap_intervals_around_the_observed_rates(experiment):
    intervals = summary(experiment)["modes"]["mda"]["intervals"]
    assert intervals["success_rate"]["mean"] == pytest.approx(0.25)
    assert intervals["knock_over_rate"]["mean"] == pytest.approx(0.25)
    assert 0.0 <= intervals["success_rate"]["low"] <= 0.25 <= intervals["success_rate"]["high"]


def test_eq_7_is_reported_as_the_papers_sum_over_steps_beside_our_mean():
    results = [
        dataclasses.replace(_result("we", i, cos=0.1 * (i + 1)), cosine_distance_eq7_sum=s)
        for i, s in enumerate((10.0, 40.0))
    ]
    config = ExperimentConfig(modes=("we",), episodes=2)
    entry = summary(ExperimentResult(config, {"we": results}))["modes"]["we"]
    assert entry["cosine_distance_eq7_sum"]["arithmetic_mean"] == pytest.approx(25.0)
    assert entry["cosine_distance_eq7_sum"]["geometric_mean"] == pytest.approx(20.0)
    assert entry["cosine_distance_eq7"]["arithmetic"]["mean"] == pytest.approx(0.15)


def test_phase_breakdown_counts_failures_by_their_last_phase_and_zero_commands():
    results = [
        dataclasses.replace(_result("mda", 0), phase_steps={"approach": 10, "grasp": 4},
                            phase_zero_steps={"approach": 5, "grasp": 4}, end_phase="grasp"),
        dataclasses.replace(_result("mda", 1, time=9.0), phase_steps={"approach": 10},
                            phase_zero_steps={}, end_phase="done"),
    ]  # fmt: skip
    config = ExperimentConfig(modes=("mda",), episodes=2)
    phases = summary(ExperimentResult(config, {"mda": results}))["modes"]["mda"]["phases"]
    assert phases["approach"]["steps"] == 20
    assert phases["approach"]["zero_command_share"] == pytest.approx(0.25)
    assert phases["grasp"]["zero_command_share"] == 1.0
    assert (phases["grasp"]["failures_ended"], phases["done"]["failures_ended"]) == (1, 0)
    assert phases["grasp"]["failure_outcomes"] == {"timeout": 1}
    assert phases["lift"]["zero_command_share"] is None


def test_summary_records_its_provenance_and_seeds(experiment):
    data = summary(experiment)
    prov = data["provenance"]
    assert set(prov) >= {"commit", "dirty", "command", "versions", "python"}
    assert prov["versions"]["scipy"] == "1.13.1"
    assert data["config"]["seeds"] == [0]
    given = {"commit": "abc", "dirty": False, "command": ["we_eval"], "versions": {}}
    assert summary(experiment, given)["provenance"] == given


def test_table_shows_the_paired_tests_and_the_phase_breakdown(experiment):
    text = table_markdown(summary(experiment))
    assert "McNemar p=0.500 (0 vs 2 discordant)" in text
    assert "Wilcoxon p=" in text
    assert "paired t log p=" in text
    assert "Eq. 7 as the paper writes it, Σ_t D_t per episode" in text
    assert "| mode | approach | grasp | lift | transport | release | done |" in text


def test_episodes_go_to_a_csv_and_can_be_left_out_of_the_summary(tmp_path, experiment):
    write_report(experiment, tmp_path, bags=False, plots=False, episode_list=False)
    assert "episodes" not in json.loads((tmp_path / "summary.json").read_text())
    rows = (tmp_path / "episodes.csv").read_text().splitlines()
    assert len(rows) == 13  # header and 12 episodes
    assert rows[0].startswith("mode,index,seed,profile,success,")
    assert ',"{""approach"":' not in rows[1]  # no phases in these episodes: an empty dict
