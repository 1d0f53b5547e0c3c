"""The operator's input from a recorded bag instead of the model."""

from __future__ import annotations

import numpy as np
import pytest
from sim_operator.operator import OperatorObservation
from we_bags.bag_io import FLOAT64, TWIST_STAMPED, BagWriter, float64_msg, twist_stamped_msg
from we_evaluation.episode import EpisodeSettings, EpisodeSpec, run_episode
from we_evaluation.errors import EvaluationError
from we_evaluation.recorded_operator import HOLD_AFTER_END, RecordedOperator
from we_filter.stamped import StampedTwist

ORIGIN_NS = 5_000_000_000  # the recording's clock: any origin, episode time 0 = first twist


def _obs(t: float) -> OperatorObservation:
    z3 = np.zeros(3)
    return OperatorObservation(t, z3, np.array([1.0, 0, 0, 0]), 0.08, z3, z3)


def _write(path, *, seconds=1.0, rate=30.0, frame="panda_link0", gripper=True):
    topics = {"/teleop/human_twist": TWIST_STAMPED}
    if gripper:
        topics["/teleop/human_gripper"] = FLOAT64
    with BagWriter(path, topics) as bag:
        for k in range(round(seconds * rate)):
            stamp = ORIGIN_NS + round(k / rate * 1e9)
            twist = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.01 * k])
            bag.write("/teleop/human_twist", stamp,
                      twist_stamped_msg(StampedTwist(stamp, frame, twist)))  # fmt: skip
            if gripper:
                bag.write("/teleop/human_gripper", stamp, float64_msg(-0.002 * k))
    return path


def test_actions_are_held_from_the_last_message():
    op = RecordedOperator([0.0, 1.0], [[1, 0, 0, 0, 0, 0], [2, 0, 0, 0, 0, 0]], [0.5], [0.03])
    before_gripper = op.act(_obs(0.2))
    assert before_gripper[0] == 1.0
    assert before_gripper[6] == 0.0
    u = op.act(_obs(0.7))
    assert u[0] == 1.0
    assert u[6] == pytest.approx(0.03)
    assert op.act(_obs(1.05))[0] == 2.0


def test_after_the_recording_the_operator_lets_go():
    op = RecordedOperator([0.0, 1.0], np.ones((2, 6)))
    op.act(_obs(1.0 + HOLD_AFTER_END / 2))
    assert not op.finished
    u = op.act(_obs(1.0 + 2 * HOLD_AFTER_END))
    assert op.finished
    np.testing.assert_array_equal(u, np.zeros(7))


def test_time_must_advance():
    op = RecordedOperator([0.0], np.ones((1, 6)))
    op.act(_obs(0.5))
    with pytest.raises(EvaluationError, match="is not after"):
        op.act(_obs(0.5))


def test_from_bag_reads_twists_and_gripper_on_the_episode_clock(tmp_path):
    op = RecordedOperator.from_bag(_write(tmp_path / "rec"))
    assert op.duration == pytest.approx(29 / 30)
    u = op.act(_obs(10 / 30 + 1e-6))
    np.testing.assert_allclose(u, [0.05, 0, 0, 0, 0, 0.1, -0.02])


def test_a_bag_without_gripper_gives_a_still_gripper(tmp_path):
    op = RecordedOperator.from_bag(_write(tmp_path / "rec", gripper=False))
    assert op.act(_obs(0.5))[6] == 0.0


def test_a_twist_in_another_frame_is_refused(tmp_path):
    with pytest.raises(EvaluationError, match="frame 'camera'"):
        RecordedOperator.from_bag(_write(tmp_path / "rec", frame="camera"))


def test_a_bag_without_human_twist_is_refused_naming_its_topics(tmp_path):
    with BagWriter(tmp_path / "rec", {"/teleop/robot_gripper": FLOAT64}) as bag:
        bag.write("/teleop/robot_gripper", ORIGIN_NS, float64_msg(0.0))
    with pytest.raises(EvaluationError, match="no human_twist topic.*robot_gripper"):
        RecordedOperator.from_bag(tmp_path / "rec")


def test_a_missing_bag_is_refused(tmp_path):
    with pytest.raises(EvaluationError, match="does not exist"):
        RecordedOperator.from_bag(tmp_path / "nothing")


def test_non_finite_recordings_are_refused():
    with pytest.raises(EvaluationError, match="NaN or inf"):
        RecordedOperator([0.0], [[np.nan, 0, 0, 0, 0, 0]])


def test_an_episode_runs_on_the_recorded_input(tmp_path):
    bag = _write(tmp_path / "rec", seconds=1.0)
    settings = EpisodeSettings(time_limit=1.5, operator_bag=str(bag))
    result = run_episode(EpisodeSpec("passthrough", 0, 0, "careful", settings, record=True))
    tr = result.trace
    assert result.profile == "recorded"
    np.testing.assert_allclose(tr.u_h[:30, 0], 0.05)
    np.testing.assert_allclose(tr.u_con[:30], tr.u_h[:30])
    moved = tr.ee_position[29, 0] - tr.ee_position[0, 0]
    assert moved == pytest.approx(0.05 * 29 / 30, rel=0.25)
