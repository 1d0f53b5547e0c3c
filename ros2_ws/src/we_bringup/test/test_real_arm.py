"""The real-arm recipe (we_bringup.real_arm, real_arm.launch.py): its nodes, files and layers.

The parameter files are handed to real rcl in the order launch_ros would pass them for the
filter (its packaged file, the argument defaults, the robot profile, the user's file, the given
arguments), as in test_launch_precedence.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from we_bringup.errors import BringupError
from we_bringup.launching import (
    explicit_arguments,
    layer_documents,
    parameter_layers,
    real_arm_arguments,
    real_arm_entries,
)
from we_bringup.real_arm import NODES, PROFILES, parameter_files

CONFIG = Path(__file__).resolve().parents[1] / "config"
ARGUMENT_NAMES = [a[0] for a in real_arm_arguments()]


def _values(**given: str) -> dict[str, str]:
    return {name: default for name, default, *_ in real_arm_arguments()} | given


def _filter_entry(**given: str) -> tuple:
    (entry,) = (e for e in real_arm_entries(_values(**given)) if e[0] == "we_filter")
    return entry


def _path(file) -> str:
    return str(CONFIG / file[2]) if isinstance(file, tuple) else file


def _filter_parameters(make_node, tmp_path, **given: str) -> dict:
    """mode, frame_id and max_linear of /teleop/we_filter started as real_arm.launch.py would."""
    _, _, name, _, files, overrides, _, base = _filter_entry(**given)
    layers = parameter_layers(
        overrides, _values(**given), explicit_arguments(given, ARGUMENT_NAMES)
    )
    low, high = layer_documents(name, *layers)
    paths = [_path(f) for f in base]
    for label, document in (("low", low), ("high", high)):
        if document is not None:
            (tmp_path / f"{label}.yaml").write_text(yaml.safe_dump(document), encoding="utf-8")
    paths += [str(tmp_path / "low.yaml")] if low else []
    paths += [_path(f) for f in files] + ([str(tmp_path / "high.yaml")] if high else [])
    args = ["--ros-args"] + [w for p in paths for w in ("--params-file", p)]
    node = make_node("we_filter", namespace="/teleop", cli_args=args)
    for parameter, default in (("mode", "x"), ("frame_id", "x"), ("max_linear", 0.0)):
        node.declare_parameter(parameter, default)
    return {p: node.get_parameter(p).value for p in ("mode", "frame_id", "max_linear")}


def _limit(profile: str) -> float:
    document = yaml.safe_load((CONFIG / f"{profile}.yaml").read_text(encoding="utf-8"))
    return document["/**/we_filter"]["ros__parameters"]["max_linear"]


def test_the_recipe_runs_the_tracker_the_planner_and_the_filter():
    assert [e[:3] for e in real_arm_entries(_values())] == [
        ("hand_tracker", "hand_tracker_node", "hand_tracker"),
        ("robot_policy", "robot_policy_node", "robot_policy"),
        ("we_filter", "we_filter_node", "we_filter"),
    ]


def test_every_node_starts_from_its_packaged_file():
    for entry in real_arm_entries(_values()):
        assert entry[7] == (("we_bringup", "config", f"{entry[0]}.yaml"),)
        assert (CONFIG / f"{entry[0]}.yaml").is_file()


def test_the_default_profile_is_the_generic_one():
    assert _values()["robot_profile"] == "generic"
    assert _filter_entry()[4] == (("we_bringup", "config", "generic.yaml"),)


@pytest.mark.parametrize("profile", PROFILES)
def test_every_profile_is_a_file_in_config(profile):
    assert (CONFIG / f"{profile}.yaml").is_file()


def test_a_params_file_comes_after_the_profile():
    files = _filter_entry(robot_profile="panda", params_file="/tmp/mine.yaml")[4]
    assert files == (("we_bringup", "config", "panda.yaml"), "/tmp/mine.yaml")


def test_only_the_filter_takes_the_profile():
    (tracker,) = (n for n in NODES if n.package == "hand_tracker")
    assert parameter_files(tracker, _values(robot_profile="panda")) == ()


def test_an_unknown_profile_is_refused_by_name():
    (filt,) = (n for n in NODES if n.package == "we_filter")
    with pytest.raises(BringupError, match="robot_profile:='ur5'"):
        parameter_files(filt, _values(robot_profile="ur5"))


def test_the_profile_wins_over_the_filters_packaged_file(make_node, tmp_path):
    resolved = _filter_parameters(make_node, tmp_path, robot_profile="panda")
    assert resolved["max_linear"] == _limit("panda")


def test_the_default_profile_applies_without_arguments(make_node, tmp_path):
    assert _filter_parameters(make_node, tmp_path)["max_linear"] == _limit("generic")


def test_the_frame_argument_default_wins_over_the_packaged_files_empty_frame(make_node, tmp_path):
    assert _filter_parameters(make_node, tmp_path)["frame_id"] == "panda_link0"


def test_a_params_file_wins_over_the_profile(make_node, tmp_path):
    mine = tmp_path / "mine.yaml"
    mine.write_text("/**/we_filter:\n  ros__parameters:\n    max_linear: 0.1\n    mode: mda\n")
    resolved = _filter_parameters(make_node, tmp_path, robot_profile="panda", params_file=str(mine))
    assert (resolved["max_linear"], resolved["mode"]) == (0.1, "mda")


def test_a_given_argument_wins_over_the_params_file(make_node, tmp_path):
    mine = tmp_path / "mine.yaml"
    mine.write_text("/**:\n  ros__parameters:\n    mode: mda\n")
    resolved = _filter_parameters(make_node, tmp_path, params_file=str(mine), mode="passthrough")
    assert resolved["mode"] == "passthrough"
