"""The video of a live run's episodes from sim_robot's scene camera (OpenCV's VideoWriter).

:class:`EpisodeVideo` takes the camera's RGB frames as they come (:meth:`add`: rendered from the
bag after the run by :mod:`we_bringup.episode_render`, or live from sim_robot's camera with
``we_pipeline --live-camera``) and keeps an episode's frames until it has ended
(:meth:`end_episode`): only then is its outcome known, and every frame of the episode is written
with the episode index, the filter mode and the outcome overlaid (the frames between an episode's
end and the next one's start are left out). The file is an MPEG-4 Part 2 ``.mp4`` (fourcc
``mp4v``: the encoder this opencv-python-headless build has; ``avc1``/H.264 is not in it), at the
given rate, frames scaled up to at least :data:`MIN_SIZE`. :func:`read_video` decodes a written
file (the tests check it), :func:`read_frames` returns its frames.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from we_bringup.errors import BringupError

__all__ = [
    "FOURCC",
    "MIN_SIZE",
    "EpisodeVideo",
    "VideoInfo",
    "overlay",
    "read_frames",
    "read_video",
]

Frame = npt.NDArray[np.uint8]
FOURCC = "mp4v"
MIN_SIZE = (320, 240)  # width, height


@dataclass(frozen=True, slots=True)
class VideoInfo:
    """A decoded video: frame count, size (width, height) and rate (fps)."""

    frames: int
    size: tuple[int, int]
    fps: float


def overlay(frame_bgr: Frame, lines: list[str]) -> Frame:
    """``frame_bgr`` with ``lines`` of text in its top left corner (white on a dark band)."""
    import cv2

    out = frame_bgr.copy()
    scale = max(0.4, out.shape[1] / 800.0)
    height = int(22 * scale / 0.5)
    cv2.rectangle(out, (0, 0), (out.shape[1], height * len(lines) + 6), (0, 0, 0), -1)
    for k, line in enumerate(lines):
        y = height * (k + 1)
        cv2.putText(
            out, line, (6, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), 1, cv2.LINE_AA
        )
    return out


class EpisodeVideo:
    """Writes the episodes' frames to ``path`` at ``fps`` (see the module docstring)."""

    def __init__(self, path: Path, fps: float, mode: str) -> None:
        if not fps > 0:
            raise BringupError(f"video rate {fps!r} fps must be positive")
        self.path = Path(path)
        self.fps = float(fps)
        self.mode = mode
        self.frames_written = 0
        self.episodes_written = 0
        self._pending: list[Frame] = []
        self._writer = None
        self._size: tuple[int, int] | None = None

    def add(self, rgb: Frame) -> None:
        """One camera frame (H, W, 3) RGB of the episode running."""
        frame = np.asarray(rgb, dtype=np.uint8)
        if frame.ndim != 3 or frame.shape[2] != 3:
            raise BringupError(f"a camera frame must be (H, W, 3) RGB, got shape {frame.shape}")
        self._pending.append(frame)

    def discard(self) -> None:
        """Drop the frames kept since the last episode ended (between episodes)."""
        self._pending = []

    def end_episode(self, index: int, outcome: str, duration_s: float) -> int:
        """Write the kept frames with ``index`` (from 0), the mode and ``outcome`` overlaid; the
        number of frames written."""
        frames, self._pending = self._pending, []
        label = [f"episode {index + 1}  mode {self.mode}", f"{outcome} ({duration_s:.1f} s)"]
        for frame in frames:
            bgr = np.ascontiguousarray(frame[:, :, ::-1])
            bgr = self._scaled(bgr)
            self._open(bgr)
            self._writer.write(overlay(bgr, label))
        self.frames_written += len(frames)
        self.episodes_written += 1
        return len(frames)

    def _scaled(self, bgr: Frame) -> Frame:
        import cv2

        if self._size is not None:
            if (bgr.shape[1], bgr.shape[0]) != self._size:
                bgr = cv2.resize(bgr, self._size, interpolation=cv2.INTER_LINEAR)
            return bgr
        height, width = bgr.shape[:2]
        factor = max(1.0, MIN_SIZE[0] / width, MIN_SIZE[1] / height)
        if factor > 1.0:
            size = (int(round(width * factor)) // 2 * 2, int(round(height * factor)) // 2 * 2)
            bgr = cv2.resize(bgr, size, interpolation=cv2.INTER_LINEAR)
        return bgr

    def _open(self, bgr: Frame) -> None:
        import cv2

        if self._writer is not None:
            return
        self._size = (bgr.shape[1], bgr.shape[0])
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fourcc = cv2.VideoWriter_fourcc(*FOURCC)
        writer = cv2.VideoWriter(str(self.path), fourcc, self.fps, self._size)
        if not writer.isOpened():
            raise BringupError(f"OpenCV cannot write the video {str(self.path)!r} ({FOURCC} .mp4)")
        self._writer = writer

    def close(self) -> None:
        """Finish the file (frames of an episode that did not end are not written)."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None


def _capture(path: Path):
    import cv2

    capture = cv2.VideoCapture(str(path))
    if not capture.isOpened():
        capture.release()
        raise BringupError(f"OpenCV cannot open the video {str(path)!r}")
    return capture


def _decoded(capture) -> Iterator[Frame]:
    try:
        while True:
            ok, frame = capture.read()
            if not ok:
                return
            yield frame
    finally:
        capture.release()


def read_frames(path: Path) -> list[Frame]:
    """Every decodable frame (BGR) of the video at ``path``; :class:`BringupError` if OpenCV
    cannot open it."""
    return list(_decoded(_capture(path)))


def read_video(path: Path) -> VideoInfo:
    """Decode every frame of the video at ``path``; :class:`BringupError` if it cannot."""
    import cv2

    capture = _capture(path)
    fps = float(capture.get(cv2.CAP_PROP_FPS))
    count, size = 0, (0, 0)
    for frame in _decoded(capture):
        count, size = count + 1, (frame.shape[1], frame.shape[0])
    if count == 0:
        raise BringupError(f"the video {str(path)!r} has no decodable frame")
    return VideoInfo(count, size, fps)
