"""Each per-node parameter file in config/ is one the node accepts.

A file holds exactly ``/**/<node>: ros__parameters:`` (the node in any namespace; the launch files
and we_pipeline use /teleop), every name in it is a parameter of that node's ``PARAMETERS``, and
the values pass ``we_common.parameters.check_parameters``: rclpy's own rules (exact types, ranges,
choices), without starting the node.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hand_tracker.parameters import PARAMETERS as HAND_TRACKER
from robot_policy.parameters import PARAMETERS as ROBOT_POLICY
from sim_operator.parameters import PARAMETERS as SIM_OPERATOR
from sim_robot.parameters import PARAMETERS as SIM_ROBOT
from we_bringup.pipeline import MODEL_PIPELINE, PIPELINE
from we_common.parameters import check_parameters
from we_filter.parameters import PARAMETERS as WE_FILTER

CONFIG = Path(__file__).resolve().parents[1] / "config"
# Both operators' pipelines: the hand tracker's and the simulated operator's.
DESCRIPTIONS = {node.name: node for node in (*PIPELINE.nodes, *MODEL_PIPELINE.nodes)}
NODES = tuple(DESCRIPTIONS)
SPECS_OF_PACKAGE = {
    "hand_tracker": HAND_TRACKER,
    "robot_policy": ROBOT_POLICY,
    "sim_operator": SIM_OPERATOR,
    "sim_robot": SIM_ROBOT,
    "we_filter": WE_FILTER,
}
# Files beside the nodes' own: the robot profiles (test_robot_profiles.py) and MoveIt Servo's
# overlay (tests/test_servo_recipe.py).
OTHER_FILES = ("generic.yaml", "panda.yaml", "servo_overlay.yaml")
# Files that set every parameter of their node at its default (the others leave some to the
# launch arguments, e.g. the hand tracker's source).
AT_DEFAULTS = ("robot_policy", "sim_robot", "sim_operator")


def _specs(node: str):
    return SPECS_OF_PACKAGE[DESCRIPTIONS[node].package]


def _parameters(node: str) -> dict:
    document = yaml.safe_load((CONFIG / f"{node}.yaml").read_text(encoding="utf-8"))
    return document[f"/**/{node}"]["ros__parameters"]


def test_every_file_in_config_is_the_file_of_a_pipeline_node():
    files = sorted(p.name for p in CONFIG.iterdir() if p.name not in OTHER_FILES)
    assert files == sorted(f"{node}.yaml" for node in NODES)


@pytest.mark.parametrize("node", NODES)
def test_the_file_holds_only_the_ros_parameters_of_its_node(node):
    document = yaml.safe_load((CONFIG / f"{node}.yaml").read_text(encoding="utf-8"))
    assert list(document) == [f"/**/{node}"]
    assert list(document[f"/**/{node}"]) == ["ros__parameters"]


@pytest.mark.parametrize("node", NODES)
def test_every_name_in_the_file_is_a_parameter_of_the_node(node):
    unknown = set(_parameters(node)) - {spec.name for spec in _specs(node)}
    assert not unknown, f"config/{node}.yaml sets {sorted(unknown)}, which {node} does not declare"


@pytest.mark.parametrize("node", NODES)
def test_every_value_in_the_file_passes_the_nodes_checks(node):
    values = _parameters(node)
    checked = check_parameters(_specs(node), values)  # a ValueError names a refused value
    for name, value in values.items():
        assert checked[name] == (tuple(value) if isinstance(value, list) else value), name


@pytest.mark.parametrize("node", AT_DEFAULTS)
def test_the_file_sets_every_parameter_to_its_default_with_its_type(node):
    values = _parameters(node)
    assert set(values) == {spec.name for spec in _specs(node)}
    for spec in _specs(node):
        # YAML has lists where the specs have tuples; a double is written 60.0, not 60.
        default = list(spec.default) if isinstance(spec.default, tuple) else spec.default
        assert type(values[spec.name]) is type(default), spec.name
        assert values[spec.name] == default, spec.name


def test_the_checks_refuse_a_value_of_the_wrong_type():
    values = {**_parameters("sim_robot"), "control_rate_hz": 60}
    with pytest.raises(ValueError, match="'control_rate_hz' = 60 has type int, expected double"):
        check_parameters(_specs("sim_robot"), values)
