"""The episode watch of we_pipeline: episode ends, the steps scored, the progress line."""

from __future__ import annotations

import math

import numpy as np
import pytest
from we_bringup.episodes import (
    TRANSITIONS,
    EpisodeState,
    EpisodeTracker,
    StepPairer,
    format_progress,
)
from we_bringup.errors import BringupError
from we_common.action_metrics import action_acceptance, mean_cosine_distance


def status(episode, *, elapsed=1.0, success=False, failed=False, reason="", seed=None):
    return {
        "episode": episode,
        "seed": episode if seed is None else seed,
        "elapsed": elapsed,
        "success": success,
        "failed": failed,
        "failure_reason": reason,
    }


def test_every_transition_leads_to_another_state():
    assert all(state is not nxt for (state, _), nxt in TRANSITIONS.items())


def test_an_episode_ends_on_its_first_done_status_with_its_outcome_and_duration():
    tracker = EpisodeTracker()
    assert tracker.on_status(status(0, elapsed=0.1), 10.0) is None
    assert tracker.state is EpisodeState.RUNNING
    record = tracker.on_status(status(0, elapsed=17.5, success=True), 28.0)
    assert tracker.state is EpisodeState.ENDED
    assert (record.index, record.episode, record.outcome) == (0, 0, "success")
    assert record.duration_s == 17.5
    assert record.wall_s == pytest.approx(18.0)
    assert tracker.on_status(status(0, elapsed=17.6, success=True), 28.1) is None


def test_a_failure_is_named_by_its_reason():
    tracker = EpisodeTracker()
    tracker.on_status(status(3), 0.0)
    record = tracker.on_status(status(3, failed=True, reason="knocked_over"), 1.0)
    assert record.outcome == "knocked_over"
    assert not record.success


def test_the_next_episode_starts_only_with_a_later_status_that_is_not_done():
    tracker = EpisodeTracker()
    tracker.on_status(status(0), 0.0)
    tracker.on_status(status(0, success=True), 1.0)
    tracker.on_status(status(1, failed=True, reason="timeout"), 1.1)  # stale done: ignored
    assert tracker.state is EpisodeState.ENDED
    tracker.on_status(status(1, elapsed=0.02), 1.2)
    assert tracker.state is EpisodeState.RUNNING
    assert tracker.current_episode == 1


def test_a_run_that_starts_on_a_done_episode_waits_for_the_next():
    tracker = EpisodeTracker()
    tracker.on_status(status(0, success=True), 0.0)
    assert tracker.state is EpisodeState.WAITING


def test_steps_count_only_while_an_episode_runs_and_give_eq7_and_eq8():
    tracker = EpisodeTracker()
    rng = np.random.default_rng(3)
    tracker.on_step(np.ones(7), -np.ones(7))  # before the episode: left out
    tracker.on_status(status(0), 0.0)
    u_h, u_con = rng.normal(size=(20, 7)), rng.normal(size=(20, 7))
    for h, c in zip(u_h, u_con, strict=True):
        tracker.on_step(h, c, unanswered=1)
    record = tracker.on_status(status(0, success=True), 1.0)
    tracker.on_step(np.ones(7), -np.ones(7))  # after it: left out
    assert record.steps == 20
    assert record.unanswered == 20
    assert record.cosine_distance_eq7 == pytest.approx(mean_cosine_distance(u_h, u_con))
    assert record.action_acceptance_eq8 == pytest.approx(action_acceptance(u_h, u_con))


def test_an_episode_without_steps_has_nan_metrics_and_null_json():
    tracker = EpisodeTracker()
    tracker.on_status(status(0), 0.0)
    record = tracker.on_status(status(0, failed=True, reason="timeout"), 1.0)
    assert math.isnan(record.action_acceptance_eq8)
    assert record.to_dict()["cosine_distance_eq7"] is None


def test_a_status_without_an_episode_number_is_refused_naming_it():
    with pytest.raises(BringupError, match="integer episode"):
        EpisodeTracker().on_status({"success": True}, 0.0)


def test_each_filtered_twist_answers_the_newest_human_twist_stamped_before_it():
    pairer = StepPairer()
    assert pairer.on_filtered_twist([0.0] * 6, 5) is None  # nothing to answer: a dead-man zero
    pairer.on_human_gripper(0.02)
    pairer.on_filtered_gripper(0.01)
    pairer.on_human_twist([0.1, 0, 0, 0, 0, 0], 100)
    pairer.on_human_twist([0.2, 0, 0, 0, 0, 0], 133)  # the first one is never answered
    u_h, u_con = pairer.on_filtered_twist([0.15, 0, 0, 0, 0, 0], 135)
    assert u_h.tolist() == [0.2, 0, 0, 0, 0, 0, 0.02]
    assert u_con.tolist() == [0.15, 0, 0, 0, 0, 0, 0.01]
    assert pairer.on_filtered_twist([0.0] * 6, 140) is None
    assert pairer.take_unanswered() == 1
    assert pairer.take_unanswered() == 0


def test_an_answer_received_after_the_next_human_twist_still_pairs_with_its_own():
    pairer = StepPairer()
    pairer.on_human_twist([0.1, 0, 0, 0, 0, 0], 100)
    pairer.on_human_twist([0.2, 0, 0, 0, 0, 0], 133)  # arrives before the answer to the first
    first = pairer.on_filtered_twist([0.11, 0, 0, 0, 0, 0], 102)
    second = pairer.on_filtered_twist([0.21, 0, 0, 0, 0, 0], 135)
    assert first[0][0] == 0.1
    assert second[0][0] == 0.2
    assert pairer.take_unanswered() == 0


def test_the_gripper_command_after_a_twist_belongs_to_that_step():
    pairer = StepPairer()
    pairer.on_human_twist([0.1, 0, 0, 0, 0, 0], 100)
    pairer.on_human_gripper(-0.05)
    u_h, _ = pairer.on_filtered_twist([0.1, 0, 0, 0, 0, 0], 101)
    assert u_h[6] == -0.05


def test_the_progress_line_names_index_outcome_duration_and_both_metrics():
    tracker = EpisodeTracker()
    tracker.on_status(status(4, seed=9), 0.0)
    tracker.on_step(np.ones(7), np.ones(7))
    record = tracker.on_status(status(4, elapsed=12.25, success=True, seed=9), 13.0)
    line = format_progress(record, 2, "we")
    assert line.startswith("episode 1/2 (we, seed 9): success in 12.2 s")
    assert "Eq. 7 cosine distance 0.000" in line
    assert "Eq. 8 acceptance 1.000" in line
