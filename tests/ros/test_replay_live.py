"""Live replay on real ROS 2: `ros2 bag play` -> we_filter_node -> `ros2 bag record`, compared with
the offline `we_filter_replay` output for the same fixture bag.

Runs through launch_testing in the ROS 2 Jazzy image (`docker compose -f docker/compose.yaml run
--rm test`); elsewhere it is skipped. The fixture bag (tests/fixtures/make_fixture_bags.py,
`nominal_mcap`) is played with `replay.launch.py` at a fifth of its speed on its own /clock, so the
node's clock and timeouts follow the recorded time as the offline tool's do.

What may differ, and why the comparison allows it: the live node sees messages of different topics
in DDS delivery order, which may swap a human and a robot message recorded less than about a
millisecond apart (the offline tool uses the recorded order), and after the last message the bag's
clock stops, so the live node cannot send the final dead-man zero that the offline tool computes.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import unittest
from pathlib import Path

import pytest

SKIP_REASON = (
    "needs ROS 2 Jazzy (rclpy, launch_testing, ros2 bag): runs in the Docker image, "
    "`docker compose -f docker/compose.yaml run --rm test`"
)
pytest.importorskip("launch_testing", reason=SKIP_REASON)
pytest.importorskip("launch_ros", reason=SKIP_REASON)

import launch_testing.actions  # noqa: E402
import launch_testing.asserts  # noqa: E402
import rclpy  # noqa: E402
from ament_index_python.packages import get_package_share_directory  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from launch import LaunchDescription  # noqa: E402
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from we_bags.bag_io import FLOAT64, TWIST_STAMPED, read_bag  # noqa: E402

REPO_ROOT = Path(__file__).resolve().parents[2]
FIXTURE = "nominal_mcap"
RATE = 0.2
TWIST_TOPIC, GRIPPER_TOPIC = "/teleop/filtered_twist", "/teleop/filtered_gripper"
MIN_EXACT_FRACTION = 0.9  # messages identical to the offline output (see the module docstring)
LIVE_TIMEOUT_S = 240.0


def _outputs(bag: Path) -> tuple[list[tuple[float, ...]], list[float], set[str]]:
    """Filtered twists (6 values each), gripper velocities and twist frame ids of a bag."""
    twists, grippers, frames = [], [], set()
    for record in read_bag(bag, {TWIST_TOPIC: TWIST_STAMPED, GRIPPER_TOPIC: FLOAT64}):
        if record.topic == TWIST_TOPIC:
            t = record.msg.twist
            twists.append(
                (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z)
            )
            frames.add(record.msg.header.frame_id)
        else:
            grippers.append(record.msg.data)
    return twists, grippers, frames


def _exact_fraction(live: list[tuple[float, ...]], offline: list[tuple[float, ...]]) -> float:
    """Share of message pairs, in order, whose values are identical (to rounding)."""
    pairs = list(zip(live, offline, strict=False))
    same = sum(
        all(math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12) for a, b in zip(x, y, strict=True))
        for x, y in pairs
    )
    return same / max(len(pairs), 1)


@pytest.mark.launch_test
def generate_test_description():
    work = Path(tempfile.mkdtemp(prefix="we_filter_live_replay_"))
    subprocess.run(
        [sys.executable, str(REPO_ROOT / "tests" / "fixtures" / "make_fixture_bags.py"), str(work)],
        check=True,
    )
    bag, offline, live = work / FIXTURE, work / "offline", work / "live"
    subprocess.run(
        ["ros2", "run", "we_bags", "we_filter_replay", str(bag), str(offline)], check=True
    )
    replay_launch = Path(get_package_share_directory("we_bags")) / "launch" / "replay.launch.py"
    description = LaunchDescription(
        [
            IncludeLaunchDescription(
                PythonLaunchDescriptionSource(str(replay_launch)),
                launch_arguments={
                    "bag": str(bag),
                    "output": str(live),
                    "rate": str(RATE),
                    "start_delay": "5.0",  # discovery of node, recorder and probe first
                    "stop_when_played": "false",
                }.items(),
            ),
            launch_testing.actions.ReadyToTest(),
        ]
    )
    return description, {"work": work, "offline": offline, "live": live}


class TestLiveNodeFiltersThePlayedBag(unittest.TestCase):
    def test_node_publishes_a_filtered_twist_for_every_offline_output(self, offline):
        expected = len(_outputs(offline)[0])
        assert expected > 50, f"the fixture gave only {expected} filtered twists offline"
        context = rclpy.Context()
        rclpy.init(context=context)
        node = rclpy.create_node("live_replay_probe", context=context)
        received: list[float] = []
        node.create_subscription(
            TwistStamped, TWIST_TOPIC, lambda _msg: received.append(time.monotonic()), 100
        )
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        spinner = threading.Thread(target=executor.spin, daemon=True)
        spinner.start()
        try:
            deadline = time.monotonic() + LIVE_TIMEOUT_S
            # Done when the offline count (less its final dead-man zero) has arrived and the
            # stream has been quiet for 3 s, i.e. the bag has played out.
            while time.monotonic() < deadline:
                quiet = received and time.monotonic() - received[-1] > 3.0
                if len(received) >= expected - 1 and quiet:
                    break
                time.sleep(0.2)
            assert (
                expected - 1 <= len(received) <= expected
            ), f"{len(received)} live filtered twists, offline {expected}"
        finally:
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown(context=context)


@launch_testing.post_shutdown_test()
class TestRecordedOutputMatchesOfflineReplay(unittest.TestCase):
    def test_recorded_bag_matches_the_offline_replay(self, live, offline, work):
        self.addCleanup(shutil.rmtree, work, True)
        live_twists, live_grippers, live_frames = _outputs(live)
        offline_twists, offline_grippers, offline_frames = _outputs(offline)
        assert len(live_twists) in (len(offline_twists) - 1, len(offline_twists))
        assert live_frames == offline_frames
        assert _exact_fraction(live_twists, offline_twists) >= MIN_EXACT_FRACTION
        gripper_share = _exact_fraction(
            [(g,) for g in live_grippers], [(g,) for g in offline_grippers]
        )
        assert gripper_share >= MIN_EXACT_FRACTION

    def test_every_process_exited_cleanly(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)
