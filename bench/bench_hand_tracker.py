"""Hand tracker throughput and latency on 640x480 frames, MediaPipe in tracking (video) mode.

End to end from a BGR frame to the twist (`HandTracker.process`), and from a sensor_msgs/Image
as plain data to everything the node publishes (`HandTrackerSession.on_image`). The frames show
a real photographed hand (../shared/data/hands/four, beside the repository) drifting across the
image. Prints one JSON object per line with a `name` key. Goal: at least 30 frames per second.

The photographs are `data/hands/four` of the shared data (`$WE_SHARED_DIR`, else `../shared`
beside the repository); without them (a fresh clone) one line says the benchmark was skipped,
and the exit status is 0. `--quick`: 30 frames instead of 300 (seconds, for the test).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

import cv2
import numpy as np
from hand_tracker.detector import MediaPipeHandDetector
from hand_tracker.image import bgr_to_image
from hand_tracker.session import HandTrackerSession
from hand_tracker.tracker import HandTracker

WIDTH, HEIGHT = 640, 480
FRAMES = 300
QUICK_FRAMES = 30
WARM_UP = 10
GOAL_FPS = 30.0


def hands_folder() -> Path:
    """``data/hands/four`` of ``$WE_SHARED_DIR``, else of ``../shared`` beside the repository."""
    shared = os.environ.get("WE_SHARED_DIR")
    root = Path(shared) if shared else Path(__file__).resolve().parents[1].parent / "shared"
    return root / "data" / "hands" / "four"


def hand_close_up(folder: Path) -> np.ndarray | None:
    """The first photograph with a hand, zoomed so the hand fills about half the frame height;
    None when no photograph shows one."""
    with MediaPipeHandDetector(static_image_mode=True) as detector:
        for path in sorted(folder.glob("*.jpg")):
            image = cv2.imread(str(path))
            hand = detector.detect(np.ascontiguousarray(image[:, :, ::-1]))
            if hand is not None:
                u, v = (
                    hand.points[:, 0].mean() * image.shape[1],
                    hand.points[:, 1].mean() * image.shape[0],
                )
                side = 2.0 * np.ptp(hand.points[:, 1]) * image.shape[0]
                box = cv2.getRectSubPix(image, (int(side), int(side)), (float(u), float(v)))
                return cv2.resize(box, (HEIGHT // 2, HEIGHT // 2), interpolation=cv2.INTER_CUBIC)
    return None


def frames(close_up: np.ndarray, count: int) -> list[np.ndarray]:
    """``count`` frames with the close-up drifting on a circle of 60 px radius (2 s a turn)."""
    out = []
    side = close_up.shape[0]
    for k in range(count):
        canvas = np.full((HEIGHT, WIDTH, 3), 127, np.uint8)
        x = int(WIDTH / 2 - side / 2 + 60 * math.cos(k / 10))
        y = int(HEIGHT / 2 - side / 2 + 60 * math.sin(k / 10))
        canvas[y : y + side, x : x + side] = close_up
        out.append(canvas)
    return out


def report(name: str, latencies_s: list[float], detected: int, **extra: object) -> None:
    lat = np.array(latencies_s[WARM_UP:]) * 1e3
    fps = 1e3 / float(np.mean(lat))
    print(
        json.dumps(
            {
                "name": name,
                "frames": int(lat.size),
                "fps": round(fps, 1),
                "latency_ms_median": round(float(np.median(lat)), 2),
                "latency_ms_p99": round(float(np.percentile(lat, 99)), 2),
                "detected_fraction": round(detected / len(latencies_s), 3),
                "goal_fps": GOAL_FPS,
                "meets_goal": fps >= GOAL_FPS,
                **extra,
            }
        ),
        flush=True,
    )


def skipped(reason: str) -> None:
    print(json.dumps({"name": "hand_tracker", "skipped": reason}), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_FRAMES} frames (seconds)")
    args = parser.parse_args()
    folder = hands_folder()
    if not folder.is_dir():
        skipped(f"the hand photographs {folder} are absent (set WE_SHARED_DIR)")
        return
    close_up = hand_close_up(folder)
    if close_up is None:
        skipped(f"MediaPipe finds no hand in the photographs of {folder}")
        return
    sequence = frames(close_up, QUICK_FRAMES if args.quick else FRAMES)

    tracker = HandTracker(MediaPipeHandDetector(static_image_mode=False))
    latencies, detected = [], 0
    for k, frame in enumerate(sequence):
        start = time.perf_counter()
        obs = tracker.process(frame, k / GOAL_FPS)
        latencies.append(time.perf_counter() - start)
        detected += obs.detected
    tracker.detector.close()
    report("hand_tracker_frame_to_twist_640x480", latencies, detected, model_complexity=1)

    session = HandTrackerSession(HandTracker(MediaPipeHandDetector(static_image_mode=False)))
    images = [bgr_to_image(frame) for frame in sequence]
    latencies, detected = [], 0
    for k, image in enumerate(images):
        start = time.perf_counter()
        out = session.on_image(image, k * 33_333_333)
        latencies.append(time.perf_counter() - start)
        detected += out.position is not None
    session.tracker.detector.close()
    report("hand_tracker_image_msg_to_outputs_640x480", latencies, detected, model_complexity=1)


if __name__ == "__main__":
    main()
