"""The episode video rendered from a bag: sim_robot's scene posed from /joint_states and
object_pose, one frame per 1/fps s of each ended episode, an mp4 OpenCV decodes."""

from __future__ import annotations

import json
from itertools import pairwise

import numpy as np
import pytest
from sim_robot.scene import HOME_CONFIGURATION, JOINT_NAMES
from we_bags.bag_io import TYPESTORE, BagWriter
from we_bringup.episode_render import render_episodes
from we_bringup.episode_video import read_frames, read_video
from we_bringup.errors import BringupError

MS = 1_000_000
T0 = 1_700_000_000 * 1_000_000_000
STRING = "std_msgs/msg/String"
POSE = "geometry_msgs/msg/PoseStamped"
JOINT_STATE = "sensor_msgs/msg/JointState"
STATUS_TOPIC = "/teleop/task_status"
OBJECT_TOPIC = "/teleop/object_pose"
TICK_MS = 50  # sim_robot's ticks in these bags: 20 Hz
BAND = 60  # rows of the overlay band and a margin, left out when frames are compared


def _header():
    t = TYPESTORE.types
    return t["std_msgs/msg/Header"](
        stamp=t["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=""
    )


def _joint_state(q1):
    positions = np.array(HOME_CONFIGURATION, dtype=np.float64)
    positions[0] = q1
    return TYPESTORE.types[JOINT_STATE](
        header=_header(),
        name=list(JOINT_NAMES),
        position=positions,
        velocity=np.zeros(9),
        effort=np.zeros(9),
    )


def _object_pose(x, y, z):
    t = TYPESTORE.types
    pose = t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=x, y=y, z=z),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    return t[POSE](header=_header(), pose=pose)


def _status(episode, elapsed, **flags):
    doc = {"episode": episode, "seed": episode, "elapsed": elapsed, **flags}
    return TYPESTORE.types[STRING](data=json.dumps(doc))


def _write(path, episodes, *, joint_states=True):
    """``episodes``: (ticks, last status flags, q1 at the start, q1 at the end) per episode."""
    topics = {STATUS_TOPIC: STRING, OBJECT_TOPIC: POSE}
    if joint_states:
        topics["/joint_states"] = JOINT_STATE
    with BagWriter(path, topics) as bag:
        t = T0
        for episode, (ticks, last, q_start, q_end) in enumerate(episodes):
            for k in range(ticks):
                t += TICK_MS * MS
                if joint_states:
                    q1 = q_start + (q_end - q_start) * k / (ticks - 1)
                    bag.write("/joint_states", t, _joint_state(q1))
                bag.write(OBJECT_TOPIC, t, _object_pose(0.5, 0.0, 0.1))
                flags = last if k == ticks - 1 else {}
                status = _status(episode, TICK_MS / 1000 * (k + 1), **flags)
                bag.write(STATUS_TOPIC, t, status)
    return path


@pytest.fixture
def arm_turning(tmp_path):
    """Episode 0 ends in success after 2 s (40 ticks) while the first joint turns 1.2 rad;
    episode 1 still runs after 0.5 s."""
    return _write(tmp_path / "bag", [(40, {"success": True}, 0.0, 1.2), (10, {}, 1.2, 1.2)])


def test_the_video_has_one_frame_per_tenth_of_a_second_of_each_ended_episode(arm_turning, tmp_path):
    video = render_episodes(arm_turning, tmp_path / "episodes.mp4", "we", fps=10.0)
    # episode 0 runs from its first status (tick 1) to its success (tick 40): 1.95 s, frames at
    # 0, 0.1, ..., 1.9 s; episode 1 never ends and is left out
    assert (video.episodes_written, video.frames_written) == (1, 20)
    info = read_video(tmp_path / "episodes.mp4")
    assert info.frames == 20
    assert info.size == (320, 240)
    assert info.fps == pytest.approx(10.0)


def test_the_frames_change_as_the_arm_turns_and_not_while_it_holds(tmp_path):
    bag = _write(
        tmp_path / "bag",
        [(20, {"success": True}, 0.0, 0.0), (40, {"failed": True}, 0.0, 1.2)],
    )
    render_episodes(bag, tmp_path / "episodes.mp4", "we", fps=10.0)
    frames = [f[BAND:].astype(np.int16) for f in read_frames(tmp_path / "episodes.mp4")]
    still, turning = frames[:10], frames[10:]
    assert len(turning) == 20
    held = max(np.abs(a - b).mean() for a, b in pairwise(still))
    steps = [np.abs(a - b).mean() for a, b in pairwise(turning)]
    assert held < 1.5  # the codec's noise only (its first frames after the key frame)
    assert min(steps) > 2 * held  # every frame shows the arm further on
    assert np.abs(turning[0] - turning[-1]).mean() > 5.0


def test_the_render_uses_the_requested_size_and_rate(arm_turning, tmp_path):
    render_episodes(arm_turning, tmp_path / "v.mp4", "mda", fps=20.0, size=(400, 300))
    info = read_video(tmp_path / "v.mp4")
    assert (info.frames, info.size) == (40, (400, 300))  # 0, 0.05, ..., 1.95 s
    assert info.fps == pytest.approx(20.0)


def test_a_bag_in_which_no_episode_ended_writes_no_video(tmp_path):
    bag = _write(tmp_path / "bag", [(10, {}, 0.0, 0.5)])
    video = render_episodes(bag, tmp_path / "episodes.mp4", "we")
    assert video.frames_written == 0
    assert not (tmp_path / "episodes.mp4").exists()


def test_a_bag_without_joint_states_is_refused_by_name(tmp_path):
    bag = _write(tmp_path / "bag", [(10, {"success": True}, 0.0, 0.0)], joint_states=False)
    with pytest.raises(BringupError, match="/joint_states"):
        render_episodes(bag, tmp_path / "episodes.mp4", "we")


def test_a_camera_size_sim_robot_refuses_is_refused(arm_turning, tmp_path):
    with pytest.raises(BringupError, match=r"video size \(4, 240\)"):
        render_episodes(arm_turning, tmp_path / "v.mp4", "we", size=(4, 240))
