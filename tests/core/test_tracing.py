"""Keys from landmarks (core/tracing.py) on synthetic BlazePose landmarks: runs without the
video extra."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core import tracing as tr
from stickanimator.core.pose import DEPTH_AWAY, DEPTH_TOWARD


def standing(frames: int = 1, fps: float = 30.0) -> tr.Landmarks:
    """A person facing the camera in a 640x480 picture: arms out to the sides, legs straight.
    Image pixels (y down) and world metres in MediaPipe's axes (y down, z away)."""
    px = np.full((tr.N_LANDMARKS, 2), np.nan)
    px[tr.NOSE] = (320, 80)
    px[tr.LEFT_EAR], px[tr.RIGHT_EAR] = (335, 75), (305, 75)
    px[tr.LEFT_SHOULDER], px[tr.RIGHT_SHOULDER] = (350, 120), (290, 120)
    px[tr.LEFT_ELBOW], px[tr.RIGHT_ELBOW] = (400, 120), (240, 120)
    px[tr.LEFT_WRIST], px[tr.RIGHT_WRIST] = (450, 120), (190, 120)
    px[tr.LEFT_HIP], px[tr.RIGHT_HIP] = (340, 240), (300, 240)
    px[tr.LEFT_KNEE], px[tr.RIGHT_KNEE] = (340, 320), (300, 320)
    px[tr.LEFT_ANKLE], px[tr.RIGHT_ANKLE] = (340, 400), (300, 400)
    centre = np.array([320.0, 240.0])
    world = np.zeros((tr.N_LANDMARKS, 3))
    world[:, :2] = (np.nan_to_num(px) - centre) / 200.0  # metres; z = 0 (in the picture plane)
    world[tr.NOSE, 2] = -0.1  # the nose is nearer the camera than the ears
    vis = np.ones(tr.N_LANDMARKS)
    vis[np.isnan(px[:, 0])] = 0.0
    px = np.nan_to_num(px)
    rep = (frames, 1, 1)
    return tr.Landmarks(
        np.tile(px, rep),
        np.tile(world, rep),
        np.tile(vis, (frames, 1)),
        np.ones(frames, bool),
        (640, 480),
        fps,
    )


def test_the_key_is_drawn_as_a_user_would():
    lm = standing()
    pose = tr.trace_clip(lm, unbias=False).keys[0].pose
    assert pose is not None and pose.is_complete
    torso = pose.part("torso")
    # head above the shoulders, torso down from the neck on the head circle to the hips
    assert np.isclose(np.linalg.norm(torso[0] - pose.head_center), pose.head_radius)
    assert torso[0, 1] > torso[1, 1] > torso[4, 1]
    place = tr.placement_for(lm)
    assert np.allclose(torso[1], place.to_canvas(np.array([320.0, 120.0])))  # shoulders' midpoint
    assert np.allclose(torso[4], place.to_canvas(np.array([320.0, 240.0])))  # hips' midpoint
    # limbs start at their torso joint; the subject's left is on the screen's right
    for limb, joint in (("left_arm", 1), ("right_arm", 1), ("left_leg", 4), ("right_leg", 4)):
        assert np.allclose(pose.part(limb)[0], torso[joint])
    assert pose.part("left_arm")[-1, 0] > 0 > pose.part("right_arm")[-1, 0]
    # evenly resampled, canvas +y up, the figure scaled to the canvas
    arm = pose.part("left_arm")
    assert np.allclose(np.diff(arm[:, 0]), np.diff(arm[:, 0])[0]) and np.allclose(
        arm[:, 1], arm[0, 1]
    )
    feet, top = pose.part("left_leg")[-1, 1], pose.head_center[1] + pose.head_radius
    assert 0.8 * tr.CANVAS_FIGURE_HEIGHT < top - feet < 1.1 * tr.CANVAS_FIGURE_HEIGHT
    # flat in the picture as detected: no depth flags; facing the camera, eyes straight ahead
    assert not pose.depth[1:].any()
    assert abs(tr.trace_clip(lm).keys[0].yaw_deg) < 1
    assert np.allclose(pose.eyes, 0, atol=0.3)


def test_depth_flags_follow_mediapipe_z_with_its_sign_reversed():
    lm = standing()
    world = lm.world.copy()
    world[0, tr.LEFT_WRIST, 2] = -0.3  # MediaPipe: smaller z is nearer the camera
    world[0, tr.LEFT_ELBOW, 2] = -0.15
    world[0, tr.RIGHT_ANKLE, 2] = 0.3  # the right foot goes back, away from the camera
    lm = tr.Landmarks(lm.image, world, lm.visibility, lm.found, lm.size, lm.fps)
    pose = tr.trace_clip(lm, unbias=False).keys[0].pose
    assert (pose.depth[1] == DEPTH_TOWARD).all()
    assert pose.depth[4, 2:].tolist() == [DEPTH_AWAY, DEPTH_AWAY]  # the shank
    assert not pose.depth[4, :2].any()  # the thigh stays in the picture


def test_a_shallow_segment_takes_the_world_landmarks_sign_too():
    """BlazePose's sign beats the lift's guess even for segments turned a little out of the
    picture (docs/video.md), so a forearm turned by 5 degrees gets its flag."""
    lm = standing()
    world = lm.world.copy()
    elbow, wrist = world[0, tr.LEFT_ELBOW], world[0, tr.LEFT_WRIST]
    forearm = float(np.linalg.norm(wrist - elbow))
    world[0, tr.LEFT_WRIST, 2] = elbow[2] + forearm * np.sin(np.radians(5.0))  # away
    lm = tr.Landmarks(lm.image, world, lm.visibility, lm.found, lm.size, lm.fps)
    pose = tr.trace_clip(lm, unbias=False).keys[0].pose
    assert pose.depth[1, 2:].tolist() == [DEPTH_AWAY, DEPTH_AWAY]  # the forearm's segments
    assert not pose.depth[1, :2].any()  # the upper arm lies in the picture


def _turned(lm: tr.Landmarks, yaw_deg: float) -> tr.Landmarks:
    """`lm`'s world landmarks turned about the vertical by `yaw_deg` (the project's facing:
    +90 faces the screen's right)."""
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    turn = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    w3 = tr.to_project_axes(lm.world) @ turn.T
    return tr.Landmarks(lm.image, tr.to_project_axes(w3), lm.visibility, lm.found, lm.size)


def test_the_detectors_forward_bias_is_taken_out_of_the_limbs():
    """BlazePose puts the limbs ahead of the body (docs/video.md): `unbias_limbs` turns each
    limb bone back along the body's forward axis by its bias, keeping its length."""
    lm = standing()
    w3 = tr.to_project_axes(tr.unbias_limbs(lm).world[0])
    before = tr.to_project_axes(lm.world[0])
    for name, ids in tr.LIMB_LANDMARKS.items():
        bias = tr.LIMB_FORWARD_BIAS["arm" if "arm" in name else "leg"]
        assert np.allclose(w3[ids[0]], before[ids[0]])  # the shoulder or hip stays
        for (a, b), shift in zip(((ids[0], ids[1]), (ids[1], ids[2])), bias, strict=True):
            bone, was = w3[b] - w3[a], before[b] - before[a]
            assert np.isclose(np.linalg.norm(bone), np.linalg.norm(was))
            # facing the camera, forward is toward it: a limb in the picture goes back
            assert np.isclose(bone[2] / np.linalg.norm(bone), -shift / np.hypot(1.0, shift))
    untouched = [i for i in range(tr.N_LANDMARKS) if i not in (13, 14, 15, 16, 25, 26, 27, 28)]
    assert np.allclose(w3[untouched], before[untouched])
    # the flags follow: the limbs that lay in the picture now lean away from the viewer
    pose = tr.trace_clip(lm).keys[0].pose
    assert (pose.depth[1:] == DEPTH_AWAY).all()
    # seen from the side, forward lies in the picture: the depths change by under 2 %
    # (each bone is only turned across the picture), and no sign changes
    side = _turned(lm, 90.0)
    z_side = tr.to_project_axes(tr.unbias_limbs(side).world[0])[:, 2]
    z_was = tr.to_project_axes(side.world[0])[:, 2]
    assert np.allclose(z_side, z_was, rtol=0.02, atol=1e-9)
    assert np.abs(z_side - z_was).max() > 0  # the limbs did move (across the picture)
    # from behind, forward is away from the viewer: the limbs come toward it
    back = tr.to_project_axes(tr.unbias_limbs(_turned(lm, 180.0)).world[0])
    assert back[tr.LEFT_WRIST, 2] > back[tr.LEFT_ELBOW, 2] > back[tr.LEFT_SHOULDER, 2]
    # a frame without its shoulders and hips is left as it is
    world = lm.world.copy()
    world[0, tr.LEFT_HIP] = np.nan
    missing = tr.Landmarks(lm.image, world, lm.visibility, lm.found, lm.size)
    assert np.allclose(tr.unbias_limbs(missing).world, world, equal_nan=True)


def test_facing_yaw_from_the_shoulder_and_hip_lines():
    lm = standing()
    # turn the body 90 degrees: the left shoulder/hip come toward the camera (MediaPipe -z)
    world = lm.world.copy()
    for left, right in (tr.SHOULDERS, tr.HIPS):
        world[0, left] = (0, world[0, left, 1], -0.2)
        world[0, right] = (0, world[0, right, 1], 0.2)
    yaw = tr.facing_yaw(tr.to_project_axes(world[0]), lm.visibility[0])
    # the left side faces the viewer, so the figure faces the screen's left: -90
    assert np.isclose(yaw, -90.0)
    back = lm.world.copy()
    back[0, :, 0] *= -1  # left and right swapped in 3D: the back is to the camera
    assert np.isclose(abs(tr.facing_yaw(tr.to_project_axes(back[0]), lm.visibility[0])), 180.0)


def test_a_part_not_seen_is_left_undrawn_with_a_message():
    lm = standing()
    vis = lm.visibility.copy()
    vis[0, tr.RIGHT_WRIST] = 0.1
    key = tr.trace_clip(tr.Landmarks(lm.image, lm.world, vis, lm.found, lm.size, lm.fps)).keys[0]
    assert key.pose.has("left_arm") and not key.pose.has("right_arm")
    assert key.messages == ("The right arm was not seen clearly: it is left undrawn.",)
    vis[0, tr.LEFT_HIP] = 0.0
    key = tr.trace_frame(lm.image[0], lm.world[0], vis[0], tr.placement_for(lm), frame=7)
    assert key.pose is None and "frame 7" in key.messages[0]


def waving(frames: int = 90, noise: float = 0.0, seed: int = 0) -> tuple[tr.Landmarks, np.ndarray]:
    """The left wrist swings up and down twice (extremes at known frames), with pixel noise."""
    lm = standing(frames)
    t = np.arange(frames)
    height = 60 * np.sin(2 * np.pi * t / 45.0)  # tops at 11, 56; bottoms at 34, 79
    image = lm.image.copy()
    image[:, tr.LEFT_WRIST, 1] -= height
    image[:, tr.LEFT_ELBOW, 1] -= height / 2
    clean = image.copy()
    image += np.random.default_rng(seed).normal(0, noise, image.shape)
    return tr.Landmarks(image, lm.world, lm.visibility, lm.found, lm.size, lm.fps), clean


def test_smoothing_takes_out_jitter_and_keeps_the_motion():
    lm, clean = waving(noise=3.0)
    smoothed = tr.smooth(lm)
    err_raw = np.abs(lm.image[:, tr.LEFT_WRIST] - clean[:, tr.LEFT_WRIST]).mean()
    err_smooth = np.abs(smoothed.image[:, tr.LEFT_WRIST] - clean[:, tr.LEFT_WRIST]).mean()
    assert err_smooth < 0.6 * err_raw
    # the swing's extremes survive (a window of 0.2 s against a 1.5 s swing)
    assert np.ptp(smoothed.image[:, tr.LEFT_WRIST, 1]) > 0.9 * np.ptp(clean[:, tr.LEFT_WRIST, 1])


def test_keys_go_to_the_extremes_of_the_motion():
    lm, _ = waving()
    trace = tr.trace_clip(lm)
    keys = sorted(trace.keys)
    assert keys[0] == 0 and keys[-1] == 89
    for extreme in (11, 34, 56, 79):
        assert min(abs(k - extreme) for k in keys) <= 2, (extreme, keys)
    assert len(keys) < 20  # a few keys, not every frame
    every = sorted(tr.trace_clip(lm, every=30).keys)
    assert {0, 30, 60} <= set(every) and len(every) > 4


@pytest.mark.parametrize("noise", [0.0, 3.0])
def test_every_traced_frame_is_within_the_tolerance_of_what_the_app_shows(noise):
    """The keys are chosen on the app's own in-betweens: each traced frame's points lie within
    KEY_TOLERANCE of the figure's height of the animation the keys make (measured on the
    keys' linear in-between, the app's spline strayed 4.9 % and 6.0 % here)."""
    from stickanimator.core.animation import Evaluator

    lm, _ = waving(noise=noise)
    trace = tr.trace_clip(lm)
    shown = Evaluator({f: k.pose for f, k in trace.keys.items()}, lm.frame_count).frames2d
    for f, frame in enumerate(trace.frames):
        off = np.linalg.norm(shown.parts[f] - frame.pose.parts, axis=-1).max()
        assert off <= tr.KEY_TOLERANCE * tr.CANVAS_FIGURE_HEIGHT + 1e-9, (f, off)


def test_frames_without_a_person_are_never_keys():
    lm, _ = waving()
    found = lm.found.copy()
    found[40:50] = False
    vis = lm.visibility.copy()
    vis[40:50] = 0
    trace = tr.trace_clip(tr.Landmarks(lm.image, lm.world, vis, found, lm.size, lm.fps))
    assert not set(trace.keys) & set(range(40, 50))
    assert trace.messages[-1] == "No person was found in 10 of 90 frames."


def test_a_traced_key_keeps_the_facing_the_landmarks_gave():
    from stickanimator.core.pose import Pose
    from stickanimator.core.tracing import faced

    pose = Pose()
    assert faced(pose, 91.6).facing == 92.0
    assert faced(pose, -179.9).facing == 180.0
    assert faced(pose, float("nan")).facing is None
    assert faced(pose, None).facing is None


def mirror_reading(lm: tr.Landmarks) -> tr.Landmarks:
    """What a detector reports for the mirror image of `lm`'s picture: x reflected (pixels
    about the width, world about the hips) and left named right."""
    swap = tr.MIRROR_INDEX
    image = lm.image[:, swap].copy()
    image[..., 0] = lm.size[0] - image[..., 0]
    world = lm.world[:, swap].copy()
    world[..., 0] *= -1
    return tr.Landmarks(image, world, lm.visibility[:, swap], lm.found, lm.size, lm.fps)


def test_a_mirror_images_reading_is_put_back_in_the_pictures_pixels_and_names():
    lm = standing()
    assert tr.MIRROR_INDEX[tr.LEFT_WRIST] == tr.RIGHT_WRIST
    assert tr.MIRROR_INDEX[tr.RIGHT_ANKLE] == tr.LEFT_ANKLE and tr.MIRROR_INDEX[tr.NOSE] == 0
    assert sorted(tr.MIRROR_INDEX) == list(range(tr.N_LANDMARKS))
    back = tr.unmirror(mirror_reading(lm))
    assert np.allclose(back.image, lm.image) and np.allclose(back.world, lm.world)
    assert np.allclose(back.visibility, lm.visibility)
    # as it came, the mirror image's left wrist is the picture's right wrist reflected (a
    # figure facing the camera still does so in a mirror, with its hands exchanged)
    wrist = mirror_reading(lm).image[0, tr.LEFT_WRIST, 0]
    assert wrist == 640 - lm.image[0, tr.RIGHT_WRIST, 0]


def test_the_mirror_reading_averages_depth_where_both_face_the_same_way():
    lm = standing(frames=2)
    world_a, world_b = lm.world.copy(), lm.world.copy()
    world_a[:, tr.LEFT_WRIST, 2] = -0.30  # one reading has the wrist too near the camera,
    world_b[:, tr.LEFT_WRIST, 2] = -0.10  # the other too far: the truth is between
    image_b = lm.image + 4.0
    direct = tr.Landmarks(lm.image, world_a, lm.visibility, lm.found, lm.size, lm.fps)
    mirrored = tr.Landmarks(image_b, world_b, lm.visibility, lm.found, lm.size, lm.fps)
    both = tr.combine_mirrored(direct, mirrored)
    assert np.allclose(both.world[:, tr.LEFT_WRIST, 2], -0.20)
    assert np.allclose(both.image, lm.image)  # the picture's own image landmarks
    # a frame only one of the two found keeps that one's reading
    found = np.array([True, False])
    missed = tr.Landmarks(lm.image, world_a, lm.visibility * found[:, None], found, lm.size)
    one = tr.combine_mirrored(missed, mirrored)
    assert one.found.all() and np.allclose(one.world[1], world_b[1])
    assert np.allclose(one.image[1], image_b[1])


def test_a_mirror_reading_that_faces_the_other_way_is_not_averaged():
    lm = standing()
    # the same picture read as a back view: left and right named the other way round and
    # the depths reflected (the body turned round behind the same silhouette)
    world = lm.world[:, tr.MIRROR_INDEX].copy()
    world[..., 2] *= -1
    back = tr.Landmarks(
        lm.image[:, tr.MIRROR_INDEX], world, lm.visibility, lm.found, lm.size, lm.fps
    )
    assert abs(tr.trace_clip(back).frames[0].yaw_deg) > 150
    both = tr.combine_mirrored(lm, back)
    assert np.allclose(both.world, lm.world) and np.allclose(both.image, lm.image)
    assert abs(tr.trace_clip(both).frames[0].yaw_deg) < 1
