"""SimConfig, SceneLayout and CameraConfig validation."""

from __future__ import annotations

import math

import pytest
from sim_robot import CameraConfig, SceneLayout, SimConfig, SimRobotError


def test_defaults_are_valid_and_tick_four_physics_steps():
    config = SimConfig()
    assert config.steps_per_tick == 4
    assert config.control_period == pytest.approx(1 / 60)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("seed", -1, "seed"),
        ("seed", 1.0, "seed"),
        ("gui", 1, "gui"),
        ("physics_hz", 0.0, "physics_hz"),
        ("control_hz", 100.0, "divide"),
        ("control_hz", 480.0, "divide"),
        ("command_timeout", -0.1, "command_timeout"),
        ("max_linear_speed", math.nan, "max_linear_speed"),
        ("max_angular_speed", math.inf, "max_angular_speed"),
        ("joint_speed_scale", 1.5, "joint_speed_scale"),
        ("dls_damping", 0.0, "dls_damping"),
        ("tilt_threshold", 2.0, "tilt_threshold"),
        ("solver_iterations", 0, "solver_iterations"),
        ("time_limit", "long", "time_limit"),
        ("layout", None, "layout"),
        ("camera", "front", "camera"),
    ],
)
def test_sim_config_refuses_bad_values_naming_them(field, value, match):
    with pytest.raises(SimRobotError, match=match):
        SimConfig(**{field: value})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"object_size": (0.04, 0.04, 0.18)}, "does not fit"),
        ({"object_size": (0.02, 0.02)}, "object_size"),
        ({"grasp_depth": 0.2}, "grasp_depth"),
        ({"holder_position": (0.5, math.nan)}, r"holder_position\[1\]"),
        ({"bin_scale": -1.0}, "bin_scale"),
    ],
)
def test_scene_layout_refuses_impossible_geometry(kwargs, match):
    with pytest.raises(SimRobotError, match=match):
        SceneLayout(**kwargs)


def test_layout_goals_follow_the_geometry():
    layout = SceneLayout(holder_position=(0.5, -0.1), bin_position=(0.4, 0.3))
    assert layout.pick_position == pytest.approx((0.5, -0.1, 0.01 + 0.18 - 0.03))
    assert layout.place_position == pytest.approx((0.4, 0.3, 0.30))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"width": 4}, "width"),
        ({"height": 120.0}, "height"),
        ({"fov_deg": 180.0}, "fov_deg"),
        ({"near": 1.0, "far": 0.5}, "far"),
        ({"eye": (0.0, 0.0, 0.0), "target": (0.0, 0.0, 0.0)}, "coincide"),
    ],
)
def test_camera_config_refuses_bad_values(kwargs, match):
    with pytest.raises(SimRobotError, match=match):
        CameraConfig(**kwargs)
