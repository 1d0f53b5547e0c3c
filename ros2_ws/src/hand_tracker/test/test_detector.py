"""MediaPipe on the real photographs: detection rate, aperture ordering (four > rock), the lite
model against the full one, and the downscaling before MediaPipe."""

import cv2
import numpy as np
import pytest
from hand_tracker.detector import DetectorConfig, HandLandmarks, MediaPipeHandDetector
from hand_tracker.errors import HandTrackerError
from hand_tracker.palm import PalmModel
from hand_tracker.tracker import bgr_to_rgb

GESTURES = ("four", "rock", "none")
MODELS = {"lite": 0, "full": 1}


def photographs(hands_dir):
    """[(gesture, file name, BGR image)] of every photograph, in a fixed order."""
    return [
        (gesture, path.name, cv2.imread(str(path)))
        for gesture in GESTURES
        for path in sorted((hands_dir / gesture).glob("*.jpg"))
    ]


def detect_all(photos, **config):
    """The HandLandmarks (or None) of each photograph in static-image mode."""
    with MediaPipeHandDetector(static_image_mode=True, config=DetectorConfig(**config)) as d:
        return [d.detect(bgr_to_rgb(image)) for _, _, image in photos]


def palm_px(hand, size):
    """The mean wrist/index/little-knuckle distance (pixels): the hand's own length unit."""
    xy = hand.points[:, :2] * size
    return float(np.mean([np.linalg.norm(xy[i] - xy[j]) for i, j in ((0, 5), (0, 17), (5, 17))]))


@pytest.fixture(scope="module")
def photos(hands_dir):
    return photographs(hands_dir)


@pytest.fixture(scope="module")
def single_hand(photos):
    """Per photograph: whether neither model finds a second hand in it (with two hands in view,
    MediaPipe's one hand may be the one that does not make the gesture)."""
    import mediapipe as mp

    counts = np.zeros(len(photos), int)
    for complexity in MODELS.values():
        with mp.solutions.hands.Hands(
            static_image_mode=True, max_num_hands=2, model_complexity=complexity
        ) as hands:
            for k, (_, _, image) in enumerate(photos):
                found = hands.process(bgr_to_rgb(image)).multi_hand_landmarks or []
                counts[k] = max(counts[k], len(found))
    return [bool(c <= 1) for c in counts]


@pytest.fixture(scope="module")
def landmarks(photos):
    """{model: the HandLandmarks (or None) of each photograph}."""
    return {name: detect_all(photos, model_complexity=c) for name, c in MODELS.items()}


@pytest.fixture(scope="module", params=list(MODELS), ids=list(MODELS))
def detections(request, photos, landmarks):
    """{gesture: [(file name, HandLandmarks or None, (width, height), index)]} of one model."""
    hands = landmarks[request.param]
    out = {gesture: [] for gesture in GESTURES}
    for k, ((gesture, name, image), hand) in enumerate(zip(photos, hands, strict=True)):
        out[gesture].append((name, hand, (image.shape[1], image.shape[0]), k))
    return out


def test_the_default_model_is_the_full_one():
    assert DetectorConfig().model_complexity == MODELS["full"]


def test_at_least_80_percent_of_the_photographs_are_detected(detections):
    rows = [r for gesture in GESTURES for r in detections[gesture]]
    assert len(rows) == 30
    detected = sum(hand is not None for _, hand, _, _ in rows)
    assert detected / len(rows) >= 0.8, f"only {detected} of {len(rows)} detected"


def test_detections_are_21_normalised_landmarks(detections):
    for _, hand, _, _ in detections["rock"]:
        if hand is not None:
            assert isinstance(hand, HandLandmarks)
            assert hand.points.shape == (21, 3)
            assert np.all((hand.points[:, :2] > -0.1) & (hand.points[:, :2] < 1.1))
            assert hand.handedness in ("Left", "Right")
            assert 0.0 <= hand.score <= 1.0


def test_every_open_hand_has_a_larger_aperture_than_every_rock_sign(detections, single_hand):
    model = PalmModel()

    def apertures(gesture):
        return [
            model.estimate(hand.points, size).aperture
            for _, hand, size, k in detections[gesture]
            if hand is not None and single_hand[k]
        ]

    four, rock = apertures("four"), apertures("rock")
    assert len(four) >= 5
    assert len(rock) >= 5
    assert min(four) > max(rock), f"four {sorted(four)} vs rock {sorted(rock)}"


def test_the_lite_model_finds_the_full_models_landmarks_in_single_hand_photographs(
    photos, landmarks, single_hand
):
    full, lite = landmarks["full"], landmarks["lite"]
    assert [h is None for h in lite] == [h is None for h in full]
    offsets = []  # mean landmark distance, in palm sizes
    for (_, _, image), a, b, one in zip(photos, full, lite, single_hand, strict=True):
        if a is not None and one:
            size = (image.shape[1], image.shape[0])
            gap = np.linalg.norm((a.points[:, :2] - b.points[:, :2]) * size, axis=1).mean()
            offsets.append(gap / palm_px(a, size))
    assert len(offsets) >= 20
    assert np.median(offsets) < 0.06, sorted(offsets)
    assert max(offsets) < 0.2, sorted(offsets)


def test_a_frame_wider_than_the_detection_width_gives_the_same_landmarks(photos):
    """Photographs enlarged 2.5 times (about 1280 px wide): landmarks found at 640 px and at
    full size agree to a few hundredths of the palm, since they are normalised."""
    enlarged = [
        (g, n, cv2.resize(image, None, fx=2.5, fy=2.5, interpolation=cv2.INTER_CUBIC))
        for g, n, image in photos
        if g == "four"
    ][:6]
    full = detect_all(enlarged, detection_width=0)
    scaled = detect_all(enlarged, detection_width=640)
    offsets = [
        np.linalg.norm((a.points[:, :2] - b.points[:, :2]) * image.shape[1::-1], axis=1).mean()
        / palm_px(a, image.shape[1::-1])
        for (_, _, image), a, b in zip(enlarged, full, scaled, strict=True)
        if a is not None and b is not None
    ]
    assert len(offsets) >= 4
    assert max(offsets) < 0.05, offsets


def test_only_a_frame_wider_than_the_detection_width_is_scaled():
    with MediaPipeHandDetector(config=DetectorConfig(detection_width=640)) as detector:
        wide = np.zeros((720, 1280, 3), np.uint8)
        assert detector.scaled(wide).shape == (360, 640, 3)
        narrow = np.zeros((480, 640, 3), np.uint8)
        assert detector.scaled(narrow) is narrow
    with MediaPipeHandDetector(config=DetectorConfig(detection_width=0)) as detector:
        assert detector.scaled(wide) is wide


def test_blank_image_has_no_hand():
    with MediaPipeHandDetector(static_image_mode=True) as detector:
        assert detector.detect(np.full((240, 320, 3), 127, np.uint8)) is None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"model_complexity": 2}, "model_complexity"),
        ({"min_detection_confidence": 1.5}, "min_"),
        ({"detection_width": -1}, "detection_width"),
        ({"detection_width": 7681}, "detection_width"),
    ],
)
def test_bad_detector_parameters_are_refused(kwargs, match):
    with pytest.raises(HandTrackerError, match=match):
        DetectorConfig(**kwargs)
