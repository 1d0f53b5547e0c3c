"""we_bringup.runner: executables and parameter files found, command lines, process handling.

The process tests run small Python programs, not ROS nodes (the live tests in tests/live run the
nodes); each is bounded in time and every process it starts is gone when it ends.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from we_bringup.errors import BringupError
from we_bringup.pipeline import PIPELINE, RECORDER
from we_bringup.runner import (
    ProcessCommand,
    ProcessGroup,
    RunOptions,
    find_executable,
    find_params_file,
    main,
    node_command,
    options_from_args,
    parse_args,
    prepare,
)

PACKAGE = Path(__file__).resolve().parents[1]  # we_bringup's source tree
DEFAULTS = PIPELINE.argument_values()


@pytest.fixture
def _no_ament(monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)


@pytest.fixture
def ament_prefix(tmp_path, monkeypatch):
    """An ament index with package ``demo_pkg``: lib/demo_pkg/demo_node, share/.../demo.yaml."""
    prefix = tmp_path / "install"
    index = prefix / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True)
    (index / "demo_pkg").write_text("")
    exe = prefix / "lib" / "demo_pkg" / "demo_node"
    exe.parent.mkdir(parents=True)
    exe.write_text("#!/bin/sh\n")
    exe.chmod(0o755)
    config = prefix / "share" / "demo_pkg" / "config"
    config.mkdir(parents=True)
    (config / "demo.yaml").write_text("/**:\n  ros__parameters: {}\n")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(prefix))
    return prefix


def test_an_executable_comes_from_the_ament_index_first(ament_prefix):
    assert find_executable("demo_pkg", "demo_node") == ament_prefix / "lib/demo_pkg/demo_node"


@pytest.mark.usefixtures("_no_ament")
def test_an_executable_comes_from_the_interpreters_directory_without_an_index():
    found = find_executable("we_filter", "we_filter_node")
    assert found == Path(sys.executable).parent / "we_filter_node"


@pytest.mark.usefixtures("_no_ament")
def test_a_missing_executable_is_an_error_naming_it():
    with pytest.raises(BringupError, match="no executable 'no_such_node' of package 'we_filter'"):
        find_executable("we_filter", "no_such_node")


def test_a_parameter_file_comes_from_the_share_directory_first(ament_prefix):
    expected = ament_prefix / "share" / "demo_pkg" / "config" / "demo.yaml"
    assert find_params_file("demo_pkg", "demo.yaml") == expected


@pytest.mark.usefixtures("_no_ament")
@pytest.mark.usefixtures("_no_ament")
def test_a_parameter_file_comes_from_the_source_tree_of_an_editable_install():
    import we_bringup

    if PACKAGE not in Path(we_bringup.__file__).resolve().parents:
        pytest.skip("we_bringup is not imported from its source tree here (an install space)")
    expected = PACKAGE / "config" / "we_filter.yaml"
    assert find_params_file("we_bringup", "we_filter.yaml") == expected


@pytest.mark.usefixtures("_no_ament")
def test_a_missing_parameter_file_is_an_error_naming_it():
    with pytest.raises(
        BringupError, match="no parameter file 'absent.yaml' of package 'we_filter'"
    ):
        find_params_file("we_filter", "absent.yaml")


@pytest.mark.usefixtures("_no_ament")
def test_a_node_command_has_the_arguments_ros2_run_passes():
    values = PIPELINE.argument_values(mode="mda")
    command = node_command(
        PIPELINE.node("we_filter"),
        values,
        namespace="/teleop",
        extra_parameters={"human_timeout_s": 0.3, "mode": "we"},
    )
    params = find_params_file("we_bringup", "we_filter.yaml")  # the source tree or an install
    assert command.argv == (
        str(Path(sys.executable).parent / "we_filter_node"),
        "--ros-args",
        "-r",
        "__ns:=/teleop",
        "-r",
        "__node:=we_filter",
        "--params-file",
        str(params),
        "-p",
        "mode:=we",
        "-p",
        "use_sim_time:=false",
        "-p",
        "human_timeout_s:=0.3",
    )
    assert command.parameters == {"mode": "we", "use_sim_time": False, "human_timeout_s": 0.3}
    assert command.params_files == (params,)


@pytest.mark.usefixtures("_no_ament")
def test_the_recorder_command_takes_the_bag_before_the_ros_arguments(tmp_path):
    command = node_command(
        RECORDER, DEFAULTS, namespace="/teleop", placeholders={"bag": str(tmp_path / "bag")}
    )
    assert command.argv[1:] == (str(tmp_path / "bag"), "--ros-args", "-r", "__ns:=/teleop")
    assert command.label == "we_record"


@pytest.mark.usefixtures("_no_ament")
def test_a_missing_placeholder_is_an_error():
    with pytest.raises(BringupError, match="we_record: no value for the placeholder 'bag'"):
        node_command(RECORDER, DEFAULTS, namespace="/teleop")


@pytest.mark.usefixtures("_no_ament")
def test_prepare_records_first_and_passes_the_video_to_the_hand_tracker(tmp_path):
    run = prepare(
        RunOptions(out=tmp_path, operator="hand", video="/videos/hand.mp4", isolate=False)
    )
    assert [c.label for c in run.commands] == [
        "we_record",
        "sim_robot",
        "robot_policy",
        "we_filter",
        "hand_tracker",
    ]
    assert run.bag == tmp_path / "bag"
    assert run.commands[0].argv[1] == str(tmp_path / "bag")
    tracker = run.commands[-1]
    assert tracker.parameters["source"] == "/videos/hand.mp4"
    assert tracker.parameters["source_loop"] is True
    assert run.node_labels == ["sim_robot", "robot_policy", "we_filter", "hand_tracker"]


@pytest.mark.usefixtures("_no_ament")
def test_prepare_isolates_the_childrens_environment_only(tmp_path, monkeypatch):
    monkeypatch.delenv("WE_DDS_ISOLATED", raising=False)
    monkeypatch.setenv("ROS_DOMAIN_ID", "7")
    run = prepare(RunOptions(out=tmp_path, operator="hand", video="0", record=False))
    assert run.env["ROS_DOMAIN_ID"] == str(run.domain_id) != "7"
    assert run.env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert os.environ["ROS_DOMAIN_ID"] == "7"


@pytest.mark.usefixtures("_no_ament")
def test_prepare_without_isolation_keeps_the_domain(tmp_path, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "7")
    run = prepare(RunOptions(out=tmp_path, operator="hand", video="0", record=False, isolate=False))
    assert run.env["ROS_DOMAIN_ID"] == "7"
    assert run.domain_id is None


@pytest.mark.usefixtures("_no_ament")
def test_prepare_refuses_to_overwrite_an_earlier_bag(tmp_path):
    (tmp_path / "bag").mkdir()
    with pytest.raises(BringupError, match="pass --overwrite"):
        prepare(RunOptions(out=tmp_path, operator="hand", video="0", isolate=False))
    run = prepare(
        RunOptions(out=tmp_path, operator="hand", video="0", isolate=False, overwrite=True)
    )
    assert not run.bag.exists()


@pytest.mark.usefixtures("_no_ament")
def test_prepare_refuses_parameters_for_an_unknown_node(tmp_path):
    with pytest.raises(BringupError, match=r"--param for unknown node\(s\) \['planner'\]"):
        prepare(
            RunOptions(
                out=tmp_path, operator="hand", video="0", isolate=False, parameters={"planner": {}}
            )
        )


@pytest.mark.usefixtures("_no_ament")
def test_prepare_generates_the_hand_video_when_none_is_given(tmp_path, capsys):
    run = prepare(
        RunOptions(out=tmp_path, operator="hand", hands=tmp_path / "no_photos", isolate=False)
    )
    assert run.video_source == str(tmp_path / "hand.avi")
    assert (tmp_path / "hand.avi").is_file()
    assert "has no hand" in capsys.readouterr().err


def test_parse_args_reads_parameter_overrides_as_yaml():
    args = parse_args(["--param", "we_filter:human_timeout_s:=0.3", "--param", "x:y:=true"])
    assert args.param == [("we_filter", "human_timeout_s", 0.3), ("x", "y", True)]


@pytest.mark.parametrize("bad", ["we_filter:human_timeout_s=0.3", "human_timeout_s:=0.3", ":a:=1"])
def test_parse_args_refuses_a_malformed_parameter_override(bad, capsys):
    with pytest.raises(SystemExit) as exit_info:
        parse_args(["--param", bad])
    assert exit_info.value.code == 2
    assert "is not NODE:NAME:=VALUE" in capsys.readouterr().err


def test_parse_args_refuses_a_duration_that_is_not_positive(capsys):
    with pytest.raises(SystemExit):
        parse_args(["--duration", "0"])
    assert "must be positive" in capsys.readouterr().err


def test_summarize_a_missing_bag_exits_1_naming_it(tmp_path, capsys):
    assert main(["--summarize", str(tmp_path / "nothing")]) == 1
    assert "nothing" in capsys.readouterr().err


# ---------------------------------------------------------------------- processes

# Each prints "up" once its signal handlers are in place (and, interruptible, inside its try):
# _wait_up waits for it before a test signals the process.
# A child installs Python's SIGINT handler itself, as every node does (we_common.node_main): a
# child inherits an ignored SIGINT from a test run started in the background (`cmd &` in a
# non-interactive shell), and Python then leaves SIGINT ignored.
UP = "print('up', flush=True)\n"
HANDLER = "import signal\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
LOOP = "while True:\n    time.sleep(0.05)\n"
SLEEPER = "import time\n" + HANDLER + UP + LOOP
INTERRUPTIBLE = (
    "import time\n" + HANDLER + "try:\n    print('up', flush=True)\n    time.sleep(60)\n"
    "except KeyboardInterrupt:\n    pass\n"
)
DEAF_TO_SIGINT = "import signal, time\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\n" + UP + LOOP
DEAF = (
    "import signal, time\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\n"
    "signal.signal(signal.SIGTERM, signal.SIG_IGN)\n" + UP + LOOP
)


def _python(label: str, code: str) -> ProcessCommand:
    return ProcessCommand(label, "test", "python", (sys.executable, "-u", "-c", code), (), {})


def _wait_up(group: ProcessGroup, *labels: str, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    for label in labels:
        while "up" not in group.log_path(label).read_text(errors="replace").split("\n")[-2:]:
            assert time.monotonic() < deadline, f"{label} did not start"
            time.sleep(0.02)


def test_stop_ends_processes_with_sigint_and_reports_their_status(tmp_path):
    with ProcessGroup(
        [_python("a", INTERRUPTIBLE), _python("b", INTERRUPTIBLE)],
        env=os.environ,
        log_dir=tmp_path,
    ) as group:
        group.start()
        _wait_up(group, "a", "b")
        reports = group.stop(sigint_timeout_s=10.0)
    assert [(r.label, r.returncode, r.signal_sent) for r in reports] == [
        ("a", 0, "SIGINT"),
        ("b", 0, "SIGINT"),
    ]
    assert all(r.clean and r.stop_seconds < 10.0 for r in reports)


def test_stop_escalates_to_sigterm_and_sigkill_and_says_so(tmp_path):
    said = []
    with ProcessGroup(
        [_python("deaf_to_sigint", DEAF_TO_SIGINT), _python("deaf", DEAF)],
        env=os.environ,
        log_dir=tmp_path,
    ) as group:
        group.start()
        _wait_up(group, "deaf_to_sigint", "deaf")
        reports = group.stop(sigint_timeout_s=0.3, sigterm_timeout_s=0.3, report=said.append)
    assert [(r.label, r.returncode, r.signal_sent) for r in reports] == [
        ("deaf_to_sigint", -signal.SIGTERM, "SIGTERM"),
        ("deaf", -signal.SIGKILL, "SIGKILL"),
    ]
    assert not any(r.clean for r in reports)
    assert (
        said[0]
        == "we_pipeline: deaf_to_sigint, deaf still running 0.3 s after SIGINT: sending SIGTERM"
    )
    assert said[1] == "we_pipeline: deaf still running 0.3 s after SIGTERM: sending SIGKILL"


def test_a_process_that_had_exited_is_reported_without_a_signal(tmp_path):
    with ProcessGroup(
        [_python("done", "raise SystemExit(3)")], env=os.environ, log_dir=tmp_path
    ) as group:
        group.start()
        group.process("done").wait(timeout=20)
        (report,) = group.stop()
    assert (report.returncode, report.signal_sent, report.clean) == (3, None, False)
    assert report.describe() == "done: exit status 3 (had exited before the stop)"


def test_kill_and_restart_run_the_same_command_again(tmp_path):
    with ProcessGroup([_python("node", INTERRUPTIBLE)], env=os.environ, log_dir=tmp_path) as group:
        group.start()
        first = group.process("node").pid
        _wait_up(group, "node")
        with pytest.raises(BringupError, match="runs already"):
            group.start(["node"])
        assert group.kill("node") == -signal.SIGKILL
        group.restart("node")
        assert group.process("node").pid != first
        _wait_up(group, "node")
        (report,) = group.stop()
    assert report.clean
    assert [(h.label, h.returncode) for h in group.history] == [("node", -signal.SIGKILL)]
    assert group.log_path("node").read_text().count("=== ") == 2


def test_restart_refuses_a_running_process(tmp_path):
    with ProcessGroup([_python("node", SLEEPER)], env=os.environ, log_dir=tmp_path) as group:
        group.start()
        _wait_up(group, "node")  # so that leaving the group stops it by SIGINT
        with pytest.raises(BringupError, match="still runs"):
            group.restart("node")


def test_leaving_the_group_stops_every_process(tmp_path):
    with ProcessGroup([_python("node", INTERRUPTIBLE)], env=os.environ, log_dir=tmp_path) as group:
        group.start()
        process = group.process("node")
        _wait_up(group, "node")
    assert process.poll() == 0


def test_children_do_not_get_the_terminals_ctrl_c(tmp_path):
    with ProcessGroup([_python("node", SLEEPER)], env=os.environ, log_dir=tmp_path) as group:
        group.start()
        assert os.getsid(group.process("node").pid) != os.getsid(0)
        _wait_up(group, "node")  # so that leaving the group stops it by SIGINT


def test_children_die_with_the_runner(tmp_path):
    # A runner (a Python process holding a ProcessGroup) is SIGKILLed: its child gets SIGTERM.
    runner = textwrap.dedent(
        f"""
        import os, sys, time
        from pathlib import Path
        from we_bringup.runner import ProcessCommand, ProcessGroup
        argv = (sys.executable, "-c", {SLEEPER!r})
        child = ProcessCommand("child", "t", "python", argv, (), {{}})
        group = ProcessGroup([child], env=os.environ, log_dir=Path({str(tmp_path)!r}))
        group.start()
        print(group.process("child").pid, flush=True)
        time.sleep(60)
        """
    )
    parent = subprocess.Popen([sys.executable, "-c", runner], stdout=subprocess.PIPE, text=True)
    try:
        child = int(parent.stdout.readline())
        parent.kill()
        parent.wait(timeout=10)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and _exists(child):
            time.sleep(0.05)
        assert not _exists(child), f"child {child} outlived its runner"
    finally:
        if parent.poll() is None:
            parent.kill()
        parent.stdout.close()
        if "child" in locals() and _exists(child):
            os.kill(child, signal.SIGKILL)


def _exists(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # A zombie (exited, its new parent not yet reaping it) counts as gone.
    status = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    return status != "Z"


@pytest.mark.usefixtures("_no_ament")
def test_a_parameter_file_comes_from_the_install_prefix_of_an_unsourced_colcon_install(
    tmp_path, monkeypatch
):
    package_dir = tmp_path / "install" / "lib" / "python3.11" / "site-packages" / "demo_cfg"
    package_dir.mkdir(parents=True)
    (package_dir / "__init__.py").write_text("")
    config = tmp_path / "install" / "share" / "demo_cfg" / "config" / "demo.yaml"
    config.parent.mkdir(parents=True)
    config.write_text("/**:\n  ros__parameters: {}\n")
    monkeypatch.syspath_prepend(str(package_dir.parent))
    assert find_params_file("demo_cfg", "demo.yaml") == config


@pytest.mark.usefixtures("_no_ament")
def test_prepare_runs_the_simulated_operator_by_default_without_a_hand_video(tmp_path):
    run = prepare(RunOptions(out=tmp_path, isolate=False))
    assert run.node_labels == ["sim_robot", "robot_policy", "we_filter", "sim_operator"]
    assert run.video_source is None
    assert not (tmp_path / "hand.avi").exists()


@pytest.mark.usefixtures("_no_ament")
def test_seed_sets_the_base_seed_of_every_seeded_node_and_param_still_wins(tmp_path):
    options = RunOptions(
        out=tmp_path, isolate=False, seed=7, parameters={"robot_policy": {"seed": 3}}
    )
    seeds = {c.label: c.parameters.get("seed") for c in prepare(options).commands}
    assert seeds == {
        "we_record": None,
        "sim_robot": 7,
        "robot_policy": 3,
        "we_filter": None,
        "sim_operator": 7,
    }


@pytest.mark.usefixtures("_no_ament")
def test_the_scene_camera_is_off_unless_the_live_camera_is_asked_for(tmp_path):
    commands = prepare(RunOptions(out=tmp_path, isolate=False)).commands
    sim = next(c for c in commands if c.label == "sim_robot")
    assert sim.parameters["camera_rate_hz"] == 0.0


@pytest.mark.usefixtures("_no_ament")
def test_the_live_camera_runs_at_the_video_size_and_rate(tmp_path):
    commands = prepare(RunOptions(out=tmp_path, isolate=False, live_camera=True)).commands
    sim = next(c for c in commands if c.label == "sim_robot")
    assert sim.parameters["camera_width"] == 320
    assert sim.parameters["camera_rate_hz"] == 10.0


def test_live_camera_is_off_by_default_and_set_by_its_flag():
    assert options_from_args(parse_args([])).live_camera is False
    assert options_from_args(parse_args(["--live-camera"])).live_camera is True


def _undecodable(tmp_path):
    path = tmp_path / "broken.mp4"
    path.write_bytes(b"\x00not a video" * 64)
    return str(path)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--episodes", "0"], "--episodes 0: the run needs at least 1 episode"),
        (["--episodes", "-3"], "--episodes -3: the run needs at least 1 episode"),
        (["--operator", "hand", "--video", "{tmp}/missing.mp4"], "no such file or folder"),
        (["--operator", "hand", "--video", "{undecodable}"], "OpenCV cannot decode a frame"),
        (["--operator", "hand", "--video", "{tmp}"], "holds no .jpg or .png image"),
        (
            ["--video", "{undecodable}"],
            "--video is the hand tracker's input: it needs --operator hand",
        ),
        (["--camera", "0"], "--camera is the hand tracker's input"),
    ],
)
def test_bad_input_is_one_error_line_and_status_2_before_anything_starts(
    tmp_path, capsys, arguments, message
):
    out = tmp_path / "out"
    words = [a.format(tmp=tmp_path, undecodable=_undecodable(tmp_path)) for a in arguments]
    assert main([*words, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("we_pipeline: error: ")
    assert message in err[0]
    assert not out.exists()  # nothing prepared, nothing started


@pytest.mark.parametrize(
    ("arguments", "sim_time"),
    [
        ([], True),
        (["--operator", "hand"], False),
        (["--clock", "wall"], False),
        (["--operator", "hand", "--use-sim-time"], True),
    ],
)
def test_the_model_operator_runs_on_the_simulation_clock_and_the_hand_on_the_wall_clock(
    arguments, sim_time
):
    assert options_from_args(parse_args(arguments)).use_sim_time is sim_time
