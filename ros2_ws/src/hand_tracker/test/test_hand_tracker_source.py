"""OpenCV frame sources: folder of images, video file, device index, bad specs."""

import cv2
import numpy as np
import pytest
from hand_tracker.errors import HandTrackerError
from hand_tracker.source import CaptureSource, FolderSource, open_source


def _frame(value):
    return np.full((48, 64, 3), value, np.uint8)


@pytest.fixture
def image_folder(tmp_path):
    for name, value in (("b.png", 100), ("a.png", 50), ("c.png", 150)):
        cv2.imwrite(str(tmp_path / name), _frame(value))
    (tmp_path / "notes.txt").write_text("not an image")
    return tmp_path


def test_folder_plays_images_in_name_order(image_folder):
    source = open_source(str(image_folder))
    assert isinstance(source, FolderSource)
    assert [int(f[0, 0, 0]) for f in source] == [50, 100, 150]


def test_folder_loops_when_asked(image_folder):
    source = open_source(str(image_folder), loop=True)
    assert [int(source.read()[0, 0, 0]) for _ in range(5)] == [50, 100, 150, 50, 100]


def test_folder_without_images_is_refused(tmp_path):
    (tmp_path / "x.txt").write_text("")
    with pytest.raises(HandTrackerError, match="holds no"):
        open_source(str(tmp_path))


def test_video_file_is_read_frame_by_frame(tmp_path):
    path = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (64, 48))
    for value in (40, 120, 200):
        writer.write(_frame(value))
    writer.release()
    source = open_source(str(path))
    assert isinstance(source, CaptureSource)
    frames = list(source)
    assert len(frames) == 3
    assert [int(f.mean()) for f in frames] == pytest.approx([40, 120, 200], abs=3)
    assert source.fps == pytest.approx(30.0)


@pytest.mark.parametrize("spec", ["", "   "])
def test_empty_spec_is_refused(spec):
    with pytest.raises(HandTrackerError, match="empty"):
        open_source(spec)


def test_missing_path_is_refused(tmp_path):
    with pytest.raises(HandTrackerError, match="neither a device index nor an existing path"):
        open_source(str(tmp_path / "nope.mp4"))


def test_unreadable_video_is_refused(tmp_path):
    path = tmp_path / "broken.mp4"
    path.write_bytes(b"not a video")
    with pytest.raises(HandTrackerError, match="cannot open video file"):
        open_source(str(path))


def test_absent_device_is_refused():
    with pytest.raises(HandTrackerError, match="cannot open camera device 99"):
        open_source("99")
