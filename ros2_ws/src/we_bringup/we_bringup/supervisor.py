"""The episode supervisor of ``we_pipeline --episodes N``: an rclpy node inside the runner.

It subscribes (under the pipeline's namespace) to ``task_status``, the operator's
``human_twist``/``human_gripper``, the filter's ``filtered_twist``/``filtered_gripper`` and, when
a video is asked for, sim_robot's ``camera/image_raw``, and feeds them, as plain data, to
:class:`~we_bringup.episodes.EpisodeTracker` (episode ends, Eq. 7 and Eq. 8) and
:class:`~we_bringup.episode_video.EpisodeVideo`. Between episodes it calls the nodes' ``~/reset``
services (std_srvs/Trigger) in the order given. It runs in its own rclpy context and domain (the
children's, from their environment), spun by a SingleThreadedExecutor in a daemon thread; the
runner's main thread polls :meth:`EpisodeSupervisor.ended`.

Its subscriptions are best effort (they match reliable and best-effort publishers alike) with a
deep queue; each twist is kept with its stamp and the time it arrived (on the nodes' clock:
``use_sim_time`` when they follow ``/clock``), and at an episode's end the steps are paired by
:func:`we_bringup.pairing.pair_twists`, the bag summary's rule, so the order in which the
supervisor receives a human twist and the filter's answer does not matter.
"""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from we_common.interfaces import (
    CAMERA_IMAGE,
    FILTERED_GRIPPER,
    FILTERED_TWIST,
    HUMAN_GRIPPER,
    HUMAN_TWIST,
    TASK_STATUS,
)

from we_bringup.episode_video import EpisodeVideo
from we_bringup.episodes import EpisodeRecord, EpisodeState, EpisodeTracker, StepLog
from we_bringup.errors import BringupError

__all__ = ["DDS_VARIABLES", "EpisodeSupervisor"]

# What the supervisor takes from the children's environment to join their domain.
DDS_VARIABLES = (
    "ROS_DOMAIN_ID",
    "ROS_AUTOMATIC_DISCOVERY_RANGE",
    "FASTRTPS_DEFAULT_PROFILES_FILE",
    "WE_DDS_ISOLATED",
)
_QUEUE = 200


def _twist(msg) -> tuple[float, ...]:
    t = msg.twist
    return (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z)


def _stamp_ns(msg) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


class EpisodeSupervisor:
    """See the module docstring. ``env`` is the children's environment (its DDS settings are
    applied to this process before rclpy starts); ``video`` is where the episodes' video goes
    (None: no video); ``use_sim_time``: the nodes' clock is ``/clock`` (receive times on it)."""

    def __init__(
        self,
        namespace: str,
        env: Mapping[str, str],
        *,
        mode: str,
        video: Path | None = None,
        video_fps: float = 10.0,
        use_sim_time: bool = False,
    ) -> None:
        import rclpy
        from geometry_msgs.msg import TwistStamped
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import Image
        from std_msgs.msg import Float64, String

        for name in DDS_VARIABLES:
            if name in env:
                os.environ[name] = env[name]
        self._lock = threading.Lock()
        self.tracker = EpisodeTracker()
        self._ended: list[EpisodeRecord] = []
        self.video = None if video is None else EpisodeVideo(video, video_fps, mode)
        self.statuses = 0
        self.error: str | None = None
        self._context = Context()
        rclpy.init(context=self._context)
        self.node = rclpy.create_node(
            "we_pipeline_supervisor",
            namespace=namespace,
            context=self._context,
            parameter_overrides=[Parameter("use_sim_time", value=bool(use_sim_time))],
        )
        qos = QoSProfile(depth=_QUEUE, reliability=ReliabilityPolicy.BEST_EFFORT)
        sub = self.node.create_subscription
        sub(String, TASK_STATUS, self._on_status, qos)
        sub(TwistStamped, HUMAN_TWIST, self._on_human_twist, qos)
        sub(Float64, HUMAN_GRIPPER, self._on_human_gripper, qos)
        sub(TwistStamped, FILTERED_TWIST, self._on_filtered_twist, qos)
        sub(Float64, FILTERED_GRIPPER, self._on_filtered_gripper, qos)
        if self.video is not None:
            sub(Image, CAMERA_IMAGE, self._on_image, QoSProfile(depth=10))
        self._stopping = threading.Event()
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name="supervisor", daemon=True)
        self._thread.start()

    # -- the spin thread -----------------------------------------------------------------------

    def _spin(self) -> None:
        try:
            while not self._stopping.is_set() and self._context.ok():
                self._executor.spin_once(timeout_sec=0.1)
        except Exception as err:  # reported to the runner, which stops the run
            if not self._stopping.is_set():
                self.error = f"{type(err).__name__}: {err}"

    def _on_status(self, msg) -> None:
        try:
            status = json.loads(msg.data)
        except ValueError:
            return
        if not isinstance(status, dict):
            return
        with self._lock:
            self.statuses += 1
            before = self.tracker.state
            record = self.tracker.on_status(status, time.monotonic())
            if record is not None:
                self._ended.append(record)
                if self.video is not None:
                    self.video.end_episode(record.index, record.outcome, record.duration_s)
            elif before is not EpisodeState.RUNNING and self.tracker.state is EpisodeState.RUNNING:
                if self.video is not None:
                    self.video.discard()

    def _received_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def _to_step_log(self, add, *values) -> None:
        """``add(log, *values)`` on the running episode's :class:`StepLog` (none between
        episodes)."""
        with self._lock:
            log = self.tracker.step_log
            if log is not None:
                add(log, *values)

    def _on_human_twist(self, msg) -> None:
        twist, stamp = _twist(msg), _stamp_ns(msg)
        self._to_step_log(StepLog.on_human_twist, twist, stamp, self._received_ns())

    def _on_human_gripper(self, msg) -> None:
        self._to_step_log(StepLog.on_human_gripper, msg.data)

    def _on_filtered_gripper(self, msg) -> None:
        self._to_step_log(StepLog.on_filtered_gripper, msg.data)

    def _on_filtered_twist(self, msg) -> None:
        twist, stamp = _twist(msg), _stamp_ns(msg)
        self._to_step_log(StepLog.on_filtered_twist, twist, stamp, self._received_ns())

    def _on_image(self, msg) -> None:
        if msg.encoding != "rgb8":
            return
        frame = np.frombuffer(bytes(msg.data), dtype=np.uint8)
        try:
            frame = frame.reshape(msg.height, msg.step)[:, : msg.width * 3]
            frame = frame.reshape(msg.height, msg.width, 3)
        except ValueError:
            return
        with self._lock:
            if self.video is not None and self.tracker.state is EpisodeState.RUNNING:
                self.video.add(frame)

    # -- the runner's side -------------------------------------------------------------------

    def ended(self) -> list[EpisodeRecord]:
        """The episodes that ended since the last call."""
        with self._lock:
            records, self._ended = self._ended, []
        return records

    @property
    def state(self) -> EpisodeState:
        with self._lock:
            return self.tracker.state

    def reset(self, services: Sequence[str], timeout_s: float) -> list[str]:
        """Call each ``~/reset`` service (full names) in order; their answers. A service that
        is not there within ``timeout_s``, does not answer or refuses is a :class:`BringupError`
        naming it."""
        from std_srvs.srv import Trigger

        answers = []
        for name in services:
            client = self.node.create_client(Trigger, name)
            try:
                if not client.wait_for_service(timeout_sec=timeout_s):
                    raise BringupError(f"the reset service {name} is not there ({timeout_s:g} s)")
                future = client.call_async(Trigger.Request())
                deadline = time.monotonic() + timeout_s
                while not future.done() and time.monotonic() < deadline:
                    time.sleep(0.01)
                if not future.done():
                    future.cancel()
                    raise BringupError(
                        f"the reset service {name} did not answer in {timeout_s:g} s"
                    )
                response = future.result()
                if not response.success:
                    raise BringupError(f"{name} refused the reset: {response.message}")
                answers.append(f"{name}: {response.message}")
            finally:
                self.node.destroy_client(client)
        return answers

    def close(self) -> None:
        """Stop the spin, the node and the context; finish the video."""
        import rclpy

        self._stopping.set()
        self._thread.join(timeout=5.0)
        with self._lock:
            if self.video is not None:
                self.video.close()
        self._executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)
