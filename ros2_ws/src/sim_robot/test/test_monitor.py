"""TaskMonitor on synthetic object states (no simulator)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from sim_robot import SceneLayout, SimRobotError
from sim_robot.monitor import ObjectState, TaskMonitor, tilt_of

LAYOUT = SceneLayout()
HALF = LAYOUT.object_size[2] / 2.0
UPRIGHT = np.array([0.0, 0.0, 0.0, 1.0])
IN_HOLDER = np.array([*LAYOUT.holder_position, LAYOUT.holder_floor + HALF])
IN_BIN = np.array([*LAYOUT.bin_position, 0.03])
LYING = Rotation.from_euler("x", math.pi / 2).as_quat()


def _state(position, orientation=UPRIGHT, speed=0.0, fingers=(False, False), opening=0.08):
    return ObjectState(
        position=np.asarray(position, dtype=float),
        orientation=np.asarray(orientation, dtype=float),
        speed=speed,
        left_finger_contact=fingers[0],
        right_finger_contact=fingers[1],
        robot_contact=any(fingers),
        gripper_opening=opening,
    )


def _monitor() -> TaskMonitor:
    return TaskMonitor(LAYOUT, tilt_threshold=0.5, time_limit=60.0)


def _grasped(position):
    return _state(position, fingers=(True, True), opening=0.02)


def test_object_resting_in_the_holder_is_neither_done_nor_knocked_over():
    status = _monitor().update(1.0, _state(IN_HOLDER))
    assert not status.done
    assert not status.knocked_over
    assert status.elapsed == 1.0


def test_tilted_ungrasped_object_is_knocked_over():
    tilted = Rotation.from_euler("y", 0.6).as_quat()
    status = _monitor().update(0.5, _state(IN_HOLDER, tilted))
    assert status.knocked_over
    assert status.failed
    assert status.failure_reason == "knocked_over"


def test_object_pushed_out_of_the_holder_is_knocked_over():
    status = _monitor().update(0.5, _state(IN_HOLDER + np.array([0.05, 0.0, 0.0])))
    assert status.knocked_over


def test_closed_fingers_pushing_the_object_are_not_a_grasp():
    pushed = _state(IN_HOLDER + np.array([0.05, 0.0, 0.0]), fingers=(True, True), opening=0.0)
    status = _monitor().update(0.5, pushed)
    assert not status.grasped
    assert not status.holding
    assert status.knocked_over


def test_grasped_object_leaving_the_holder_is_lifted_not_knocked_over():
    status = _monitor().update(0.5, _grasped(IN_HOLDER + np.array([0.0, 0.0, 0.15])))
    assert status.grasped
    assert status.lifted
    assert not status.failed


def test_brief_contact_loss_during_the_lift_is_not_a_release():
    monitor = _monitor()
    monitor.update(1.0, _grasped(IN_HOLDER + np.array([0.0, 0.0, 0.01])))
    status = monitor.update(1.1, _state(IN_HOLDER + np.array([0.0, 0.0, 0.05]), speed=0.1))
    assert not status.failed


def test_released_in_the_bin_succeeds_after_settling():
    monitor = _monitor()
    monitor.update(2.0, _grasped(IN_HOLDER + np.array([0.0, 0.0, 0.15])))
    assert not monitor.update(3.0, _state(IN_BIN, LYING)).success  # at rest, not yet settled
    status = monitor.update(3.3, _state(IN_BIN, LYING))
    assert status.success
    assert status.in_bin
    assert status.completion_time == pytest.approx(3.3)
    assert not status.failed


def test_a_success_reports_the_object_grasped_though_it_ends_released():
    monitor = _monitor()
    before = monitor.update(1.0, _state(IN_HOLDER))
    assert (before.grasped, before.holding) == (False, False)
    held = monitor.update(2.0, _grasped(IN_HOLDER + np.array([0.0, 0.0, 0.15])))
    assert (held.grasped, held.holding) == (True, True)
    monitor.update(3.0, _state(IN_BIN, LYING))
    status = monitor.update(3.3, _state(IN_BIN, LYING))
    assert status.success
    assert (status.grasped, status.holding, status.lifted) == (True, False, True)
    assert json.loads(status.to_json())["grasped"] is True


def test_grasped_starts_false_again_after_a_reset():
    monitor = _monitor()
    monitor.update(2.0, _grasped(IN_HOLDER + np.array([0.0, 0.0, 0.15])))
    monitor.reset()
    status = monitor.update(0.1, _state(IN_HOLDER))
    assert (status.grasped, status.holding) == (False, False)


def test_object_moving_in_the_bin_has_not_succeeded_yet():
    monitor = _monitor()
    monitor.update(3.0, _state(IN_BIN, LYING, speed=0.3))
    assert not monitor.update(3.5, _state(IN_BIN, LYING, speed=0.3)).success


def test_lifted_object_dropped_on_the_table_has_dropped():
    monitor = _monitor()
    monitor.update(2.0, _grasped(IN_HOLDER + np.array([0.0, 0.0, 0.15])))
    status = monitor.update(3.0, _state([0.4, 0.0, 0.01], LYING))
    assert status.dropped
    assert status.failure_reason == "dropped"


def test_lifted_object_still_falling_outside_the_bin_has_not_failed_yet():
    monitor = _monitor()
    monitor.update(2.0, _grasped(IN_HOLDER + np.array([0.0, 0.0, 0.15])))
    assert not monitor.update(3.0, _state([0.4, 0.0, 0.2], speed=1.0)).failed


def test_episode_times_out_at_the_limit():
    monitor = _monitor()
    assert not monitor.update(59.9, _state(IN_HOLDER)).failed
    status = monitor.update(60.0, _state(IN_HOLDER))
    assert status.failed
    assert status.failure_reason == "timeout"


def test_status_is_frozen_once_done_until_reset():
    monitor = _monitor()
    monitor.update(1.0, _state(IN_HOLDER + np.array([0.1, 0.0, 0.0])))
    frozen = monitor.update(2.0, _state(IN_HOLDER))
    assert frozen.knocked_over
    assert frozen.elapsed == 1.0
    monitor.reset()
    assert not monitor.update(0.1, _state(IN_HOLDER)).done


def test_status_serialises_to_a_json_object_with_done():
    status = _monitor().update(60.0, _state(IN_HOLDER))
    data = json.loads(status.to_json())
    assert data["done"] is True
    assert data["failure_reason"] == "timeout"
    assert data["elapsed"] == 60.0


@given(st.floats(0.0, math.pi / 2 - 1e-3), st.floats(-math.pi, math.pi))
def test_tilt_is_the_angle_from_upright_whatever_the_yaw(angle, yaw):
    quaternion = Rotation.from_euler("zy", [yaw, angle]).as_quat()
    assert tilt_of(quaternion) == pytest.approx(angle, abs=1e-6)


@pytest.mark.parametrize("name", ["tilt_threshold", "time_limit"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_monitor_refuses_non_positive_or_non_finite_settings(name, value):
    kwargs = {"tilt_threshold": 0.5, "time_limit": 60.0, name: value}
    with pytest.raises(SimRobotError, match=name):
        TaskMonitor(LAYOUT, **kwargs)


def test_monitor_refuses_a_misshapen_pose():
    with pytest.raises(SimRobotError, match="position"):
        _monitor().update(0.0, _state([0.0, 0.0]))


def test_status_fields_are_plain_python_types_whatever_the_input():
    monitor = _monitor()
    monitor.update(2.0, _grasped(IN_HOLDER + np.array([0.0, 0.0, 0.15])))
    status = monitor.update(2.1, _state(IN_BIN, LYING))
    for name, value in status.to_dict().items():
        assert type(value) in (bool, float, str, type(None)), name
