"""sensor_msgs/Image plain data <-> numpy: encodings, padded rows, depth, clear errors."""

import numpy as np
import pytest
from hand_tracker.errors import HandTrackerError
from hand_tracker.image import ImageData, bgr_to_image, image_to_bgr, image_to_depth
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

frames = arrays(
    np.uint8,
    st.tuples(st.integers(1, 12), st.integers(1, 12), st.just(3)),
    elements=st.integers(0, 255),
)


@settings(max_examples=40, deadline=None)
@given(frames, st.sampled_from(["bgr8", "rgb8"]))
def test_colour_encodings_round_trip(frame, encoding):
    np.testing.assert_array_equal(image_to_bgr(bgr_to_image(frame, encoding)), frame)


def test_rgb8_bytes_are_in_red_green_blue_order():
    frame = np.array([[[10, 20, 30]]], np.uint8)  # B, G, R
    image = bgr_to_image(frame, "rgb8")
    assert image.data == bytes([30, 20, 10])
    assert (image.width, image.height, image.step) == (1, 1, 3)


def test_mono8_becomes_three_equal_channels():
    image = ImageData(height=2, width=2, encoding="mono8", step=2, data=bytes([0, 50, 100, 255]))
    bgr = image_to_bgr(image)
    assert bgr.shape == (2, 2, 3)
    np.testing.assert_array_equal(bgr[..., 0], [[0, 50], [100, 255]])
    np.testing.assert_array_equal(bgr[..., 0], bgr[..., 2])


def test_mono8_from_bgr_uses_the_luma_weights():
    frame = np.array([[[0, 0, 255], [255, 255, 255]]], np.uint8)
    assert bgr_to_image(frame, "mono8").data == bytes([76, 255])


def test_padded_rows_are_cropped():
    # 2x2 bgr8 with 2 bytes of padding per row
    row0 = bytes([1, 2, 3, 4, 5, 6, 0, 0])
    row1 = bytes([7, 8, 9, 10, 11, 12, 0, 0])
    image = ImageData(height=2, width=2, encoding="bgr8", step=8, data=row0 + row1)
    np.testing.assert_array_equal(image_to_bgr(image).reshape(-1), np.arange(1, 13))


@pytest.mark.parametrize(
    ("image", "match"),
    [
        (ImageData(1, 1, "yuv422", 2, b"\0\0"), "unsupported image encoding 'yuv422'"),
        (ImageData(1, 1, "bayer_rggb8", 1, b"\0"), "unsupported image encoding"),
        (ImageData(0, 0, "bgr8", 0, b""), "empty"),
        (ImageData(2, 2, "bgr8", 5, b"\0" * 10), "step 5 is smaller"),
        (ImageData(2, 2, "bgr8", 6, b"\0" * 11), "11 bytes, expected step \\* height = 12"),
        (ImageData(2, 2, "rgb8", 6, b"\0" * 13), "13 bytes"),
    ],
)
def test_bad_images_are_refused_with_a_clear_error(image, match):
    with pytest.raises(HandTrackerError, match=match):
        image_to_bgr(image)


def test_depth_16uc1_is_scaled_to_metres_and_zero_is_missing():
    data = np.array([[0, 500], [1000, 65535]], dtype="<u2").tobytes()
    depth = image_to_depth(ImageData(2, 2, "16UC1", 4, data), depth_scale=0.001)
    assert np.isnan(depth[0, 0])
    np.testing.assert_allclose(depth.reshape(-1)[1:], [0.5, 1.0, 65.535])


def test_depth_32fc1_big_endian_is_read_in_metres():
    data = np.array([[0.75, np.nan]], dtype=">f4").tobytes()
    depth = image_to_depth(ImageData(1, 2, "32FC1", 8, data, is_bigendian=True))
    assert depth[0, 0] == pytest.approx(0.75)
    assert np.isnan(depth[0, 1])


def test_colour_image_is_not_a_depth_image():
    with pytest.raises(HandTrackerError, match="supported: 16UC1, 32FC1"):
        image_to_depth(ImageData(1, 1, "bgr8", 3, b"\0\0\0"))


@pytest.mark.parametrize(
    ("frame", "encoding", "match"),
    [
        (np.zeros((2, 2, 3), np.float32), "bgr8", "uint8"),
        (np.zeros((2, 2), np.uint8), "bgr8", "uint8"),
        (np.zeros((0, 2, 3), np.uint8), "bgr8", "non-empty"),
        (np.zeros((2, 2, 3), np.uint8), "16UC1", "unsupported image encoding"),
    ],
)
def test_bad_frames_cannot_become_images(frame, encoding, match):
    with pytest.raises(HandTrackerError, match=match):
        bgr_to_image(frame, encoding)
