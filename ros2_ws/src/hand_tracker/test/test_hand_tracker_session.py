"""Per-frame session logic: outputs stamped with the frame's time, refusals, depth pairing."""

import numpy as np
import pytest
from hand_tracker.errors import HandTrackerError
from hand_tracker.image import ImageData, bgr_to_image
from hand_tracker.session import HandTrackerSession, TrackerSessionConfig
from hand_tracker.tracker import Clutch, HandTracker

NS = 1_000_000_000
PERIOD_NS = NS // 30


class Script:
    def __init__(self, results):
        self.results = list(results)

    def detect(self, frame_rgb):
        return self.results.pop(0) if self.results else None


@pytest.fixture
def moving_hand(make_landmarks):
    return [make_landmarks(centre_px=(300 + 3 * k, 240)) for k in range(12)]


def session_for(hands, **config):
    tracker = HandTracker(Script(hands), clutch=Clutch(engage_frames=2))
    return HandTrackerSession(tracker, TrackerSessionConfig(**config))


def test_moving_hand_gives_a_twist_stamped_with_the_frame_time(moving_hand, blank_frame):
    session = session_for(moving_hand)
    outs = [session.on_frame(blank_frame, 5 * NS + k * PERIOD_NS) for k in range(12)]
    last = outs[-1]
    assert last.stamp_ns == 5 * NS + 11 * PERIOD_NS
    assert last.tracked
    assert last.twist_frame_id == "panda_link0"
    assert last.twist[1] > 0.0  # image right: robot +y
    assert last.pose_frame_id == "hand_camera_optical_frame"
    assert last.position is not None
    assert last.position[2] > 0.0
    assert last.refusal is None


def test_image_message_frame_id_names_the_pose_frame(moving_hand, blank_frame):
    session = session_for(moving_hand)
    out = session.on_image(bgr_to_image(blank_frame, "rgb8"), NS, "realsense_color_optical_frame")
    assert out.pose_frame_id == "realsense_color_optical_frame"
    assert out.position is not None


def test_no_hand_from_the_start_sends_no_command(blank_frame):
    session = session_for([])
    outs = [session.on_frame(blank_frame, NS + k * PERIOD_NS) for k in range(5)]
    assert [o.send_command for o in outs] == [False] * 5
    assert [o.tracked for o in outs] == [False] * 5


def test_tracked_hand_sends_a_command_every_frame(moving_hand, blank_frame):
    session = session_for(moving_hand)
    outs = [session.on_frame(blank_frame, NS + k * PERIOD_NS) for k in range(6)]
    assert [o.tracked for o in outs] == [False] + [True] * 5  # engage_frames = 2
    assert [o.send_command for o in outs] == [False] + [True] * 5


def test_lost_hand_sends_one_zero_then_nothing(make_landmarks, blank_frame):
    hands = [make_landmarks(centre_px=(300 + 3 * k, 240)) for k in range(4)] + [None] * 4
    session = session_for(hands)
    outs = [session.on_frame(blank_frame, NS + k * PERIOD_NS) for k in range(8)]
    assert [o.tracked for o in outs] == [False, True, True, True, False, False, False, False]
    assert [o.send_command for o in outs] == [False, True, True, True, True, False, False, False]
    np.testing.assert_array_equal(outs[4].twist, 0.0)
    assert outs[4].gripper_velocity == 0.0


def test_hand_back_after_a_loss_sends_again(make_landmarks, blank_frame):
    hands = [make_landmarks(centre_px=(300 + 3 * k, 240)) for k in range(3)] + [None] * 2
    hands += [make_landmarks(centre_px=(320 + 3 * k, 240)) for k in range(3)]
    session = session_for(hands)
    outs = [session.on_frame(blank_frame, NS + k * PERIOD_NS) for k in range(8)]
    assert [o.send_command for o in outs] == [False, True, True, True, False, False, True, True]


def test_refused_frame_while_tracked_sends_one_zero(moving_hand, blank_frame):
    session = session_for(moving_hand)
    for k in range(3):
        session.on_frame(blank_frame, NS + k * PERIOD_NS)
    first = session.on_image(ImageData(2, 2, "yuv422", 4, b"\0" * 8), NS + 3 * PERIOD_NS)
    second = session.on_image(ImageData(2, 2, "yuv422", 4, b"\0" * 8), NS + 4 * PERIOD_NS)
    assert first.refusal is not None
    assert first.send_command
    np.testing.assert_array_equal(first.twist, 0.0)
    assert not second.send_command


def test_refused_frame_while_absent_sends_nothing(blank_frame):
    out = session_for([]).on_frame(None, NS)
    assert out.refusal is not None
    assert not out.send_command


def test_end_of_input_while_tracked_sends_one_zero(moving_hand, blank_frame):
    session = session_for(moving_hand)
    for k in range(3):
        session.on_frame(blank_frame, NS + k * PERIOD_NS)
    end = session.zero_output(NS + 3 * PERIOD_NS)
    assert end.send_command
    np.testing.assert_array_equal(end.twist, 0.0)
    assert not session.zero_output(NS + 4 * PERIOD_NS).send_command


def test_no_hand_gives_zero_twist_and_no_pose(blank_frame):
    out = session_for([None]).on_frame(blank_frame, NS)
    assert not out.tracked
    np.testing.assert_array_equal(out.twist, 0.0)
    assert out.gripper_velocity == 0.0
    assert out.position is None
    assert out.orientation is None
    assert out.refusal is None


@pytest.mark.parametrize(
    ("image", "match"),
    [
        (ImageData(2, 2, "yuv422", 4, b"\0" * 8), "unsupported image encoding 'yuv422'"),
        (ImageData(480, 640, "bgr8", 1920, b"\0" * 100), "100 bytes"),
        (ImageData(0, 0, "bgr8", 0, b""), "empty"),
    ],
)
def test_bad_image_is_refused_with_zero_twist(moving_hand, blank_frame, image, match):
    session = session_for(moving_hand)
    outs = [session.on_frame(blank_frame, k * PERIOD_NS) for k in range(6)]
    assert [o.tracked for o in outs] == [False] + [True] * 5  # engage_frames = 2
    out = session.on_image(image, 6 * PERIOD_NS)
    assert out.refusal is not None
    assert match.replace("\\", "") in out.refusal
    np.testing.assert_array_equal(out.twist, 0.0)
    assert out.gripper_velocity == 0.0
    assert not out.tracked
    assert not session.tracker.engaged  # clutch released: re-anchors on the next good frame


@pytest.mark.parametrize(
    "frame", [np.zeros((0, 0, 3), np.uint8), np.zeros((4, 4, 3), np.int16), "frame", None]
)
def test_bad_frame_is_refused_not_raised(frame):
    out = session_for([]).on_frame(frame, NS)
    assert out.refusal is not None
    assert out.refusal.startswith("frame refused")
    np.testing.assert_array_equal(out.twist, 0.0)


def test_stamp_going_back_is_refused_then_tracking_recovers(moving_hand, blank_frame):
    session = session_for(moving_hand)
    session.on_frame(blank_frame, 10 * NS)
    back = session.on_frame(blank_frame, 9 * NS)
    assert back.refusal is not None
    assert "stamp" in back.refusal
    np.testing.assert_array_equal(back.twist, 0.0)
    assert session.on_frame(blank_frame, 9 * NS + PERIOD_NS).refusal is None


def test_depth_image_close_in_time_sets_the_depth(moving_hand, blank_frame):
    session = session_for(moving_hand, depth_max_age_s=0.05)
    depth = np.full((480, 640), 700, dtype="<u2")  # mm
    assert session.on_depth(ImageData(480, 640, "16UC1", 1280, depth.tobytes()), NS) is None
    near = session.on_frame(blank_frame, NS + 10_000_000)
    far = session.on_frame(blank_frame, NS + 200_000_000)
    assert near.position[2] == pytest.approx(0.7)
    assert far.position[2] != pytest.approx(0.7)


def test_bad_depth_image_is_refused_and_dropped(blank_frame):
    session = session_for([])
    refusal = session.on_depth(ImageData(2, 2, "mono16", 4, b"\0" * 8), NS)
    assert refusal is not None
    assert "mono16" in refusal


def test_annotated_image_is_produced_when_enabled(moving_hand, blank_frame):
    session = session_for(moving_hand, publish_image=True)
    out = session.on_frame(blank_frame, NS)
    assert out.annotated is not None
    assert (out.annotated.width, out.annotated.height, out.annotated.encoding) == (640, 480, "bgr8")
    assert any(out.annotated.data)  # skeleton and text drawn on the black frame
    assert session_for(moving_hand).on_frame(blank_frame, NS).annotated is None


def test_annotated_image_is_not_drawn_when_not_wanted(moving_hand, blank_frame):
    session = session_for(moving_hand, publish_image=True)
    out = session.on_frame(blank_frame, NS, image_wanted=False)
    assert out.annotated is None
    assert out.observation is not None
    assert out.observation.detected
    image = session.on_image(bgr_to_image(blank_frame), NS + PERIOD_NS, image_wanted=False)
    assert image.annotated is None
    assert session.on_frame(blank_frame, NS + 2 * PERIOD_NS).annotated is not None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"robot_frame": ""}, "robot_frame"), ({"depth_scale": 0.0}, "depth_scale")],
)
def test_bad_session_config_is_refused(kwargs, match):
    with pytest.raises(HandTrackerError, match=match):
        TrackerSessionConfig(**kwargs)


def test_core_and_session_import_without_rclpy_or_mediapipe():
    import subprocess
    import sys

    code = (
        "import sys, hand_tracker, hand_tracker.parameters, hand_tracker.session,"
        " hand_tracker.source;"
        "print(sorted(m for m in ('rclpy', 'mediapipe') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
