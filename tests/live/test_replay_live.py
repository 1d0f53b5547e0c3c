"""A recorded bag played into a live ``we_filter_node`` process gives the offline replay's output.

Three processes, started by this test through ``we_bringup.runner.ProcessGroup`` (which stops
what still runs at the end, SIGINT then SIGTERM then SIGKILL, by process id):
``we_bag_play`` publishes the fixture bag's inputs (``human_twist``, ``robot_twist``,
``human_gripper``, ``robot_gripper`` in ``/teleop``) with their recorded timing and the bag time on
``/clock`` (before each message, at that message's log time, and at 100 Hz); ``we_filter_node``
runs with the pipeline's parameter file, ``use_sim_time`` (so its clock at each message is the
message's recorded log time, as the offline tool's is) and ``output_stamp:=human`` (so each
filtered twist carries its human input's stamp, the same live and offline) and the output limiter
off (see ``LIMITER_OFF``); ``we_record`` records
``filtered_twist`` and ``filtered_gripper``. The offline ``we_filter_replay`` runs over the same
bag with the same parameters, and the two outputs are compared.

What is compared. The filtered twists that answer an input (header stamp at or before the bag's
last human stamp) must be identical, message for message and in order: the same count, the same
stamps, frame ids and six float64 values, bit for bit. So must every filtered gripper value. The
stop after the recording ends is compared as a stop only: offline the dead-man fires at the exact
deadline and the stop ramp follows it at exact steps, live the node's 10 ms watchdog fires on the
first ``/clock`` tick past it, so the ramp's commands and their number depend on that phase. Both
must end with an exact zero twist, with ramps of about the same length.

Why a spaced bag, played at half speed. The node's executor does not take messages in arrival
order: when several topics have a message pending it takes them in its own fixed order (the
order of its subscriptions, ``human_twist`` before ``robot_twist``). A robot message still pending
when the next human message arrives, because the two were published close together or the node
or the player fell behind, is then taken after it: that filter step uses the previous robot
message and its output differs, typically one component by exactly the tolerance (0.01), and the
filter state carries the difference on. Measured here: on ``nominal_mcap`` (messages as close as
a few microseconds) 114-115 of 118 filtered twists identical; on a bag whose log times are only
2 ms apart, 1 of 118 differed in 2 of 4 runs (at rate 1 and at rate 0.5), on this shared 2-core
machine. The ``spaced`` fixture therefore also has no robot message in the 10 ms before a human
message of its channel, and is played at rate 0.5 (20 ms of wall time): the match must then be
exact. On ``nominal_mcap`` the match fraction is printed and only bounded below.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from we_bags.bag_io import FLOAT64, TWIST_STAMPED, read_bag
from we_bags.replay import main as replay_main
from we_bringup.runner import ProcessCommand, ProcessGroup

REPO_ROOT = Path(__file__).resolve().parents[2]
PARAMS_FILE = REPO_ROOT / "ros2_ws" / "src" / "we_bringup" / "config" / "we_filter.yaml"
NS = "/teleop"
INPUTS = [f"{NS}/human_twist", f"{NS}/robot_twist", f"{NS}/human_gripper", f"{NS}/robot_gripper"]
TWIST_TOPIC, GRIPPER_TOPIC = f"{NS}/filtered_twist", f"{NS}/filtered_gripper"
# The output limiter off: with it on, the watchdog's catch-up and stop-ramp steps come at the
# 10 ms tick's phase live and at exact times offline, and each changes the next filter step's
# starting point, so the two runs could only agree on the filter's decisions, not the commands.
LIMITER_OFF = ["-p", "max_linear_accel:=0.0", "-p", "max_angular_accel:=0.0"]
PARAMETERS = ["--params-file", str(PARAMS_FILE), "-p", "output_stamp:=human", *LIMITER_OFF]
RATE = 0.5  # wall-clock gaps of at least 4 ms in the spaced bag (see the docstring)
HOLD_S = 0.6  # bag time the clock runs on after the last message: the dead-man stop and its ramp
STARTUP_TIMEOUT_S = 60.0
PLAY_TIMEOUT_S = 120.0
STOP_TIMEOUT_S = 15.0
MIN_NOMINAL_FRACTION = 0.9

_spec = importlib.util.spec_from_file_location(
    "make_fixture_bags", REPO_ROOT / "tests" / "fixtures" / "make_fixture_bags.py"
)
fixtures = importlib.util.module_from_spec(_spec)
sys.modules.setdefault(_spec.name, fixtures)  # dataclasses look their module up there
_spec.loader.exec_module(fixtures)


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    return fixtures.make_fixture_bags(tmp_path_factory.mktemp("fixtures"))


@dataclass(frozen=True)
class Outputs:
    twists: list[tuple[int, str, tuple[float, ...]]]  # (stamp ns, frame id, 6 values)
    grippers: list[float]


def read_outputs(bag: Path) -> Outputs:
    twists, grippers = [], []
    for rec in read_bag(bag, {TWIST_TOPIC: TWIST_STAMPED, GRIPPER_TOPIC: FLOAT64}):
        if rec.topic == GRIPPER_TOPIC:
            grippers.append(rec.msg.data)
            continue
        t, h = rec.msg.twist, rec.msg.header
        values = (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z)
        twists.append((h.stamp.sec * 1_000_000_000 + h.stamp.nanosec, h.frame_id, values))
    return Outputs(twists, grippers)


def last_human_stamp(bag: Path) -> int:
    stamps = [
        r.msg.header.stamp.sec * 1_000_000_000 + r.msg.header.stamp.nanosec
        for r in read_bag(bag, {f"{NS}/human_twist": TWIST_STAMPED})
    ]
    return max(stamps)


def offline(bag: Path, out: Path) -> Outputs:
    assert replay_main([str(bag), str(out), "--ros-args", *PARAMETERS]) == 0
    return read_outputs(out)


def _command(label: str, module: str, *args: str) -> ProcessCommand:
    return ProcessCommand(label, "", module, (sys.executable, "-m", module, *args), (), {})


def _wait_for_log(group: ProcessGroup, label: str, *needles: str, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        text = group.log_path(label).read_text(errors="replace")
        if all(n in text for n in needles):
            return True
        if label not in group.running():
            return False
        time.sleep(0.05)
    return False


def live(bag: Path, work: Path) -> Outputs:
    """Play ``bag`` into a live node, record its outputs; the recorded outputs."""
    out = work / "live"
    ros_ns = ["--ros-args", "-r", f"__ns:={NS}"]
    node = _command(
        "node",
        "we_filter.we_filter_node",
        *ros_ns,
        "-r",
        "__node:=we_filter",
        *PARAMETERS,
        "-p",
        "use_sim_time:=true",
    )
    recorder = _command(
        "recorder",
        "we_bringup.recorder_node",
        str(out),
        "--topic",
        "filtered_twist",
        "--topic",
        "filtered_gripper",
        "--poll-interval",
        "0.1",
        *ros_ns,
    )
    player = _command(
        "player",
        "we_bringup.bag_player_node",
        str(bag),
        "--topics",
        *INPUTS,
        "--rate",
        str(RATE),
        "--clock",
        "100",
        "--hold",
        str(HOLD_S),
        "--wait-for-subscribers",
        str(STARTUP_TIMEOUT_S),
        "--start-delay",
        "1.0",  # the recorder's new subscriptions matched by the node's publishers
        *ros_ns,
    )
    with ProcessGroup([node, recorder, player], env=dict(os.environ), log_dir=work) as group:

        def log(label: str) -> str:
            return group.log_path(label).read_text(errors="replace")

        group.start(["node", "recorder"])
        subscribed = _wait_for_log(
            group,
            "recorder",
            f"recording {TWIST_TOPIC}",
            f"recording {GRIPPER_TOPIC}",
            timeout_s=STARTUP_TIMEOUT_S,
        )
        assert subscribed, f"recorder:\n{log('recorder')}\nnode:\n{log('node')}"
        group.start(["player"])
        assert group.process("player").wait(timeout=PLAY_TIMEOUT_S) == 0, log("player")
        assert "without a matched subscriber" not in log("player")
        time.sleep(0.5)  # the last outputs on their way to the recorder
        for label in ("recorder", "node"):
            (report,) = group.stop([label], sigint_timeout_s=STOP_TIMEOUT_S, report=print)
            assert report.clean, f"{report.describe()}\n{log(label)}"
    return read_outputs(out)


def split_at(twists, last_input_stamp: int):
    """(the twists that answer an input, the stop after the recording ended)."""
    answers = [t for t in twists if t[0] <= last_input_stamp]
    return answers, twists[len(answers) :]


def exact_fraction(live_twists, offline_twists) -> float:
    same = sum(a == b for a, b in zip(live_twists, offline_twists, strict=False))
    return same / max(len(offline_twists), 1)


def test_live_node_fed_by_the_spaced_bag_gives_the_offline_output_exactly(bags, tmp_path):
    bag = bags["spaced"]
    expected = offline(bag, tmp_path / "offline")
    got = live(bag, tmp_path / "run")
    last = last_human_stamp(bag)
    expected_answers, expected_stop = split_at(expected.twists, last)
    got_answers, got_stop = split_at(got.twists, last)

    assert len(expected_answers) > 100
    assert len(got_answers) == len(expected_answers)
    mismatched = [
        k for k, (a, b) in enumerate(zip(got_answers, expected_answers, strict=False)) if a != b
    ]
    assert not mismatched, (
        f"{len(mismatched)} of {len(expected_answers)} differ; first: "
        f"live {got_answers[mismatched[0]]} offline {expected_answers[mismatched[0]]}"
    )
    assert got.grippers == expected.grippers
    print(f"spaced: stop ramp of {len(got_stop)} twists live, {len(expected_stop)} offline")
    zero = (0.0,) * 6
    assert expected_stop, "the offline replay sent no stop after the recording ended"
    assert expected_stop[-1][2] == zero
    assert got_stop, "the live node sent no stop after the recording ended"
    assert got_stop[-1][2] == zero
    assert abs(len(got_stop) - len(expected_stop)) <= 2, (got_stop, expected_stop)


def test_live_node_fed_by_the_nominal_bag_matches_the_offline_output_nearly(bags, tmp_path):
    bag = bags["nominal_mcap"]
    expected = offline(bag, tmp_path / "offline")
    got = live(bag, tmp_path / "run")
    last = last_human_stamp(bag)
    expected_answers, _ = split_at(expected.twists, last)
    got_answers, _ = split_at(got.twists, last)

    fraction = exact_fraction(got_answers, expected_answers)
    print(
        f"nominal_mcap live vs offline: {fraction:.3f} of {len(expected_answers)} filtered "
        f"twists identical ({len(got_answers)} live)"
    )
    assert len(got_answers) == len(expected_answers)
    assert [t[0] for t in got_answers] == [t[0] for t in expected_answers]  # the same steps
    assert fraction >= MIN_NOMINAL_FRACTION
    # The size of a difference is not bounded: a swapped step uses the previous robot message,
    # and the filter state carries the difference on (a fresh-clone run saw more than 0.02).
