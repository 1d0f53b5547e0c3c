"""The hand tracker: frames in, palm pose, aperture and the operator's command u_H out.

Per frame: landmarks (from the injected detector) -> palm pose and aperture (`palm`) ->
One Euro smoothing -> time derivative of the smoothed pose -> camera-to-robot mapping
(`mapping`). The twist is expressed in the robot base frame (`panda_link0`):

    v_C = (p_k - p_{k-1}) / dt                          (m/s, camera frame)
    w_C = rotvec(R_k R_{k-1}^T) / dt                    (rad/s, camera frame)
    g   = gripper_gain (a_k - a_{k-1}) / dt             (m/s, positive opens)

Clutch: while no hand is seen the twist and gripper velocity are zero at once and the smoothing
is reset. A hand that appears is first watched for `engage_frames` consecutive frames (MediaPipe's
tracking refines the first palm detection over a few frames, which would otherwise read as
motion); the last of them anchors the pose, and the twist is the motion from there on. A gap
longer than `max_frame_gap_s`, or an implausible jump faster than `max_hand_speed`, re-anchors in
the same way. So the robot never jumps when the hand comes back somewhere else.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from .detector import HandLandmarks, LandmarkDetector
from .errors import HandTrackerError
from .mapping import TwistMapping
from .one_euro import RANGES as ONE_EURO_RANGES
from .one_euro import OneEuroFilter
from .palm import PalmModel, PalmPose
from .ranges import INT64_MAX, POSITIVE, Bounds, check_ranges

__all__ = [
    "Clutch",
    "HandObservation",
    "HandTracker",
    "Smoothing",
    "bgr_to_rgb",
    "validate_frame",
]

_NAN3 = np.full(3, np.nan)
_NAN4 = np.full(4, np.nan)


@dataclass(frozen=True)
class Smoothing:
    """One Euro parameters shared by position, orientation and aperture (see `one_euro`)."""

    min_cutoff: float = 1.5
    beta: float = 0.5
    d_cutoff: float = 1.0

    RANGES: ClassVar[Mapping[str, Bounds]] = ONE_EURO_RANGES

    def __post_init__(self) -> None:
        self.make()  # the filter checks its parameters

    def make(self) -> OneEuroFilter:
        return OneEuroFilter(self.min_cutoff, self.beta, self.d_cutoff)


@dataclass(frozen=True)
class Clutch:
    """When the twist follows the hand (see the module docstring).

    max_frame_gap_s: a longer gap between frames re-anchors the clutch (s).
    max_hand_speed: a raw palm speed above this (m/s) is taken as a detection glitch and
    re-anchors instead of commanding a jump.
    engage_frames: consecutive frames with a hand before the clutch engages.
    """

    max_frame_gap_s: float = 0.5
    max_hand_speed: float = 3.0
    engage_frames: int = 5

    RANGES: ClassVar[Mapping[str, Bounds]] = {
        "max_frame_gap_s": POSITIVE,
        "max_hand_speed": POSITIVE,
        "engage_frames": (1, INT64_MAX),
    }

    def __post_init__(self) -> None:
        check_ranges(self, self.RANGES)


@dataclass(frozen=True)
class HandObservation:
    """The tracker's result for one frame.

    stamp_s: the frame's time (s). detected: a hand was found. engaged: the clutch is engaged
    (the hand has been tracked for `engage_frames` frames and anchored), so the twist follows it.
    anchored: this frame (re)set the clutch anchor, so its command is zero. position (m) and
    orientation (quaternion x, y, z, w):
    the smoothed palm pose in the camera optical frame, NaN when no hand is detected. aperture:
    0 closed .. 1 open (NaN when not detected). twist (6,): [vx, vy, vz (m/s), wx, wy, wz (rad/s)]
    in the robot frame, zero unless tracking. gripper_velocity (m/s, positive opens).
    landmarks: the detector's output, or None.
    """

    stamp_s: float
    detected: bool
    engaged: bool
    anchored: bool
    position: npt.NDArray[np.float64] = field(default_factory=lambda: _NAN3.copy())
    orientation: npt.NDArray[np.float64] = field(default_factory=lambda: _NAN4.copy())
    aperture: float = math.nan
    twist: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))
    gripper_velocity: float = 0.0
    landmarks: HandLandmarks | None = None


def validate_frame(frame: object) -> npt.NDArray[np.uint8]:
    """`frame` as a (H, W, 3) uint8 BGR array, or HandTrackerError naming what is wrong."""
    if not isinstance(frame, np.ndarray):
        raise HandTrackerError(f"frame must be a numpy array, got {type(frame).__name__}")
    if frame.dtype != np.uint8:
        raise HandTrackerError(f"frame dtype must be uint8, got {frame.dtype}")
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise HandTrackerError(f"frame must be (height, width, 3) BGR, got shape {frame.shape}")
    if frame.shape[0] < 2 or frame.shape[1] < 2:
        raise HandTrackerError(f"frame is empty or too small: shape {frame.shape}")
    return frame


def bgr_to_rgb(frame_bgr: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
    """A contiguous RGB copy of a (H, W, 3) uint8 BGR frame, by OpenCV: the numpy copy of the
    reversed channel view takes ten times as long or more (docs/hand_tracker.md, "Frame rate")."""
    import cv2

    return cv2.cvtColor(np.ascontiguousarray(frame_bgr), cv2.COLOR_BGR2RGB)


class HandTracker:
    """Turns a stream of frames into `HandObservation`s (pose, aperture, twist, gripper command).

    detector: a `LandmarkDetector` (MediaPipe in tracking mode for live use; anything scripted in
    tests). palm: the `PalmModel`. mapping: the `TwistMapping`. smoothing: One Euro parameters.
    clutch: when the twist follows the hand (`Clutch`).
    """

    def __init__(
        self,
        detector: LandmarkDetector,
        palm: PalmModel | None = None,
        mapping: TwistMapping | None = None,
        smoothing: Smoothing | None = None,
        clutch: Clutch | None = None,
    ) -> None:
        if not isinstance(detector, LandmarkDetector):
            raise HandTrackerError(f"detector needs a detect(frame_rgb) method, got {detector!r}")
        self.detector = detector
        self.palm = palm if palm is not None else PalmModel()
        self.mapping = mapping if mapping is not None else TwistMapping()
        self.smoothing = smoothing if smoothing is not None else Smoothing()
        self.clutch = clutch if clutch is not None else Clutch()
        self._last_stamp: float | None = None
        self.reset()

    @property
    def engaged(self) -> bool:
        """Whether the clutch is engaged (a hand is tracked and anchored)."""
        return self._prev is not None

    def reset(self) -> None:
        """Release the clutch: the next hand re-anchors. Stamps may then start over."""
        self._filters = [self.smoothing.make() for _ in range(3)]
        self._prev: tuple[float, npt.NDArray[np.float64], Rotation, float] | None = None
        self._prev_raw: npt.NDArray[np.float64] | None = None
        self._seen = 0
        self._last_stamp = None

    def process(
        self,
        frame_bgr: npt.NDArray[np.uint8],
        stamp_s: float,
        depth_m: npt.NDArray[np.floating] | None = None,
    ) -> HandObservation:
        """Track the hand in `frame_bgr` (H, W, 3) uint8 taken at `stamp_s` (s).

        `depth_m`: optional depth image (m) aligned with the frame. Bad input raises
        HandTrackerError and leaves the tracker's state unchanged.
        """
        frame = validate_frame(frame_bgr)
        self._check_stamp(stamp_s)
        hand = self.detector.detect(bgr_to_rgb(frame))
        return self.process_landmarks(hand, (frame.shape[1], frame.shape[0]), stamp_s, depth_m)

    def process_landmarks(
        self,
        hand: HandLandmarks | None,
        image_size: tuple[int, int],
        stamp_s: float,
        depth_m: npt.NDArray[np.floating] | None = None,
    ) -> HandObservation:
        """Same as `process` from already detected landmarks (None: no hand in the frame)."""
        self._check_stamp(stamp_s)
        pose: PalmPose | None = None
        self.palm.check_inputs(None if hand is None else hand.points, image_size, depth_m)
        if hand is not None:
            try:
                pose = self.palm.estimate(hand.points, image_size, depth_m)
            except HandTrackerError:
                pose = None  # a degenerate palm from the detector is no hand, not bad input
        t = float(stamp_s)
        last = self._last_stamp
        if pose is None:
            self.reset()
            self._last_stamp = t
            return HandObservation(
                stamp_s=t, detected=False, engaged=False, anchored=False, landmarks=hand
            )
        if self._interrupted(pose, t, last):
            self.reset()  # the warm-up starts over, as for a hand that was lost
        self._seen += 1
        self._last_stamp = t
        self._prev_raw = pose.position.copy()
        if self._seen < self.clutch.engage_frames:
            return HandObservation(
                stamp_s=t,
                detected=True,
                engaged=False,
                anchored=False,
                position=pose.position,
                orientation=pose.orientation,
                aperture=pose.aperture,
                landmarks=hand,
            )
        anchored = self._prev is None
        p = self._filters[0](pose.position, t)
        q = self._filters[1](self._continuous(pose.orientation), t)
        a = float(self._filters[2](np.array([pose.aperture]), t)[0])
        R = Rotation.from_quat(q / np.linalg.norm(q))
        twist, g = np.zeros(6), 0.0
        if not anchored and self._prev is not None:
            t0, p0, R0, a0 = self._prev
            dt = t - t0
            v_cam = (p - p0) / dt
            w_cam = (R * R0.inv()).as_rotvec() / dt
            twist = self.mapping.twist(v_cam, w_cam)
            g = self.mapping.gripper_velocity((a - a0) / dt)
        self._prev = (t, p, R, a)
        return HandObservation(
            stamp_s=t,
            detected=True,
            engaged=True,
            anchored=anchored,
            position=p,
            orientation=R.as_quat(),
            aperture=float(np.clip(a, 0.0, 1.0)),
            twist=twist,
            gripper_velocity=g,
            landmarks=hand,
        )

    def _check_stamp(self, stamp_s: float) -> None:
        if not isinstance(stamp_s, int | float) or not math.isfinite(stamp_s):
            raise HandTrackerError(f"stamp must be a finite time in seconds, got {stamp_s!r}")
        if self._last_stamp is not None and stamp_s <= self._last_stamp:
            raise HandTrackerError(
                f"stamp {stamp_s!r} s does not follow the previous frame's {self._last_stamp!r} s"
            )

    def _interrupted(self, pose: PalmPose, t: float, last: float | None) -> bool:
        """Whether tracking broke off before this frame: a long gap or an implausible jump."""
        if self._prev_raw is None or last is None:
            return False
        dt = t - last
        if dt > self.clutch.max_frame_gap_s:
            return True
        return bool(
            np.linalg.norm(pose.position - self._prev_raw) / dt > self.clutch.max_hand_speed
        )

    def _continuous(self, q: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """q or -q (the same rotation), whichever is nearer the last smoothed quaternion."""
        previous = self._filters[1].value
        if previous is not None and float(np.dot(previous, q)) < 0.0:
            return -q
        return q
