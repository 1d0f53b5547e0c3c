"""The hand_tracker node on real rclpy (the fixtures of we_common.testing)."""

import cv2
import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped
from hand_tracker.errors import HandTrackerError
from hand_tracker.hand_tracker_node import HandTrackerNode, main
from hand_tracker.messages import CAMERA_DEPTH, CAMERA_IMAGE
from hand_tracker.parameters import DYNAMICALLY_TYPED, FIELD_OF, PARAMETERS, VALIDATED_BY
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, Float64
from we_common.interfaces import (
    BASE_FRAME,
    HAND_CAMERA_FRAME,
    HAND_IMAGE,
    HAND_POSE,
    HAND_TRACKED,
    HUMAN_GRIPPER,
    HUMAN_TWIST,
)
from we_common.parameters import descriptor

NS = 1_000_000_000


@pytest.fixture
def blank_frame():
    """Small frames keep the messages cheap (landmarks are normalised to any size)."""
    return np.zeros((120, 160, 3), np.uint8)


class Script:
    """Replays landmark results, then no hand."""

    def __init__(self, results=()):
        self.results = list(results)
        self.closed = False

    def detect(self, frame_rgb):
        return self.results.pop(0) if self.results else None

    def close(self):
        self.closed = True


def image_msg(frame, stamp_ns, encoding="bgr8", frame_id="usb_cam"):
    msg = Image()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS)
    msg.header.frame_id = frame_id
    msg.height, msg.width = frame.shape[:2]
    msg.encoding = encoding
    msg.step = frame.shape[1] * 3
    msg.data = np.ascontiguousarray(frame).tobytes()
    return msg


@pytest.fixture
def probe(make_node):
    """A node in /teleop that records every output of the hand tracker."""
    node = make_node("probe", namespace="/teleop")
    node.got = {"twist": [], "gripper": [], "pose": [], "tracked": [], "image": []}
    for topic, kind, key in (
        (HUMAN_TWIST, TwistStamped, "twist"),
        (HUMAN_GRIPPER, Float64, "gripper"),
        (HAND_POSE, PoseStamped, "pose"),
        (HAND_TRACKED, Bool, "tracked"),
        (HAND_IMAGE, Image, "image"),
    ):
        qos = qos_profile_sensor_data if kind is Image else 10  # images are best effort
        node.create_subscription(kind, topic, lambda m, key=key: node.got[key].append(m), qos)
    node.camera = node.create_publisher(Image, CAMERA_IMAGE, 10)
    return node


def twist_vector(msg):
    t = msg.twist
    return np.array([t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z])


def test_moving_hand_publishes_a_twist_stamped_with_the_image_time(
    make_node, probe, spin_until, make_landmarks, blank_frame
):
    hands = [make_landmarks(centre_px=(300 + 3 * k, 240)) for k in range(10)]
    make_node(HandTrackerNode, namespace="/teleop", detector=Script(hands))
    for k in range(10):
        probe.camera.publish(image_msg(blank_frame, 7 * NS + k * NS // 30))
        assert spin_until(lambda k=k: len(probe.got["tracked"]) == k + 1)
    last = probe.got["twist"][-1]
    assert (last.header.stamp.sec, last.header.stamp.nanosec) == (7, 9 * NS // 30)
    assert last.header.frame_id == BASE_FRAME
    assert twist_vector(last)[1] > 0.0  # image right: robot +y
    assert [m.data for m in probe.got["tracked"]] == [False] * 4 + [True] * 6
    assert len(probe.got["twist"]) == 6  # only while tracked
    assert len(probe.got["gripper"]) == 6
    pose = probe.got["pose"][-1]
    assert pose.header.frame_id == "usb_cam"
    assert pose.pose.position.z > 0.0
    assert probe.got["image"] == []


@pytest.mark.parametrize("encoding", ["yuv422", "32FC1"])
def test_unknown_encoding_is_refused_with_a_log_and_no_command(
    make_node, probe, spin_until, spin_some, blank_frame, capfd, encoding
):
    make_node(HandTrackerNode, namespace="/teleop", detector=Script())
    probe.camera.publish(image_msg(blank_frame, NS, encoding=encoding))
    assert spin_until(lambda: probe.got["tracked"])
    spin_some()
    assert probe.got["tracked"][0].data is False
    assert probe.got["twist"] == []  # no hand was tracked: nothing to stop
    assert probe.got["pose"] == []
    assert f"unsupported image encoding '{encoding}'" in capfd.readouterr().err


def test_image_with_too_few_bytes_while_tracked_is_refused_with_one_zero_twist(
    make_node, probe, spin_until, make_landmarks, blank_frame, capfd
):
    hands = [make_landmarks(centre_px=(300 + 3 * k, 240)) for k in range(5)]
    make_node(HandTrackerNode, namespace="/teleop", detector=Script(hands))
    for k in range(5):
        probe.camera.publish(image_msg(blank_frame, NS + k * NS // 30))
        assert spin_until(lambda k=k: len(probe.got["tracked"]) == k + 1)
    assert probe.got["tracked"][-1].data is True
    msg = image_msg(blank_frame, NS + 5 * NS // 30)
    msg.data = bytes(100)
    probe.camera.publish(msg)
    assert spin_until(lambda: len(probe.got["tracked"]) == 6 and len(probe.got["twist"]) == 2)
    np.testing.assert_array_equal(twist_vector(probe.got["twist"][-1]), 0.0)
    assert probe.got["tracked"][-1].data is False
    assert "100 bytes" in capfd.readouterr().err


def test_lost_hand_publishes_one_zero_twist_then_only_hand_tracked(
    make_node, probe, spin_until, spin_some, make_landmarks, blank_frame
):
    hands = [make_landmarks(centre_px=(300 + 3 * k, 240)) for k in range(6)]  # then no hand
    make_node(HandTrackerNode, namespace="/teleop", detector=Script(hands))
    for k in range(10):
        probe.camera.publish(image_msg(blank_frame, NS + k * NS // 30))
        assert spin_until(lambda k=k: len(probe.got["tracked"]) == k + 1)
    spin_some()
    assert [m.data for m in probe.got["tracked"]] == [False] * 4 + [True] * 2 + [False] * 4
    assert len(probe.got["twist"]) == 3  # two tracked frames and the one zero
    assert len(probe.got["gripper"]) == 3
    np.testing.assert_array_equal(twist_vector(probe.got["twist"][-1]), 0.0)
    assert probe.got["gripper"][-1].data == 0.0
    last = probe.got["twist"][-1].header.stamp
    assert (last.sec, last.nanosec) == (1, 6 * NS // 30)  # the frame that lost the hand


def test_annotated_image_is_published_when_enabled(
    make_node, probe, spin_until, make_landmarks, blank_frame
):
    node = make_node(
        HandTrackerNode,
        namespace="/teleop",
        detector=Script([make_landmarks()]),
        parameter_overrides=[Parameter("publish_image", value=True)],
    )
    assert spin_until(lambda: node.count_subscribers(f"/teleop/{HAND_IMAGE}") > 0)
    probe.camera.publish(image_msg(blank_frame, NS))
    assert spin_until(lambda: probe.got["image"])
    image = probe.got["image"][0]
    assert (image.width, image.height, image.encoding) == (160, 120, "bgr8")
    assert image.header.stamp.sec == 1
    assert any(bytes(image.data))


def test_annotated_image_is_not_drawn_while_nobody_subscribes(make_node, make_landmarks):
    node = make_node(
        HandTrackerNode,
        namespace="/teleop",
        detector=Script([make_landmarks()]),
        parameter_overrides=[Parameter("publish_image", value=True)],
    )
    assert node.count_subscribers(f"/teleop/{HAND_IMAGE}") == 0
    drawn = []
    node._publish = drawn.append  # what the session hands the publishers, per frame
    node._on_image(image_msg(np.zeros((120, 160, 3), np.uint8), NS))
    assert len(drawn) == 1
    assert drawn[0].annotated is None
    assert drawn[0].observation is not None
    assert drawn[0].observation.detected


def test_folder_source_is_played_then_a_zero_twist_ends_it(
    make_node, probe, spin_until, make_landmarks, tmp_path
):
    for k in range(8):
        cv2.imwrite(str(tmp_path / f"{k:03d}.png"), np.zeros((120, 160, 3), np.uint8))
    hands = [make_landmarks(centre_px=(300, 240 - 3 * k)) for k in range(8)]
    make_node(
        HandTrackerNode,
        namespace="/teleop",
        detector=Script(hands),
        parameter_overrides=[
            Parameter("source", value=str(tmp_path)),
            Parameter("source_rate_hz", value=100.0),
            Parameter("engage_frames", value=2),
        ],
    )
    assert spin_until(lambda: len(probe.got["tracked"]) >= 9, timeout_sec=10.0)
    tracked = [m.data for m in probe.got["tracked"]]
    assert tracked == [False] + [True] * 7 + [False]  # engage_frames = 2
    twists = np.array([twist_vector(m) for m in probe.got["twist"]])
    assert len(twists) == 8  # the seven tracked frames and the end's zero
    assert np.all(twists[2:7, 2] > 0.0)  # up in the image: robot +z
    np.testing.assert_array_equal(twists[7], 0.0)
    assert probe.got["pose"][0].header.frame_id == HAND_CAMERA_FRAME


def test_source_given_as_an_integer_opens_that_camera_device(make_node, capfd):
    # `--ros-args -p source:=0` gives an integer; there is no camera 97 here
    with pytest.raises(HandTrackerError, match="cannot open camera device 97"):
        make_node(
            HandTrackerNode, detector=Script(), parameter_overrides=[Parameter("source", value=97)]
        )


def test_parameter_defaults_match_the_library_defaults(make_node):
    node = make_node(HandTrackerNode, namespace="/teleop", detector=Script())
    for name, config in VALIDATED_BY.items():
        assert node.get_parameter(name).value == getattr(config(), FIELD_OF[name]), name


def _declared(make_node, node):
    own_of_every_node = set(make_node("plain").get_parameters_by_prefix(""))  # use_sim_time, ...
    return set(node.get_parameters_by_prefix("")) - own_of_every_node


def test_node_declares_exactly_the_parameter_specifications(make_node):
    node = make_node(HandTrackerNode, namespace="/teleop", detector=Script())
    assert _declared(make_node, node) == {spec.name for spec in PARAMETERS}
    for spec in PARAMETERS:
        expected, declared = descriptor(spec), node.describe_parameter(spec.name)
        assert declared.type == expected.type, spec.name
        assert list(declared.floating_point_range) == list(expected.floating_point_range), spec.name
        assert list(declared.integer_range) == list(expected.integer_range), spec.name
        assert declared.read_only, spec.name
        assert declared.description == spec.description, spec.name
        assert declared.dynamic_typing == (spec.name in DYNAMICALLY_TYPED), spec.name


def test_parameters_are_read_only(make_node):
    node = make_node(HandTrackerNode, namespace="/teleop", detector=Script())
    result = node.set_parameters([Parameter("linear_gain", value=2.0)])[0]
    assert not result.successful
    assert node.get_parameter("linear_gain").value == 1.0


def test_out_of_range_parameter_is_refused_at_start(make_node):
    from rclpy.exceptions import InvalidParameterValueException

    with pytest.raises(InvalidParameterValueException, match="horizontal_fov_deg"):
        make_node(
            HandTrackerNode,
            detector=Script(),
            parameter_overrides=[Parameter("horizontal_fov_deg", value=179.5)],
        )


@pytest.mark.parametrize(
    ("override", "match"),
    [
        (Parameter("axis_map", value="x,x,z"), "axis map"),
        (Parameter("source", value="/no/such/video.mp4"), "neither a device index"),
        (Parameter("robot_frame", value=" "), "robot_frame"),
    ],
)
def test_bad_configuration_stops_the_node_with_a_clear_error(make_node, capfd, override, match):
    with pytest.raises(HandTrackerError, match=match):
        make_node(HandTrackerNode, detector=Script(), parameter_overrides=[override])
    assert "hand_tracker cannot start" in capfd.readouterr().err


def test_destroying_the_node_closes_the_detector(make_node):
    detector = Script()
    node = HandTrackerNode(detector=detector, context=make_node("anchor").context)
    node.destroy_node()
    assert detector.closed


def test_default_node_runs_mediapipe_and_reports_no_hand_on_a_blank_image(
    make_node, probe, spin_until, blank_frame
):
    make_node(HandTrackerNode, namespace="/teleop")
    probe.camera.publish(image_msg(blank_frame, NS))
    assert spin_until(lambda: probe.got["tracked"], timeout_sec=10.0)
    assert probe.got["tracked"][0].data is False
    assert probe.got["twist"] == []


def test_aligned_depth_image_sets_the_palm_depth(
    make_node, probe, spin_until, spin_some, make_landmarks, blank_frame
):
    make_node(
        HandTrackerNode,
        namespace="/teleop",
        detector=Script([make_landmarks()]),
        parameter_overrides=[Parameter("use_depth", value=True)],
    )
    depth = Image()
    depth.header.stamp.sec = 3
    depth.height, depth.width, depth.encoding, depth.step = 120, 160, "16UC1", 320
    depth.data = np.full((120, 160), 650, dtype="<u2").tobytes()  # 0.65 m
    probe.create_publisher(Image, CAMERA_DEPTH, 10).publish(depth)
    spin_some()
    probe.camera.publish(image_msg(blank_frame, 3 * NS + 10_000_000))
    assert spin_until(lambda: probe.got["pose"])
    assert probe.got["pose"][0].pose.position.z == pytest.approx(0.65)


def test_zero_image_stamps_are_replaced_by_the_node_clock(
    make_node, probe, spin_until, make_landmarks, blank_frame, capfd
):
    make_node(HandTrackerNode, namespace="/teleop", detector=Script([make_landmarks()]))
    probe.camera.publish(image_msg(blank_frame, 0))
    assert spin_until(lambda: probe.got["pose"])
    assert probe.got["pose"][0].header.stamp.sec > 0
    assert "image stamps are zero" in capfd.readouterr().err


def test_main_refuses_an_integer_for_a_double_parameter_with_one_line(capfd):
    status = main(["hand_tracker_node", "--ros-args", "-p", "source_rate_hz:=30"])
    err = capfd.readouterr().err
    assert status == 1
    assert "refusing to start" in err
    assert "source_rate_hz" in err
    assert "Traceback" not in err


@pytest.mark.parametrize(
    ("old", "new"), [("source_fps", "source_rate_hz"), ("max_hand_speed", "max_hand_linear")]
)
def test_main_refuses_a_renamed_parameter_by_its_old_name_naming_the_new_one(capfd, old, new):
    status = main(["hand_tracker_node", "--ros-args", "-p", f"{old}:=30.0"])
    err = capfd.readouterr().err
    assert status == 1
    assert f"refusing to start: parameter '{old}' was renamed '{new}'" in err
    assert "Traceback" not in err
