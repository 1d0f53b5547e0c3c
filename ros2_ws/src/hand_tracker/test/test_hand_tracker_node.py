"""The hand_tracker node on real rclpy (the fixtures of we_common.testing)."""

import inspect
import re
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from geometry_msgs.msg import PoseStamped, TwistStamped
from hand_tracker.errors import HandTrackerError
from hand_tracker.hand_tracker_node import HandTrackerNode, main
from hand_tracker.mapping import TwistMapping
from hand_tracker.palm import PalmModel
from hand_tracker.session import SessionConfig
from hand_tracker.tracker import HandTracker, Smoothing
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, Float64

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
        ("human_twist", TwistStamped, "twist"),
        ("human_gripper", Float64, "gripper"),
        ("hand_pose", PoseStamped, "pose"),
        ("hand_tracked", Bool, "tracked"),
        ("hand_image", Image, "image"),
    ):
        qos = qos_profile_sensor_data if kind is Image else 10  # images are best effort
        node.create_subscription(kind, topic, lambda m, key=key: node.got[key].append(m), qos)
    node.camera = node.create_publisher(Image, "hand_camera/image_raw", 10)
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
    assert last.header.frame_id == "panda_link0"
    assert twist_vector(last)[1] > 0.0  # image right: robot +y
    assert [m.data for m in probe.got["tracked"]] == [False] * 4 + [True] * 6
    assert len(probe.got["gripper"]) == 10
    pose = probe.got["pose"][-1]
    assert pose.header.frame_id == "usb_cam"
    assert pose.pose.position.z > 0.0
    assert probe.got["image"] == []


@pytest.mark.parametrize("encoding", ["yuv422", "32FC1"])
def test_unknown_encoding_is_refused_with_a_log_and_a_zero_twist(
    make_node, probe, spin_until, blank_frame, capfd, encoding
):
    make_node(HandTrackerNode, namespace="/teleop", detector=Script())
    probe.camera.publish(image_msg(blank_frame, NS, encoding=encoding))
    assert spin_until(lambda: probe.got["twist"] and probe.got["tracked"])
    np.testing.assert_array_equal(twist_vector(probe.got["twist"][0]), 0.0)
    assert probe.got["tracked"][0].data is False
    assert probe.got["pose"] == []
    assert f"unsupported image encoding '{encoding}'" in capfd.readouterr().err


def test_image_with_too_few_bytes_is_refused(make_node, probe, spin_until, blank_frame, capfd):
    make_node(HandTrackerNode, namespace="/teleop", detector=Script())
    msg = image_msg(blank_frame, NS)
    msg.data = bytes(100)
    probe.camera.publish(msg)
    assert spin_until(lambda: probe.got["twist"])
    np.testing.assert_array_equal(twist_vector(probe.got["twist"][0]), 0.0)
    assert "100 bytes" in capfd.readouterr().err


def test_annotated_image_is_published_when_enabled(
    make_node, probe, spin_until, make_landmarks, blank_frame
):
    make_node(
        HandTrackerNode,
        namespace="/teleop",
        detector=Script([make_landmarks()]),
        parameter_overrides=[Parameter("publish_image", value=True)],
    )
    probe.camera.publish(image_msg(blank_frame, NS))
    assert spin_until(lambda: probe.got["image"])
    image = probe.got["image"][0]
    assert (image.width, image.height, image.encoding) == (160, 120, "bgr8")
    assert image.header.stamp.sec == 1
    assert any(bytes(image.data))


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
            Parameter("source_fps", value=100.0),
            Parameter("engage_frames", value=2),
        ],
    )
    assert spin_until(lambda: len(probe.got["tracked"]) >= 9, timeout_sec=10.0)
    twists = np.array([twist_vector(m) for m in probe.got["twist"]])
    assert np.all(twists[3:8, 2] > 0.0)  # up in the image: robot +z
    np.testing.assert_array_equal(twists[8], 0.0)
    assert probe.got["tracked"][8].data is False
    assert probe.got["pose"][0].header.frame_id == "hand_camera_optical_frame"


def test_source_given_as_an_integer_opens_that_camera_device(make_node, capfd):
    # `--ros-args -p source:=0` gives an integer; there is no camera 97 here
    with pytest.raises(HandTrackerError, match="cannot open camera device 97"):
        make_node(
            HandTrackerNode, detector=Script(), parameter_overrides=[Parameter("source", value=97)]
        )


def test_parameter_defaults_match_the_library_defaults(make_node):
    node = make_node(HandTrackerNode, namespace="/teleop", detector=Script())

    def value(name):
        return node.get_parameter(name).value

    palm = inspect.signature(PalmModel).parameters
    assert value("horizontal_fov_deg") == palm["horizontal_fov_deg"].default
    assert value("palm_size_m") == palm["palm_size_m"].default
    assert value("aperture_closed_ratio") == palm["closed_ratio"].default
    assert value("aperture_open_ratio") == palm["open_ratio"].default
    for name in ("axis_map", "linear_gain", "angular_gain", "gripper_gain", "dead_band_linear",
                 "dead_band_angular", "dead_band_gripper", "max_linear_speed",
                 "max_angular_speed", "max_gripper_speed"):  # fmt: skip
        assert value(name) == getattr(TwistMapping(), name), name
    for name in ("min_cutoff", "beta", "d_cutoff"):
        assert value(name) == getattr(Smoothing(), name), name
    tracker = inspect.signature(HandTracker).parameters
    for name in ("max_frame_gap_s", "max_hand_speed", "engage_frames"):
        assert value(name) == tracker[name].default, name
    for name in ("robot_frame", "camera_frame", "publish_image", "depth_scale", "depth_max_age_s"):
        assert value(name) == getattr(SessionConfig(), name), name


def test_parameters_are_read_only(make_node):
    node = make_node(HandTrackerNode, namespace="/teleop", detector=Script())
    result = node.set_parameters([Parameter("linear_gain", value=2.0)])[0]
    assert not result.successful
    assert node.get_parameter("linear_gain").value == 1.0


def test_out_of_range_parameter_is_refused_at_start(make_node):
    from rclpy.exceptions import InvalidParameterValueException

    with pytest.raises(InvalidParameterValueException):
        make_node(
            HandTrackerNode,
            detector=Script(),
            parameter_overrides=[Parameter("palm_size_m", value=5.0)],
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
    np.testing.assert_array_equal(twist_vector(probe.got["twist"][0]), 0.0)


def _repository_root():
    here = Path(__file__).resolve()
    return next(p for p in here.parents if (p / "ros2_ws").is_dir())


def test_every_parameter_is_documented_and_its_default_is_in_the_parameter_file(make_node):
    node = make_node(HandTrackerNode, namespace="/teleop", detector=Script())
    own_of_every_node = set(make_node("plain").get_parameters_by_prefix(""))  # use_sim_time, ...
    declared = {
        name: p.value
        for name, p in node.get_parameters_by_prefix("").items()
        if name not in own_of_every_node
    }
    docs = (_repository_root() / "docs" / "hand_tracker.md").read_text(encoding="utf-8")
    config = Path(__file__).resolve().parents[1] / "config" / "hand_tracker.yaml"
    yaml_params = yaml.safe_load(config.read_text(encoding="utf-8"))["/**/hand_tracker"][
        "ros__parameters"
    ]
    documented = {
        m.group(1): yaml.safe_load(m.group(2))
        for m in re.finditer(r"^\| `(\w+)` \| `([^`]*)` \|", docs, flags=re.M)
    }
    assert documented == declared  # every parameter in the table, with its default
    for name, value in yaml_params.items():
        assert declared[name] == value, name
    assert set(declared) - set(yaml_params) == {"source", "source_loop"}  # set per run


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
    probe.create_publisher(Image, "hand_camera/depth/image_raw", 10).publish(depth)
    spin_some()
    probe.camera.publish(image_msg(blank_frame, 3 * NS + 10_000_000))
    assert spin_until(lambda: probe.got["pose"])
    assert probe.got["pose"][0].pose.position.z == pytest.approx(0.65)


def test_zero_image_stamps_are_replaced_by_the_node_clock(
    make_node, probe, spin_until, blank_frame, capfd
):
    make_node(HandTrackerNode, namespace="/teleop", detector=Script())
    probe.camera.publish(image_msg(blank_frame, 0))
    assert spin_until(lambda: probe.got["twist"])
    assert probe.got["twist"][0].header.stamp.sec > 0
    assert "image stamps are zero" in capfd.readouterr().err


def test_main_refuses_an_integer_for_a_double_parameter_with_one_line(capfd):
    status = main(["hand_tracker_node", "--ros-args", "-p", "source_fps:=30"])
    err = capfd.readouterr().err
    assert status == 1
    assert "refusing to start" in err
    assert "source_fps" in err
    assert "Traceback" not in err
