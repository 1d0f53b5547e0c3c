"""we_filter_replay: command line, ROS argument rules, the replay over small hand-made bags, its
refusals (nothing filtered, an incomplete or corrupt bag) and its clean failures (unwritable
output, full disk, signals: those run the tool in a subprocess and read its stderr)."""

from __future__ import annotations

import errno
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.writer import Writer as McapLibWriter
from rosbags.rosbag2 import StoragePlugin, Writer
from we_bags.bag_io import (
    DIAGNOSTIC_ARRAY,
    FLOAT64,
    FLOAT64_MULTI_ARRAY,
    LATEST_STAMP_NS,
    TWIST,
    TWIST_STAMPED,
    TYPESTORE,
    BagWriter,
    float64_msg,
    read_bag,
    twist_msg,
    twist_stamped_msg,
)
from we_bags.errors import WEBagsError
from we_bags.mcap_storage import McapStorageWriter
from we_bags.replay import main, parse_args, replay
from we_filter.factory import make_filter
from we_filter.limiter import RateLimits
from we_filter.messages import twist_from_twist_stamped
from we_filter.parameters import FilterSessionConfig
from we_filter.previous_command import set_previous_command
from we_filter.session import WATCHDOG_PERIOD_S
from we_filter.stamped import StampedTwist, stamp_to_ns

S = 1_000_000_000
MS = 1_000_000
T0 = 50 * S
H = np.array([0.1, -0.05, 0.02, 0.2, -0.1, 0.05])
R = np.array([0.08, 0.04, 0.02, 0.1, 0.1, -0.05])
OUTPUTS = {
    "/teleop/filtered_twist": TWIST_STAMPED,
    "/teleop/filtered_gripper": FLOAT64,
    "/teleop/filter_debug": FLOAT64_MULTI_ARRAY,
    "/diagnostics": DIAGNOSTIC_ARRAY,
}


# frame_id explicitly: its default is about to become empty (the first frame seen)
PANDA = ["--ros-args", "-p", "frame_id:=panda_link0"]
LIMITER_OFF = ["-p", "max_linear_accel:=0.0", "-p", "max_angular_accel:=0.0"]
DEFAULT_LIMITS = RateLimits(5.0, 10.0)  # max_linear_accel, max_angular_accel
# Continuous output (issue 18): after max_output_gap_s (default 0.05 s) without an output the last
# command goes out again, freshly stamped; a stop's zero goes out on three consecutive ticks of
# the watchdog, then the channel is silent.
GAP = 50 * MS
TICK = round(WATCHDOG_PERIOD_S * S)
FINAL_ZEROS = 3


def repeats(last_ns, until_ns):
    """When the command sent at ``last_ns`` is repeated: every GAP after it, before ``until_ns``."""
    return list(range(last_ns + GAP, until_ns, GAP))


def final_zeros(first_ns):
    """A stop's zero at ``first_ns`` and on the next ticks."""
    return [first_ns + k * TICK for k in range(FINAL_ZEROS)]


def early_stop_ns(deadline_ns: int, command) -> int:
    """When the default limiter's stop from ``command`` begins, to be zero by ``deadline_ns``."""
    return deadline_ns - DEFAULT_LIMITS.stop_time_ns(command) - round(WATCHDOG_PERIOD_S * S)


def ts(t, vec, frame="panda_link0"):
    return twist_stamped_msg(StampedTwist(t, frame, vec))


def make_bag(
    path, n=10, ns="/teleop", human_type=TWIST_STAMPED, period=33 * MS, frame="panda_link0", t0=T0
):
    """Robot twists every 10 ms from ``t0``, human twists every ``period`` from ``t0`` + 5 ms."""
    topics = {f"{ns}/human_twist": human_type, f"{ns}/robot_twist": TWIST_STAMPED}
    records = []
    for k in range(n * 4):
        t = t0 + k * 10 * MS
        records.append((t, f"{ns}/robot_twist", ts(t, R * (1 + k / 40), frame)))
    for k in range(n):
        t = t0 + 5 * MS + k * period
        msg = ts(t - MS, H * (1 - k / 20), frame) if human_type == TWIST_STAMPED else twist_msg(H)
        records.append((t, f"{ns}/human_twist", msg))
    records.sort(key=lambda r: r[0])
    with BagWriter(path, topics) as bag:
        for t, topic, msg in records:
            bag.write(topic, t, msg)
    return path


def twist_bag(path, records, storage="mcap"):
    """A bag of ``(input, log time, message)`` on ``/teleop/{human,robot}_twist``."""
    topics = {"/teleop/human_twist": TWIST_STAMPED, "/teleop/robot_twist": TWIST_STAMPED}
    with BagWriter(path, topics, storage=storage) as bag:
        for name, t, msg in records:
            bag.write(f"/teleop/{name}", t, msg)
    return path


def outputs(path):
    return list(read_bag(path, OUTPUTS))


# ---------------------------------------------------------------- command line


def test_parse_args_reads_parameters_as_yaml_values(tmp_path):
    opts = parse_args(
        ["in", "out", "--ros-args", "-p", "m_r:=2.0", "-p", "mode:=mda", "-p", "tolerance:=1e-3",
         "-p", "human_input_stamped:=false", "-p", "diagnostics_window:=7"]
    )  # fmt: skip
    assert opts.parameters == {
        "m_r": 2.0,
        "mode": "mda",
        "tolerance": 1e-3,
        "human_input_stamped": False,
        "diagnostics_window": 7,
    }


def test_parse_args_applies_remaps_on_expanded_names():
    opts = parse_args(
        ["in", "out", "--ros-args", "-r", "human_twist:=/spacenav/twist", "-r", "__ns:=/arm",
         "-r", "other_node:robot_twist:=/x"]
    )  # fmt: skip
    assert opts.resolve("human_twist") == "/spacenav/twist"
    assert opts.resolve("robot_twist") == "/arm/robot_twist"  # rule for another node
    assert opts.resolve("/diagnostics") == "/diagnostics"
    assert opts.resolve("~/reset") == "/arm/we_filter/reset"


def test_parse_args_reads_a_params_file_before_the_overrides(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("/teleop/we_filter:\n  ros__parameters:\n    mode: mda\n    m_r: 3.0\n")
    opts = parse_args(["in", "out", "--ros-args", "--params-file", str(path), "-p", "m_r:=4.0"])
    assert opts.parameters == {"mode": "mda", "m_r": 4.0}


def test_parse_args_ignores_params_of_other_nodes(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("/other:\n  ros__parameters:\n    mode: mda\n")
    assert parse_args(["in", "out", "--ros-args", "--params-file", str(path)]).parameters == {}


@pytest.mark.parametrize(
    "ros_args", [["-p", "m_r"], ["--enclave", "x"], ["-p"]], ids=["no_value", "unknown", "no_arg"]
)
def test_parse_args_usage_errors_exit_with_status_2(ros_args):
    with pytest.raises(SystemExit) as exc:
        parse_args(["in", "out", "--ros-args", *ros_args])
    assert exc.value.code == 2


def test_integer_for_a_double_parameter_is_refused_as_the_node_refuses_it(tmp_path, capsys):
    make_bag(tmp_path / "in")
    code = main([str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args", "-p", "m_r:=1"])
    assert code == 1
    assert capsys.readouterr().err.endswith(
        "[teleop.we_filter]: refusing to start: Trying to set parameter 'm_r' to '1' of type "
        "'INTEGER', expecting type 'DOUBLE': m_r\n"
    )
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("param", "match"),
    [
        ("mode:=fast", "refusing to start: parameter 'mode' = 'fast' is not one of"),
        (
            "m_r:=-1.0",
            "refusing to start: Invalid parameter value (-1.0) for parameter. Reason: "
            "Parameter m_r out of range Min: 0.001, Max: 1000.0",
        ),
    ],
)
def test_invalid_parameter_values_are_refused(tmp_path, capsys, param, match):
    make_bag(tmp_path / "in")
    assert main([str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args", "-p", param]) == 1
    assert match in capsys.readouterr().err


# ---------------------------------------------------------------- replay


def test_replay_reproduces_the_core_filter_with_recorded_time_as_the_clock(tmp_path):
    make_bag(tmp_path / "in")
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 0
    twists = [r for r in outputs(tmp_path / "out") if r.topic == "/teleop/filtered_twist"]
    ref = make_filter("we", dof=6)
    for k, rec in enumerate(twists[:10]):
        t = T0 + 5 * MS + k * 33 * MS
        latest_robot = R * (1 + (t - T0) // (10 * MS) / 40)
        expected = ref.step(H * (1 - k / 20), latest_robot).u_con
        plain = twist_from_twist_stamped(rec.msg)
        np.testing.assert_array_equal(plain.twist, expected)
        assert rec.log_time_ns == t
        assert plain.stamp_ns == t  # output_stamp "now": the recorded receive time
        assert plain.frame_id == "panda_link0"


@pytest.mark.parametrize("limiter", ["on", "off"])
def test_replay_ends_with_the_deadman_zero_after_the_last_human_input(tmp_path, limiter):
    make_bag(tmp_path / "in")
    extra = [] if limiter == "on" else ["--ros-args", *LIMITER_OFF]
    replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out"), *extra]))
    twists = [r for r in outputs(tmp_path / "out") if r.topic == "/teleop/filtered_twist"]
    steps = [T0 + 5 * MS + k * 33 * MS for k in range(10)]
    deadline = steps[-1] - MS + 200 * MS  # the last human stamp + timeout
    last_command = twist_from_twist_stamped(twists[len(steps) - 1].msg).twist
    # With the limiter the stop ends by the deadline (here in one step: the command is within
    # a * dt of zero, dt since its last repeat); without it the zero comes at the deadline.
    stop = early_stop_ns(deadline, last_command) if limiter == "on" else deadline
    # One output per human input, the last command repeated until the stop, the stop's zeros.
    expected = [*steps, *repeats(steps[-1], stop), *final_zeros(stop)]
    assert [r.log_time_ns for r in twists] == expected
    assert len(expected) == 10 + 3 + 3
    assert stop <= deadline  # the zero by the deadline (its repeats are zeros too)
    vecs = [twist_from_twist_stamped(r.msg).twist for r in twists]
    for vec in vecs[len(steps) : -FINAL_ZEROS]:
        np.testing.assert_array_equal(vec, last_command)
    for vec in vecs[-FINAL_ZEROS:]:
        np.testing.assert_array_equal(vec, np.zeros(6))


@pytest.mark.parametrize("limiter", ["on", "off"])
def test_replay_publishes_the_deadman_zero_during_a_pause(tmp_path, limiter):
    make_bag(tmp_path / "in", n=4, period=300 * MS)  # every gap exceeds human_timeout_s
    extra = [] if limiter == "on" else ["--ros-args", *LIMITER_OFF]
    replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out"), *extra]))
    twists = [twist_from_twist_stamped(r.msg) for r in outputs(tmp_path / "out")
              if r.topic == "/teleop/filtered_twist"]  # fmt: skip
    times = [t.stamp_ns for t in twists]
    zeros = [t.stamp_ns for t in twists if not t.twist.any()]
    # Steps at 5, 305, 605, 905 ms, each followed by the dead-man 200 ms after its stamp; the
    # robot stream ends at 150 ms, so the steps at 605 and 905 ms publish zero (stale robot, on
    # three ticks), and the dead-man after them commits without another zero (already sent).
    # While a command is out it is repeated every max_output_gap_s until its stop.
    steps = [T0 + 5 * MS + k * 300 * MS for k in range(4)]
    deadman = [t - MS + 200 * MS for t in steps]
    stale = [*final_zeros(steps[2]), *final_zeros(steps[3])]
    if limiter == "off":
        # Without the limiter nothing anticipates the robot's deadline, so the watchdog stops at
        # it: the step at 305 ms is repeated until the robot's deadline (its stream ends at
        # 150 ms, robot_timeout_s 0.2), whose zero goes out on three ticks; the dead-man at
        # 504 ms then commits without another zero. No repeat goes past the robot's deadline.
        robot_deadline = T0 + 150 * MS + 200 * MS
        assert times == [steps[0], *repeats(steps[0], deadman[0]), *final_zeros(deadman[0]),
                         steps[1], *repeats(steps[1], robot_deadline),
                         *final_zeros(robot_deadline), *stale]  # fmt: skip
        assert zeros == [*final_zeros(deadman[0]), *final_zeros(robot_deadline), *stale]
        return
    # With the limiter a stop from a moving command ends by the first input deadline: the
    # human one for the step at 5 ms (after its repeats), the robot's (150 + 200 ms) for the
    # step at 305 ms; each ramp takes two ticks (the time since the previous output, a repeat
    # or the step, lets the first ramp step only part of the way), then the zero on two more.
    robot_deadline = T0 + 350 * MS
    stop_0 = early_stop_ns(deadman[0], twists[0].twist)
    stop_1 = early_stop_ns(robot_deadline, twists[8].twist)
    assert times == [steps[0], *repeats(steps[0], stop_0), stop_0, *final_zeros(stop_0 + TICK),
                     steps[1], stop_1, *final_zeros(stop_1 + TICK), *stale]  # fmt: skip
    assert zeros == [*final_zeros(stop_0 + TICK), *final_zeros(stop_1 + TICK), *stale]
    for k in (1, 2, 3):  # the repeats of the step at 5 ms
        np.testing.assert_array_equal(twists[k].twist, twists[0].twist)
    for ramp, command in ((twists[4], twists[0].twist), (twists[9], twists[8].twist)):
        assert 0 < np.linalg.norm(ramp.twist) < np.linalg.norm(command)
    assert final_zeros(stop_0 + TICK)[-1] <= deadman[0]
    assert final_zeros(stop_1 + TICK)[-1] <= robot_deadline


def test_replay_writes_diagnostics_every_second_of_recorded_time(tmp_path):
    make_bag(tmp_path / "in", n=70)  # 2.3 s of human input
    replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out")]))
    diags = [r for r in outputs(tmp_path / "out") if r.topic == "/diagnostics"]
    assert [r.log_time_ns for r in diags] == [T0 + S, T0 + 2 * S]
    assert stamp_to_ns(diags[0].msg.header.stamp) == T0 + S
    assert diags[0].msg.status[0].name == "we_filter: filter"


def test_replay_writes_the_debug_topic_per_step(tmp_path):
    make_bag(tmp_path / "in")
    replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out")]))
    debug = [r for r in outputs(tmp_path / "out") if r.topic == "/teleop/filter_debug"]
    assert len(debug) == 10
    assert debug[0].msg.layout.dim[1].label == "vx,vy,vz,wx,wy,wz"


def test_replay_follows_namespace_and_remaps(tmp_path):
    make_bag(tmp_path / "in", ns="/arm")
    opts = parse_args(
        [str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args", "-r", "__ns:=/arm",
         "-r", "filtered_twist:=/servo_node/delta_twist_cmds"]
    )  # fmt: skip
    result = replay(opts)
    assert result.written["/servo_node/delta_twist_cmds"] == 10 + 3 + 3  # steps, repeats, zeros
    assert result.written["/arm/filter_debug"] == 10


def test_replay_reads_plain_twist_human_input_when_asked(tmp_path):
    make_bag(tmp_path / "in", human_type=TWIST)
    opts = parse_args(
        [str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args",
         "-p", "human_input_stamped:=false", "-p", "mode:=passthrough",
         "-p", "frame_id:=panda_link0"]
    )  # fmt: skip
    replay(opts)
    twists = [r for r in outputs(tmp_path / "out") if r.topic == "/teleop/filtered_twist"]
    plain = twist_from_twist_stamped(twists[0].msg)
    np.testing.assert_array_equal(plain.twist, H)
    assert plain.frame_id == "panda_link0"  # empty input frame takes the parameter


def test_replay_refuses_plain_twist_when_stamped_is_expected(tmp_path, capsys):
    make_bag(tmp_path / "in", human_type=TWIST)
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 1
    assert "has type geometry_msgs/msg/Twist, expected" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_replay_refuses_a_bag_without_the_human_topic(tmp_path, capsys):
    make_bag(tmp_path / "in", ns="/other")
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 1
    assert "lacks topic(s) /teleop/human_twist" in capsys.readouterr().err


def test_replay_refuses_an_existing_output_and_leaves_it_alone(tmp_path, capsys):
    make_bag(tmp_path / "in")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "keep").write_text("x")
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 1
    assert "exists already" in capsys.readouterr().err
    assert (tmp_path / "out" / "keep").read_text() == "x"


def test_corrupt_input_leaves_no_output_bag(tmp_path, capsys):
    make_bag(tmp_path / "in", n=60)
    data = next((tmp_path / "in").glob("*.mcap"))
    data.write_bytes(data.read_bytes()[: len(data.read_bytes()) // 2])
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 1
    assert "error" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


def test_replay_of_a_bag_with_some_refused_inputs_logs_counts_and_succeeds(tmp_path, capsys):
    twist_bag(
        tmp_path / "in",
        [("robot_twist", T0, ts(T0, R)),
         ("human_twist", T0 + MS, ts(T0 + MS, H, frame="world")),
         ("human_twist", T0 + 2 * MS, ts(T0 + 2 * MS, H * np.nan)),
         ("human_twist", T0 + 3 * MS, ts(T0 + 3 * MS, H))],
    )  # fmt: skip
    assert main([str(tmp_path / "in"), str(tmp_path / "out"), *PANDA]) == 0
    captured = capsys.readouterr()
    assert "[ERROR]" in captured.err
    assert "frame_id 'world' differs" in captured.err
    assert "refused inputs: {'/teleop/human_twist': 2}" in captured.out
    assert "'frame_refused': 1" in captured.out
    assert "'dropped_nonfinite': 1" in captured.out


def test_replay_raises_wefiltererror_for_a_missing_input_bag(tmp_path):
    with pytest.raises(WEBagsError, match="does not exist"):
        replay(parse_args([str(tmp_path / "none"), str(tmp_path / "out")]))


def test_float64_gripper_topics_are_filtered(tmp_path):
    topics = {
        "/teleop/human_twist": TWIST_STAMPED,
        "/teleop/robot_twist": TWIST_STAMPED,
        "/teleop/human_gripper": FLOAT64,
        "/teleop/robot_gripper": FLOAT64,
    }
    with BagWriter(tmp_path / "in", topics) as bag:
        bag.write("/teleop/robot_gripper", T0, float64_msg(0.02))
        bag.write("/teleop/human_gripper", T0 + MS, float64_msg(0.03))
        bag.write("/teleop/human_gripper", T0 + 2 * MS, float64_msg(-0.01))
    opts = parse_args([str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args", "-p",
                       "mode:=mda"])  # fmt: skip
    replay(opts)
    grip = [(r.log_time_ns, r.msg.data) for r in outputs(tmp_path / "out")
            if r.topic == "/teleop/filtered_gripper"]  # fmt: skip
    ref = make_filter("mda", dof=1)
    steps = [ref.step([0.03], [0.02]).u_con[0], ref.step([-0.01], [0.02]).u_con[0]]
    # The second command repeated until the robot gripper's deadline (200 ms after its only
    # input, before the dead-man's 200 ms after the human one), whose zero goes out on three
    # ticks.
    robot_deadline = T0 + 200 * MS
    again = repeats(T0 + 2 * MS, robot_deadline)
    assert grip == [
        (T0 + MS, steps[0]),
        (T0 + 2 * MS, steps[1]),
        *((t, steps[1]) for t in again),
        *((t, 0.0) for t in final_zeros(robot_deadline)),
    ]
    assert len(again) == 3


def test_replay_accepts_a_parameter_file_setting_every_parameter(tmp_path):
    # As a launch file's: every parameter at its default (we_bringup tests its packaged one).
    config = tmp_path / "we_filter.yaml"
    doc = {"/**/we_filter": {"ros__parameters": FilterSessionConfig().as_parameters()}}
    config.write_text(yaml.safe_dump(doc))
    make_bag(tmp_path / "in")
    opts = parse_args(
        [str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args", "--params-file", str(config),
         "-p", "mode:=passthrough"]
    )  # fmt: skip
    assert opts.parameters["max_linear"] == 0.5
    assert replay(opts).written["/teleop/filtered_twist"] == 10 + 3 + 3  # steps, repeats, zeros


# ---------------------------------------------------------------- nothing filtered (exit 3)


def last_line(err):
    return err.strip().splitlines()[-1]


def test_a_bag_in_another_frame_exits_3_naming_the_counter_and_leaves_nothing(tmp_path, capsys):
    make_bag(tmp_path / "in", n=150, frame="base_link")  # a UR arm's bag
    assert main([str(tmp_path / "in"), str(tmp_path / "out"), *PANDA]) == 3
    line = last_line(capsys.readouterr().err)
    assert line.startswith("we_filter_replay: error: no filtered twist: 750 of 750 twist inputs ")
    assert "750 of 750 twist inputs refused: frame 'base_link' is not 'panda_link0'" in line
    assert "/teleop/human_twist 150 of 150, frame_refused 150" in line
    assert "/teleop/robot_twist 600 of 600, frame_refused 600" in line
    assert line.endswith("; no output bag")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


def test_the_same_bag_replays_with_its_own_frame(tmp_path):
    make_bag(tmp_path / "in", n=150, frame="base_link")
    args = [str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args", "-p", "frame_id:=base_link"]
    assert main(args) == 0


def test_every_human_input_non_finite_exits_3_with_that_reason(tmp_path, capsys):
    humans = [("human_twist", T0 + k * MS, ts(T0 + k * MS, H * np.inf)) for k in range(1, 6)]
    twist_bag(tmp_path / "in", [("robot_twist", T0, ts(T0, R)), *humans])
    assert main([str(tmp_path / "in"), str(tmp_path / "out"), *PANDA]) == 3
    line = last_line(capsys.readouterr().err)
    assert "5 of 6 twist inputs refused: non-finite values" in line
    assert "/teleop/human_twist 5 of 5, dropped_nonfinite 5" in line


def test_a_refused_robot_input_leaves_only_zeros_and_exits_3(tmp_path, capsys):
    records = []
    for t in (T0 + k * 10 * MS for k in range(4)):
        records += [("robot_twist", t, ts(t, R, frame="world")), ("human_twist", t + MS, ts(t, H))]
    twist_bag(tmp_path / "in", records)
    assert main([str(tmp_path / "in"), str(tmp_path / "out"), *PANDA]) == 3
    line = last_line(capsys.readouterr().err)
    assert "4 of 8 twist inputs refused: frame 'world' is not 'panda_link0'" in line
    assert "the other 4 /teleop/human_twist input(s) got zero: /teleop/robot_twist missing" in line


def test_a_bag_without_human_input_exits_3(tmp_path, capsys):
    twist_bag(tmp_path / "in", [("robot_twist", T0, ts(T0, R))])
    assert main([str(tmp_path / "in"), str(tmp_path / "out"), *PANDA]) == 3
    assert "no filter step: the bag holds no human input (messages: /teleop/human_twist 0, " in (
        last_line(capsys.readouterr().err)
    )


# ---------------------------------------------------------------- incomplete or corrupt input


def test_the_summary_says_what_was_verified_and_what_cannot_be(tmp_path, capsys):
    make_bag(tmp_path / "in")
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert (
        "input verified: message counts of 2 topic(s) against metadata.yaml, 1 chunk CRC(s), "
        "data section CRC, summary CRC, counts of the statistics record\n"
    ) in out
    assert "not verifiable" not in out


def test_the_summary_of_a_we_numeric_replay_gives_the_solver_counts_and_shares(tmp_path, capsys):
    make_bag(tmp_path / "in")
    args = [str(tmp_path / "in"), str(tmp_path / "out"), *PANDA, "-p", "mode:=we_numeric"]
    assert main(args) == 0
    ref = make_filter("we_numeric", dof=6)
    for k in range(10):  # the bag's human steps, each with the latest robot twist
        t = T0 + 5 * MS + k * 33 * MS
        ref.step(H * (1 - k / 20), R * (1 + (t - T0) // (10 * MS) / 40))
    s = ref.stats
    assert (s.solved, s.converged, s.returned_x0, s.violated) == (15, 5, 10, 10)
    assert (
        "we_filter_replay: numeric solver (we_numeric): 15 DOF-steps solved, 5 converged "
        "(33.3%), 10 returned x0 = u_R (66.7%), 10 violate |e_c| <= e_b (66.7%)\n"
    ) in capsys.readouterr().out


def test_a_replay_in_another_mode_reports_no_solver_counts(tmp_path, capsys):
    make_bag(tmp_path / "in")
    result = replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out"), *PANDA]))
    assert result.solver is None
    assert main([str(tmp_path / "in"), str(tmp_path / "out2"), *PANDA]) == 0
    assert "numeric solver" not in capsys.readouterr().out


def test_the_diagnostics_of_a_we_numeric_replay_carry_the_solver_counts(tmp_path):
    make_bag(tmp_path / "in", n=40)  # 1.3 s of human input: one report after 1 s
    opts = parse_args([str(tmp_path / "in"), str(tmp_path / "out"), *PANDA, "-p",
                       "mode:=we_numeric"])  # fmt: skip
    result = replay(opts)
    (diag,) = (r for r in outputs(tmp_path / "out") if r.topic == "/diagnostics")
    values = {kv.key: kv.value for kv in diag.msg.status[0].values}
    # Eq. 6's c0 is the command sent (issue 18): here the limiter holds some steps back, and the
    # watchdog's catch-up steps send commands of their own.
    sent = [(r.log_time_ns, twist_from_twist_stamped(r.msg).twist)
            for r in outputs(tmp_path / "out") if r.topic == "/teleop/filtered_twist"]  # fmt: skip
    assert result.counters["rate_limited"] > 0
    ref = make_filter("we_numeric", dof=6)
    at_report = None
    for k in range(40):
        t = T0 + 5 * MS + k * 33 * MS
        if t > T0 + S and at_report is None:
            at_report = ref.stats  # the report at 1 s counts the steps before it
        before = [u for when, u in sent if when < t]
        if before:
            set_previous_command(ref, before[-1])
        ref.step(H * (1 - k / 20), R * (1 + (t - T0) // (10 * MS) / 40))
    keys = ("numeric_solved", "numeric_converged", "numeric_returned_x0", "numeric_violated")
    s = at_report
    assert [int(values[k]) for k in keys] == [s.solved, s.converged, s.returned_x0, s.violated]
    assert s.solved > 0
    assert result.solver == ref.stats


def test_the_summary_of_an_sqlite3_bag_says_its_contents_are_not_verifiable(tmp_path, capsys):
    records = [("robot_twist", T0, ts(T0, R)), ("human_twist", T0 + MS, ts(T0 + MS, H))]
    twist_bag(tmp_path / "in", records, storage="sqlite3")
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "input verified: message counts of 2 topic(s) against metadata.yaml, SQLite " in out
    assert "not verifiable: message contents (sqlite3 bags carry no checksums)" in out


def rosbags_written(path, stamps):
    """A bag from rosbags' Writer alone (no CRCs, log time 0 allowed), robot then human twists."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = [
            writer.add_connection(f"/teleop/{name}", TWIST_STAMPED, typestore=TYPESTORE)
            for name in ("robot_twist", "human_twist")
        ]
        for k, t in enumerate(stamps):
            msg = ts(t + MS, H if k % 2 else R)
            writer.write(conns[k % 2], t, TYPESTORE.serialize_cdr(msg, TWIST_STAMPED))
    return path


def test_a_bag_whose_first_log_time_is_0_is_replayed_whole(tmp_path, capsys):
    rosbags_written(tmp_path / "in", [k * 10 * MS for k in range(390)])
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 0
    assert "we_filter_replay: 390 input messages -> " in capsys.readouterr().out


def chunk_span(mcap):
    """(start, end) byte offsets of the first chunk record of an mcap file."""
    data, at = mcap.read_bytes(), 8
    while data[at] != 0x06:
        at += 9 + struct.unpack_from("<Q", data, at + 1)[0]
    return at, at + 9 + struct.unpack_from("<Q", data, at + 1)[0]


def message_records(mcap, start, end):
    """Offsets of the message records inside an uncompressed chunk record at ``start``."""
    data = mcap.read_bytes()
    at, found = start + 9 + 8 + 8 + 8 + 4 + 4 + 8, []
    while at < end:
        if data[at] == 0x05:
            found.append(at)
        at += 9 + struct.unpack_from("<Q", data, at + 1)[0]
    return found


def flip(path, at):
    data = bytearray(path.read_bytes())
    data[at] ^= 0xFF
    path.write_bytes(bytes(data))


def test_a_message_lost_to_one_flipped_byte_of_a_bag_without_crcs_is_refused(tmp_path, capsys):
    bag = rosbags_written(tmp_path / "in", [T0 + k * MS for k in range(780)])
    mcap = next(bag.glob("*.mcap"))
    flip(mcap, message_records(mcap, *chunk_span(mcap))[400])  # the opcode: a reader skips it
    assert main([str(bag), str(tmp_path / "out")]) == 1
    line = last_line(capsys.readouterr().err)
    assert line == (
        f"we_filter_replay: error: bag '{bag}': metadata.yaml counts 390 message(s) on "
        "'/teleop/robot_twist', the mcap storage holds 389"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


def test_sixty_single_byte_flips_in_a_chunk_are_all_refused(tmp_path, capsys):
    bag = make_bag(tmp_path / "in", n=40)
    start, end = chunk_span(next(bag.glob("*.mcap")))
    rng = np.random.default_rng(20240613)
    codes = []
    for k, at in enumerate(rng.choice(np.arange(start, end), size=60, replace=False)):
        copy = shutil.copytree(bag, tmp_path / f"flip{k}")
        flip(next(copy.glob("*.mcap")), int(at))
        codes.append(main([str(copy), str(tmp_path / f"out{k}")]))
        shutil.rmtree(copy)
    capsys.readouterr()
    assert codes == [1] * 60
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


def test_log_times_after_2038_are_refused_by_name(tmp_path, capsys):
    late = 2**31 * S
    assert late > LATEST_STAMP_NS
    twist_bag(tmp_path / "in", [("robot_twist", late, ts(T0, R)), ("human_twist", late, ts(T0, H))])
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 1
    line = last_line(capsys.readouterr().err)
    assert "/teleop/robot_twist message at log time 2147483648.000 s (2038-01-19T03:14:08Z)" in line
    assert "is after 2038-01-19T03:14:07Z" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


# ---------------------------------------------------------------- output failures, cleanly


def test_an_unwritable_output_directory_ends_with_one_line(tmp_path, capsys, monkeypatch):
    """Injected: mkdtemp raises PermissionError as for a user without write access."""
    make_bag(tmp_path / "in")
    (tmp_path / "ro").mkdir()

    def refuse(**kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", kwargs["dir"])

    monkeypatch.setattr("we_bags.bag_io.tempfile.mkdtemp", refuse)
    assert main([str(tmp_path / "in"), str(tmp_path / "ro" / "out")]) == 1
    err = capsys.readouterr().err
    assert err == (
        f"we_filter_replay: error: cannot create output bag '{tmp_path}/ro/out' in "
        f"'{tmp_path}/ro': Permission denied\n"
    )


def test_an_output_under_proc_ends_with_one_line(tmp_path, capsys):
    make_bag(tmp_path / "in")
    assert main([str(tmp_path / "in"), "/proc/we_filter_replay_out"]) == 1
    assert capsys.readouterr().err == (
        "we_filter_replay: error: cannot create output bag '/proc/we_filter_replay_out' in "
        "'/proc': No such file or directory\n"
    )


def test_a_full_disk_mid_write_ends_with_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    """Injected: the mcap storage writer raises ENOSPC at its 100th message."""
    make_bag(tmp_path / "in", n=60)
    (tmp_path / "disk").mkdir()
    real, calls = McapStorageWriter.write, []

    def write(self, *args):
        calls.append(1)
        if len(calls) == 100:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, *args)

    monkeypatch.setattr(McapStorageWriter, "write", write)
    assert main([str(tmp_path / "in"), str(tmp_path / "disk" / "out")]) == 1
    assert last_line(capsys.readouterr().err) == (
        f"we_filter_replay: error: cannot write output bag '{tmp_path}/disk/out': "
        "No space left on device"
    )
    assert list((tmp_path / "disk").iterdir()) == []


@pytest.fixture
def small_tmpfs(tmp_path):
    """A 64 KiB tmpfs mounted for the test (root only); skips when it cannot be mounted."""
    mount = tmp_path / "small"
    mount.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root and mount(8)")
    cmd = ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=30, check=False)
    if result.returncode != 0:
        pytest.skip(f"cannot mount a 64 KiB tmpfs here: {result.stderr.strip()}")
    try:
        yield mount
    finally:
        if subprocess.run(["umount", str(mount)], timeout=30, check=False).returncode != 0:
            subprocess.run(["umount", "-l", str(mount)], timeout=30, check=False)
            pytest.fail("the tmpfs was still busy: a file in it was left open")


def test_a_really_full_disk_ends_with_one_line_and_leaves_nothing(tmp_path, small_tmpfs, capsys):
    make_bag(tmp_path / "in", n=3000)  # about 1.4 MB of output: rosbags writes at 1 MiB
    assert main([str(tmp_path / "in"), str(small_tmpfs / "out")]) == 1
    assert last_line(capsys.readouterr().err) == (
        f"we_filter_replay: error: cannot write output bag '{small_tmpfs}/out': "
        "No space left on device"
    )
    assert list(small_tmpfs.iterdir()) == []


def replay_process(bag, out, **popen):
    return subprocess.Popen(
        [sys.executable, "-m", "we_bags.replay", str(bag), str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ),
        **popen,
    )


# The child imports everything as root, then drops to nobody: the interpreter and the standard
# library may live where nobody cannot read (here, /root/.pyenv), the replay's own files not.
_AS_NOBODY = """
import os, sys
from we_bags.replay import main
os.setgroups([])
os.setgid(65534)
os.setuid(65534)
sys.exit(main(sys.argv[1:]))
"""


def test_an_output_directory_nobody_may_write_ends_with_one_line():
    """Real permissions: the replay runs as user nobody (uid 65534) on a directory of root's."""
    if os.geteuid() != 0:
        pytest.skip("dropping privileges to nobody needs root")
    base = Path(tempfile.mkdtemp(prefix="we_filter_replay_nobody_"))  # pytest's tmp is 0700
    try:
        base.chmod(0o755)
        make_bag(base / "in")
        (base / "ro").mkdir(mode=0o755)
        proc = subprocess.run(
            [sys.executable, "-c", _AS_NOBODY, str(base / "in"), str(base / "ro" / "out")],
            capture_output=True, text=True, timeout=60, env=dict(os.environ), cwd=base,
            check=False,
        )  # fmt: skip
        assert proc.returncode == 1, proc.stderr
        assert "Traceback" not in proc.stderr
        assert proc.stderr == (
            f"we_filter_replay: error: cannot create output bag '{base}/ro/out' in "
            f"'{base}/ro': Permission denied\n"
        )
        assert list((base / "ro").iterdir()) == []
    finally:
        shutil.rmtree(base)


@pytest.fixture(scope="module")
def large_bag(tmp_path_factory):
    """About 50,000 messages: the replay takes a second or more, writing 4 to 5 MB."""
    return make_bag(tmp_path_factory.mktemp("large") / "in", n=10_000)


@pytest.mark.parametrize(
    "sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name
)
def test_a_signal_mid_write_ends_with_one_line_and_leaves_nothing(tmp_path, large_bag, sig):
    proc = replay_process(large_bag, tmp_path / "out")
    try:
        deadline = time.monotonic() + 60
        # Mid-write: rosbags has flushed its first 1 MiB chunk into the hidden directory.
        while not any(p.stat().st_size > 2**20 for p in tmp_path.glob(".out.*/out/*.mcap")):
            assert proc.poll() is None, f"replay ended before the signal: {proc.communicate()}"
            assert time.monotonic() < deadline, "the replay never started writing"
            time.sleep(0.002)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 128 + sig
    assert "Traceback" not in err
    assert last_line(err) == f"we_filter_replay: interrupted by {sig.name}; no output bag"
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- output limiter (default on)


def test_replay_ends_a_fast_motion_with_the_limiters_stop_ramp_by_the_deadline(tmp_path):
    fast = np.array([0.5, 0.0, 0.0, 0.0, 0.0, 1.0])  # the default max_linear, max_angular
    topics = {"/teleop/human_twist": TWIST_STAMPED, "/teleop/robot_twist": TWIST_STAMPED}
    with BagWriter(tmp_path / "in", topics) as bag:
        bag.write("/teleop/robot_twist", T0, ts(T0, R))
        for k in range(4):  # from rest the limiter needs four 50 ms steps to reach full speed
            t = T0 + MS + k * 50 * MS
            bag.write("/teleop/human_twist", t, ts(t, fast))
    replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args",
                       "-p", "mode:=passthrough", "-p", "robot_timeout_s:=5.0"]))  # fmt: skip
    twists = [r for r in outputs(tmp_path / "out") if r.topic == "/teleop/filtered_twist"]
    vecs = [twist_from_twist_stamped(r.msg).twist for r in twists]
    times = [r.log_time_ns for r in twists]
    # The last human step (catch-up ticks come between the steps; a repeat due at the step's
    # time goes out just before it).
    step_t = T0 + MS + 150 * MS
    last = len(times) - 1 - times[::-1].index(step_t)
    np.testing.assert_array_equal(vecs[last], fast)
    stop = step_t + 200 * MS  # the dead-man deadline of the last human input
    begin = early_stop_ns(stop, fast)
    assert begin == stop - 110 * MS  # ramp bound 0.1 s + tick
    again = repeats(step_t, begin)  # the full-speed command repeated until the ramp begins
    first = last + 1 + len(again)
    assert times[last + 1 : first] == again == [step_t + GAP]
    assert times[first] == begin
    assert np.diff(times[first:]).tolist() == [10 * MS] * (len(times) - first - 1)  # a step a tick
    norms = [np.linalg.norm(v[:3]) for v in vecs[last:]]
    assert norms == sorted(norms, reverse=True)
    for vec in vecs[-FINAL_ZEROS:]:  # the zero on three ticks
        np.testing.assert_array_equal(vec, np.zeros(6))
    assert all(v.any() for v in vecs[:-FINAL_ZEROS])
    assert times[-1] <= stop  # zero by the deadline; the dead-man then holds without a twist


def test_a_bag_with_a_topic_of_an_unknown_type_replays_and_says_it_was_not_decoded(
    tmp_path, capsys
):
    bag = make_bag(tmp_path / "in")
    with (bag / "metadata.yaml").open() as f:
        info = yaml.safe_load(f)["rosbag2_bagfile_information"]
    # The same bag with one more channel, /rosout-like, of a type the Jazzy typestore lacks.
    mcap = next(bag.glob("*.mcap"))
    with mcap.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        kept = [(summary.channels[m.channel_id].topic, m.log_time, m.data) for _s, _c, m in
                reader.iter_messages()]  # fmt: skip
    mcap.unlink()
    with mcap.open("wb") as f:
        writer = McapLibWriter(f)
        writer.start(profile="ros2", library="test")
        ids = {}
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            sid = writer.register_schema(schema.name, schema.encoding, schema.data)
            ids[channel.topic] = writer.register_channel(channel.topic, "cdr", sid)
        unknown = writer.register_schema("test_msgs/msg/Arrays", "ros2msg", b"bool[3] bool_values")
        ids["/arrays"] = writer.register_channel("/arrays", "cdr", unknown)
        for topic, t, data in kept:
            writer.add_message(ids[topic], log_time=t, data=data, publish_time=t)
        for k in range(4):
            writer.add_message(
                ids["/arrays"], log_time=T0 + k, data=b"\0\1\0\0\1\0\1", publish_time=T0 + k
            )
        writer.finish()
    info["topics_with_message_count"].append(
        {
            "topic_metadata": {
                "name": "/arrays",
                "type": "test_msgs/msg/Arrays",
                "serialization_format": "cdr",
                "offered_qos_profiles": [],
                "type_description_hash": "RIHS01_" + "0" * 64,
            },
            "message_count": 4,
        }
    )
    (bag / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}))
    assert main([str(bag), str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "not decoded (types unknown here; counted): /arrays [test_msgs/msg/Arrays]" in out
    assert "message counts of 3 topic(s) against metadata.yaml" in out


@pytest.mark.parametrize(
    ("ros_args", "status"),
    [
        (["-p", "m_r:=1"], 1),  # a DOUBLE given an integer: rclpy's refusal
        (["-p", "m_r:=-1.0"], 1),  # out of the descriptor's range
        (["-p", "mode:=fast"], 1),  # refused by the filter's own check
        (["-p", "m_r"], 2),  # rcl cannot parse it
    ],
    ids=["type", "range", "choice", "unparsable"],
)
def test_bad_ros_arguments_end_as_the_node_ends_with_the_same_line_and_status(
    tmp_path, ros_args, status
):
    make_bag(tmp_path / "in")
    env = dict(os.environ)
    node = subprocess.run(
        [sys.executable, "-c", "import sys; from we_filter.we_filter_node import main; "
         "sys.exit(main())", "--ros-args", "-r", "__ns:=/teleop", *ros_args],
        capture_output=True, text=True, timeout=60, env=env, check=False,
    )  # fmt: skip
    tool = subprocess.run(
        [sys.executable, "-m", "we_bags.replay", str(tmp_path / "in"), str(tmp_path / "out"),
         "--ros-args", *ros_args],
        capture_output=True, text=True, timeout=60, env=env, check=False,
    )  # fmt: skip
    assert (node.returncode, tool.returncode) == (status, status)

    def reason(stderr):
        line = last_line(stderr)
        marker = "refusing to start: " if status == 1 else "cannot start: "
        assert marker in line, stderr
        return line.split(marker, 1)[1].removeprefix("failed to initialize rcl: ")

    assert reason(tool.stderr) == reason(node.stderr)
    if status == 1:
        assert last_line(tool.stderr).startswith("[FATAL] [")
        assert "] [teleop.we_filter]: refusing to start: " in last_line(tool.stderr)
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------- operator presence


def presence_bag(path, hand_tracked):
    """Zero human twists every 33 ms from 5 ms and planner twists every 10 ms for 0.7 s, with
    ``hand_tracked`` ``(log time, value)`` messages (none: a bag without the topic)."""
    topics = {"/teleop/human_twist": TWIST_STAMPED, "/teleop/robot_twist": TWIST_STAMPED}
    if hand_tracked:
        topics["/teleop/hand_tracked"] = "std_msgs/msg/Bool"
    bool_msg = TYPESTORE.types["std_msgs/msg/Bool"]
    records = [(T0 + k * 10 * MS, "robot_twist", ts(T0 + k * 10 * MS, R)) for k in range(70)]
    records += [(T0 + 5 * MS + k * 33 * MS, "human_twist", ts(T0 + 5 * MS + k * 33 * MS,
                 np.zeros(6))) for k in range(21)]  # fmt: skip
    records += [(t, "hand_tracked", bool_msg(data=value)) for t, value in hand_tracked]
    records.sort(key=lambda r: r[0])
    with BagWriter(path, topics) as bag:
        for t, name, msg in records:
            bag.write(f"/teleop/{name}", t, msg)
    return path


def test_a_recorded_hand_tracked_false_stops_every_mode_until_true_and_a_fresh_input(tmp_path):
    # ocip_robot replaces a zero human twist by the planner's: only presence stops it.
    args = ["--ros-args", "-p", "mode:=ocip_robot", *LIMITER_OFF]
    lost, back = T0 + 200 * MS, T0 + 400 * MS
    presence_bag(tmp_path / "in", [(T0, True), (lost, False), (back, True)])
    result = replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out"), *args]))
    assert result.counters["presence_stops"] == 1
    twists = [
        (r.log_time_ns, twist_from_twist_stamped(r.msg).twist)
        for r in outputs(tmp_path / "out")
        if r.topic == "/teleop/filtered_twist"
    ]
    before = [u for t, u in twists if t < lost]
    np.testing.assert_array_equal(before[-1], R)  # the planner's twist while present
    # Absent: the dead-man's stop at once (one zero, limiter off, on three ticks), then nothing
    # while the human twists go on; back: the next fresh human input moves the arm again.
    absent = [(t, u) for t, u in twists if lost <= t <= back]
    assert [t for t, _u in absent] == final_zeros(lost)
    assert all(not u.any() for _t, u in absent)
    first_back = next((t, u) for t, u in twists if t > back)
    assert first_back[0] == T0 + 5 * MS + 12 * 33 * MS  # the first human input after 400 ms
    np.testing.assert_array_equal(first_back[1], R)


def test_a_bag_without_hand_tracked_replays_on_the_dead_man_alone(tmp_path):
    presence_bag(tmp_path / "in", [])
    args = ["--ros-args", "-p", "mode:=ocip_robot", *LIMITER_OFF]
    result = replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out"), *args]))
    assert result.counters["presence_stops"] == 0
    moving = [twist_from_twist_stamped(r.msg).twist for r in outputs(tmp_path / "out")
              if r.topic == "/teleop/filtered_twist" and r.log_time_ns < T0 + 600 * MS]  # fmt: skip
    assert len(moving) == 19  # one per human input
    assert all(np.array_equal(u, R) for u in moving)
