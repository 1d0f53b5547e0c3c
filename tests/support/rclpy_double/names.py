"""Name validation, expansion and ``--ros-args`` parsing, as rcl does them.

``expand_topic_name('~/x', 'node', '/ns') == '/ns/node/x'``; relative names get the node's
namespace; absolute names stay. ``-r from:=to`` remaps resolved names (``node:from:=to`` only for
that node), ``-r __ns:=/ns`` and ``-r __node:=name`` rename the node, ``-p name:=value`` and
``--params-file FILE`` give parameter overrides.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import yaml

from .exceptions import (
    InvalidNamespaceException,
    InvalidNodeNameException,
    InvalidServiceNameException,
    InvalidTopicNameException,
)

__all__ = [
    "RosArgs",
    "expand_topic_name",
    "parse_ros_args",
    "remove_ros_args",
    "validate_namespace",
    "validate_node_name",
    "validate_topic_name",
]

_NODE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def validate_node_name(node_name: str) -> None:
    if not node_name:
        raise InvalidNodeNameException(node_name, "node name must not be empty", 0)
    if node_name[0].isdigit():
        raise InvalidNodeNameException(node_name, "node name must not start with a number", 0)
    if not _NODE_NAME.match(node_name):
        bad = next(i for i, c in enumerate(node_name) if not (c.isalnum() or c == "_"))
        raise InvalidNodeNameException(
            node_name, "node name must not contain characters other than alphanumerics or '_'", bad
        )


def _check_tokens(name: str, exc, what: str) -> None:
    if not name.startswith("/"):
        raise exc(name, f"{what} must be absolute, it must lead with a '/'", 0)
    if name != "/" and name.endswith("/"):
        raise exc(name, f"{what} must not end with a '/'", len(name) - 1)
    if "//" in name:
        raise exc(name, f"{what} must not contain repeated '/'", name.index("//"))
    index = 1
    for token in name[1:].split("/") if name != "/" else []:
        if not _TOKEN.match(token):
            raise exc(
                name,
                f"{what} tokens must be alphanumerics or '_' and must not start with a number",
                index,
            )
        index += len(token) + 1


def validate_namespace(namespace: str) -> None:
    _check_tokens(namespace, InvalidNamespaceException, "namespace")


def validate_topic_name(name: str, *, is_service: bool = False) -> None:
    """Validate a (possibly relative) topic or service name before expansion."""
    exc = InvalidServiceNameException if is_service else InvalidTopicNameException
    what = "service name" if is_service else "topic name"
    if not name:
        raise exc(name, f"{what} must not be empty", 0)
    if "~" in name[1:]:
        raise exc(name, "'~' must only be at the start of the name", name.index("~", 1))
    body = name[1:] if name.startswith("~") else name
    probe = re.sub(r"\{[A-Za-z_][A-Za-z0-9_]*\}", "x", body)
    if not probe:
        return
    _check_tokens(probe if probe.startswith("/") else "/" + probe, exc, what)


def expand_topic_name(topic_name: str, node_name: str, node_namespace: str) -> str:
    namespace = node_namespace or "/"
    node_path = ("" if namespace == "/" else namespace) + "/" + node_name
    name = topic_name.replace("{node}", node_name).replace("{ns}", namespace)
    name = name.replace("{namespace}", namespace)
    if name == "~":
        return node_path
    if name.startswith("~/"):
        return node_path + name[1:]
    if name.startswith("/"):
        return name
    return ("" if namespace == "/" else namespace) + "/" + name


def normalize_namespace(namespace: str | None) -> str:
    namespace = namespace or ""
    if not namespace.startswith("/"):
        namespace = "/" + namespace
    if len(namespace) > 1 and namespace.endswith("/"):
        namespace = namespace.rstrip("/") or "/"
    validate_namespace(namespace)
    return namespace


@dataclass
class RosArgs:
    """What ``--ros-args`` says: remaps, node/namespace renames, parameter overrides."""

    remaps: list[tuple[str | None, str, str]] = field(default_factory=list)
    node_name: dict[str | None, str] = field(default_factory=dict)
    namespace: dict[str | None, str] = field(default_factory=dict)
    parameters: list[tuple[str | None, str, object]] = field(default_factory=list)

    def extend(self, other: RosArgs) -> None:
        self.remaps.extend(other.remaps)
        self.node_name.update(other.node_name)
        self.namespace.update(other.namespace)
        self.parameters.extend(other.parameters)


def _split_rule(rule: str) -> tuple[str | None, str, str]:
    if ":=" not in rule:
        raise ValueError(f"Couldn't parse remap or parameter rule: '{rule}' (expected a:=b)")
    lhs, rhs = rule.split(":=", 1)
    node = None
    if ":" in lhs:
        node, lhs = lhs.split(":", 1)
    return node, lhs, rhs


def _params_file(path: str, args: RosArgs) -> None:
    from .parameter import Parameter, get_parameter_value, parameter_value_to_python

    with open(path, encoding="utf-8") as handle:
        document = yaml.safe_load(handle) or {}

    def flatten(prefix: str, values: dict, target: str | None) -> None:
        for key, value in values.items():
            name = f"{prefix}{key}"
            if isinstance(value, dict):
                flatten(name + ".", value, target)
            else:
                parsed = parameter_value_to_python(get_parameter_value(yaml.safe_dump(value)))
                Parameter(name, value=parsed)  # type check
                args.parameters.append((target, name, parsed))

    for node_key, content in document.items():
        if not isinstance(content, dict) or "ros__parameters" not in content:
            raise RuntimeError(
                f"Invalid structure of parameter file {path} for node {node_key}: "
                "expected the format of ros2 param dump"
            )
        target = None if node_key in ("/**", "**") else node_key.lstrip("/").split("/")[-1]
        flatten("", content["ros__parameters"], target)


def parse_ros_args(argv: list[str] | None) -> RosArgs:
    """Parse every ``--ros-args ... [--]`` section of ``argv``."""
    from .parameter import get_parameter_value, parameter_value_to_python

    out = RosArgs()
    if not argv:
        return out
    inside = False
    items = iter(argv)
    for arg in items:
        if arg == "--ros-args":
            inside = True
            continue
        if not inside:
            continue
        if arg == "--":
            inside = False
        elif arg in ("-r", "--remap"):
            node, lhs, rhs = _split_rule(next(items))
            if lhs == "__node":
                out.node_name[node] = rhs
            elif lhs == "__ns":
                out.namespace[node] = rhs
            else:
                out.remaps.append((node, lhs, rhs))
        elif arg in ("-p", "--param"):
            node, name, raw = _split_rule(next(items))
            value = parameter_value_to_python(get_parameter_value(raw))
            out.parameters.append((node, name, value))
        elif arg == "--params-file":
            _params_file(next(items), out)
        elif arg in ("--log-level", "--enclave", "-e"):
            next(items)
        elif arg in ("--disable-rosout-logs", "--enable-rosout-logs", "--disable-stdout-logs"):
            pass
        else:
            raise ValueError(f"rclpy double: unsupported ROS argument '{arg}' in {argv}")
    return out


def remove_ros_args(args: list[str] | None = None) -> list[str]:
    """rclpy.utilities.remove_ros_args: the arguments outside ``--ros-args`` sections."""
    out, inside = [], False
    for arg in args or []:
        if arg == "--ros-args":
            inside = True
        elif inside and arg == "--":
            inside = False
        elif not inside:
            out.append(arg)
    return out
