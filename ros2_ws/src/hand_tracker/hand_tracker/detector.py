"""Hand landmark detectors: the protocol the tracker needs, and MediaPipe's Hands behind it."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from .errors import HandTrackerError
from .ranges import Bounds, check_ranges

__all__ = ["DetectorConfig", "HandLandmarks", "LandmarkDetector", "MediaPipeHandDetector"]


@dataclass(frozen=True)
class HandLandmarks:
    """One detected hand: 21 landmarks (21, 3) in MediaPipe's normalised image coordinates
    (x / width, y / height, z relative to the wrist on the scale of x), the handedness label
    ("Left" or "Right", as MediaPipe names it for a mirrored image) and its score in [0, 1]."""

    points: npt.NDArray[np.float64]
    handedness: str = ""
    score: float = 1.0


@runtime_checkable
class LandmarkDetector(Protocol):
    """Anything that finds one hand in an RGB image (H, W, 3) uint8, or returns None."""

    def detect(self, frame_rgb: npt.NDArray[np.uint8]) -> HandLandmarks | None: ...


@dataclass(frozen=True)
class DetectorConfig:
    """MediaPipe Hands' settings (docs/hand_tracker.md, "Frame rate", for the numbers).

    model_complexity: 0 (lite) or 1 (full) palm and landmark models; the lite ones take about
    0.55 of the full ones' time per frame, but on a still hand their angular velocity jitters
    1.6 to 3 times as much. min_detection_confidence: palm detection threshold.
    min_tracking_confidence: landmark tracking threshold; below it the palm detector runs again.
    detection_width: a wider frame is scaled down to this width (pixels, aspect ratio kept)
    before MediaPipe sees it; the landmarks are normalised, so nothing downstream changes. 0
    never scales: with the full models scaling saves nothing measurable, with the lite ones a
    1280x720 frame at 640 takes 0.7 of the CPU time.
    """

    model_complexity: int = 1
    min_detection_confidence: float = 0.5
    min_tracking_confidence: float = 0.5
    detection_width: int = 0

    RANGES: ClassVar[Mapping[str, Bounds]] = {
        "model_complexity": (0, 1),
        "min_detection_confidence": (0.0, 1.0),
        "min_tracking_confidence": (0.0, 1.0),
        "detection_width": (0, 7680),
    }

    def __post_init__(self) -> None:
        check_ranges(self, self.RANGES)


class MediaPipeHandDetector:
    """MediaPipe 0.10.21 `solutions.hands.Hands`, one hand, in tracking (video) mode by default.

    static_image_mode: False for streams (the palm detector runs only when tracking is lost);
        True for unrelated photographs. config: the model and thresholds (`DetectorConfig`).
    """

    def __init__(
        self, static_image_mode: bool = False, config: DetectorConfig | None = None
    ) -> None:
        config = config if config is not None else DetectorConfig()
        try:
            import mediapipe as mp
        except ImportError as err:
            raise HandTrackerError(
                "MediaPipe is not importable; install mediapipe==0.10.21 (see "
                f"requirements-mediapipe.txt): {err}"
            ) from err
        import cv2

        self._cv2 = cv2
        self.config = config
        self._hands: Any = mp.solutions.hands.Hands(
            static_image_mode=static_image_mode,
            max_num_hands=1,
            model_complexity=config.model_complexity,
            min_detection_confidence=config.min_detection_confidence,
            min_tracking_confidence=config.min_tracking_confidence,
        )

    def detect(self, frame_rgb: npt.NDArray[np.uint8]) -> HandLandmarks | None:
        """The most confident hand in `frame_rgb`, or None."""
        result = self._hands.process(self.scaled(frame_rgb))
        if not result.multi_hand_landmarks:
            return None
        points = np.array(
            [(p.x, p.y, p.z) for p in result.multi_hand_landmarks[0].landmark], dtype=np.float64
        )
        label, score = "", 1.0
        if result.multi_handedness:
            category = result.multi_handedness[0].classification[0]
            label, score = str(category.label), float(category.score)
        return HandLandmarks(points=points, handedness=label, score=score)

    def scaled(self, frame: npt.NDArray[np.uint8]) -> npt.NDArray[np.uint8]:
        """`frame` as MediaPipe gets it: no wider than `config.detection_width` (area-averaged)."""
        width = self.config.detection_width
        if not width or frame.shape[1] <= width:
            return frame
        height = max(1, round(frame.shape[0] * width / frame.shape[1]))
        return self._cv2.resize(frame, (width, height), interpolation=self._cv2.INTER_AREA)

    def close(self) -> None:
        """Release MediaPipe's graph."""
        self._hands.close()

    def __enter__(self) -> MediaPipeHandDetector:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
