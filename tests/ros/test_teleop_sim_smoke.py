"""Smoke test of teleop_sim.launch.py (we_bringup) on real ROS 2: headless, ``operator:=hand`` with
a video as the hand.

All four nodes come up in /teleop, the human and robot twists reach the filter, and the filtered
twist flows to the simulated arm. Runs through launch_testing in the ROS 2 Jazzy image
(`docker compose -f docker/compose.yaml run --rm test`); elsewhere it is skipped.

The video is written here with OpenCV: from the hand photographs in ../shared/data/hands when they
are beside the repository (MediaPipe then tracks a hand), otherwise from plain synthetic frames
(no hand: the tracker publishes no human twist, so the flow test is skipped).
"""

from __future__ import annotations

import math
import shutil
import tempfile
import threading
import time
import unittest
from pathlib import Path

import pytest

SKIP_REASON = (
    "needs ROS 2 Jazzy (rclpy, launch_testing): runs in the Docker image, "
    "`docker compose -f docker/compose.yaml run --rm test`"
)
pytest.importorskip("launch_testing", reason=SKIP_REASON)
pytest.importorskip("launch_ros", reason=SKIP_REASON)

import cv2  # noqa: E402
import launch_testing.actions  # noqa: E402
import launch_testing.asserts  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from ament_index_python.packages import get_package_share_directory  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from launch import LaunchDescription  # noqa: E402
from launch.actions import IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

NAMESPACE = "/teleop"
NODES = {"hand_tracker", "robot_policy", "we_filter", "sim_robot"}
STARTUP_TIMEOUT_S = 60.0
FLOW_TIMEOUT_S = 90.0
MIN_MESSAGES = 20
HANDS = Path(__file__).resolve().parents[3] / "shared" / "data" / "hands" / "four"


def _frames(size=(640, 480), count=90) -> list[np.ndarray]:
    photos = sorted(HANDS.glob("*.jpg")) if HANDS.is_dir() else []
    if photos:
        image = cv2.resize(cv2.imread(str(photos[0])), size)
        # Slide the hand sideways so that the tracker sees motion.
        return [np.roll(image, 2 * k, axis=1) for k in range(count)]
    width, height = size
    return [
        np.full((height, width, 3), (40 + k % 100, 90, 140), dtype=np.uint8) for k in range(count)
    ]


def _write_video(path: Path) -> Path:
    frames = _frames()
    height, width = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (width, height))
    if not writer.isOpened():
        raise RuntimeError(f"OpenCV cannot write the test video {path}")
    for frame in frames:
        writer.write(frame)
    writer.release()
    return path


@pytest.mark.launch_test
def generate_test_description():
    work = Path(tempfile.mkdtemp(prefix="we_filter_smoke_"))
    video = _write_video(work / "hand.avi")
    share = Path(get_package_share_directory("we_bringup"))
    launch_file = share / "launch" / "teleop_sim.launch.py"
    description = LaunchDescription(
        [
            IncludeLaunchDescription(
                PythonLaunchDescriptionSource(str(launch_file)),
                launch_arguments={
                    "operator": "hand",
                    "source": str(video),
                    "loop": "true",
                    "gui": "false",
                    "mode": "we",
                    "use_sim_time": "false",
                }.items(),
            ),
            launch_testing.actions.ReadyToTest(),
        ]
    )
    return description, {"work": work}


class TestPipelineComesUpAndFilteredTwistFlows(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.context = rclpy.Context()
        rclpy.init(context=cls.context)
        cls.node = rclpy.create_node("teleop_smoke_probe", context=cls.context)
        cls.messages = {"filtered_twist": [], "human_twist": [], "robot_twist": []}
        for topic, store in cls.messages.items():
            cls.node.create_subscription(TwistStamped, f"{NAMESPACE}/{topic}", store.append, 50)
        cls.executor = SingleThreadedExecutor(context=cls.context)
        cls.executor.add_node(cls.node)
        cls.spinner = threading.Thread(target=cls.executor.spin, daemon=True)
        cls.spinner.start()

    @classmethod
    def tearDownClass(cls):
        cls.executor.shutdown()
        cls.node.destroy_node()
        rclpy.try_shutdown(context=cls.context)

    def _running_nodes(self) -> set[str]:
        return {
            name
            for name, namespace in self.node.get_node_names_and_namespaces()
            if namespace == NAMESPACE
        }

    def test_all_four_nodes_come_up_in_the_teleop_namespace(self):
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while time.monotonic() < deadline and not self._running_nodes() >= NODES:
            time.sleep(0.5)
        assert self._running_nodes() >= NODES, f"running in {NAMESPACE}: {self._running_nodes()}"

    def test_filtered_twist_flows_from_human_and_robot_twists(self):
        if not HANDS.is_dir():
            self.skipTest(f"no hand photographs in {HANDS}: no human twist without a tracked hand")
        deadline = time.monotonic() + FLOW_TIMEOUT_S
        while time.monotonic() < deadline and min(map(len, self.messages.values())) < MIN_MESSAGES:
            time.sleep(0.5)
        counts = {topic: len(store) for topic, store in self.messages.items()}
        assert min(counts.values()) >= MIN_MESSAGES, f"messages received: {counts}"
        for msg in list(self.messages["filtered_twist"]):
            t = msg.twist
            values = (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z)
            assert all(math.isfinite(v) for v in values), values
            assert msg.header.frame_id, "filtered twist without frame_id: MoveIt Servo refuses it"


@launch_testing.post_shutdown_test()
class TestPipelineShutsDownCleanly(unittest.TestCase):
    def test_every_node_exited_cleanly(self, proc_info, work):
        self.addCleanup(shutil.rmtree, work, True)
        launch_testing.asserts.assertExitCodes(proc_info)
