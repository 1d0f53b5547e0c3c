"""summary.json's episodes and the episode plot, from a small bag written in tmp_path."""

from __future__ import annotations

import json

import numpy as np
import pytest
from we_bags.bag_io import TWIST_STAMPED, TYPESTORE, BagWriter, twist_stamped_msg
from we_bringup.episode_plot import episode_series, plot_episodes
from we_bringup.episodes import EpisodeTracker, episode_entries
from we_bringup.errors import BringupError
from we_bringup.summary import summarize_bag
from we_filter.stamped import StampedTwist

MS = 1_000_000
T0 = 1_700_000_000 * 1_000_000_000
STRING = "std_msgs/msg/String"
POSE = "geometry_msgs/msg/PoseStamped"
TOPICS = {
    "/teleop/human_twist": TWIST_STAMPED,
    "/teleop/robot_twist": TWIST_STAMPED,
    "/teleop/filtered_twist": TWIST_STAMPED,
    "/teleop/task_status": STRING,
    "/teleop/ee_pose": POSE,
}


def _pose(x, y):
    t = TYPESTORE.types
    header = t["std_msgs/msg/Header"](
        stamp=t["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id="panda_link0"
    )
    pose = t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.3),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    return t[POSE](header=header, pose=pose)


def _twist(vx):
    return twist_stamped_msg(StampedTwist(0, "panda_link0", np.array([vx, 0, 0, 0, 0, 0])))


def _status(episode, elapsed, **flags):
    doc = {"episode": episode, "seed": episode, "elapsed": elapsed, **flags}
    return TYPESTORE.types[STRING](data=json.dumps(doc))


@pytest.fixture
def two_episodes(tmp_path):
    """Episode 0 succeeds after 1 s (10 ticks), episode 1 is still running after 0.5 s."""
    path = tmp_path / "bag"
    with BagWriter(path, TOPICS) as bag:
        t = T0
        for episode, ticks, last in ((0, 10, {"success": True}), (1, 5, {})):
            for k in range(ticks):
                t += 100 * MS
                flags = last if k == ticks - 1 else {}
                bag.write("/teleop/ee_pose", t, _pose(0.3 + 0.01 * k, 0.01 * k))
                bag.write("/teleop/human_twist", t, _twist(0.1))
                bag.write("/teleop/robot_twist", t, _twist(0.2))
                bag.write("/teleop/filtered_twist", t, _twist(0.15))
                bag.write("/teleop/task_status", t, _status(episode, 0.1 * (k + 1), **flags))
    return path


def test_each_episode_gets_the_messages_logged_during_its_statuses(two_episodes):
    first, second = episode_series(two_episodes)
    assert (first.episode, first.outcome, second.outcome) == (0, "success", "running")
    assert len(first.ee) == 10
    assert len(second.ee) == 5
    assert [len(first.twists[t]) for t in ("human_twist", "robot_twist", "filtered_twist")] == [
        10,
        10,
        10,
    ]
    assert first.twists["filtered_twist"][0][1] == pytest.approx(0.15)


def test_one_png_per_episode_is_written(two_episodes, tmp_path):
    paths = plot_episodes(two_episodes, tmp_path / "plots")
    assert [p.name for p in paths] == ["episode_0.png", "episode_1.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


def test_a_bag_without_task_status_has_no_episode_plot(tmp_path):
    path = tmp_path / "bag"
    with BagWriter(path, {"/teleop/human_twist": TWIST_STAMPED}) as bag:
        bag.write("/teleop/human_twist", T0, _twist(0.1))
    with pytest.raises(BringupError, match="no task_status"):
        episode_series(path)


def test_summary_episodes_carry_the_live_records_and_mark_the_unfinished_one(two_episodes):
    tracker = EpisodeTracker()
    tracker.on_status({"episode": 0, "seed": 0, "elapsed": 0.1}, 0.0)
    tracker.step_log.on_human_twist(np.ones(6), 50_000_000, 50_000_000)
    tracker.step_log.on_human_gripper(1.0)
    tracker.step_log.on_filtered_gripper(1.0)
    tracker.step_log.on_filtered_twist(np.ones(6), 51_000_000, 51_000_000)
    record = tracker.on_status({"episode": 0, "seed": 0, "elapsed": 1.0, "success": True}, 1.0)
    entries = episode_entries(summarize_bag(two_episodes).episodes, [record])
    assert [e["outcome"] for e in entries] == ["success", "running"]
    assert entries[0]["duration_s"] == 1.0
    assert entries[0]["action_acceptance_eq8"] == 1.0
    assert entries[0]["cosine_distance_eq7"] == pytest.approx(0.0, abs=1e-12)
    assert entries[1]["action_acceptance_eq8"] is None
    assert entries[1]["duration_s"] == pytest.approx(0.5)
