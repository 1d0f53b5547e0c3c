"""The sim_robot node's parameter table and its conversion to settings (no ROS)."""

from __future__ import annotations

import math

import pytest
from sim_robot import CameraConfig, SimRobotError
from sim_robot.config import CAMERA_SIZE_RANGE
from sim_robot.parameters import PARAMETERS, NodeSettings, settings_from_parameters

SPECS = {spec.name: spec for spec in PARAMETERS}


def test_defaults_build_the_default_settings():
    settings = settings_from_parameters({})
    assert settings.sim.control_hz == 60.0
    assert settings.real_time_factor == 1.0
    assert settings.publish_clock is False
    assert settings.session.camera_rate == 5.0


@pytest.mark.parametrize("spec", PARAMETERS, ids=lambda s: s.name)
def test_every_default_lies_in_its_range_and_has_a_matching_type(spec):
    expected = {"double": float, "integer": int, "bool": bool, "string": str}[spec.kind]
    assert type(spec.default) is expected
    if spec.bounds is not None:
        assert spec.bounds[0] <= spec.default <= spec.bounds[1]
    assert spec.description


def test_values_reach_the_configurations():
    settings = settings_from_parameters(
        {"holder_x_m": 0.5, "bin_y_m": 0.25, "camera_width": 64, "refuse_factor": 3.0, "seed": 9}
    )
    assert settings.sim.layout.holder_position == (0.5, -0.15)
    assert settings.sim.layout.bin_position == (0.45, 0.25)
    assert settings.sim.camera.width == 64
    assert settings.session.refuse_factor == 3.0
    assert settings.sim.seed == 9


def test_control_rate_that_does_not_divide_the_physics_rate_is_refused():
    with pytest.raises(SimRobotError, match="divide"):
        settings_from_parameters({"control_rate_hz": 100.0})


@pytest.mark.parametrize(
    ("old", "new"),
    [(former, spec.name) for spec in PARAMETERS for former in spec.former_names],
)
def test_a_former_name_is_refused_naming_the_new_one(old, new):
    with pytest.raises(SimRobotError, match=f"'{old}' was renamed '{new}'"):
        settings_from_parameters({old: SPECS[new].default})


def test_every_parameter_name_follows_the_naming_rule():
    old_style = (
        "_speed",
        "_timeout",
        "_hz",
        "_rate",
        "_limit",
        "_threshold",
        "_jitter",
        "_x",
        "_y",
    )
    assert [n for n in SPECS if n.endswith(old_style) and not n.endswith("_rate_hz")] == []


def test_unknown_parameter_is_refused_naming_it():
    with pytest.raises(SimRobotError, match="speed_limit"):
        settings_from_parameters({"speed_limit": 1.0})


def test_defaults_are_the_library_configurations_defaults():
    assert settings_from_parameters({}) == NodeSettings()


@pytest.mark.parametrize(
    ("values", "match"),
    [
        ({"control_rate_hz": 60}, "control_rate_hz.*decimal point"),
        ({"seed": True}, "seed"),
        ({"max_linear": 50.0}, "max_linear"),
        ({"camera_width": 2000}, "camera_width"),
    ],
)
def test_a_value_rclpy_would_refuse_is_refused_naming_the_parameter(values, match):
    with pytest.raises(SimRobotError, match=match):
        settings_from_parameters(values)


@pytest.mark.parametrize("name", ["camera_width", "camera_height"])
def test_camera_size_range_is_the_one_the_camera_config_accepts(name):
    low, high = SPECS[name].bounds
    assert (low, high) == CAMERA_SIZE_RANGE
    field = name.removeprefix("camera_")
    assert getattr(CameraConfig(**{field: high}), field) == high
    with pytest.raises(SimRobotError, match=field):
        CameraConfig(**{field: high + 1})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"real_time_factor": 0.0}, "real_time_factor"),
        ({"real_time_factor": math.nan}, "real_time_factor"),
        ({"publish_clock": 1}, "publish_clock"),
    ],
)
def test_node_settings_refuse_bad_values(kwargs, match):
    with pytest.raises(SimRobotError, match=match):
        NodeSettings(**kwargs)
