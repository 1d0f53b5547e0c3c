"""docs/parameters.md: every node's parameter table, generated from the node's specifications.

Each node package lists its parameters once, as ``<package>.parameters.PARAMETERS`` (a tuple of
``we_common.parameters.ParameterSpec``); its node declares exactly those. This module writes
them out as Markdown (``make docs``), and ``tests/test_node_parameters.py`` fails when the file in
the repository differs from what the code gives::

    python -m we_bringup.parameter_docs docs/parameters.md          # rewrite
    python -m we_bringup.parameter_docs --check docs/parameters.md  # exit 1 when stale
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from pathlib import Path

from we_common.interfaces import DEFAULT_NAMESPACE
from we_common.parameters import ParameterSpec, markdown_table

__all__ = ["NODE_PACKAGES", "document", "main", "parameters_of"]

NODE_PACKAGES = ("we_filter", "hand_tracker", "sim_operator", "robot_policy", "sim_robot")
"""The node packages, in the order of the document."""

_HEADER = f"""# Parameters of every node

Generated from each package's ``parameters.PARAMETERS`` by `make docs`; do not edit by hand
(`tests/test_node_parameters.py` compares this file with the code). Every node runs as
`{DEFAULT_NAMESPACE}/<node>` in the pipeline; its shipped parameter file is
`ros2_ws/src/we_bringup/config/<node>.yaml`. Besides these, every node has rclpy's `use_sim_time`
(bool, default `false`; `true` runs the node on `/clock`).

Set parameters at start (`-p NAME:=VALUE`, `--params-file FILE`), or at run time with
`ros2 param set {DEFAULT_NAMESPACE}/<node> NAME VALUE` unless they are read-only. rclpy refuses a
value of the wrong type (a double needs a decimal point: `1.0`) or out of range, with the reason,
and nothing changes; the node's library then checks what a range cannot say (e.g. that
`control_rate_hz` divides 240) and the node refuses to start, naming the parameter.
"""


def parameters_of(package: str) -> tuple[ParameterSpec, ...]:
    """``<package>.parameters.PARAMETERS``."""
    return tuple(importlib.import_module(f"{package}.parameters").PARAMETERS)


def document() -> str:
    """The whole of docs/parameters.md."""
    sections = [_HEADER]
    for package in NODE_PACKAGES:
        sections.append(
            f"## {package}\n\n`ros2 run {package} {package}_node`, node "
            f"`{DEFAULT_NAMESPACE}/{package}`.\n\n{markdown_table(parameters_of(package))}"
        )
    return "\n".join(sections)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("path", type=Path, help="the Markdown file (docs/parameters.md)")
    parser.add_argument("--check", action="store_true", help="exit 1 when the file is stale")
    args = parser.parse_args(argv)
    text = document()
    if args.check:
        current = args.path.read_text(encoding="utf-8") if args.path.is_file() else ""
        if current != text:
            print(f"{args.path} is out of date: run make docs", file=sys.stderr)
            return 1
        return 0
    args.path.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
