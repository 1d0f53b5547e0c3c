"""hand_tracker: MediaPipe hand tracking as the operator's input device (twist and gripper).

The core imports without ROS (and without MediaPipe until a `MediaPipeHandDetector` is made);
only `hand_tracker_node` imports rclpy. See docs/hand_tracker.md.
"""

from .detector import HandLandmarks, LandmarkDetector, MediaPipeHandDetector
from .errors import HandTrackerError
from .mapping import TwistMapping
from .one_euro import OneEuroFilter
from .palm import PalmModel, PalmPose
from .tracker import HandObservation, HandTracker, Smoothing

__all__ = [
    "HandLandmarks",
    "HandObservation",
    "HandTracker",
    "HandTrackerError",
    "LandmarkDetector",
    "MediaPipeHandDetector",
    "OneEuroFilter",
    "PalmModel",
    "PalmPose",
    "Smoothing",
    "TwistMapping",
]
