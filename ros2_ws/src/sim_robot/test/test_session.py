"""SimSession: the node's message handling without ROS."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys

import numpy as np
import pytest
from sim_robot import BASE_FRAME, GRIPPER_DOWN_XYZW, PandaSim, SimConfig, SimRobotError
from sim_robot.session import SimSession, SimSessionConfig
from we_common.geometry import proportional_twist


@pytest.fixture
def session(sim):
    sim.reset(0)
    return SimSession(sim, SimSessionConfig(camera_rate=0.0))


def _run(session, ticks, twist=None, gripper=None):
    tick = None
    for _ in range(ticks):
        if twist is not None:
            session.on_twist(BASE_FRAME, twist[:3], twist[3:])
        if gripper is not None:
            session.on_gripper(gripper)
        tick = session.tick()
    return tick


def test_accepted_twist_moves_the_arm(session):
    start = session.sim.observe().ee_position
    tick = _run(session, 30, twist=[0.1, 0, 0, 0, 0, 0])
    assert tick.observation.ee_position[0] - start[0] > 0.04


@pytest.mark.parametrize("frame", ["", "world", "panda_hand"])
def test_twist_in_another_frame_is_refused_naming_it_and_stops_the_arm(session, frame):
    _run(session, 10, twist=[0.1, 0, 0, 0, 0, 0])
    verdict = session.on_twist(frame, [0.1, 0, 0], [0, 0, 0])
    assert not verdict.accepted
    assert repr(frame) in verdict.reason
    before = session.tick().observation.ee_position
    after = _run(session, 20).observation.ee_position
    assert np.linalg.norm(after - before) < 2e-3


@pytest.mark.parametrize(
    ("linear", "angular"), [([np.nan, 0, 0], [0, 0, 0]), ([0, 0, 0], [0, np.inf, 0])]
)
def test_non_finite_twist_is_refused(session, linear, angular):
    verdict = session.on_twist(BASE_FRAME, linear, angular)
    assert not verdict.accepted
    assert "non-finite" in verdict.reason


def test_misshapen_twist_is_refused(session):
    verdict = session.on_twist(BASE_FRAME, [0.1, 0.0], [0.0, 0.0, 0.0])
    assert not verdict.accepted


def test_twist_slightly_beyond_the_limit_is_clamped(session):
    verdict = session.on_twist(BASE_FRAME, [0.8, 0, 0], [0, 0, 0])
    assert verdict.accepted
    assert verdict.clamped


def test_twist_far_beyond_the_limit_is_refused_not_clamped(session):
    verdict = session.on_twist(BASE_FRAME, [0.0, 0.0, -100.0], [0, 0, 0])
    assert not verdict.accepted
    assert "100 m/s" in verdict.reason
    start = session.sim.observe().ee_position
    after = _run(session, 20).observation.ee_position
    assert np.linalg.norm(after - start) < 2e-3


@pytest.mark.parametrize(("value", "accepted"), [(0.05, True), (0.3, True), (5.0, False)])
def test_gripper_velocity_is_clamped_or_refused_by_magnitude(session, value, accepted):
    assert session.on_gripper(value).accepted is accepted


@pytest.mark.parametrize("value", [float("nan"), float("inf"), "open"])
def test_non_numeric_or_non_finite_gripper_velocity_is_refused(session, value):
    assert not session.on_gripper(value).accepted


def test_silent_twist_source_is_zeroed_while_the_gripper_keeps_talking(session):
    session.on_twist(BASE_FRAME, [0.1, 0, 0], [0, 0, 0])
    timeout_ticks = round(session.sim.config.command_timeout * session.sim.config.control_hz)
    _run(session, timeout_ticks + 2, gripper=-0.02)
    before = session.sim.observe().ee_position
    after = _run(session, 20, gripper=-0.02).observation
    assert np.linalg.norm(after.ee_position - before) < 1e-3
    assert after.gripper_opening < 0.07  # the gripper command still acts


def test_camera_images_come_at_the_configured_rate(sim):
    sim.reset(0)
    session = SimSession(sim, SimSessionConfig(camera_rate=10.0))
    images = [session.tick().image for _ in range(60)]  # 1 s of simulated time
    shots = [image for image in images if image is not None]
    assert len(shots) == 10
    assert shots[0].shape == (sim.config.camera.height, sim.config.camera.width, 3)


def test_clock_is_monotonic_across_a_reset(session):
    stamps = [session.tick().stamp_ns for _ in range(5)]
    message = session.reset()
    assert "episode 1" in message
    assert session.sim.seed == session.sim.config.seed + 1
    stamps += [session.tick().stamp_ns for _ in range(5)]
    assert all(later > earlier for earlier, later in itertools.pairwise(stamps))
    assert session.sim.sim_time == pytest.approx(5 / 60)


def test_reset_starts_an_episode_without_the_old_commands(session):
    _run(session, 5, twist=[0.1, 0, 0, 0, 0, 0])
    session.reset()
    start = session.sim.observe().ee_position
    after = _run(session, 10).observation.ee_position
    assert np.linalg.norm(after - start) < 1e-3


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"accepted_frames": ()}, "accepted_frames"),
        ({"refuse_factor": 0.5}, "refuse_factor"),
        ({"camera_rate": -1.0}, "camera_rate"),
    ],
)
def test_session_config_refuses_bad_values(kwargs, match):
    with pytest.raises(SimRobotError, match=match):
        SimSessionConfig(**kwargs)


def test_session_refuses_a_config_of_the_wrong_type():
    with PandaSim(SimConfig()) as instance, pytest.raises(SimRobotError, match="SimSessionConfig"):
        SimSession(instance, {"camera_rate": 1.0})


# -- the calling sequence of a caller without ROS (the closed-loop evaluation) --------------------


def test_state_can_be_read_before_the_first_tick(session):
    assert session.observe().sim_time == 0.0
    assert session.status.elapsed == 0.0
    assert not session.status.done


def test_command_of_a_tick_drives_the_arm_to_a_goal_in_simulated_time(session):
    obs = session.observe()
    goal = obs.ee_position + np.array([0.05, -0.03, 0.02])
    for _ in range(90):
        twist = proportional_twist(
            obs.ee_position, obs.ee_orientation, goal, GRIPPER_DOWN_XYZW, 3.0, 3.0, 0.3, 1.0
        )
        verdict = session.command(BASE_FRAME, twist, 0.0)
        assert not verdict.refused
        tick = session.tick()
        obs = tick.observation
    assert obs.sim_time == pytest.approx(90 / session.sim.config.control_hz)
    assert np.linalg.norm(obs.ee_position - goal) < 3e-3
    assert tick.status == session.status


def test_command_within_the_limits_is_applied_unchanged(session):
    twist = [0.01, -0.02, 0.03, 0.1, 0.0, -0.2]
    verdict = session.command(BASE_FRAME, twist, -0.01)
    assert (verdict.refused, verdict.clamped) == (False, False)
    applied = session.tick().applied
    np.testing.assert_array_equal(applied.twist, twist)
    assert applied.gripper_velocity == -0.01
    assert not applied.clamped


def test_command_beyond_the_limits_is_reported_clamped_and_applied_at_the_limits(session):
    config = session.sim.config
    verdict = session.command(BASE_FRAME, [0.0, 0.6, 0.8, 0.0, 0.0, 0.0], 0.2)
    assert verdict.clamped
    assert not verdict.refused
    applied = session.tick().applied
    assert applied.clamped
    np.testing.assert_allclose(applied.twist[:3], [0.0, 0.6 * 0.5, 0.8 * 0.5])
    assert np.linalg.norm(applied.twist[:3]) <= config.max_linear_speed
    assert applied.gripper_velocity == config.max_gripper_speed


@pytest.mark.parametrize(
    ("frame", "twist"),
    [
        ("world", [0.1, 0, 0, 0, 0, 0]),
        (BASE_FRAME, [0.1] * 7),
        (BASE_FRAME, [0, 0, -100.0, 0, 0, 0]),
    ],
    ids=["frame", "length", "magnitude"],
)
def test_refused_twist_of_a_tick_is_applied_as_zero_while_the_gripper_acts(session, frame, twist):
    verdict = session.command(frame, twist, -0.02)
    assert verdict.refused
    assert not verdict.twist.accepted
    assert verdict.gripper.accepted
    applied = session.tick().applied
    np.testing.assert_array_equal(applied.twist, np.zeros(6))
    assert applied.gripper_velocity == -0.02


def test_silent_inputs_are_applied_as_zero_after_their_timeout(session):
    session.command(BASE_FRAME, [0.05, 0, 0, 0, 0, 0], 0.01)
    config = session.sim.config
    ticks = round(config.command_timeout * config.control_hz)
    applied = [session.tick().applied for _ in range(ticks + 1)]
    assert applied[0].twist[0] == 0.05
    assert applied[ticks - 1].gripper_velocity == 0.01
    np.testing.assert_array_equal(applied[ticks].twist, np.zeros(6))
    assert applied[ticks].gripper_velocity == 0.0


def test_camera_renders_when_asked_with_the_periodic_camera_off(session):
    assert session.tick().image is None
    image = session.render_camera()
    camera = session.sim.config.camera
    assert image.shape == (camera.height, camera.width, 3)
    assert image.dtype == np.uint8
    assert image.std() > 0.0  # a scene, not a blank frame


def test_session_runs_without_rclpy():
    code = "import sys, sim_robot.session, sim_robot.parameters; print('rclpy' in sys.modules)"
    # The whole environment: the ROS wheels' bootstrap re-executes the interpreter with it.
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=dict(os.environ)
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "False"
