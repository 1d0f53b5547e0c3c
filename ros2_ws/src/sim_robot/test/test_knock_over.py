"""The task monitor in the simulator: sweeping the gripper through the upright object.

The sweep runs along base x at grasp height, through the object's axis. The fingers open along
base y, so an open gripper straddles the handle and passes it; closed, the fingers hit it.
"""

from __future__ import annotations

import numpy as np
import pytest

SWEEP = 0.24  # m, centred on the object


def _sweep(sim, drive_to, speed: float, gripper_velocity: float):
    sim.reset(0)
    x, y, z = sim.config.layout.pick_position
    start = np.array([x - SWEEP / 2.0, y, z])
    drive_to(sim, start + np.array([0.0, 0.0, 0.12]), gripper_velocity)
    drive_to(sim, start, gripper_velocity)
    for _ in range(round(SWEEP / speed * sim.config.control_hz)):
        sim.command([speed, 0.0, 0.0, 0.0, 0.0, 0.0], gripper_velocity)
        sim.step()
    for _ in range(30):  # let the object come to rest
        sim.command(np.zeros(6), gripper_velocity)
        obs = sim.step()
    assert obs.ee_position[0] > x + 0.08  # the tool really went through the object's place
    return sim.status


def test_fast_sweep_through_the_object_knocks_it_over(sim, drive_to):
    status = _sweep(sim, drive_to, speed=0.5, gripper_velocity=-0.1)
    assert status.knocked_over
    assert status.failure_reason == "knocked_over"


def test_slow_sweep_with_the_gripper_open_around_the_object_does_not(sim, drive_to):
    status = _sweep(sim, drive_to, speed=0.05, gripper_velocity=0.1)
    assert not status.knocked_over
    assert not status.failed
    assert status.tilt < 0.1


@pytest.mark.parametrize("speed", [0.05, 0.2])
def test_closed_gripper_pushing_the_object_knocks_it_over_at_any_speed(sim, drive_to, speed):
    assert _sweep(sim, drive_to, speed=speed, gripper_velocity=-0.1).knocked_over
