"""HandTracker with a scripted detector: clutch, warm-up, motion signs, bad input."""

import math

import numpy as np
import pytest
from hand_tracker.errors import HandTrackerError
from hand_tracker.mapping import TwistMapping
from hand_tracker.tracker import Clutch, HandTracker, bgr_to_rgb
from scipy.spatial.transform import Rotation

DT = 1 / 30
SIZE = (640, 480)


def run(tracker, hands, t0=0.0):
    """Feed landmark results (or None) at 30 Hz; the observations."""
    return [tracker.process_landmarks(h, SIZE, t0 + k * DT) for k, h in enumerate(hands)]


@pytest.fixture
def tracker():
    return HandTracker(_NoDetector(), clutch=Clutch(engage_frames=3))


class _NoDetector:
    def detect(self, frame_rgb):
        return None


def test_still_hand_commands_zero(tracker, make_landmarks):
    obs = run(tracker, [make_landmarks()] * 20)
    assert all(o.detected for o in obs)
    np.testing.assert_array_equal(np.array([o.twist for o in obs]), 0.0)
    assert all(o.gripper_velocity == 0.0 for o in obs)


def test_clutch_engages_after_the_warm_up_frames(tracker, make_landmarks):
    obs = run(tracker, [make_landmarks()] * 5)
    assert [o.engaged for o in obs] == [False, False, True, True, True]
    assert [o.anchored for o in obs] == [False, False, True, False, False]


@pytest.mark.parametrize(
    ("motion", "axis", "sign"),
    [
        ({"centre_px": lambda k: (320 + 3 * k, 240)}, 1, +1),  # image right: robot left (+y)
        ({"centre_px": lambda k: (320, 240 - 3 * k)}, 2, +1),  # image up: robot up (+z)
        ({"scale_px": lambda k: 80 + 1.0 * k}, 0, +1),  # growing: nearer: robot forward (+x)
        ({"scale_px": lambda k: 80 - 1.0 * k}, 0, -1),
    ],
)
def test_linear_motion_follows_the_axis_map(tracker, make_landmarks, motion, axis, sign):
    ((key, f),) = motion.items()
    obs = run(tracker, [make_landmarks(**{key: f(k)}) for k in range(20)])
    twist = np.array([o.twist for o in obs[8:]])
    assert np.all(sign * twist[:, axis] > 0.0)
    others = np.delete(twist[:, :3], axis, axis=1)
    assert np.all(np.abs(others) < 0.2 * np.abs(twist[:, [axis]]))


def test_rotation_about_the_camera_axis_gives_robot_roll(tracker, make_landmarks):
    # +z in the optical frame (clockwise on screen) maps to -x in panda_link0 with "-z,x,-y"
    rate = math.radians(30)  # rad/s
    hands = [
        make_landmarks(rotation=Rotation.from_rotvec([0, 0, rate * k * DT])) for k in range(30)
    ]
    twist = np.array([o.twist for o in run(tracker, hands)[15:]])
    assert np.all(twist[:, 3] < 0.0)
    assert twist[-1, 3] == pytest.approx(-rate, rel=0.15)
    np.testing.assert_allclose(twist[:, 4:], 0.0, atol=1e-9)


def test_closing_hand_commands_closing_gripper(tracker, make_landmarks):
    hands = [make_landmarks(openness=1.0 - k / 40) for k in range(30)]
    g = [o.gripper_velocity for o in run(tracker, hands)[10:]]
    assert all(v < 0.0 for v in g)


def test_lost_hand_gives_zero_twist_at_once(tracker, make_landmarks):
    moving = [make_landmarks(centre_px=(320 + 4 * k, 240)) for k in range(10)]
    obs = run(tracker, [*moving, None, None])
    assert np.any(obs[9].twist != 0.0)
    for o in obs[10:]:
        assert not o.detected
        assert not o.engaged
        np.testing.assert_array_equal(o.twist, 0.0)
        assert o.gripper_velocity == 0.0
        assert np.all(np.isnan(o.position))


def test_found_again_elsewhere_does_not_jump(tracker, make_landmarks):
    hands = [make_landmarks(centre_px=(200, 240))] * 5 + [None] * 3
    hands += [make_landmarks(centre_px=(500, 300), scale_px=120)] * 10
    obs = run(tracker, hands)
    np.testing.assert_array_equal(np.array([o.twist for o in obs]), 0.0)
    assert obs[8 + 2].anchored


def test_long_gap_between_frames_re_anchors(make_landmarks):
    tracker = HandTracker(_NoDetector(), clutch=Clutch(engage_frames=1, max_frame_gap_s=0.2))
    tracker.process_landmarks(make_landmarks(centre_px=(200, 240)), SIZE, 0.0)
    obs = tracker.process_landmarks(make_landmarks(centre_px=(400, 240)), SIZE, 1.0)
    assert obs.anchored
    np.testing.assert_array_equal(obs.twist, 0.0)


def test_implausible_jump_re_anchors_instead_of_commanding_it(make_landmarks):
    tracker = HandTracker(_NoDetector(), clutch=Clutch(engage_frames=1, max_hand_speed=1.0))
    tracker.process_landmarks(make_landmarks(centre_px=(100, 240)), SIZE, 0.0)
    obs = tracker.process_landmarks(make_landmarks(centre_px=(600, 240)), SIZE, DT)
    assert obs.anchored
    np.testing.assert_array_equal(obs.twist, 0.0)


def test_twist_respects_the_speed_limit(make_landmarks):
    tracker = HandTracker(
        _NoDetector(),
        mapping=TwistMapping(max_linear_speed=0.05),
        clutch=Clutch(engage_frames=1, max_hand_speed=50.0),
    )
    obs = run(tracker, [make_landmarks(centre_px=(100 + 20 * k, 240)) for k in range(10)])
    assert max(np.linalg.norm(o.twist[:3]) for o in obs) == pytest.approx(0.05)


def test_observation_reports_smoothed_pose_and_aperture(tracker, make_landmarks):
    obs = run(tracker, [make_landmarks(openness=1.0)] * 5)[-1]
    assert obs.aperture == pytest.approx(1.0)
    assert np.linalg.norm(obs.orientation) == pytest.approx(1.0)
    assert obs.position[2] > 0.0


@pytest.mark.parametrize(
    ("frame", "match"),
    [
        (np.zeros((0, 0, 3), np.uint8), "empty"),
        (np.zeros((480, 640, 3), np.float32), "dtype"),
        (np.zeros((480, 640), np.uint8), "shape"),
        (np.zeros((480, 640, 4), np.uint8), "shape"),
        ("not an image", "numpy array"),
        (None, "numpy array"),
    ],
)
def test_bad_frames_are_refused_with_a_clear_error(tracker, frame, match):
    with pytest.raises(HandTrackerError, match=match):
        tracker.process(frame, 0.0)


def test_bad_frame_leaves_the_clutch_as_it_was(tracker, make_landmarks):
    run(tracker, [make_landmarks()] * 5)
    with pytest.raises(HandTrackerError):
        tracker.process(np.zeros((4, 4), np.uint8), 1.0)
    assert tracker.engaged


@pytest.mark.parametrize("stamp", [0.0, -1.0, math.nan, math.inf])
def test_stamps_must_increase_and_be_finite(tracker, make_landmarks, stamp):
    tracker.process_landmarks(make_landmarks(), SIZE, 0.0)
    with pytest.raises(HandTrackerError, match="stamp"):
        tracker.process_landmarks(make_landmarks(), SIZE, stamp)


def test_degenerate_detection_counts_as_no_hand(tracker, make_landmarks):
    run(tracker, [make_landmarks()] * 4)
    collapsed = type(make_landmarks())(points=np.full((21, 3), 0.5))
    obs = tracker.process_landmarks(collapsed, SIZE, 1.0)
    assert not obs.detected
    np.testing.assert_array_equal(obs.twist, 0.0)


def test_frames_go_through_the_injected_detector_as_rgb(make_landmarks):
    seen = []

    class Recorder:
        def detect(self, frame_rgb):
            seen.append(frame_rgb)
            return make_landmarks()

    frame = np.zeros((480, 640, 3), np.uint8)
    frame[..., 0] = 255  # blue in BGR
    obs = HandTracker(Recorder()).process(frame, 0.0)
    assert obs.detected
    assert seen[0][0, 0].tolist() == [0, 0, 255]


@pytest.mark.parametrize(
    "view",
    [lambda f: f, lambda f: f[10:-10, 20:-20], lambda f: f[:, ::2]],
    ids=["whole", "cropped", "strided"],
)
def test_bgr_to_rgb_is_the_channel_reversal_as_a_contiguous_copy(view):
    frame = view(np.random.default_rng(3).integers(0, 256, (48, 64, 3), dtype=np.uint8))
    rgb = bgr_to_rgb(frame)
    np.testing.assert_array_equal(rgb, frame[:, :, ::-1])
    assert rgb.flags["C_CONTIGUOUS"]
    assert not np.shares_memory(rgb, frame)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"engage_frames": 0}, "engage_frames"),
        ({"engage_frames": 1.5}, "engage_frames"),
        ({"max_frame_gap_s": 0.0}, "max_frame_gap_s"),
        ({"max_hand_speed": -1.0}, "max_hand_speed"),
    ],
)
def test_bad_clutch_parameters_are_refused(kwargs, match):
    with pytest.raises(HandTrackerError, match=match):
        Clutch(**kwargs)


def test_detector_without_detect_is_refused():
    with pytest.raises(HandTrackerError, match="detect"):
        HandTracker(object())
