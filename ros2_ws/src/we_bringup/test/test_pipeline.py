"""we_bringup.pipeline: the one description of the pipeline, and parameter values for ``-p``."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from we_bringup.errors import BringupError
from we_bringup.pipeline import (
    ARGUMENTS,
    LIVE_SCENE_CAMERA,
    MODEL_PIPELINE,
    NAMESPACE,
    NODE_LAUNCHES,
    OPERATOR_ARGUMENT,
    OPERATORS,
    PIPELINE,
    RECORDER,
    RESET_ORDER,
    SCENE_CAMERA,
    TELEOP_ARGUMENTS,
    ArgumentBinding,
    LaunchArgument,
    NodeDescription,
    NodeLaunch,
    Pipeline,
    RemapBinding,
    format_parameter_value,
)

PACKAGE = Path(__file__).resolve().parents[1]  # we_bringup's source tree


def test_the_pipeline_runs_the_four_nodes_in_teleop():
    assert PIPELINE.namespace == NAMESPACE == "/teleop"
    assert [(n.package, n.executable, n.name) for n in PIPELINE.nodes] == [
        ("sim_robot", "sim_robot_node", "sim_robot"),
        ("robot_policy", "robot_policy_node", "robot_policy"),
        ("we_filter", "we_filter_node", "we_filter"),
        ("hand_tracker", "hand_tracker_node", "hand_tracker"),
    ]


def test_the_launch_arguments_are_those_of_teleop_sim():
    assert [(a.name, a.default) for a in ARGUMENTS] == [
        ("mode", "we"),
        ("source", "0"),
        ("loop", "false"),
        ("gui", "false"),
        ("use_sim_time", "false"),
    ]
    assert PIPELINE.node("we_filter").bindings[0] == ArgumentBinding("mode", "mode", "str")
    assert (OPERATOR_ARGUMENT, *ARGUMENTS) == TELEOP_ARGUMENTS
    assert (OPERATOR_ARGUMENT.name, OPERATOR_ARGUMENT.default) == ("operator", "model")
    assert OPERATOR_ARGUMENT.choices == tuple(OPERATORS) == ("model", "hand")


def test_the_hand_tracker_takes_the_video_source():
    node = PIPELINE.node(PIPELINE.video_node)
    assert node.executable == "hand_tracker_node"
    bound = {b.parameter: b.argument for b in node.bindings}
    assert bound["source"] == PIPELINE.video_argument == "source"
    assert bound["source_loop"] == "loop"


def test_sim_robot_publishes_the_clock_when_the_others_use_sim_time():
    values = PIPELINE.argument_values(use_sim_time="true")
    sim = PIPELINE.node("sim_robot").resolved_parameters(values)
    assert sim == {**SCENE_CAMERA, "gui": False, "publish_clock": True}
    for label in ("robot_policy", "we_filter", "hand_tracker"):
        assert PIPELINE.node(label).resolved_parameters(values)["use_sim_time"] is True


@pytest.mark.parametrize("node", PIPELINE.nodes, ids=lambda n: n.label)
def test_every_parameter_file_of_the_description_exists_in_we_bringup(node):
    assert (PACKAGE / "config" / node.params_file).is_file()


def test_argument_values_fill_in_the_defaults():
    values = PIPELINE.argument_values(source="/tmp/hand.avi", loop="true")
    assert values == {
        "mode": "we",
        "source": "/tmp/hand.avi",
        "loop": "true",
        "gui": "false",
        "use_sim_time": "false",
    }


def test_argument_values_refuse_an_unknown_argument():
    with pytest.raises(BringupError, match="unknown launch argument.*'speed'"):
        PIPELINE.argument_values(speed="1")


def test_argument_values_refuse_a_mode_outside_the_choices():
    with pytest.raises(BringupError, match="mode:='fast' is not one of we, mda"):
        PIPELINE.argument_values(mode="fast")


def test_a_source_of_digits_stays_a_string():
    node = PIPELINE.node("hand_tracker")
    params = node.resolved_parameters(PIPELINE.argument_values(source="0"))
    assert params["source"] == "0"


@pytest.mark.parametrize(("text", "value"), [("true", True), ("False", False), ("TRUE", True)])
def test_a_bool_binding_reads_true_and_false(text, value):
    assert ArgumentBinding("gui", "gui", "bool").typed(text) is value


def test_a_bool_binding_refuses_other_words():
    with pytest.raises(BringupError, match="gui:='yes' must be true or false"):
        ArgumentBinding("gui", "gui", "bool").typed("yes")


def test_a_binding_of_unknown_type_is_refused():
    with pytest.raises(BringupError, match="value_type 'int'"):
        ArgumentBinding("rate", "rate", "int")


def test_fixed_parameters_come_before_bound_ones():
    node = NodeDescription(
        "we_filter",
        "we_filter_node",
        "we_filter",
        parameters={"human_timeout_s": 0.3},
        bindings=(ArgumentBinding("mode", "mode"),),
    )
    assert list(node.resolved_parameters({"mode": "mda"}).items()) == [
        ("human_timeout_s", 0.3),
        ("mode", "mda"),
    ]


def test_a_parameter_both_fixed_and_bound_is_refused():
    with pytest.raises(BringupError, match=r"\['mode'\] both fixed and bound"):
        NodeDescription(
            "we_filter",
            "we_filter_node",
            "we_filter",
            parameters={"mode": "we"},
            bindings=(ArgumentBinding("mode", "mode"),),
        )


def test_a_pipeline_binding_an_undeclared_argument_is_refused():
    node = NodeDescription("p", "p_node", "p", bindings=(ArgumentBinding("x", "nowhere"),))
    with pytest.raises(BringupError, match="unknown launch argument 'nowhere'"):
        Pipeline("/teleop", (LaunchArgument("source", "0", ""),), (node,), "p", "source")


def test_a_pipeline_whose_video_node_takes_no_video_is_refused():
    node = NodeDescription("p", "p_node", "p")
    with pytest.raises(BringupError, match="video node 'p' takes no launch argument 'source'"):
        Pipeline("/teleop", (LaunchArgument("source", "0", ""),), (node,), "p", "source")


def test_every_node_of_the_pipeline_has_a_launch_file_of_its_own():
    assert sorted(NODE_LAUNCHES) == sorted(n.label for n in PIPELINE.nodes)


def test_a_node_launch_binding_an_undeclared_argument_is_refused():
    with pytest.raises(BringupError, match=r"undeclared launch argument\(s\) \['rate'\]"):
        NodeLaunch("p", bindings=(ArgumentBinding("rate_hz", "rate"),))


def test_a_node_launch_remapping_to_an_undeclared_argument_is_refused():
    with pytest.raises(BringupError, match=r"undeclared launch argument\(s\) \['topic'\]"):
        NodeLaunch("p", remaps=(RemapBinding("image", "topic"),))


@pytest.mark.parametrize("name", ["namespace", "params_file"])
def test_a_node_launch_redeclaring_a_common_argument_is_refused(name):
    with pytest.raises(BringupError, match="take one of namespace, params_file"):
        NodeLaunch("p", arguments=(LaunchArgument(name, "x", ""),))


def test_the_recorder_takes_the_bag_and_keeps_its_own_node_name():
    assert (RECORDER.package, RECORDER.executable, RECORDER.name) == (
        "we_bringup",
        "we_record",
        None,
    )
    assert RECORDER.arguments == ("{bag}",)
    assert RECORDER.label == "we_record"


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (True, "true"),
        (False, "false"),
        (3, "3"),
        (0.2, "0.2"),
        (1e-06, "1.0e-06"),
        (60.0, "60.0"),
        ("we", "we"),
        ("/tmp/hand.avi", "/tmp/hand.avi"),
        ("0", '"0"'),
        ("true", '"true"'),
        ("", '""'),
        ((1.0, 0.0), "[1.0, 0.0]"),
    ],
)
def test_format_parameter_value_writes_what_yaml_reads_back(value, text):
    assert format_parameter_value(value) == text
    expected = list(value) if isinstance(value, tuple) else value
    assert yaml.safe_load(text) == expected


@given(st.text(alphabet=st.characters(blacklist_categories=("Cs",))))
def test_every_string_stays_the_same_string_through_yaml(value):
    assert yaml.safe_load(format_parameter_value(value)) == value


def test_format_parameter_value_refuses_other_types():
    with pytest.raises(BringupError, match=r"parameter value \{'a': 1\}"):
        format_parameter_value({"a": 1})


def test_the_scene_camera_is_off_in_the_pipeline():
    assert SCENE_CAMERA["camera_rate_hz"] == 0.0


def test_the_live_scene_camera_is_large_and_fast_enough_for_the_episode_video():
    assert LIVE_SCENE_CAMERA["camera_width"] >= 320
    assert LIVE_SCENE_CAMERA["camera_height"] >= 240
    assert LIVE_SCENE_CAMERA["camera_rate_hz"] >= 10.0


def test_the_model_pipeline_runs_the_simulated_operator_in_place_of_the_hand_tracker():
    labels = [n.label for n in MODEL_PIPELINE.nodes]
    assert "hand_tracker" not in labels
    assert "sim_operator" in labels
    assert MODEL_PIPELINE.video_node is None
    assert OPERATORS == {"model": MODEL_PIPELINE, "hand": PIPELINE}
    assert set(RESET_ORDER) <= set(labels)
    assert RESET_ORDER[-1] == "sim_robot"
