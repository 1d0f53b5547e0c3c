"""A short video of a moving hand for the live pipeline's hand tracker (OpenCV, MJPG ``.avi``).

:func:`make_hand_video` cuts the first hand MediaPipe finds in the photographs of a folder
(``../shared/data/hands/four`` beside the repository by default), pastes it on a grey canvas and
moves it: a horizontal slide and a scale change (the hand coming closer and going back), one
period over the whole video so that a looping playback has no jump. Through the hand tracker's
default axis map (``-z,x,-y``) the slide drives the arm along y and the scale along x, at up to
about 0.15 m/s. It then runs MediaPipe in tracking mode over the frames, as the node will, and
reports the share of frames with a hand (:attr:`HandVideo.tracked_fraction`).

Without photographs (or when MediaPipe finds no hand in them) it writes frames without a hand,
and says so on stderr: the tracker then tracks no hand and publishes no twist (only
``hand_tracked`` false), so the arm does not move.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from we_bringup.errors import BringupError

__all__ = [
    "DEFAULT_FPS",
    "DEFAULT_SECONDS",
    "DEFAULT_SIZE",
    "HandVideo",
    "default_hands_dir",
    "find_hand_patch",
    "hand_frames",
    "make_hand_video",
    "repository_root",
    "synthetic_frames",
    "tracked_fraction",
    "write_video",
]

Frame = npt.NDArray[np.uint8]

DEFAULT_FPS = 30.0
DEFAULT_SECONDS = 4.0
DEFAULT_SIZE = (640, 480)  # width, height
PATCH_PX = 240  # the hand's square close-up: its palm then spans about 60 px (0.7 m away)
SLIDE_PX = 80.0  # half-width of the horizontal slide
SCALE_SWING = 0.12  # relative change of the hand's apparent size
BACKGROUND = 127
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png")


@dataclass(frozen=True, slots=True)
class HandVideo:
    """A written video: ``photograph`` is the hand's source (None: synthetic frames without a
    hand), ``tracked_fraction`` the share of frames in which MediaPipe tracked a hand (None: not
    checked)."""

    path: Path
    frames: int
    fps: float
    size: tuple[int, int]
    photograph: Path | None
    tracked_fraction: float | None

    @property
    def has_hand(self) -> bool:
        """Whether the video shows a hand (made from a photograph)."""
        return self.photograph is not None


def repository_root(start: Path | None = None) -> Path | None:
    """The folder holding ``ros2_ws`` above ``start`` (default: this file), or None."""
    here = (start or Path(__file__)).resolve()
    for parent in (here, *here.parents):
        if (parent / "ros2_ws" / "src").is_dir():
            return parent
    return None


def default_hands_dir(start: Path | None = None) -> Path | None:
    """``../shared/data/hands/four`` beside the repository root, when it exists."""
    root = repository_root(start)
    if root is None:
        return None
    folder = root.parent / "shared" / "data" / "hands" / "four"
    return folder if folder.is_dir() else None


def _photographs(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)


def find_hand_patch(folder: Path) -> tuple[Frame, Path] | None:
    """A ``PATCH_PX`` square close-up (BGR) of the first photograph of ``folder`` in which
    MediaPipe finds a hand, with that photograph; None when no photograph shows one."""
    import cv2
    from hand_tracker.detector import MediaPipeHandDetector

    with MediaPipeHandDetector(static_image_mode=True) as detector:
        for path in _photographs(folder):
            image = cv2.imread(str(path), cv2.IMREAD_COLOR)
            if image is None:
                continue
            hand = detector.detect(np.ascontiguousarray(image[:, :, ::-1]))
            if hand is None:
                continue
            height, width = image.shape[:2]
            xy = hand.points[:, :2] * [width, height]
            centre, half = (xy.min(0) + xy.max(0)) / 2, (xy.max(0) - xy.min(0)).max()
            x0, y0 = np.maximum(centre - half, 0).astype(int)
            x1, y1 = np.minimum(centre + half, [width, height]).astype(int)
            crop = image[y0:y1, x0:x1]
            patch = cv2.resize(crop, (PATCH_PX, PATCH_PX), interpolation=cv2.INTER_CUBIC)
            return patch, path
    return None


def hand_frames(patch: Frame, count: int, size: tuple[int, int] = DEFAULT_SIZE) -> Iterator[Frame]:
    """``count`` frames of ``patch`` sliding and scaling over one period (seamless when looped)."""
    import cv2

    width, height = size
    canvas = np.full((height, width, 3), BACKGROUND, np.uint8)
    ph, pw = patch.shape[:2]
    if ph > height or pw > width:
        raise BringupError(f"hand patch {pw}x{ph} does not fit in a {width}x{height} frame")
    y0, x0 = (height - ph) // 2, (width - pw) // 2
    canvas[y0 : y0 + ph, x0 : x0 + pw] = patch
    for k in range(count):
        phase = 2.0 * math.pi * k / count
        matrix = cv2.getRotationMatrix2D(
            (width / 2, height / 2), 0.0, 1.0 + SCALE_SWING * math.cos(phase)
        )
        matrix[0, 2] += SLIDE_PX * math.sin(phase)
        yield cv2.warpAffine(
            canvas, matrix, (width, height), borderValue=(BACKGROUND, BACKGROUND, BACKGROUND)
        )


def synthetic_frames(count: int, size: tuple[int, int] = DEFAULT_SIZE) -> Iterator[Frame]:
    """``count`` frames without a hand: a slowly changing colour, so the video is not still."""
    width, height = size
    for k in range(count):
        yield np.full((height, width, 3), (40 + k % 100, 90, 140), dtype=np.uint8)


def write_video(path: Path, frames: Sequence[Frame], fps: float) -> None:
    """``frames`` (BGR) as an MJPG ``.avi`` at ``fps``."""
    import cv2

    if not frames:
        raise BringupError(f"no frames to write to {str(path)!r}")
    height, width = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (width, height))
    if not writer.isOpened():
        raise BringupError(f"OpenCV cannot write the video {str(path)!r} (MJPG .avi)")
    try:
        for frame in frames:
            writer.write(frame)
    finally:
        writer.release()


def tracked_fraction(path: Path) -> float:
    """The share of the video's frames in which MediaPipe (tracking mode, as the node runs it)
    finds a hand."""
    import cv2
    from hand_tracker.detector import MediaPipeHandDetector

    capture = cv2.VideoCapture(str(path))
    if not capture.isOpened():
        raise BringupError(f"OpenCV cannot read the video {str(path)!r}")
    seen = found = 0
    try:
        with MediaPipeHandDetector(static_image_mode=False) as detector:
            while True:
                ok, frame = capture.read()
                if not ok:
                    break
                seen += 1
                if detector.detect(np.ascontiguousarray(frame[:, :, ::-1])) is not None:
                    found += 1
    finally:
        capture.release()
    if seen == 0:
        raise BringupError(f"the video {str(path)!r} has no readable frame")
    return found / seen


def make_hand_video(
    path: Path,
    hands: Path | None = None,
    *,
    seconds: float = DEFAULT_SECONDS,
    fps: float = DEFAULT_FPS,
    size: tuple[int, int] = DEFAULT_SIZE,
    check: bool = True,
) -> HandVideo:
    """Write the hand video to ``path`` (see the module docstring) and describe it.

    ``hands`` is the folder of photographs (default :func:`default_hands_dir`). ``check`` runs
    MediaPipe over the written frames to measure :attr:`HandVideo.tracked_fraction`.
    """
    if not (seconds > 0 and fps > 0):
        raise BringupError(f"video length {seconds!r} s at {fps!r} fps: both must be positive")
    count = max(2, round(seconds * fps))
    folder = hands if hands is not None else default_hands_dir()
    found = None
    if folder is None:
        reason = "no hand photographs beside the repository (../shared/data/hands/four)"
    elif not folder.is_dir():
        reason = f"the hand photographs folder {str(folder)!r} does not exist"
    else:
        found = find_hand_patch(folder)
        reason = f"MediaPipe finds no hand in the photographs of {str(folder)!r}"
    if found is None:
        print(
            f"warning: {reason}; the video has no hand, so the hand tracker will track no hand "
            "and send no twist (pass --hands DIR or --video PATH for a real hand)",
            file=sys.stderr,
        )
        frames = list(synthetic_frames(count, size))
        photograph = None
    else:
        patch, photograph = found
        frames = list(hand_frames(patch, count, size))
    path.parent.mkdir(parents=True, exist_ok=True)
    write_video(path, frames, fps)
    fraction = tracked_fraction(path) if check else None
    return HandVideo(path, count, fps, size, photograph, fraction)
