"""PandaSim: the twist command path, limits, timeout, determinism, bad input, camera."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from sim_robot import CameraConfig, PandaSim, SimConfig, SimRobotError


def _hold(sim: PandaSim, twist, seconds: float, gripper: float = 0.0):
    observations = []
    for _ in range(round(seconds * sim.config.control_hz)):
        sim.command(twist, gripper)
        observations.append(sim.step())
    return observations


def _rotation_between(q_from, q_to) -> np.ndarray:
    return (Rotation.from_quat(q_to) * Rotation.from_quat(q_from).inv()).as_rotvec()


@pytest.mark.parametrize(
    ("axis", "speed"), [(0, 0.1), (0, -0.1), (1, 0.1), (1, -0.1), (2, 0.1), (2, -0.1)]
)
def test_constant_linear_twist_moves_the_tool_v_t_along_its_axis(sim, axis, speed):
    start = sim.reset(0)
    twist = np.zeros(6)
    twist[axis] = speed
    end = _hold(sim, twist, 1.0)[-1]
    displacement = end.ee_position - start.ee_position
    assert displacement[axis] == pytest.approx(speed * 1.0, rel=0.10)
    others = np.delete(displacement, axis)
    assert np.all(np.abs(others) < 0.01)
    assert np.linalg.norm(_rotation_between(start.ee_orientation, end.ee_orientation)) < 0.02


@pytest.mark.parametrize("axis", [3, 4, 5])
def test_angular_twist_rotates_the_tool_about_that_base_axis(sim, axis):
    start = sim.reset(0)
    twist = np.zeros(6)
    twist[axis] = 0.4
    end = _hold(sim, twist, 1.0)[-1]
    rotation = _rotation_between(start.ee_orientation, end.ee_orientation)
    assert rotation[axis - 3] == pytest.approx(0.4, rel=0.10)
    assert np.all(np.abs(np.delete(rotation, axis - 3)) < 0.04)
    assert np.linalg.norm(end.ee_position - start.ee_position) < 0.01


def test_zero_twist_holds_the_pose(sim):
    sim.reset(0)
    start = _hold(sim, np.zeros(6), 0.2)[-1]
    end = _hold(sim, np.zeros(6), 2.0)[-1]
    assert np.linalg.norm(end.ee_position - start.ee_position) < 1e-3
    assert np.linalg.norm(_rotation_between(start.ee_orientation, end.ee_orientation)) < 2e-3
    assert end.gripper_opening == pytest.approx(start.gripper_opening, abs=1e-3)


def test_twist_beyond_the_limits_is_clamped_to_them_direction_kept(sim):
    sim.reset(0)
    applied = sim.command([0.0, 3.0, 4.0, 0.0, 0.0, 9.0], 1.0)
    config = sim.config
    assert applied.clamped
    assert np.linalg.norm(applied.twist[:3]) == pytest.approx(config.max_linear_speed)
    np.testing.assert_allclose(applied.twist[:3] / config.max_linear_speed, [0.0, 0.6, 0.8])
    assert np.linalg.norm(applied.twist[3:]) == pytest.approx(config.max_angular_speed)
    assert applied.gripper_velocity == config.max_gripper_speed


def test_twist_within_the_limits_is_held_unchanged(sim):
    sim.reset(0)
    applied = sim.command([0.01, -0.02, 0.03, 0.1, 0.0, -0.2], -0.01)
    assert not applied.clamped
    np.testing.assert_array_equal(applied.twist, [0.01, -0.02, 0.03, 0.1, 0.0, -0.2])


def test_measured_tool_speed_stays_within_the_linear_limit(sim):
    """A step from rest to ten times the limit: at most a 10 % overshoot in the first tick."""
    sim.reset(0)
    observations = _hold(sim, [0.0, 0.0, -5.0, 0.0, 0.0, 0.0], 0.4)
    speeds = [np.linalg.norm(o.ee_twist[:3]) for o in observations]
    assert max(speeds) <= sim.config.max_linear_speed * 1.10
    assert max(speeds[3:]) <= sim.config.max_linear_speed * 1.02
    assert min(speeds[3:]) > sim.config.max_linear_speed * 0.9


def test_joint_speeds_and_positions_stay_within_the_urdf_limits(sim):
    """Push the tool outwards and spin it until the arm is stretched against its limits."""
    sim.reset(0)
    limits = sim.joint_limits
    lower, upper, velocity = limits.lower, limits.upper, limits.velocity
    for obs in _hold(sim, [0.5, 0.0, 0.2, 0.0, 0.0, 1.5], 3.0):
        q, qdot = obs.joint_positions[:7], obs.joint_velocities[:7]
        assert np.all(q >= lower - 1e-3)
        assert np.all(q <= upper + 1e-3)
        assert np.all(np.abs(qdot) <= velocity * 1.05)
        assert np.all(np.isfinite(obs.ee_position))


def test_gripper_velocity_closes_and_opens_within_its_travel(sim):
    sim.reset(0)
    closed = _hold(sim, np.zeros(6), 1.5, gripper=-0.1)[-1]
    assert closed.gripper_opening < 0.002
    opened = _hold(sim, np.zeros(6), 1.5, gripper=0.1)[-1]
    assert opened.gripper_opening == pytest.approx(0.08, abs=0.002)


def test_arm_stops_once_commands_stop_for_the_timeout(sim):
    sim.reset(0)
    sim.command([0.1, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0)
    ticks = round(sim.config.command_timeout * sim.config.control_hz)
    moving = [sim.step() for _ in range(ticks - 1)]
    assert moving[-1].ee_position[0] - moving[0].ee_position[0] > 0.01
    after = [sim.step() for _ in range(30)]
    assert np.linalg.norm(after[-1].ee_position - after[5].ee_position) < 1e-3


@pytest.mark.parametrize(
    "twist", [[np.nan, 0, 0, 0, 0, 0], [0, 0, np.inf, 0, 0, 0], [0, 0, 0, 0, -np.inf, 0]]
)
def test_non_finite_twist_is_refused_and_stops_the_arm(sim, twist):
    sim.reset(0)
    moving = _hold(sim, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0], 0.3)[-1]
    with pytest.raises(SimRobotError, match="finite"):
        sim.command(twist, 0.0)
    for _ in range(10):
        sim.step()
    settled = sim.step()
    assert np.all(np.isfinite(settled.ee_position))
    assert np.linalg.norm(settled.ee_position - moving.ee_position) < 0.02
    assert np.linalg.norm(settled.ee_twist[:3]) < 1e-2


def test_non_finite_gripper_velocity_is_refused(sim):
    sim.reset(0)
    with pytest.raises(SimRobotError, match="finite"):
        sim.command(np.zeros(6), float("nan"))


@pytest.mark.parametrize("twist", [np.zeros(5), np.zeros(7), "fast", None])
def test_misshapen_twist_is_refused(sim, twist):
    sim.reset(0)
    with pytest.raises(SimRobotError, match="command"):
        sim.command(twist, 0.0)


def _drive_pattern(instance: PandaSim) -> np.ndarray:
    rows = []
    for k in range(90):
        phase = k / 30.0
        instance.command([0.1 * np.cos(phase), 0.1 * np.sin(phase), -0.05, 0.0, 0.0, 0.3], -0.05)
        obs = instance.step()
        rows.append(np.concatenate([obs.joint_positions, obs.object_position]))
    return np.array(rows)


def _trajectory(seed: int) -> np.ndarray:
    with PandaSim(SimConfig(seed=seed)) as instance:
        return _drive_pattern(instance)


def test_same_seed_and_commands_give_the_same_trajectory():
    np.testing.assert_array_equal(_trajectory(5), _trajectory(5))


def test_different_seeds_start_differently():
    first, second = _trajectory(5)[0], _trajectory(6)[0]
    assert not np.allclose(first, second)


def test_reset_with_the_same_seed_restores_the_initial_state(sim):
    fresh = sim.reset(3)
    _hold(sim, [0.1, 0.1, 0.0, 0.0, 0.0, 0.2], 0.5, gripper=-0.05)
    again = sim.reset(3)
    assert again.sim_time == 0.0
    np.testing.assert_array_equal(again.joint_positions, fresh.joint_positions)
    np.testing.assert_array_equal(again.object_position, fresh.object_position)
    assert not sim.status.done


def test_two_simulators_in_one_process_are_independent():
    with PandaSim(SimConfig(seed=1)) as moved, PandaSim(SimConfig(seed=1)) as still:
        assert moved.client != still.client
        start = still.observe().ee_position
        for _ in range(30):
            moved.command([0.0, 0.2, 0.0, 0.0, 0.0, 0.0], 0.0)
            moved.step()
            still.step()
        assert moved.observe().ee_position[1] - start[1] > 0.05
        assert np.linalg.norm(still.observe().ee_position - start) < 1e-3


def test_fresh_episode_is_neither_done_nor_knocked_over(sim):
    sim.reset(0)
    _hold(sim, np.zeros(6), 0.5)
    status = sim.status
    assert not status.done
    assert not status.knocked_over
    assert status.tilt < 0.05
    assert status.elapsed == pytest.approx(0.5)


def test_camera_renders_an_rgb_image_of_the_configured_size():
    config = SimConfig(camera=CameraConfig(width=64, height=48))
    with PandaSim(config) as instance:
        image = instance.render_camera()
    assert image.shape == (48, 64, 3)
    assert image.dtype == np.uint8
    assert image.std() > 10.0  # a scene, not a blank frame


def test_closed_simulator_refuses_to_step():
    instance = PandaSim(SimConfig())
    instance.close()
    instance.close()
    with pytest.raises(SimRobotError, match="closed"):
        instance.step()


@pytest.mark.parametrize("seed", [-1, 1.5, True])
def test_reset_refuses_a_bad_seed(sim, seed):
    with pytest.raises(SimRobotError, match="seed"):
        sim.reset(seed)


def test_episode_after_other_episodes_repeats_the_fresh_trajectory():
    fresh = _trajectory(5)
    with PandaSim(SimConfig(seed=2)) as instance:
        for _ in range(40):
            instance.command([0.2, 0.0, -0.2, 0.0, 0.0, 0.5], -0.1)
            instance.step()
        instance.reset(5)
        again = _drive_pattern(instance)
    np.testing.assert_array_equal(again, fresh)
