"""What the hand_tracker node does per frame, without ROS: messages as plain data.

A frame (a sensor_msgs/Image as `ImageData`, or a BGR array from an OpenCV source) goes through
the `HandTracker`; the result is everything the node publishes for it, stamped with the frame's
time. Bad input never escapes: it becomes a `FrameOutput` with a zero twist, zero gripper
velocity, `tracked=False` and a `refusal` message for the node to log; the clutch is released,
so tracking re-anchors on the next good frame.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt
from we_common.interfaces import BASE_FRAME, HAND_CAMERA_FRAME

from .annotate import annotate
from .errors import HandTrackerError
from .image import ImageData, bgr_to_image, image_to_bgr, image_to_depth
from .presence import PresenceGate
from .ranges import NON_NEGATIVE, POSITIVE, Bounds, check_ranges
from .tracker import HandObservation, HandTracker

__all__ = ["FrameOutput", "HandTrackerSession", "TrackerSessionConfig"]


@dataclass(frozen=True)
class TrackerSessionConfig:
    """robot_frame: frame id of the twist. camera_frame: frame id of the hand pose when the image
    has none (OpenCV sources). publish_image: produce the annotated image. depth_scale: metres
    per unit of a 16UC1 depth image. depth_max_age_s: a depth image is used for a colour frame
    only when their stamps differ by at most this much (s)."""

    robot_frame: str = BASE_FRAME
    camera_frame: str = HAND_CAMERA_FRAME
    publish_image: bool = False
    depth_scale: float = 0.001
    depth_max_age_s: float = 0.05

    RANGES: ClassVar[Mapping[str, Bounds]] = {
        "depth_scale": POSITIVE,
        "depth_max_age_s": NON_NEGATIVE,
    }

    def __post_init__(self) -> None:
        for name in ("robot_frame", "camera_frame"):
            if not str(getattr(self, name)).strip():
                raise HandTrackerError(f"{name} must not be empty")
        check_ranges(self, self.RANGES)


@dataclass(frozen=True)
class FrameOutput:
    """Everything published for one frame.

    stamp_ns: the frame's time (ns), for every header. twist (6,) in `twist_frame_id`
    (human_twist); gripper_velocity (m/s, human_gripper); tracked (hand_tracked: the clutch is
    engaged); position and orientation (xyzw) in `pose_frame_id` (hand_pose), None when no hand;
    annotated (hand_image) when enabled; refusal: why the frame was refused, else None.
    send_command: publish `twist` and `gripper_velocity` for this frame (`presence`): True while
    tracked and for the one zero when tracking is lost, False while no hand is tracked.
    """

    stamp_ns: int
    twist: npt.NDArray[np.float64]
    twist_frame_id: str
    gripper_velocity: float
    tracked: bool
    pose_frame_id: str
    position: npt.NDArray[np.float64] | None = None
    orientation: npt.NDArray[np.float64] | None = None
    annotated: ImageData | None = None
    refusal: str | None = None
    observation: HandObservation | None = None
    send_command: bool = True


class HandTrackerSession:
    """Per-frame logic of the node: conversion, tracking, refusal handling, depth pairing."""

    def __init__(self, tracker: HandTracker, config: TrackerSessionConfig | None = None) -> None:
        self.tracker = tracker
        self.config = config if config is not None else TrackerSessionConfig()
        self._depth: tuple[int, npt.NDArray[np.float64]] | None = None
        self._presence = PresenceGate()

    def on_depth(self, image: ImageData, stamp_ns: int) -> str | None:
        """Keep an aligned depth image for the colour frames near `stamp_ns`; a refusal or None."""
        try:
            self._depth = (int(stamp_ns), image_to_depth(image, self.config.depth_scale))
        except HandTrackerError as err:
            self._depth = None
            return f"depth image refused: {err}"
        return None

    def on_image(
        self, image: ImageData, stamp_ns: int, frame_id: str = "", image_wanted: bool = True
    ) -> FrameOutput:
        """Process a sensor_msgs/Image (bgr8, rgb8 or mono8) stamped `stamp_ns` (see
        `on_frame` for `image_wanted`)."""
        try:
            frame = image_to_bgr(image)
        except HandTrackerError as err:
            return self.zero_output(stamp_ns, frame_id, f"image refused: {err}")
        return self.on_frame(frame, stamp_ns, frame_id, image_wanted)

    def on_frame(
        self, frame_bgr: Any, stamp_ns: int, frame_id: str = "", image_wanted: bool = True
    ) -> FrameOutput:
        """Process a BGR (H, W, 3) uint8 frame taken at `stamp_ns` (ns).

        The annotated image is drawn when `publish_image` is set and `image_wanted` (the node:
        someone subscribes to it), since drawing and converting it costs a tenth of a frame."""
        try:
            obs = self.tracker.process(frame_bgr, int(stamp_ns) * 1e-9, self._depth_for(stamp_ns))
        except (HandTrackerError, TypeError) as err:
            return self.zero_output(stamp_ns, frame_id, f"frame refused: {err}")
        annotated = None
        if self.config.publish_image and image_wanted:
            annotated = bgr_to_image(annotate(frame_bgr, obs))
        tracked = obs.engaged
        return FrameOutput(
            stamp_ns=int(stamp_ns),
            twist=obs.twist.copy(),
            twist_frame_id=self.config.robot_frame,
            gripper_velocity=obs.gripper_velocity,
            tracked=tracked,
            pose_frame_id=frame_id or self.config.camera_frame,
            position=obs.position.copy() if obs.detected else None,
            orientation=obs.orientation.copy() if obs.detected else None,
            annotated=annotated,
            observation=obs,
            send_command=self._presence.step(tracked),
        )

    def _depth_for(self, stamp_ns: int) -> npt.NDArray[np.float64] | None:
        if self._depth is None:
            return None
        depth_stamp, depth = self._depth
        if abs(int(stamp_ns) - depth_stamp) * 1e-9 > self.config.depth_max_age_s:
            return None
        return depth

    def zero_output(
        self, stamp_ns: Any, frame_id: str = "", refusal: str | None = None
    ) -> FrameOutput:
        """The safe output (zero twist and gripper velocity, not tracked); releases the clutch.

        Used for refused frames (with the `refusal`) and when the input stops. Its command is
        sent only when a hand was tracked until now (the one zero of a lost tracking)."""
        self.tracker.reset()
        try:
            stamp = int(stamp_ns)
        except (TypeError, ValueError):
            stamp = 0
        return FrameOutput(
            stamp_ns=stamp,
            twist=np.zeros(6),
            twist_frame_id=self.config.robot_frame,
            gripper_velocity=0.0,
            tracked=False,
            pose_frame_id=frame_id or self.config.camera_frame,
            refusal=refusal,
            send_command=self._presence.step(False),
        )
