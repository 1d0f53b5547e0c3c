"""The episode video's writer: an mp4 OpenCV decodes, at least 320x240, frames of ended
episodes only (the video rendered from a bag: test_episode_render.py)."""

from __future__ import annotations

import numpy as np
import pytest
from we_bringup.episode_video import MIN_SIZE, EpisodeVideo, overlay, read_frames, read_video
from we_bringup.errors import BringupError


def frames(count, size=(120, 160)):
    return [np.full((*size, 3), 10 * k % 255, np.uint8) for k in range(count)]


def test_the_written_video_decodes_with_every_frame_of_the_ended_episodes(tmp_path):
    video = EpisodeVideo(tmp_path / "episodes.mp4", 10.0, "we")
    for frame in frames(12):
        video.add(frame)
    assert video.end_episode(0, "success", 12.0) == 12
    for frame in frames(5):
        video.add(frame)
    video.discard()  # between episodes
    for frame in frames(8):
        video.add(frame)
    video.end_episode(1, "timeout", 60.0)
    for frame in frames(3):
        video.add(frame)  # an episode that never ended
    video.close()
    info = read_video(tmp_path / "episodes.mp4")
    assert info.frames == 20
    assert info.fps == pytest.approx(10.0)
    assert info.size[0] >= MIN_SIZE[0]
    assert info.size[1] >= MIN_SIZE[1]


def test_the_overlay_writes_into_the_top_band_only():
    frame = np.full((240, 320, 3), 128, np.uint8)
    out = overlay(frame, ["episode 1  mode we", "success (3.0 s)"])
    assert (out[:40] != 128).any()
    assert (out[120:] == 128).all()


def test_a_frame_that_is_not_rgb_is_refused(tmp_path):
    with pytest.raises(BringupError, match=r"\(H, W, 3\)"):
        EpisodeVideo(tmp_path / "v.mp4", 10.0, "we").add(np.zeros((4, 4), np.uint8))


def test_a_file_that_is_not_a_video_does_not_decode(tmp_path):
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(b"not a video at all" * 100)
    with pytest.raises(BringupError, match="bad.mp4"):
        read_video(bad)


def test_read_frames_returns_every_frame_at_the_written_size(tmp_path):
    video = EpisodeVideo(tmp_path / "v.mp4", 10.0, "we")
    for frame in frames(7, size=(240, 320)):
        video.add(frame)
    video.end_episode(0, "success", 0.7)
    video.close()
    decoded = read_frames(tmp_path / "v.mp4")
    assert len(decoded) == 7
    assert {f.shape for f in decoded} == {(240, 320, 3)}


def test_read_frames_names_a_file_it_cannot_open(tmp_path):
    with pytest.raises(BringupError, match="missing.mp4"):
        read_frames(tmp_path / "missing.mp4")
