"""replay.launch.py plays the filter's inputs only: never /clock, /diagnostics or recorded outputs.

``launch`` is not installable here, so the launch file is read with ``ast`` (as
tests/test_launch_files.py reads every launch file) and what it plays is checked through
:mod:`we_bags.play_topics`, which it calls; where launch is installed the description is built.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from we_bags.errors import WEBagsError
from we_bags.play_topics import DEFAULT_PLAY_TOPICS, FILTER_OUTPUTS, play_command, play_topics

LAUNCH_FILE = Path(__file__).resolve().parents[1] / "launch" / "replay.launch.py"
INPUTS = [
    "/teleop/human_twist",
    "/teleop/robot_twist",
    "/teleop/human_gripper",
    "/teleop/robot_gripper",
    "/teleop/hand_tracked",
]


def _tree() -> ast.Module:
    return ast.parse(LAUNCH_FILE.read_text(encoding="utf-8"), filename=str(LAUNCH_FILE))


def _calls(name: str) -> list[ast.Call]:
    return [
        n
        for n in ast.walk(_tree())
        if isinstance(n, ast.Call) and getattr(n.func, "id", getattr(n.func, "attr", None)) == name
    ]


def test_by_default_the_filter_nodes_five_inputs_are_played():
    assert play_topics("") == INPUTS
    assert list(DEFAULT_PLAY_TOPICS) == INPUTS


def test_the_play_command_names_each_topic_and_the_players_own_clock():
    cmd = play_command("in_bag", play_topics(""), "0.2", "5.0")
    assert cmd[:4] == ["ros2", "bag", "play", "in_bag"]
    topics = cmd[cmd.index("--topics") + 1 : cmd.index("--clock")]
    assert topics == INPUTS
    assert cmd[cmd.index("--clock") :] == ["--clock", "200", "--rate", "0.2", "--delay", "5.0"]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("human_twist robot_twist", ["/teleop/human_twist", "/teleop/robot_twist"]),
        ("/teleop/human_twist,/cmd_vel", ["/teleop/human_twist", "/cmd_vel"]),
        ("human_twist  human_twist", ["/teleop/human_twist"]),
    ],
)
def test_the_topics_argument_changes_what_is_played(text, expected):
    assert play_topics(text) == expected


@pytest.mark.parametrize(
    ("name", "match"),
    [
        ("/clock", "/clock is not played: the player publishes its own"),
        ("/diagnostics", "/diagnostics is not played"),
        ("filtered_twist", "/teleop/filtered_twist is not played: an output of the live filter"),
        ("/teleop/filter_debug", "/teleop/filter_debug is not played"),
        ("bad//name", "'bad//name' is not a topic name"),
        ("9lives", "'9lives' is not a topic name"),
    ],
)
def test_the_clock_diagnostics_and_the_filters_outputs_are_refused(name, match):
    with pytest.raises(WEBagsError, match=match):
        play_topics(f"human_twist {name}")


def test_the_launch_file_declares_topics_with_the_inputs_as_default():
    (declared,) = (
        c for c in _calls("DeclareLaunchArgument") if ast.literal_eval(c.args[0]) == "topics"
    )
    default = {k.arg: k.value for k in declared.keywords}["default_value"]
    assert ast.unparse(default) == "' '.join(DEFAULT_PLAY_TOPICS)"


def test_the_launch_file_plays_through_play_command_and_play_topics_only():
    plays = [c for c in _calls("ExecuteProcess") if "play_command" in ast.unparse(c)]
    assert len(plays) == 1
    assert "play_topics(value(LaunchConfiguration('topics')))" in ast.unparse(plays[0])
    literal_cmds = [
        [e.value for e in kw.value.elts if isinstance(e, ast.Constant)]
        for c in _calls("ExecuteProcess")
        for kw in c.keywords
        if kw.arg == "cmd" and isinstance(kw.value, ast.List)
    ]
    assert [cmd[:3] for cmd in literal_cmds] == [["ros2", "bag", "record"]]
    assert "/clock" not in {n.value for n in ast.walk(_tree()) if isinstance(n, ast.Constant)}


def test_the_launch_file_records_the_filters_outputs():
    assert list(FILTER_OUTPUTS) == [
        "/teleop/filtered_twist",
        "/teleop/filtered_gripper",
        "/teleop/filter_debug",
    ]
    (assign,) = (
        n
        for n in _tree().body
        if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "RECORDED_TOPICS"
    )
    assert ast.unparse(assign.value) == "[*FILTER_OUTPUTS, '/diagnostics']"


def test_the_launch_description_plays_the_inputs_where_launch_is_installed():
    pytest.importorskip("launch_ros", reason="launch_ros is only in a full ROS 2 install")
    import importlib.util

    from launch import LaunchContext
    from launch.actions import ExecuteProcess, OpaqueFunction

    spec = importlib.util.spec_from_file_location("replay_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    context = LaunchContext()
    for entity in description.entities:
        if not isinstance(entity, OpaqueFunction):
            entity.visit(context)
    context.launch_configurations["bag"] = "in_bag"
    (opaque,) = (e for e in description.entities if isinstance(e, OpaqueFunction))
    actions = opaque.execute(context)
    (play,) = (a for a in actions if isinstance(a, ExecuteProcess))
    cmd = [context.perform_substitution(part[0]) for part in play.cmd]
    assert cmd[cmd.index("--topics") + 1 : cmd.index("--clock")] == INPUTS
