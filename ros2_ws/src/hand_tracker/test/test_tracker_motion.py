"""End to end on image sequences: a photographed hand shifted, scaled and rotated with OpenCV by
known amounts, tracked by MediaPipe in tracking mode. The twist must follow the known motion
through the default axis map ("-z,x,-y"), and a still sequence must stay within the dead band."""

import cv2
import numpy as np
import pytest
from hand_tracker.detector import MediaPipeHandDetector
from hand_tracker.palm import focal_length_px
from hand_tracker.tracker import HandTracker

W, H = 640, 480
FPS = 30.0
FRAMES = 26
SETTLED = 12  # frames after which the clutch is engaged and the smoothing has caught up


@pytest.fixture(scope="module")
def hand_patch(hands_dir):
    """A 240x240 close-up of the first detected open hand of four/ (palm about 60 px)."""
    with MediaPipeHandDetector(static_image_mode=True) as detector:
        for path in sorted((hands_dir / "four").glob("*.jpg")):
            image = cv2.imread(str(path))
            hand = detector.detect(np.ascontiguousarray(image[:, :, ::-1]))
            if hand is not None:
                break
        else:
            pytest.fail("no hand detected in four/")
    xy = hand.points[:, :2] * [image.shape[1], image.shape[0]]
    centre, half = (xy.min(0) + xy.max(0)) / 2, (xy.max(0) - xy.min(0)).max()
    x0, y0 = np.maximum(centre - half, 0).astype(int)
    x1, y1 = (centre + half).astype(int)
    return cv2.resize(image[y0:y1, x0:x1], (240, 240), interpolation=cv2.INTER_CUBIC)


def frame(patch, dx=0.0, dy=0.0, scale=1.0, angle_deg=0.0):
    """The patch on a grey 640x480 canvas, moved by (dx, dy) px, scaled and rotated (degrees,
    counter-clockwise on screen) about the canvas centre."""
    canvas = np.full((H, W, 3), 127, np.uint8)
    y0, x0 = (H - patch.shape[0]) // 2, (W - patch.shape[1]) // 2
    canvas[y0 : y0 + patch.shape[0], x0 : x0 + patch.shape[1]] = patch
    M = cv2.getRotationMatrix2D((W / 2, H / 2), angle_deg, scale)
    M[:, 2] += (dx, dy)
    return cv2.warpAffine(canvas, M, (W, H), borderValue=(127, 127, 127))


def track(patch, **per_frame):
    """Observations of FRAMES frames where each keyword grows by its value per frame."""
    tracker = HandTracker(MediaPipeHandDetector(static_image_mode=False))
    try:
        obs = []
        for k in range(FRAMES):
            kwargs = {key: k * rate for key, rate in per_frame.items()}
            if "scale" in kwargs:
                kwargs["scale"] += 1.0
            obs.append(tracker.process(frame(patch, **kwargs), k / FPS))
        return tracker, obs
    finally:
        tracker.detector.close()


def settled_twists(obs):
    assert all(o.detected for o in obs), "the hand was lost in the sequence"
    assert all(o.engaged for o in obs[SETTLED:])
    return np.array([o.twist for o in obs[SETTLED:]])


def test_still_sequence_stays_within_the_dead_band(hand_patch):
    tracker, obs = track(hand_patch)
    twist = settled_twists(obs)
    assert np.all(np.abs(twist[:, :3]) <= tracker.mapping.dead_band_linear)
    assert np.all(np.abs(twist[:, 3:]) <= tracker.mapping.dead_band_angular)


@pytest.mark.parametrize(
    ("motion", "axis", "sign", "px_per_frame"),
    [
        ({"dx": 2.0}, 1, +1, (2.0, 0.0)),  # image right (operator's left): robot +y
        ({"dx": -2.0}, 1, -1, (-2.0, 0.0)),
        ({"dy": 2.0}, 2, -1, (0.0, 2.0)),  # down in the image: robot -z
    ],
)
def test_shifted_hand_moves_the_robot_along_the_mapped_axis(
    hand_patch, motion, axis, sign, px_per_frame
):
    tracker, obs = track(hand_patch, **motion)
    twist = settled_twists(obs)
    assert np.all(sign * twist[:, axis] > 0.0)
    others = np.delete(twist[:, :3], axis, axis=1)
    assert np.all(np.abs(others) < 0.3 * np.abs(twist[:, [axis]]))
    # pinhole: v = (pixels per second) * Z / f, less the dead band; the filter lags a little
    z = np.mean([o.position[2] for o in obs[SETTLED:]])
    speed = np.hypot(*px_per_frame) * FPS * z / focal_length_px(W, 60.0)
    expected = speed - tracker.mapping.dead_band_linear
    assert np.mean(np.abs(twist[-6:, axis])) == pytest.approx(expected, rel=0.3)


def test_growing_hand_comes_nearer_and_moves_the_robot_forward(hand_patch):
    _, obs = track(hand_patch, scale=0.005)
    twist = settled_twists(obs)
    assert np.all(twist[:, 0] > 0.0)
    assert np.all(np.abs(twist[:, 1:3]) < 0.3 * twist[:, [0]])
    assert obs[-1].position[2] < obs[SETTLED].position[2]


def test_hand_turning_counter_clockwise_on_screen_rolls_the_robot_positively(hand_patch):
    # counter-clockwise on screen is -z in the optical frame (y down); robot x = -camera z
    tracker, obs = track(hand_patch, angle_deg=1.0)
    twist = settled_twists(obs)
    assert np.all(twist[:, 3] > 0.0)
    assert np.all(np.abs(twist[:, 4:]) < 0.3 * twist[:, [3]])
    expected = np.radians(1.0) * FPS - tracker.mapping.dead_band_angular
    assert np.mean(twist[-6:, 3]) == pytest.approx(expected, rel=0.3)
