"""The annotated debug image: the hand's landmarks and skeleton, and the clutch state."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .tracker import HandObservation

__all__ = ["HAND_CONNECTIONS", "annotate"]

# MediaPipe's hand skeleton (landmark index pairs): thumb, fingers, and the palm.
HAND_CONNECTIONS = (
    *((0, 1), (1, 2), (2, 3), (3, 4)),
    *((0, 5), (5, 6), (6, 7), (7, 8)),
    *((9, 10), (10, 11), (11, 12)),
    *((13, 14), (14, 15), (15, 16)),
    *((0, 17), (17, 18), (18, 19), (19, 20)),
    *((5, 9), (9, 13), (13, 17)),
)


def annotate(frame_bgr: npt.NDArray[np.uint8], obs: HandObservation) -> npt.NDArray[np.uint8]:
    """A copy of `frame_bgr` with the skeleton (green engaged, yellow warming up) and status."""
    import cv2

    out = frame_bgr.copy()
    height, width = out.shape[:2]
    colour = (0, 200, 0) if obs.engaged else (0, 200, 255)
    if obs.detected and obs.landmarks is not None:
        pts = np.rint(obs.landmarks.points[:, :2] * [width, height]).astype(int)
        for a, b in HAND_CONNECTIONS:
            cv2.line(out, tuple(map(int, pts[a])), tuple(map(int, pts[b])), colour, 2)
        for p in pts:
            cv2.circle(out, tuple(map(int, p)), 3, (255, 255, 255), -1)
    if obs.engaged:
        v = obs.twist
        text = f"v=({v[0]:+.2f},{v[1]:+.2f},{v[2]:+.2f}) m/s  ap={obs.aperture:.2f}"
    else:
        text = "warming up" if obs.detected else "no hand: zero twist"
    cv2.putText(out, text, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, colour, 2, cv2.LINE_AA)
    return out
