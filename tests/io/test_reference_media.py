"""The reference under the sketch as frames: pictures by Pillow, videos by PyAV with an LRU
cache and seeks to the keyframe before a frame only when decoding on would be longer."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.io.reference_media import (
    ReferenceMediaError,
    ReferenceVideo,
    open_reference,
    tracing_problem,
)
from tests.reference_media import VIDEO_FPS, VIDEO_FRAMES, frame_number, make_picture, make_video


def test_picture_is_the_same_frame_at_every_time(tmp_path):
    media = open_reference(make_picture(tmp_path / "p.png", (80, 120)))
    assert not media.is_video and media.size == (80, 120)
    assert media.frame_at(0.0).shape == (120, 80, 3)
    assert media.frame_at(12.5) is media.frame_at(0.0)
    assert tuple(media.frame_at(0)[0, 0]) == (200, 40, 40)  # RGB, top row first


def test_video_frames_by_time_in_any_order(tmp_path):
    video = ReferenceVideo(make_video(tmp_path / "v.mp4"), cache_frames=2)
    assert (video.frame_count, video.fps, video.size) == (VIDEO_FRAMES, VIDEO_FPS, (64, 48))
    order = [0, 1, 2, 3, 9, 4, 19, 18, 0, 10, 11, 7]
    assert [frame_number(video.frame_at(i / VIDEO_FPS)) for i in order] == order
    assert video.frame_at(VIDEO_FRAMES / VIDEO_FPS) is None  # after the end
    assert video.frame_at(-0.5) is None


def test_playing_on_decodes_without_seeking_and_the_cache_answers_scrubs_back(tmp_path):
    video = ReferenceVideo(make_video(tmp_path / "v.mp4"), cache_frames=8)
    seeks = video.seeks  # opening decodes frame 0
    for i in range(VIDEO_FRAMES):
        video.frame(i)
    assert video.seeks == seeks  # straight through: one decoder run
    for i in range(VIDEO_FRAMES - 8, VIDEO_FRAMES):  # the last 8 are cached
        assert video.cached(i / VIDEO_FPS) is not None
    assert video.cached(0.0) is None
    video.frame(2)  # behind the decoder and not cached: one seek
    assert video.seeks == seeks + 1


def test_files_that_cannot_be_shown_get_one_sentence(tmp_path):
    with pytest.raises(ReferenceMediaError, match="is missing"):
        open_reference(tmp_path / "gone.png")
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"not a video at all" * 10)
    with pytest.raises(ReferenceMediaError, match="not a picture or video"):
        open_reference(junk)


def test_without_the_video_extra_tracing_says_how_to_install_it():
    problem = tracing_problem()
    try:
        import mediapipe  # noqa: F401
    except ImportError:
        assert problem is not None
        assert "pip install 'stickanimator[video]'" in problem and problem.endswith(".")
        assert problem.count(".") >= 1 and "\n" not in problem
    else:
        assert problem is None


def test_the_picture_is_upright_rgb_uint8(tmp_path):
    rgb = open_reference(make_picture(tmp_path / "p.jpg")).frame_at(0)
    assert rgb.dtype == np.uint8 and rgb.flags.c_contiguous
