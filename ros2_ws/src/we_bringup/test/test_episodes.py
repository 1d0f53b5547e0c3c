"""The episode watch of we_pipeline: episode ends, the steps scored, the progress line."""

from __future__ import annotations

import math

import numpy as np
import pytest
from we_bags.bag_io import TWIST_STAMPED, BagWriter, twist_stamped_msg
from we_bringup.episodes import (
    TRANSITIONS,
    EpisodeState,
    EpisodeTracker,
    StepLog,
    format_progress,
)
from we_bringup.errors import BringupError
from we_bringup.summary import summarize_bag
from we_common.action_metrics import action_acceptance, mean_cosine_distance
from we_filter.stamped import StampedTwist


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


MS = 1_000_000
PERIOD = 33 * MS  # the operator's 30 Hz


def feed_step(tracker, k, u_h, u_con, *, answer_first=False):
    """Human twist k (stamped k periods in) and its answer, both received 2 ms later, as the
    supervisor feeds them (none while no episode runs); with ``answer_first`` the answer
    arrives before the human twist it answers."""
    stamp, received = k * PERIOD, k * PERIOD + 2 * MS
    log = tracker.step_log
    if log is None:
        return

    def human():
        log.on_human_twist(u_h[:6], stamp, received)
        log.on_human_gripper(u_h[6])

    def answer():
        log.on_filtered_gripper(u_con[6])
        log.on_filtered_twist(u_con[:6], stamp, received)

    for part in (answer, human) if answer_first else (human, answer):
        part()


def test_no_step_log_outside_an_episode():
    tracker = EpisodeTracker()
    assert tracker.step_log is None
    tracker.on_status(status(0), 0.0)
    assert tracker.step_log is not None
    tracker.on_status(status(0, success=True), 1.0)
    assert tracker.step_log is None


def test_steps_count_only_while_an_episode_runs_and_give_eq7_and_eq8():
    tracker = EpisodeTracker()
    rng = np.random.default_rng(3)
    feed_step(tracker, 0, np.ones(7), -np.ones(7))  # before the episode: left out
    tracker.on_status(status(0), 0.0)
    u_h, u_con = rng.normal(size=(20, 7)), rng.normal(size=(20, 7))
    for k, (h, c) in enumerate(zip(u_h, u_con, strict=True)):
        feed_step(tracker, k + 1, h, c)
    record = tracker.on_status(status(0, success=True), 1.0)
    feed_step(tracker, 30, np.ones(7), -np.ones(7))  # after it: left out
    assert (record.steps, record.unanswered) == (20, 0)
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


def test_a_human_twist_without_answer_is_unanswered_and_a_repeat_is_no_step():
    log = StepLog()
    log.on_filtered_twist([0.0] * 6, 5 * MS, 6 * MS)  # before any human twist: a dead-man zero
    log.on_human_gripper(0.02)
    log.on_filtered_gripper(0.01)
    log.on_human_twist([0.1, 0, 0, 0, 0, 0], 100 * MS, 101 * MS)  # the filter dropped it
    log.on_human_twist([0.2, 0, 0, 0, 0, 0], 400 * MS, 401 * MS)
    log.on_filtered_twist([0.15, 0, 0, 0, 0, 0], 402 * MS, 403 * MS)
    log.on_filtered_twist([0.15, 0, 0, 0, 0, 0], 452 * MS, 453 * MS)  # a repeat
    u_h, u_con, unanswered = log.steps()
    assert u_h.tolist() == [[0.2, 0, 0, 0, 0, 0, 0.02]]
    assert u_con.tolist() == [[0.15, 0, 0, 0, 0, 0, 0.01]]
    assert unanswered == 1


def test_an_answer_received_after_the_next_human_twist_still_pairs_with_its_own():
    log = StepLog()
    log.on_human_twist([0.1, 0, 0, 0, 0, 0], 100 * MS, 100 * MS)
    log.on_human_twist([0.2, 0, 0, 0, 0, 0], 133 * MS, 133 * MS)  # before the first's answer
    log.on_filtered_twist([0.11, 0, 0, 0, 0, 0], 102 * MS, 134 * MS)
    log.on_filtered_twist([0.21, 0, 0, 0, 0, 0], 135 * MS, 136 * MS)
    u_h, u_con, unanswered = log.steps()
    assert u_h[:, 0].tolist() == [0.1, 0.2]
    assert u_con[:, 0].tolist() == [0.11, 0.21]
    assert unanswered == 0


def test_the_gripper_command_after_a_twist_belongs_to_that_step():
    log = StepLog()
    log.on_human_twist([0.1, 0, 0, 0, 0, 0], 100 * MS, 100 * MS)
    log.on_human_gripper(-0.05)
    log.on_filtered_twist([0.1, 0, 0, 0, 0, 0], 101 * MS, 101 * MS)
    u_h, _, _ = log.steps()
    assert u_h[0, 6] == -0.05


def _twist(vx, stamp_ns):
    return twist_stamped_msg(StampedTwist(stamp_ns, "panda_link0", np.array([vx, 0, 0, 0, 0, 0])))


def test_answers_received_before_their_human_twist_are_steps_for_the_tracker_and_the_bag(
    tmp_path,
):
    # The old disagreement: with /clock both twists of a step carry the same stamp, and the
    # supervisor may receive the answer first. Pairing on arrival (the newest human twist
    # received stamped at or before the answer) found nothing for such an answer and made the
    # next answer take two human twists, one "unanswered" (here 5 of 30), while the bag's
    # matching paired them all. Both now pair with we_bringup.pairing.pair_twists.
    rng = np.random.default_rng(1)
    u_h, u_con = rng.normal(size=(30, 7)), rng.normal(size=(30, 7))
    tracker = EpisodeTracker()
    tracker.on_status(status(0), 0.0)
    arrivals = []  # (topic, vx, stamp, received) in the supervisor's order of arrival
    for k in range(30):
        answer_first = k % 6 == 3
        feed_step(tracker, k, u_h[k], u_con[k], answer_first=answer_first)
        stamp, received = k * PERIOD, k * PERIOD + 2 * MS
        human = ("/teleop/human_twist", u_h[k, 0], stamp, received)
        answer = ("/teleop/filtered_twist", u_con[k, 0], stamp, received)
        arrivals += [answer, human] if answer_first else [human, answer]
    record = tracker.on_status(status(0, success=True), 1.0)
    bag = tmp_path / "bag"
    topics = {"/teleop/human_twist": TWIST_STAMPED, "/teleop/filtered_twist": TWIST_STAMPED}
    with BagWriter(bag, topics) as writer:
        for n, (topic, vx, stamp, _) in enumerate(arrivals):
            # log time: the order of arrival
            writer.write(topic, stamp + 2 * MS + n, _twist(float(vx), stamp))
    summary = summarize_bag(bag)
    assert (summary.receive_latency.pairs, summary.unpaired_human) == (30, 0)
    assert (record.steps, record.unanswered) == (30, 0)
    assert record.action_acceptance_eq8 == pytest.approx(action_acceptance(u_h, u_con))


def test_the_progress_line_names_index_outcome_duration_and_both_metrics():
    tracker = EpisodeTracker()
    tracker.on_status(status(4, seed=9), 0.0)
    feed_step(tracker, 1, np.ones(7), np.ones(7))
    record = tracker.on_status(status(4, elapsed=12.25, success=True, seed=9), 13.0)
    line = format_progress(record, 2, "we")
    assert line.startswith("episode 1/2 (we, seed 9): success in 12.2 s")
    assert "Eq. 7 cosine distance 0.000" in line
    assert "Eq. 8 acceptance 1.000" in line
