"""The operator session without ROS: inputs as plain data, the hand tracker's outputs."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from sim_operator.errors import SimOperatorError
from sim_operator.operator import OperatorObservation, SimulatedOperator
from sim_operator.profiles import PROFILES
from sim_operator.session import (
    STATE_TIMEOUT_S,
    OperatorSession,
    OperatorSessionConfig,
    OperatorState,
)
from sim_operator.task import scene_task
from we_common.episode_seeds import episode_seeds
from we_common.scene_layout import BIN_POSITION, GRIPPER_DOWN_XYZW, PICK_POSITION

NS = 1_000_000_000
DT_NS = NS // 30
FRAME = "panda_link0"
DOWN = GRIPPER_DOWN_XYZW
OBJECT = np.array([0.55, -0.15, 0.10])  # the object's base, as sim_robot publishes it
BIN = np.array([*BIN_POSITION, 0.0])
START = np.array([0.40, 0.0, 0.40])  # the arm's tool centre point


def status(done: bool, episode: int = 0) -> str:
    return json.dumps({"done": done, "episode": episode, "seed": 0, "success": False})


def see(session: OperatorSession, now_ns: int, ee=START, opening=0.08, obj=OBJECT, done=False,
        episode=0) -> None:  # fmt: skip
    """One sim tick's messages, as sim_robot publishes them."""
    assert session.on_ee_pose(FRAME, ee, DOWN, now_ns).accepted
    assert session.on_gripper_opening(opening, now_ns).accepted
    assert session.on_object_pose(FRAME, obj, (0.0, 0.0, 0.0, 1.0), now_ns).accepted
    assert session.on_task_status(status(done, episode), now_ns).accepted


def test_before_any_input_it_publishes_only_hand_tracked_false():
    session = OperatorSession(OperatorSessionConfig())
    out = session.tick(NS)
    assert (out.tracked, out.send_command, out.state) == (False, False, OperatorState.WAITING)


def test_it_steers_once_a_running_episode_is_seen_with_the_models_action():
    session = OperatorSession(OperatorSessionConfig(profile="careful", seed=5))
    see(session, NS)
    out = session.tick(NS)
    assert (out.tracked, out.send_command, out.state) == (True, True, OperatorState.STEERING)
    assert out.frame_id == FRAME
    assert out.stamp_ns == NS
    assert "steering" in out.notice
    # the same model, task and seed, driven directly
    twin = SimulatedOperator(PROFILES["careful"], scene_task(OBJECT, BIN),
                             episode_seeds(5, 0).operator_rng(), 1.0 / 30.0)  # fmt: skip
    expected = twin.act(OperatorObservation(0.0, START, np.array(DOWN), 0.08, OBJECT, BIN))
    np.testing.assert_array_equal([*out.twist, out.gripper_velocity], expected)
    for k in range(1, 20):
        see(session, NS + k * DT_NS)
        out = session.tick(NS + k * DT_NS)
        u = twin.act(OperatorObservation(k * DT_NS / NS, START, np.array(DOWN), 0.08, OBJECT, BIN))
        np.testing.assert_array_equal([*out.twist, out.gripper_velocity], u)


def test_the_task_is_the_scene_seen_from_the_objects_first_pose():
    session = OperatorSession(OperatorSessionConfig())
    see(session, NS, obj=OBJECT + np.array([0.01, 0.0, 0.0]))
    session.tick(NS)
    task = session.operator.task
    seen = OBJECT + np.array([0.01, 0.0, 0.0])
    np.testing.assert_allclose(task.grasp_offset, np.array(PICK_POSITION) - seen)


def test_the_operator_steers_towards_its_approach_point():
    session = OperatorSession(OperatorSessionConfig(profile="careful"))
    far = np.array(PICK_POSITION) + np.array([0.0, 0.2, 0.10])  # 20 cm left of the approach
    see(session, NS, ee=far)
    v = np.array(session.tick(NS).twist[:3])
    assert v[1] < -0.05  # towards the approach point, at speed
    assert abs(v[1]) > 5 * abs(v[0])


def test_a_status_before_any_running_one_keeps_it_waiting():
    session = OperatorSession(OperatorSessionConfig())
    see(session, NS, done=True)
    assert session.tick(NS).state is OperatorState.WAITING


def test_the_end_of_the_episode_sends_one_zero_then_only_hand_tracked_false():
    session = OperatorSession(OperatorSessionConfig())
    see(session, NS)
    assert session.tick(NS).send_command
    see(session, NS + DT_NS, done=True)
    out = session.tick(NS + DT_NS)
    assert (out.send_command, out.tracked, out.state) == (True, False, OperatorState.ENDED)
    assert out.twist == (0.0,) * 6
    assert out.gripper_velocity == 0.0
    assert "ended" in out.notice
    see(session, NS + 2 * DT_NS, done=False, episode=1)  # sim_robot reset, the operator not
    out = session.tick(NS + 2 * DT_NS)
    assert (out.send_command, out.tracked, out.state) == (False, False, OperatorState.ENDED)


def test_stale_inputs_let_go_with_one_zero_until_they_are_fresh_again():
    session = OperatorSession(OperatorSessionConfig())
    see(session, NS)
    session.tick(NS)
    late = NS + int(STATE_TIMEOUT_S * NS) + DT_NS
    out = session.tick(late)
    assert (out.send_command, out.tracked, out.state) == (True, False, OperatorState.LOST)
    assert out.twist == (0.0,) * 6
    assert not session.tick(late + DT_NS).send_command
    see(session, late + 2 * DT_NS)
    out = session.tick(late + 2 * DT_NS)
    assert (out.send_command, out.tracked, out.state) == (True, True, OperatorState.STEERING)


def test_reset_waits_for_the_next_running_episode_and_seeds_a_new_operator():
    session = OperatorSession(OperatorSessionConfig(seed=3))
    see(session, NS)
    session.tick(NS)
    see(session, NS + DT_NS, done=True)
    session.tick(NS + DT_NS)
    assert session.reset(4, 1) == "operator careful restarted for episode 1 of seed 4"
    assert (session.seed, session.operator) == (4, None)
    # sim_robot not reset yet: its ended episode does not start the new operator
    see(session, NS + 2 * DT_NS, done=True)
    assert session.tick(NS + 2 * DT_NS).state is OperatorState.WAITING
    # sim_robot's next episode: its first status, then its first poses
    assert session.on_task_status(status(False, 1), NS + 3 * DT_NS).accepted
    assert session.tick(NS + 3 * DT_NS).state is OperatorState.WAITING  # poses are the old ones
    see(session, NS + 4 * DT_NS, episode=1)
    out = session.tick(NS + 4 * DT_NS)
    assert out.state is OperatorState.STEERING
    twin = SimulatedOperator(PROFILES["careful"], scene_task(OBJECT, BIN),
                             episode_seeds(4, 1).operator_rng(), 1.0 / 30.0)  # fmt: skip
    expected = twin.act(OperatorObservation(0.0, START, np.array(DOWN), 0.08, OBJECT, BIN))
    np.testing.assert_array_equal([*out.twist, out.gripper_velocity], expected)


def test_a_sim_reset_without_an_operator_reset_restarts_the_operator_in_the_new_episode():
    session = OperatorSession(OperatorSessionConfig())
    see(session, NS)
    session.tick(NS)
    first = session.operator
    see(session, NS + DT_NS, episode=1)
    out = session.tick(NS + DT_NS)
    assert (out.state, out.send_command, out.tracked) == (OperatorState.WAITING, True, False)
    see(session, NS + 2 * DT_NS, episode=1)
    assert session.tick(NS + 2 * DT_NS).state is OperatorState.STEERING
    assert session.operator is not first


def test_a_tick_at_the_same_time_repeats_the_last_action():
    session = OperatorSession(OperatorSessionConfig())
    see(session, NS)
    a = session.tick(NS)
    b = session.tick(NS)
    assert a.twist == b.twist


@pytest.mark.parametrize(
    ("call", "reason"),
    [
        (lambda s: s.on_ee_pose("world", START, DOWN, NS), "frame 'world' is not 'panda_link0'"),
        (lambda s: s.on_ee_pose(FRAME, [0.4, np.nan, 0.3], DOWN, NS), "non-finite"),
        (lambda s: s.on_object_pose(FRAME, START, (0.0, 0.0, 0.0, 2.0), NS), "not a unit"),
        (lambda s: s.on_object_pose(FRAME, [0.1, 0.2], DOWN, NS), "position \\(3\\)"),
        (lambda s: s.on_gripper_opening(-0.01, NS), "finite and >= 0"),
        (lambda s: s.on_task_status("{done", NS), "not JSON"),
        (lambda s: s.on_task_status('{"success": true}', NS), "no boolean 'done'"),
    ],
    ids=["frame", "nan", "quaternion", "shape", "opening", "json", "no done"],
)
def test_a_bad_input_is_refused_with_its_reason_and_changes_nothing(call, reason):
    session = OperatorSession(OperatorSessionConfig())
    verdict = call(session)
    assert not verdict.accepted
    assert re.search(reason, verdict.reason)
    assert session.tick(NS).state is OperatorState.WAITING


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"profile": "sloppy"}, "unknown operator profile 'sloppy'; choose from"),
        ({"seed": -1}, "seed must be an int >= 0"),
        ({"rate_hz": 0.0}, "rate_hz must be > 0"),
        ({"adaptive": 1}, "adaptive must be a bool"),
    ],
)
def test_a_bad_setting_is_refused_by_name(kwargs, match):
    with pytest.raises(SimOperatorError, match=match):
        OperatorSessionConfig(**kwargs)


def test_the_tracker_noise_profile_is_the_models_jitter_through_the_trackers_dead_band():
    session = OperatorSession(OperatorSessionConfig(profile="tracker_noise", seed=2))
    twin = SimulatedOperator(PROFILES["tracker_noise"], scene_task(OBJECT, BIN),
                             episode_seeds(2, 0).operator_rng(), 1.0 / 30.0)  # fmt: skip
    outs, expected = [], []
    for k in range(60):
        see(session, NS + k * DT_NS)
        out = session.tick(NS + k * DT_NS)
        outs.append([*out.twist, out.gripper_velocity])
        obs = OperatorObservation(k * DT_NS / NS, START, np.array(DOWN), 0.08, OBJECT, BIN)
        expected.append(twin.act(obs))
    np.testing.assert_array_equal(outs, expected)
    assert np.count_nonzero(np.array(outs)[:, 3:6] == 0.0) > 0  # jitter the dead band swallowed
