"""teleop_sim.launch.py and we_pipeline derive the same processes from we_bringup.pipeline.

``launch`` cannot be installed here, so the launch file's pure part (``node_entries``,
``launch_arguments``) is imported by path and compared with the runner's command lines parsed
back the way rcl reads them (``-p NAME:=VALUE`` as YAML). The launch_testing smoke test in
tests/ros runs the launch file itself in the ROS 2 image.
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest
import yaml
from we_bringup.pipeline import PIPELINE, ArgumentBinding
from we_bringup.runner import node_command

LAUNCH_FILE = Path(__file__).resolve().parents[1] / "launch" / "teleop_sim.launch.py"


@pytest.fixture(scope="module")
def launch_module():
    spec = importlib.util.spec_from_file_location("teleop_sim_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _from_launch(entry, arguments):
    """What launch_ros would start for an entry, its argument bindings filled in."""
    package, executable, name, namespace, files, overrides, remaps = entry
    parameters = {
        key: value.typed(arguments[value.argument]) if isinstance(value, ArgumentBinding) else value
        for key, value in overrides
    }
    return package, executable, name, namespace, tuple(files), parameters, tuple(remaps)


def _from_runner(command):
    """The same fields read back from the runner's command line."""
    argv = list(command.argv)
    words = iter(argv[argv.index("--ros-args") + 1 :])
    namespace = name = None
    files, parameters, remaps = [], {}, []
    for word in words:
        if word == "-r":
            source, _, target = next(words).partition(":=")
            if source == "__ns":
                namespace = target
            elif source == "__node":
                name = target
            else:
                remaps.append((source, target))
        elif word == "--params-file":
            files.append(tuple(Path(next(words)).parts[-3:]))
        elif word == "-p":
            key, _, value = next(words).partition(":=")
            parameters[key] = yaml.safe_load(value)
        else:
            raise AssertionError(f"unexpected word {word!r} in {argv}")
    executable = Path(argv[0]).name
    return command.package, executable, name, namespace, tuple(files), parameters, tuple(remaps)


ARGUMENT_SETS = [
    {},
    {"mode": "mda", "source": "0", "loop": "true"},
    {"mode": "passthrough", "source": "/videos/hand.mp4", "gui": "true", "use_sim_time": "true"},
    {"source": "true", "loop": "false"},  # a file literally named "true" stays a string
]


@pytest.mark.parametrize("values", ARGUMENT_SETS, ids=lambda v: ",".join(v) or "defaults")
def test_the_launch_file_and_the_runner_start_the_same_nodes(launch_module, values):
    arguments = PIPELINE.argument_values(**values)
    launched = [_from_launch(e, arguments) for e in launch_module.node_entries()]
    run = [
        _from_runner(node_command(node, arguments, namespace=PIPELINE.namespace))
        for node in PIPELINE.nodes
    ]
    assert launched == run


def test_the_launch_file_declares_the_pipelines_arguments(launch_module):
    assert launch_module.launch_arguments() == (
        (
            "mode",
            "we",
            "Shared-control filter of we_filter_node",
            ("we", "mda", "ocip_robot", "passthrough"),
        ),
        (
            "source",
            "0",
            "Hand video: a camera device index, a video file, or a folder of images",
            None,
        ),
        ("loop", "false", "Restart a video file or image folder when it ends", ("true", "false")),
        (
            "gui",
            "false",
            "Open the PyBullet window (false: headless DIRECT mode)",
            ("true", "false"),
        ),
        (
            "use_sim_time",
            "false",
            "Run every node on the simulator's /clock (published by sim_robot)",
            ("true", "false"),
        ),
    )


def test_only_the_launch_building_function_imports_launch():
    tree = ast.parse(LAUNCH_FILE.read_text(encoding="utf-8"))
    top_level = {
        (node.module or "").partition(".")[0]
        for node in tree.body
        if isinstance(node, ast.ImportFrom)
    } | {
        alias.name.partition(".")[0]
        for node in tree.body
        if isinstance(node, ast.Import)
        for alias in node.names
    }
    assert not top_level & {"launch", "launch_ros"}, top_level


def test_the_launch_file_builds_its_nodes_from_node_entries_only():
    tree = ast.parse(LAUNCH_FILE.read_text(encoding="utf-8"))
    (generate,) = (
        n
        for n in tree.body
        if isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description"
    )
    calls = [n for n in ast.walk(generate) if isinstance(n, ast.Call)]
    node_calls = [c for c in calls if getattr(c.func, "id", None) == "Node"]
    assert len(node_calls) == 1, "one Node(...) call, in the loop over node_entries()"
    comprehension = next(
        n for n in ast.walk(generate) if isinstance(n, ast.ListComp) and n.elt is node_calls[0]
    )
    (generator,) = comprehension.generators
    assert getattr(generator.iter.func, "id", None) == "node_entries"
