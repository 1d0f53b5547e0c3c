"""Each node accepts its own parameter file, and the README documents every parameter it declares.

The nodes are built as the node tests build them (`make_node`, from we_common.testing), on real
rclpy. Their declared parameters, defaults, ranges and descriptions are read back through the
public rclpy API, so the table in the README is checked against the code itself. When a node's
parameters change, rewrite them with
`WE_FILTER_UPDATE_DOCS=1 .venv/bin/python -m pytest tests/test_node_parameters.py`.
"""

from __future__ import annotations

import importlib
import inspect
import os
from pathlib import Path

import pytest
import yaml
from rclpy.node import Node
from rclpy.parameter import Parameter

# The node packages in the order of the README's tables (every package with a <pkg>_node module:
# the `node_package` argument, from tests/conftest.py).
PACKAGES = ("we_filter", "hand_tracker", "robot_policy", "sim_robot")
NAMESPACE = "/teleop"
ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "README.md"
TABLE_BEGIN = "<!-- parameter tables: from the nodes, checked by tests/test_node_parameters.py -->"
TABLE_END = "<!-- end of parameter tables -->"
UPDATE_DOCS = "WE_FILTER_UPDATE_DOCS"  # =1: rewrite the tables in README.md from the nodes
# Declared by rclpy itself on every node; documented once in the text.
RCLPY_PARAMETERS = {"use_sim_time", "start_type_description_service"}
# rcl_interfaces/msg/ParameterType values
TYPE_NAMES = {
    1: "bool",
    2: "integer",
    3: "double",
    4: "string",
    5: "byte array",
    6: "bool array",
    7: "integer array",
    8: "double array",
    9: "string array",
}


def _node_class(package: str) -> type:
    module = importlib.import_module(f"{package}.{package}_node")
    classes = [
        c
        for c in vars(module).values()
        if inspect.isclass(c) and issubclass(c, Node) and c.__module__ == module.__name__
    ]
    assert len(classes) == 1, f"{module.__name__} should define one Node subclass: {classes}"
    return classes[0]


def _config(package: str) -> dict[str, object]:
    """The parameters of config/<node>.yaml, flattened to dotted names."""
    path = ROOT / "ros2_ws" / "src" / package / "config" / f"{package}.yaml"
    if not path.is_file():
        return {}
    flat: dict[str, object] = {}

    def walk(prefix: str, value: object) -> None:
        if isinstance(value, dict):
            for key, inner in value.items():
                walk(f"{prefix}{key}.", inner)
        else:
            flat[prefix.rstrip(".")] = value

    for section in yaml.safe_load(path.read_text(encoding="utf-8")).values():
        walk("", section["ros__parameters"])
    return flat


def _plain(value: object) -> object:
    """A parameter value as YAML gives it (rclpy may hold arrays as array.array)."""
    return value if isinstance(value, str | bool | int | float) else list(value)


def _text(value: object) -> str:
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, list):
        return "`[" + ", ".join(_text(v).strip("`") for v in value) + "]`"
    return f"`{value}`"


def _range(descriptor) -> str:
    parts = []
    for interval in list(descriptor.floating_point_range) + list(descriptor.integer_range):
        # step 0 (any double) and 1 (any integer) constrain nothing beyond the interval
        step = f", step {interval.step}" if interval.step not in (0, 1) else ""
        parts.append(f"[{interval.from_value}, {interval.to_value}]{step}")
    if descriptor.additional_constraints and not parts:
        parts.append(descriptor.additional_constraints)
    if descriptor.read_only:
        parts.append("read-only")
    return "; ".join(parts)


def _table(package: str, node: Node) -> str:
    parameters = {
        name: _plain(p.value)
        for name, p in node.get_parameters_by_prefix("").items()
        if name not in RCLPY_PARAMETERS and not name.startswith("qos_overrides.")
    }
    names = sorted(parameters)
    descriptors = dict(zip(names, node.describe_parameters(names), strict=True))
    config = _config(package)
    lines = [
        f"### `{package}` (`ros2 run {package} {package}_node`, node `{NAMESPACE}/{package}`)",
        "",
        f"| parameter | type | default | `config/{package}.yaml` | range | description |",
        "|---|---|---|---|---|---|",
    ]
    for name in names:
        value = parameters[name]
        kind = TYPE_NAMES[descriptors[name].type]
        configured = _text(config[name]) if name in config and config[name] != value else ""
        description = " ".join(descriptors[name].description.split()).replace("|", "\\|")
        lines.append(
            f"| `{name}` | {kind} | {_text(value)} | {configured} | "
            f"{_range(descriptors[name])} | {description} |"
        )
    return "\n".join(lines)


def test_the_readme_tables_cover_every_node_package(node_package):
    assert node_package in PACKAGES, f"add {node_package} to PACKAGES (the README's table order)"


def test_node_accepts_every_value_of_its_parameter_file(make_node, node_package):
    package = node_package
    config = _config(package)
    if not config:
        pytest.fail(f"{package}/config/{package}.yaml is missing or sets no parameter")
    overrides = [Parameter(name, value=value) for name, value in config.items()]
    # An undeclared name is ignored by rclpy and an invalid value raises while the node declares
    # it: both are caught here.
    node = make_node(_node_class(package), namespace=NAMESPACE, parameter_overrides=overrides)
    for name, value in config.items():
        assert node.has_parameter(name), f"{package}.yaml sets {name!r}, which the node lacks"
        assert _plain(node.get_parameter(name).value) == value, name


def test_docs_table_documents_every_parameter_of_every_node(make_node):
    tables = "\n\n".join(
        _table(package, make_node(_node_class(package), namespace=NAMESPACE))
        for package in PACKAGES
    )
    expected = f"{TABLE_BEGIN}\n\n{tables}\n\n{TABLE_END}"
    text = DOCS.read_text(encoding="utf-8")
    if os.environ.get(UPDATE_DOCS) == "1" and expected not in text:
        begin, end = text.index(TABLE_BEGIN), text.index(TABLE_END) + len(TABLE_END)
        text = text[:begin] + expected + text[end:]
        DOCS.write_text(text, encoding="utf-8")
    assert expected in text, (
        f"README.md is out of date with the nodes' parameters: rerun with {UPDATE_DOCS}=1 to "
        f"rewrite its tables, or replace its section from {TABLE_BEGIN!r} to {TABLE_END!r} "
        f"with:\n\n{expected}\n"
    )
