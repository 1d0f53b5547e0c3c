"""hand_tracker: MediaPipe hand tracking as the operator's input device (twist and gripper).

The core imports without ROS (and without MediaPipe until a `MediaPipeHandDetector` is made);
only `hand_tracker_node` and `messages` import rclpy and the message packages. The node's
parameters and the configs they make: `hand_tracker.parameters`.
"""

from .detector import DetectorConfig, HandLandmarks, LandmarkDetector, MediaPipeHandDetector
from .errors import HandTrackerError
from .mapping import TwistMapping
from .one_euro import OneEuroFilter
from .palm import PalmModel, PalmPose
from .session import TrackerSessionConfig
from .source import InputConfig
from .tracker import Clutch, HandObservation, HandTracker, Smoothing

__all__ = [
    "Clutch",
    "DetectorConfig",
    "HandLandmarks",
    "HandObservation",
    "HandTracker",
    "HandTrackerError",
    "InputConfig",
    "LandmarkDetector",
    "MediaPipeHandDetector",
    "OneEuroFilter",
    "PalmModel",
    "PalmPose",
    "TrackerSessionConfig",
    "Smoothing",
    "TwistMapping",
]
