"""The episodes' video rendered after a live run from its bag (PyBullet DIRECT, no ROS).

sim_robot's live camera costs about 58 ms of CPU per 320x240 frame in sim_robot's process, which
on 2 cores keeps the simulation from real time; so the pipeline runs with the camera off and the
video is made here, after the run. :func:`render_episodes` builds sim_robot's scene
(:func:`sim_robot.scene.build_scene`, the layout of :class:`sim_robot.config.SceneLayout`) in a
client of its own and replays the bag in recorded (log time) order:

* ``task_status`` drives the :class:`~we_bringup.episodes.EpisodeTracker` the live episode
  supervisor runs, so an episode's index, outcome and duration are those of its progress line;
* ``/joint_states`` sets the 7 arm and 2 finger joints (by name), ``object_pose`` the utensil;
* while an episode runs, a frame is taken every ``1/fps`` s of log time, showing the newest joint
  state and object pose at or before that instant, with sim_robot's camera
  (:func:`sim_robot.camera.render_rgb`, the camera sim_robot itself would use at that size), and
  handed to :class:`~we_bringup.episode_video.EpisodeVideo`, which overlays the episode index, the
  mode and the outcome once the episode has ended and writes the mp4.

Frames of an episode that did not end are left out, as in the live video. The scene is posed,
never stepped: the video shows what the bag recorded, not a new simulation.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pybullet as p
from sim_robot.camera import render_rgb
from sim_robot.config import CameraConfig, SimConfig
from sim_robot.errors import SimRobotError
from sim_robot.scene import ARM_JOINTS, FINGER_JOINTS, JOINT_NAMES, build_scene
from we_bags.bag_io import bag_topics, read_bag
from we_bags.errors import WEBagsError
from we_common.interfaces import JOINT_STATES, OBJECT_POSE, TASK_STATUS

from we_bringup.episode_video import MIN_SIZE, EpisodeVideo
from we_bringup.episodes import EpisodeState, EpisodeTracker
from we_bringup.errors import BringupError
from we_bringup.pipeline import NAMESPACE

__all__ = ["DEFAULT_FPS", "render_episodes"]

DEFAULT_FPS = 10.0
NS_PER_S = 1_000_000_000
_JOINT_OF_NAME = dict(zip(JOINT_NAMES, (*ARM_JOINTS, *FINGER_JOINTS), strict=True))
_TYPES = {
    "task_status": "std_msgs/msg/String",
    "joint_states": "sensor_msgs/msg/JointState",
    "object_pose": "geometry_msgs/msg/PoseStamped",
}


def render_episodes(
    bag: str | os.PathLike[str],
    path: Path,
    mode: str,
    namespace: str = NAMESPACE,
    *,
    fps: float = DEFAULT_FPS,
    size: tuple[int, int] = MIN_SIZE,
) -> EpisodeVideo:
    """Write the video of the ended episodes of ``bag`` to ``path`` (see the module docstring);
    the closed :class:`EpisodeVideo` (``frames_written`` 0: no episode ended, no file written).
    ``size`` is the camera's (width, height). :class:`BringupError` names a bag that cannot be
    read or lacks ``task_status`` or ``/joint_states``."""
    ns = namespace.rstrip("/")
    topics = {
        f"{ns}/{TASK_STATUS}": _TYPES["task_status"],
        JOINT_STATES: _TYPES["joint_states"],
        f"{ns}/{OBJECT_POSE}": _TYPES["object_pose"],
    }
    try:
        camera = CameraConfig(width=size[0], height=size[1])
    except SimRobotError as err:
        raise BringupError(f"video size {size!r}: {err}") from err
    video = EpisodeVideo(path, fps, mode)  # checks fps
    period_ns = round(NS_PER_S / video.fps)
    try:
        present = bag_topics(bag)
        missing = [t for t in (f"{ns}/{TASK_STATUS}", JOINT_STATES) if t not in present]
        if missing:
            raise BringupError(f"the bag {str(bag)!r} has no {' and no '.join(missing)}")
        records = read_bag(bag, topics)
        client = p.connect(p.DIRECT)
        try:
            scene = build_scene(client, SimConfig(camera=camera))
            tracker = EpisodeTracker()
            posed = False  # a joint state has been applied
            frame = None  # the last render, valid until the scene is posed again
            next_ns = 0
            for record in records:
                t = record.log_time_ns
                while tracker.state is EpisodeState.RUNNING and posed and next_ns <= t:
                    if frame is None:
                        frame = render_rgb(client, camera)
                    video.add(frame)
                    next_ns += period_ns
                if record.topic == JOINT_STATES:
                    msg = record.msg
                    for name, q in zip(msg.name, msg.position, strict=False):
                        joint = _JOINT_OF_NAME.get(name)
                        if joint is not None:
                            p.resetJointState(scene.robot, joint, float(q), physicsClientId=client)
                    posed, frame = True, None
                elif record.topic == f"{ns}/{OBJECT_POSE}":
                    pose = record.msg.pose
                    position = (pose.position.x, pose.position.y, pose.position.z)
                    o = pose.orientation
                    p.resetBasePositionAndOrientation(
                        scene.object, position, (o.x, o.y, o.z, o.w), physicsClientId=client
                    )
                    frame = None
                else:
                    try:
                        status = json.loads(record.msg.data)
                    except ValueError:
                        continue
                    if not isinstance(status, dict):
                        continue
                    before = tracker.state
                    ended = tracker.on_status(status, t / NS_PER_S)
                    if ended is not None:
                        video.end_episode(ended.index, ended.outcome, ended.duration_s)
                    elif before is not tracker.state:  # an episode started
                        video.discard()
                        next_ns = t
        finally:
            p.disconnect(physicsClientId=client)
    except WEBagsError as err:
        raise BringupError(f"cannot read the bag {str(bag)!r}: {err}") from err
    finally:
        video.close()
    return video
