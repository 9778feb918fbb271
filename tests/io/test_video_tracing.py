"""The detector on real and rendered pictures (needs the video extra: skipped without it),
and the import-video command end to end."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mediapipe", reason="needs the video extra: pip install 'stickanimator[video]'")

from stickanimator.core.tracing import combine_mirrored, placement_for, trace_clip  # noqa: E402
from stickanimator.io import pose_detect  # noqa: E402
from stickanimator.io.stickfile import read_project  # noqa: E402

MEDIA = Path(
    os.environ.get(
        "STICKANIMATOR_MEDIA", Path(__file__).resolve().parents[2].parent / "shared" / "media"
    )
)
pytestmark = pytest.mark.video


def media(name: str) -> Path:
    path = MEDIA / name
    if not path.is_file():
        pytest.skip(f"media not found: {path}")
    return path


# p02: a man with his arms raised in a "Y"; positions read off the photo (pixels, 1080x720)
P02_KNOWN = {
    "head": (565, 125),
    "left_hand": (775, 95),  # the man's left hand, on the picture's right
    "right_hand": (355, 95),
    "pelvis": (570, 315),
    "left_foot": (590, 560),
    "right_foot": (550, 560),
}


def test_photo_key_parts_are_where_the_photo_shows_them():
    landmarks = pose_detect.landmarks_of_image(
        pose_detect.read_image(media("p02_arms_raised_y.jpg"))
    )
    assert landmarks.found.all()
    key = trace_clip(landmarks).keys[0]
    pose = key.pose
    assert pose is not None and pose.is_complete and not key.messages
    place = placement_for(landmarks)
    known = {k: place.to_canvas(np.array(v, float)) for k, v in P02_KNOWN.items()}
    tolerance = 40 * place.scale  # 40 pixels of the 720-pixel-high photo
    got = {
        "head": pose.head_center,
        "left_hand": pose.part("left_arm")[-1],
        "right_hand": pose.part("right_arm")[-1],
        "pelvis": pose.part("torso")[-1],
        "left_foot": pose.part("left_leg")[-1],
        "right_foot": pose.part("right_leg")[-1],
    }
    # hands are traced shoulder-elbow-wrist and moved onto the torso's shoulder point: allow
    # half the shoulder width on top
    shoulder_shift = (
        np.linalg.norm(landmarks.image[0, 11] - landmarks.image[0, 12]) / 2 * place.scale
    )
    for name, where in known.items():
        slack = shoulder_shift if "hand" in name else 0.0
        assert np.linalg.norm(got[name] - where) < tolerance + slack, name
    # facing the camera, and the face looks at it
    assert abs(key.yaw_deg) < 30
    assert np.all(np.abs(pose.eyes) < 0.5)


def test_a_picture_without_a_person_finds_none():
    rgb = np.full((480, 640, 3), (90, 120, 160), np.uint8)
    assert not pose_detect.landmarks_of_image(rgb).found.any()


@pytest.mark.gui
def test_rendered_frames_are_traced_at_the_projected_joints(assets):
    """The default avatar posed by a CMU clip, drawn by the offscreen renderer: the detected
    joints lie on the avatar's projected joints and the key's limbs point the same way."""
    from stickanimator.io.avatar import load_humanoid
    from stickanimator.io.bvh import read_bvh
    from tests.io.rendered_figures import clip_sticks, render_clip

    avatar, mapping = load_humanoid(assets / "gltf" / "gdquest_mannequiny.glb")
    motion = read_bvh(assets / "bvh" / "cmu_02_05_punch_strike.bvh")
    frames = np.arange(200, 200 + 4 * 6, 4)
    rendered = render_clip(avatar, mapping, clip_sticks(motion, frames))
    readings = pose_detect.readings_of_frames(list(rendered.rgb), 30.0, mirror=True)
    landmarks = combine_mirrored(*readings)  # as landmarks_of_frames makes them
    assert landmarks.found.all()
    ids = [11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28]
    # the frame's reading and the mirror image's, put back in the frame's pixels and names
    for reading in (*readings, landmarks):
        err = np.linalg.norm(reading.image[:, ids] - rendered.pixels[:, ids], axis=2)
        # pixels of 640x480 (the first frame of a track is the least sure: docs/video.md)
        assert np.median(err) < 12 and np.percentile(err, 90) < 60
    # both readings have the same body in 3D (metres about the hips): the mirror image's
    # is reflected back, so its left wrist is where the frame's reading has it
    gap = np.linalg.norm(readings[0].world[1:, ids] - readings[1].world[1:, ids], axis=2)
    assert np.median(gap) < 0.1
    trace = trace_clip(landmarks)
    place = placement_for(landmarks)
    checked = 0
    for f, key in enumerate(trace.frames[1:], start=1):  # once the track has settled
        assert key is not None and key.pose is not None
        assert key.pose.has("torso") and key.pose.has("left_leg")
        for part, (a, _b, c) in {"left_arm": (11, 13, 15), "left_leg": (23, 25, 27)}.items():
            if not key.pose.has(part):
                continue  # said in the key's messages
            checked += 1
            drawn = key.pose.part(part)
            want = place.to_canvas(rendered.pixels[f, c] - rendered.pixels[f, a])
            want = want - place.to_canvas(np.zeros(2))
            got = drawn[-1] - drawn[0]
            cos = got @ want / (np.linalg.norm(got) * np.linalg.norm(want))
            assert cos > 0.9, (f, part)
    assert checked >= len(frames) - 1


@pytest.mark.gui
def test_the_default_avatar_is_traced_from_the_front_not_the_back(assets):
    """The default avatar has a face and hair: drawn from the front, BlazePose reads it as
    facing the camera, its left limbs on the picture's right (its blank head was read as a
    back view, with left and right swapped)."""
    from stickanimator.io.avatar import default_avatar, load_humanoid
    from stickanimator.io.bvh import read_bvh
    from tests.io.rendered_figures import clip_sticks, render_clip

    avatar, mapping = load_humanoid(default_avatar())
    motion = read_bvh(assets / "bvh" / "01_01.bvh")
    start = motion.frame_count // 3
    rendered = render_clip(avatar, mapping, clip_sticks(motion, np.arange(start, start + 24, 4)))
    landmarks = pose_detect.landmarks_of_frames(list(rendered.rgb), 30.0)
    assert landmarks.found.all()
    ids = [11, 12, 13, 14, 15, 16, 23, 24, 25, 26, 27, 28]
    err = np.linalg.norm(landmarks.image[:, ids] - rendered.pixels[:, ids], axis=2)
    assert np.median(err) < 12  # pixels of 640x480; a left-right swap is 40-60
    yaws = [key.yaw_deg for key in trace_clip(landmarks).frames[1:] if key is not None]
    assert len(yaws) == 5 and np.all(np.abs(yaws) < 45)


def test_import_video_writes_keys_for_a_real_clip(tmp_path):
    out = tmp_path / "squats.stick"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "stickanimator",
            "import-video",
            str(media("v02_dance_front_synthetic.mp4")),
            "-o",
            str(out),
            "--every",
            "30",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    project = read_project(out)
    assert project.settings.fps == 30 and project.settings.duration_frames >= 100
    keys = sorted(project.keys)
    assert {0, 30, 60, 90} <= set(keys)  # --every 30, plus the frames where the motion turns
    assert len(keys) > 4
    assert all(project.keys[f].has("torso") for f in keys)
    assert "Traceback" not in run.stderr


def test_import_video_photo_gives_one_key_and_no_person_is_one_sentence(tmp_path):
    out = tmp_path / "photo.stick"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "stickanimator",
            "import-video",
            str(media("p05_deep_squat.jpg")),
            "-o",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    project = read_project(out)
    assert list(project.keys) == [0]
    squat = project.keys[0]
    # a deep squat: the knees are well above the feet, near the pelvis's height
    knee_y = squat.part("left_leg")[2, 1]
    assert squat.part("left_leg")[-1, 1] < knee_y
    empty = tmp_path / "empty.png"
    from PIL import Image

    Image.new("RGB", (320, 240), (90, 120, 160)).save(empty)
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "stickanimator",
            "import-video",
            str(empty),
            "-o",
            str(tmp_path / "e.stick"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 2
    assert run.stderr.strip() == "stickanimator: no person was found in empty.png"
    assert not (tmp_path / "e.stick").exists()


def test_trace_picture_places_the_key_where_the_caller_shows_the_picture():
    """What the sketch's Trace Pose calls: the picture's pixels go where the caller says."""
    from stickanimator.core.tracing import Placement
    from stickanimator.io.video_import import trace_picture

    rgb = pose_detect.read_image(media("p02_arms_raised_y.jpg"))
    key = trace_picture(rgb, Placement(0.5, (540.0, 360.0)))  # half size, centred
    head = np.array(P02_KNOWN["head"], float)
    want = np.array([(head[0] - 540) * 0.5, (360 - head[1]) * 0.5])
    assert np.linalg.norm(key.pose.head_center - want) < 20
    empty = trace_picture(np.zeros((240, 320, 3), np.uint8))
    assert empty.pose is None and empty.messages == ("No person was found in the picture.",)
