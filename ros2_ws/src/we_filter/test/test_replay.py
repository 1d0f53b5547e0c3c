"""we_filter_replay: command line, ROS argument rules, and the replay over small hand-made bags."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from we_filter.bag_io import (
    DIAGNOSTIC_ARRAY,
    FLOAT64,
    FLOAT64_MULTI_ARRAY,
    TWIST,
    TWIST_STAMPED,
    BagWriter,
    float64_msg,
    read_bag,
    twist_msg,
    twist_stamped_msg,
)
from we_filter.errors import WEFilterError
from we_filter.factory import make_filter
from we_filter.replay import main, parse_args, replay
from we_filter.stamped import StampedTwist, stamp_to_ns, twist_from_twist_stamped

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


def ts(t, vec, frame="panda_link0"):
    return twist_stamped_msg(StampedTwist(t, frame, vec))


def make_bag(path, n=10, ns="/teleop", human_type=TWIST_STAMPED, period=33 * MS):
    """Robot twists every 10 ms from T0, human twists every ``period`` from T0 + 5 ms."""
    topics = {f"{ns}/human_twist": human_type, f"{ns}/robot_twist": TWIST_STAMPED}
    records = []
    for k in range(n * 4):
        t = T0 + k * 10 * MS
        records.append((t, f"{ns}/robot_twist", ts(t, R * (1 + k / 40))))
    for k in range(n):
        t = T0 + 5 * MS + k * period
        msg = ts(t - MS, H * (1 - k / 20)) if human_type == TWIST_STAMPED else twist_msg(H)
        records.append((t, f"{ns}/human_twist", msg))
    records.sort(key=lambda r: r[0])
    with BagWriter(path, topics) as bag:
        for t, topic, msg in records:
            bag.write(topic, t, msg)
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
    assert "'m_r' = 1 has type int, expected double" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("param", "match"),
    [("mode:=fast", "'mode' = 'fast' is not one of"), ("m_r:=-1.0", "'m_r' = -1.0 is not in")],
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


def test_replay_ends_with_the_deadman_zero_after_the_last_human_input(tmp_path):
    make_bag(tmp_path / "in")
    replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out")]))
    twists = [r for r in outputs(tmp_path / "out") if r.topic == "/teleop/filtered_twist"]
    assert len(twists) == 11
    last_human_stamp = T0 + 5 * MS + 9 * 33 * MS - MS
    assert twists[-1].log_time_ns == last_human_stamp + 200 * MS
    np.testing.assert_array_equal(twist_from_twist_stamped(twists[-1].msg).twist, np.zeros(6))


def test_replay_publishes_the_deadman_zero_during_a_pause(tmp_path):
    make_bag(tmp_path / "in", n=4, period=300 * MS)  # every gap exceeds human_timeout_s
    replay(parse_args([str(tmp_path / "in"), str(tmp_path / "out")]))
    twists = [twist_from_twist_stamped(r.msg) for r in outputs(tmp_path / "out")
              if r.topic == "/teleop/filtered_twist"]  # fmt: skip
    zeros = [t.stamp_ns for t in twists if not t.twist.any()]
    # Steps at 5, 305, 605, 905 ms, each followed by a dead-man zero 200 ms after its stamp; the
    # robot stream ends at 390 ms, so the steps at 605 and 905 ms publish zero too.
    assert len(twists) == 8
    deadman = [T0 + 4 * MS + k * 300 * MS + 200 * MS for k in range(4)]
    assert zeros == sorted([*deadman, T0 + 605 * MS, T0 + 905 * MS])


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
    assert result.written["/servo_node/delta_twist_cmds"] == 11
    assert result.written["/arm/filter_debug"] == 10


def test_replay_reads_plain_twist_human_input_when_asked(tmp_path):
    make_bag(tmp_path / "in", human_type=TWIST)
    opts = parse_args(
        [str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args",
         "-p", "human_input_stamped:=false", "-p", "mode:=passthrough"]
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


def test_replay_of_a_bag_with_refused_inputs_logs_and_counts(tmp_path, capsys):
    topics = {"/teleop/human_twist": TWIST_STAMPED, "/teleop/robot_twist": TWIST_STAMPED}
    with BagWriter(tmp_path / "in", topics) as bag:
        bag.write("/teleop/robot_twist", T0, ts(T0, R))
        bag.write("/teleop/human_twist", T0 + MS, ts(T0 + MS, H, frame="world"))
        bag.write("/teleop/human_twist", T0 + 2 * MS, ts(T0 + 2 * MS, H * np.nan))
    assert main([str(tmp_path / "in"), str(tmp_path / "out")]) == 0
    captured = capsys.readouterr()
    assert "[ERROR]" in captured.err
    assert "frame_id 'world' differs" in captured.err
    assert "'frame_refused': 1" in captured.out
    assert "'dropped_nonfinite': 1" in captured.out


def test_replay_raises_wefiltererror_for_a_missing_input_bag(tmp_path):
    with pytest.raises(WEFilterError, match="does not exist"):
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
    grip = [r.msg.data for r in outputs(tmp_path / "out") if r.topic == "/teleop/filtered_gripper"]
    ref = make_filter("mda", dof=1)
    expected = [ref.step([0.03], [0.02]).u_con[0], ref.step([-0.01], [0.02]).u_con[0], 0.0]
    assert grip == expected


def test_replay_accepts_the_packaged_parameter_file(tmp_path):
    config = Path(__file__).resolve().parents[1] / "config" / "we_filter.yaml"
    make_bag(tmp_path / "in")
    opts = parse_args(
        [str(tmp_path / "in"), str(tmp_path / "out"), "--ros-args", "--params-file", str(config),
         "-p", "mode:=passthrough"]
    )  # fmt: skip
    assert opts.parameters["max_linear"] == 0.5
    assert replay(opts).written["/teleop/filtered_twist"] == 11
