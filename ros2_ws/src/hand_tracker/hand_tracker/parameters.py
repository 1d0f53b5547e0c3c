"""The ``hand_tracker`` node's parameters (ROS-free): one specification each, and their settings.

Every parameter sets one field of one frozen library config (:data:`VALIDATED_BY`), the field
of the same name or, for a parameter renamed to the naming rule of docs/conventions.md, the field
its :data:`FIELD_OF` names: its default is that field's default and its range the config's
``RANGES`` entry (``hand_tracker.ranges``), so the node, the library and the docs cannot drift
apart. A renamed parameter's old name is refused at start-up naming the new one.
:func:`settings_from_parameters` checks values as rclpy does (exact type, range) and builds the
configs, which check the rest: the axis map, non-empty frame ids, a closed aperture
ratio below the open one. Every parameter is read once at start-up (read-only).

``source`` is dynamically typed in the node (:data:`DYNAMICALLY_TYPED`): ``-p source:=0``
arrives as an integer, which means that camera device.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, get_type_hints

from we_common.parameters import ParameterSpec, check_parameters

from .detector import DetectorConfig, LandmarkDetector, MediaPipeHandDetector
from .errors import HandTrackerError
from .mapping import TwistMapping
from .palm import PalmModel
from .session import TrackerSessionConfig
from .source import InputConfig
from .tracker import Clutch, HandTracker, Smoothing

__all__ = [
    "DYNAMICALLY_TYPED",
    "FIELD_OF",
    "PARAMETERS",
    "VALIDATED_BY",
    "HandTrackerSettings",
    "settings_from_parameters",
]

_KIND_OF_TYPE = {bool: "bool", int: "integer", float: "double", str: "string"}


@dataclass(frozen=True)
class _Field:
    config: type
    name: str
    description: str
    field: str = ""
    """The config's field, when the parameter was renamed from it (its former name)."""

    @property
    def attribute(self) -> str:
        return self.field or self.name

    @property
    def spec(self) -> ParameterSpec:
        default = getattr(self.config(), self.attribute)
        return ParameterSpec(
            self.name,
            _KIND_OF_TYPE[type(default)],
            default,
            self.description,
            bounds=self.config.RANGES.get(self.attribute),  # type: ignore[attr-defined]
            read_only=True,
            former_names=(self.field,) if self.field else (),
        )


_FIELDS = (
    _Field(InputConfig, "source", "OpenCV input: a camera device index (`0`, an integer or a "
           "string), a video file or a folder of images (jpg, jpeg, png, bmp, in name order); "
           "`''` subscribes to the camera image topic."),
    _Field(InputConfig, "source_rate_hz", "Rate (Hz) at which the OpenCV source is read.",
           "source_fps"),
    _Field(InputConfig, "source_loop", "Restart a video file or image folder at its end "
           "(otherwise tracking ends there, with one zero twist if a hand was tracked, and the "
           "node stops reading)."),
    _Field(InputConfig, "use_depth", "Subscribe to the aligned depth image too and take the palm "
           "depth from it (image-topic input only)."),
    _Field(TrackerSessionConfig, "robot_frame", "Frame id of `human_twist` (non-empty)."),
    _Field(TrackerSessionConfig, "camera_frame", "Frame id of `hand_pose` for OpenCV sources "
           "and images with an empty frame id (non-empty)."),
    _Field(TrackerSessionConfig, "publish_image", "Publish the annotated `hand_image`."),
    _Field(TrackerSessionConfig, "depth_scale", "Metres per unit of a 16UC1 depth image (0.001: "
           "millimetres)."),
    _Field(TrackerSessionConfig, "depth_max_age_s", "A depth image is used for a colour frame "
           "only if their stamps differ by at most this (s)."),
    _Field(DetectorConfig, "model_complexity", "MediaPipe palm and landmark models: 1 full, "
           "0 lite (about 0.55 of the time per frame, 1.6 to 3 times the angular jitter)."),
    _Field(DetectorConfig, "min_detection_confidence", "MediaPipe palm detection threshold."),
    _Field(DetectorConfig, "min_tracking_confidence", "MediaPipe tracking threshold (below it "
           "the palm detector runs again)."),
    _Field(DetectorConfig, "detection_width", "A wider frame is scaled down to this width "
           "(pixels, aspect ratio kept) before MediaPipe; 0 never scales (it pays with the lite "
           "model on frames wider than 640)."),
    _Field(PalmModel, "horizontal_fov_deg", "Camera horizontal field of view (deg), for the "
           "focal length."),
    _Field(PalmModel, "palm_size_m", "The operator's palm size (m), mean of the three "
           "knuckle/wrist distances; scales the depth without a depth image."),
    _Field(PalmModel, "aperture_closed_ratio", "Fingertip-to-palm ratio that reads as "
           "aperture 0."),
    _Field(PalmModel, "aperture_open_ratio", "Ratio that reads as aperture 1 (must exceed the "
           "closed ratio)."),
    _Field(Smoothing, "min_cutoff_hz", "One Euro cutoff (Hz) of a still hand; lower: less jitter, "
           "more lag.", "min_cutoff"),
    _Field(Smoothing, "beta", "One Euro speed coefficient (Hz per unit/s); higher: less lag "
           "when moving fast."),
    _Field(Smoothing, "d_cutoff_hz", "One Euro cutoff (Hz) of the derivative estimate.",
           "d_cutoff"),
    _Field(TwistMapping, "axis_map", "Robot x, y, z as signed camera optical axes, a signed "
           "permutation of x, y, z such as `-z,x,-y`."),
    _Field(TwistMapping, "linear_gain", "Robot m/s per hand m/s."),
    _Field(TwistMapping, "angular_gain", "Robot rad/s per hand rad/s."),
    _Field(TwistMapping, "gripper_gain", "Gripper opening (m) per unit of aperture."),
    _Field(TwistMapping, "dead_band_linear", "Soft dead band of each linear component (m/s)."),
    _Field(TwistMapping, "dead_band_angular", "Soft dead band of each angular component "
           "(rad/s)."),
    _Field(TwistMapping, "dead_band_gripper", "Soft dead band of the gripper velocity (m/s)."),
    _Field(TwistMapping, "max_linear", "Limit on the norm of the linear velocity (m/s).",
           "max_linear_speed"),
    _Field(TwistMapping, "max_angular", "Limit on the norm of the angular velocity "
           "(rad/s).", "max_angular_speed"),
    _Field(TwistMapping, "max_gripper", "Limit on the gripper velocity (m/s).",
           "max_gripper_speed"),
    _Field(Clutch, "max_frame_gap_s", "A longer gap between frames re-anchors the clutch (s)."),
    _Field(Clutch, "max_hand_linear", "A faster raw palm motion (m/s) is a detection glitch: "
           "re-anchor instead of commanding it.", "max_hand_speed"),
    _Field(Clutch, "engage_frames", "Consecutive frames with a hand before the clutch engages."),
)  # fmt: skip

PARAMETERS: tuple[ParameterSpec, ...] = tuple(field.spec for field in _FIELDS)
"""Every parameter of the node, in the order of the docs."""

VALIDATED_BY: Mapping[str, type] = MappingProxyType({f.name: f.config for f in _FIELDS})
"""Parameter name to the library config whose field it sets."""

FIELD_OF: Mapping[str, str] = MappingProxyType({f.name: f.attribute for f in _FIELDS})
"""Parameter name to the name of the config field it sets."""

DYNAMICALLY_TYPED = frozenset({"source"})
"""Parameters the node declares with dynamic typing (a string or an integer)."""


@dataclass(frozen=True)
class HandTrackerSettings:
    """The node's validated settings, one frozen config per part."""

    input: InputConfig
    session: TrackerSessionConfig
    detector: DetectorConfig
    palm: PalmModel
    smoothing: Smoothing
    mapping: TwistMapping
    clutch: Clutch

    def tracker(self, detector: LandmarkDetector | None = None) -> HandTracker:
        """The `HandTracker` of these settings; without `detector`, MediaPipe in tracking mode."""
        if detector is None:
            detector = MediaPipeHandDetector(static_image_mode=False, config=self.detector)
        return HandTracker(detector, self.palm, self.mapping, self.smoothing, self.clutch)


def settings_from_parameters(values: Mapping[str, Any]) -> HandTrackerSettings:
    """The settings of parameter values by name; a missing name takes its default.

    HandTrackerError names an unknown parameter, a value of the wrong type or out of its range,
    or one a config refuses. An integer for a dynamically typed parameter is its decimal text.
    """
    given = dict(values)
    for name in DYNAMICALLY_TYPED & given.keys():
        if type(given[name]) is int:
            given[name] = str(given[name])
    checked = check_parameters(PARAMETERS, given, HandTrackerError)

    def build(config: type) -> Any:
        return config(**{f.attribute: checked[f.name] for f in _FIELDS if f.config is config})

    # Each part of the settings is the config its annotation names, from the parameters of it.
    parts = get_type_hints(HandTrackerSettings)
    return HandTrackerSettings(**{part: build(config) for part, config in parts.items()})
