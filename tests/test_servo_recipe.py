"""The real-arm recipe against MoveIt Servo's documented parameters and topics (Servo is not
installable here).

``SERVO_PARAMETERS`` is the list of ServoNode's parameters (names relative to the ``moveit_servo``
prefix it reads, with their types and, where restricted, their choices) as
``moveit_ros/moveit_servo/config/servo_parameters.yaml`` of moveit/moveit2 declares them in the
generate_parameter_library file at commit 73764104d2dc6a618e30e778f6d5f95127e68758 (the new Servo
API of Jazzy: twists in their own ``header.frame_id``, no ``robot_link_command_frame``, the
planning frame from the IK solver). The node name ``servo_node`` and the ``moveit_servo`` prefix
are those of moveit_servo's ``launch/demo_ros_api.launch.py``. Checked here:
``config/servo_overlay.yaml`` sets only such names with their types, ``real_arm.launch.py`` sends
``filtered_twist`` where Servo listens, the timeout fits the filter's output gap, and the
docs/ros.md twist_mux recipe wires the filter and a joystick with sane priorities and timeouts.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from we_bringup import real_arm
from we_bringup.launching import real_arm_arguments, real_arm_entries
from we_bringup.pipeline import RemapBinding
from we_filter.parameters import PARAMETERS as FILTER_PARAMETERS

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "ros2_ws" / "src" / "we_bringup" / "config"
DOCS = ROOT / "docs" / "ros.md"

# name: (type, choices or None), from servo_parameters.yaml (module docstring).
SERVO_PARAMETERS: dict[str, tuple[type, tuple[str, ...] | None]] = {
    "thread_priority": (int, None),
    "publish_period": (float, None),
    "max_expected_latency": (float, None),
    "move_group_name": (str, None),
    "active_subgroup": (str, None),
    "pose_command_in_topic": (str, None),
    "cartesian_command_in_topic": (str, None),
    "joint_command_in_topic": (str, None),
    "command_in_type": (str, ("unitless", "speed_units")),
    "scale.linear": (float, None),
    "scale.rotational": (float, None),
    "scale.joint": (float, None),
    "incoming_command_timeout": (float, None),
    "apply_twist_commands_about_ee_frame": (bool, None),
    "pose_tracking.linear_tolerance": (float, None),
    "pose_tracking.angular_tolerance": (float, None),
    "status_topic": (str, None),
    "command_out_topic": (str, None),
    "command_out_type": (str, ("trajectory_msgs/JointTrajectory", "std_msgs/Float64MultiArray")),
    "publish_joint_positions": (bool, None),
    "publish_joint_velocities": (bool, None),
    "publish_joint_accelerations": (bool, None),
    "monitored_planning_scene_topic": (str, None),
    "joint_topic": (str, None),
    "check_octomap_collisions": (bool, None),
    "is_primary_planning_scene_monitor": (bool, None),
    "use_smoothing": (bool, None),
    "smoothing_filter_plugin_name": (str, None),
    "check_collisions": (bool, None),
    "self_collision_proximity_threshold": (float, None),
    "scene_collision_proximity_threshold": (float, None),
    "collision_check_rate": (float, None),
    "lower_singularity_threshold": (float, None),
    "hard_stop_singularity_threshold": (float, None),
    "leaving_singularity_threshold_multiplier": (float, None),
    "singularity_step_scale": (float, None),
    "halt_all_joints_in_joint_mode": (bool, None),
    "halt_all_joints_in_cartesian_mode": (bool, None),
    "joint_limit_margins": (list, None),
    "override_velocity_scaling_factor": (float, None),
}
SERVO_NODE = "servo_node"
SERVO_PREFIX = "moveit_servo"
SERVO_CARTESIAN_DEFAULT = "~/delta_twist_cmds"


def _flat(mapping: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        out |= _flat(value, f"{name}.") if isinstance(value, dict) else {name: value}
    return out


def _overlay() -> dict:
    document = yaml.safe_load((CONFIG / "servo_overlay.yaml").read_text(encoding="utf-8"))
    assert list(document) == [f"/**/{SERVO_NODE}"]
    assert list(document[f"/**/{SERVO_NODE}"]) == ["ros__parameters"]
    parameters = document[f"/**/{SERVO_NODE}"]["ros__parameters"]
    assert list(parameters) == [SERVO_PREFIX], "ServoNode reads its parameters under moveit_servo"
    return _flat(parameters[SERVO_PREFIX])


def _resolve(topic: str, node: str) -> str:
    """A node's private topic (``~/x``) as an absolute name, the node in the root namespace."""
    return f"/{node}/{topic[2:]}" if topic.startswith("~/") else topic


def _filter_default(name: str):
    return next(spec.default for spec in FILTER_PARAMETERS if spec.name == name)


def _real_arm_defaults() -> dict[str, str]:
    return {name: default for name, default, *_ in real_arm_arguments()}


@pytest.mark.parametrize("name", sorted(_overlay()))
def test_every_overlay_parameter_is_one_servo_declares_with_its_type(name):
    assert name in SERVO_PARAMETERS, f"Servo (Jazzy) declares no {name!r}"
    kind, choices = SERVO_PARAMETERS[name]
    value = _overlay()[name]
    assert type(value) is kind, f"{name} = {value!r} is not a {kind.__name__}"
    assert choices is None or value in choices, f"{name} = {value!r} is not one of {choices}"


def test_the_overlay_takes_commands_in_speed_units():
    assert _overlay()["command_in_type"] == "speed_units"


def test_jazzy_servo_has_no_robot_link_command_frame_so_the_overlay_sets_none():
    # The old Servo's parameter: Jazzy's transforms each twist from its own header.frame_id.
    assert "robot_link_command_frame" not in SERVO_PARAMETERS
    assert "robot_link_command_frame" not in _overlay()


def test_servo_listens_where_the_recipe_sends_the_filtered_twist():
    listening = _resolve(_overlay()["cartesian_command_in_topic"], SERVO_NODE)
    assert listening == real_arm.SERVO_TWIST_TOPIC == "/servo_node/delta_twist_cmds"
    assert _resolve(SERVO_CARTESIAN_DEFAULT, SERVO_NODE) == listening  # Servo's own default too
    assert _real_arm_defaults()["command_topic"] == listening


def test_the_real_arm_launch_remaps_the_filtered_twist_onto_the_command_topic():
    entries = {entry[0]: entry for entry in real_arm_entries(_real_arm_defaults())}
    remaps = dict(entries["we_filter"][6])
    assert remaps["filtered_twist"] == RemapBinding("filtered_twist", "command_topic")


def test_every_twist_of_the_real_arm_launch_has_a_frame_servo_can_transform():
    defaults = _real_arm_defaults()
    entries = {entry[0]: entry for entry in real_arm_entries(defaults)}
    assert defaults["frame_id"] == "panda_link0"
    for package, parameter in (("we_filter", "frame_id"), ("hand_tracker", "robot_frame")):
        binding = dict(entries[package][5])[parameter]
        assert binding.argument == "frame_id", (package, parameter)


def test_servos_timeout_tolerates_one_lost_repeat_of_the_filters_output():
    gap_s = _filter_default("max_output_gap_s")
    timeout_s = _overlay()["incoming_command_timeout"]
    assert timeout_s >= 2.0 * gap_s * (1.0 - 1e-9)
    assert timeout_s <= 0.1  # Servo's default: the overlay does not weaken the guard


def test_servo_publishes_faster_than_its_timeout():
    assert 0.0 < _overlay()["publish_period"] < _overlay()["incoming_command_timeout"]


def test_servos_own_speed_limits_are_the_panda_profiles():
    panda = yaml.safe_load((CONFIG / "panda.yaml").read_text(encoding="utf-8"))
    limits = panda["/**/we_filter"]["ros__parameters"]
    overlay = _overlay()
    assert overlay["scale.linear"] == limits["max_linear"]
    assert overlay["scale.rotational"] == limits["max_angular"]


def _twist_mux_recipe() -> dict:
    blocks = re.findall(r"```yaml\n(.*?)```", DOCS.read_text(encoding="utf-8"), flags=re.S)
    (block,) = (b for b in blocks if b.lstrip("# \n").startswith("twist_mux.yaml"))
    return yaml.safe_load(block)["twist_mux"]["ros__parameters"]


def test_the_twist_mux_recipe_keeps_stamped_twists_for_servo():
    assert _twist_mux_recipe()["use_stamped"] is True


def test_the_twist_mux_recipe_muxes_the_filtered_twist_below_the_joystick():
    topics = _twist_mux_recipe()["topics"]
    assert topics["shared_control"]["topic"] == "/teleop/filtered_twist"
    assert topics["joystick"]["priority"] > topics["shared_control"]["priority"]


def test_the_twist_mux_timeout_of_the_filter_tolerates_one_lost_repeat():
    timeout_s = _twist_mux_recipe()["topics"]["shared_control"]["timeout"]
    assert timeout_s >= 2.0 * _filter_default("max_output_gap_s") * (1.0 - 1e-9)


def test_the_twist_mux_lock_is_above_every_input():
    recipe = _twist_mux_recipe()
    lock = recipe["locks"]["e_stop"]
    assert all(lock["priority"] > t["priority"] for t in recipe["topics"].values())


def test_the_joystick_recipe_stamps_its_twists_in_the_arms_base_frame():
    text = DOCS.read_text(encoding="utf-8")
    assert "-p publish_stamped_twist:=true -p frame:=panda_link0" in text
