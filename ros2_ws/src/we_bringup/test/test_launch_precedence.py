"""Launch precedence: a params_file wins over the launch arguments' defaults; an argument given
explicitly wins over the file.

``launch`` cannot be installed here, so the launch description's plain-data parts are tested
(:func:`we_bringup.launching.explicit_arguments`, :func:`parameter_layers`,
:func:`layer_documents`), and the layers are then handed to real rcl in the order launch_ros
passes them (``--params-file`` per entry of ``Node(parameters=[...])``, in order): the defaults'
file, the user's file, the given arguments' file. rcl merges entries of one key across files and
resolves keys in the order they first appear, so the keys matter; each user-file key a user may
write is tried.
"""

from __future__ import annotations

import pytest
import yaml
from we_bringup.errors import BringupError
from we_bringup.launching import (
    explicit_arguments,
    layer_documents,
    node_launch_arguments,
    node_launch_entry,
    parameter_layers,
)
from we_bringup.pipeline import ArgumentBinding

NAMESPACE = "/teleop"
USER_KEYS = ["/**/we_filter", "/teleop/we_filter", "/**", "/teleop/*"]


def _filter_layers(given_values: dict[str, str]):
    """The two layers of we_filter.launch.py with ``given_values`` given on the command line."""
    arguments = node_launch_arguments("we_filter")
    values = {name: default for name, default, *_ in arguments if isinstance(default, str)}
    values |= given_values
    given = explicit_arguments(given_values, [a[0] for a in arguments])
    _, _, name, overrides, _ = node_launch_entry("we_filter")
    return layer_documents(name, *parameter_layers(overrides, values, given))


def _write(path, document) -> str:
    path.write_text(yaml.safe_dump(document), encoding="utf-8")
    return str(path)


def _resolved(make_node, tmp_path, low, user, high) -> dict:
    """mode and use_sim_time of a node /teleop/we_filter started with the three files."""
    files = []
    for label, document in (("low", low), ("user", user), ("high", high)):
        if document is not None:
            files += ["--params-file", _write(tmp_path / f"{label}.yaml", document)]
    node = make_node("we_filter", namespace=NAMESPACE, cli_args=["--ros-args", *files])
    node.declare_parameter("mode", "node_default")
    return {name: node.get_parameter(name).value for name in ("mode", "use_sim_time")}


def test_an_argument_present_before_its_declaration_was_given():
    configurations = {"mode": "mda", "unrelated": "x"}
    assert explicit_arguments(configurations, ["mode", "use_sim_time"]) == {"mode"}


def test_no_argument_present_means_none_was_given():
    assert explicit_arguments({}, ["mode", "use_sim_time"]) == frozenset()


def test_an_argument_not_given_goes_below_the_files_typed():
    binding = ArgumentBinding("use_sim_time", "use_sim_time", "bool")
    below, above = parameter_layers([("use_sim_time", binding)], {"use_sim_time": "true"}, ())
    assert below == {"use_sim_time": True}
    assert above == {}


def test_a_given_argument_goes_above_the_files():
    binding = ArgumentBinding("mode", "mode", "str")
    below, above = parameter_layers([("mode", binding)], {"mode": "mda"}, {"mode"})
    assert below == {}
    assert above == {"mode": "mda"}


def test_a_fixed_override_goes_above_the_files():
    below, above = parameter_layers([("camera_rate", 10.0), ("axes", (1, 2))], {}, ())
    assert below == {}
    assert above == {"camera_rate": 10.0, "axes": [1, 2]}


def test_the_layers_are_keyed_by_node_name_below_and_by_wildcard_above():
    low, high = layer_documents("we_filter", {"mode": "we"}, {"use_sim_time": True})
    assert low == {"/**/we_filter": {"ros__parameters": {"mode": "we"}}}
    assert high == {"/**": {"ros__parameters": {"use_sim_time": True}}}


def test_an_empty_layer_gives_no_file():
    assert layer_documents("we_filter", {}, {}) == (None, None)


def test_defaults_below_a_file_need_a_node_name():
    with pytest.raises(BringupError, match="node's name"):
        layer_documents(None, {"mode": "we"}, {})


def test_a_string_argument_that_reads_as_a_number_stays_a_string_in_its_layer():
    binding = ArgumentBinding("source", "source", "str")
    _, above = parameter_layers([("source", binding)], {"source": "0"}, {"source"})
    _, high = layer_documents("hand_tracker", {}, above)
    assert yaml.safe_load(yaml.safe_dump(high))["/**"]["ros__parameters"]["source"] == "0"


@pytest.mark.parametrize("key", USER_KEYS)
def test_the_params_file_wins_over_the_argument_defaults(make_node, tmp_path, key):
    low, high = _filter_layers({})
    user = {key: {"ros__parameters": {"mode": "mda", "use_sim_time": True}}}
    assert high is None
    assert _resolved(make_node, tmp_path, low, user, high) == {"mode": "mda", "use_sim_time": True}


@pytest.mark.parametrize("key", USER_KEYS)
def test_a_given_argument_wins_over_the_params_file(make_node, tmp_path, key):
    low, high = _filter_layers({"mode": "passthrough"})
    user = {key: {"ros__parameters": {"mode": "mda", "use_sim_time": True}}}
    resolved = _resolved(make_node, tmp_path, low, user, high)
    assert resolved == {"mode": "passthrough", "use_sim_time": True}


def test_an_argument_default_applies_where_the_file_is_silent(make_node, tmp_path):
    low, high = _filter_layers({})
    user = {"/**/we_filter": {"ros__parameters": {"mass_robot": 2.0}}}
    assert _resolved(make_node, tmp_path, low, user, high)["mode"] == "we"


def test_a_given_argument_applies_without_a_file(make_node, tmp_path):
    low, high = _filter_layers({"use_sim_time": "true"})
    assert _resolved(make_node, tmp_path, low, None, high)["use_sim_time"] is True
