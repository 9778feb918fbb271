"""Editing like a rig: FK keeps lengths, IK reaches, the root handle, mirror, limb paste."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.kinematics import (
    mirrored,
    reached,
    rotated,
    stretched,
    transformed,
    with_limb_shape,
)
from stickanimator.core.pose import PART_NAMES

from .figures import figure


def segment_lengths(pose) -> np.ndarray:
    return np.linalg.norm(np.diff(pose.parts, axis=1), axis=2)


def neck_offset(pose) -> np.ndarray:
    return pose.head_center - pose.part("torso")[0]


def bend(points) -> float:
    a, b = points[2] - points[0], points[4] - points[2]
    return float(np.sign(a[0] * b[1] - a[1] * b[0]))


POSE = figure()
rng = np.random.default_rng(7)
DRAGS = [(part, index) for part in PART_NAMES for index in range(5)]


@pytest.mark.parametrize("part, index", DRAGS)
def test_an_fk_drag_keeps_every_segment_length_and_the_figure_joined(part, index):
    target = POSE.part(part)[index] + rng.normal(0, 40, 2)
    out = rotated(POSE, part, index, target)
    assert np.allclose(segment_lengths(out), segment_lengths(POSE), atol=1e-9)
    torso = out.part("torso")
    for limb, attach in (("left_arm", 1), ("right_arm", 1), ("left_leg", 4), ("right_leg", 4)):
        assert np.allclose(out.part(limb)[0], torso[attach], atol=1e-9)
    # the head keeps its distance from the neck: it follows it
    assert np.linalg.norm(neck_offset(out)) == pytest.approx(np.linalg.norm(neck_offset(POSE)))


def test_an_fk_drag_points_the_segment_at_the_target():
    target = np.array([120.0, 40.0])
    out = rotated(POSE, "left_arm", 2, target)
    pivot = POSE.part("left_arm")[1]
    got = out.part("left_arm")[2] - pivot
    want = target - pivot
    assert got @ want / (np.linalg.norm(got) * np.linalg.norm(want)) == pytest.approx(1.0)
    assert np.allclose(out.part("left_arm")[:2], POSE.part("left_arm")[:2])  # parents stay


def test_dragging_the_neck_carries_the_head_and_the_pelvis_moves_the_whole_figure():
    out = rotated(POSE, "torso", 0, POSE.part("torso")[0] + [30.0, -5.0])

    def angle(v):
        return np.arctan2(v[1], v[0])

    turn = angle(out.part("torso")[0] - out.part("torso")[1]) - angle(
        POSE.part("torso")[0] - POSE.part("torso")[1]
    )
    assert abs(turn) > 0.1
    # the head turned about the same joint by the same angle: it sits on the neck as before
    assert angle(neck_offset(out)) - angle(neck_offset(POSE)) == pytest.approx(turn)
    moved = rotated(POSE, "torso", 4, POSE.part("torso")[4] + [50.0, 20.0])
    assert np.allclose(moved.parts - POSE.parts, [50.0, 20.0])
    assert np.allclose(moved.head_center - POSE.head_center, [50.0, 20.0])


@pytest.mark.parametrize("part", ["left_arm", "right_arm", "left_leg", "right_leg"])
def test_ik_reaches_a_reachable_target_keeping_lengths_and_the_bend(part):
    pose = rotated(POSE, part, 3, POSE.part(part)[3] + [15.0, 10.0])  # give it a bend
    pts = pose.part(part)
    reach = np.linalg.norm(pts[2] - pts[0]) + np.linalg.norm(pts[4] - pts[2])
    for _ in range(20):
        direction = rng.normal(size=2)
        target = pts[0] + direction / np.linalg.norm(direction) * rng.uniform(0.3, 0.95) * reach
        out = reached(pose, part, target)
        assert np.linalg.norm(out.part(part)[4] - target) < 1e-6
        assert np.allclose(segment_lengths(out), segment_lengths(pose), atol=1e-9)
        if bend(pts) != 0:
            assert bend(out.part(part)) == bend(pts)


def test_ik_out_of_reach_straightens_toward_the_target():
    pts = POSE.part("left_leg")
    far = pts[0] + np.array([0.0, -1000.0])
    out = reached(POSE, "left_leg", far)
    leg = out.part("left_leg")
    assert np.allclose(segment_lengths(out), segment_lengths(POSE), atol=1e-9)
    assert leg[4, 1] < leg[2, 1] < leg[0, 1]
    assert abs(leg[4, 0] - leg[0, 0]) < 1e-6


def test_stretching_an_end_of_the_torso_never_folds_it():
    torso = POSE.part("torso")
    # the pelvis dragged up past the shoulder: the torso shrinks and turns, in order
    out = stretched(POSE, "torso", 4, torso[0] + [0.0, -10.0])
    t = out.part("torso")
    steps = np.diff(t, axis=0)
    assert np.all(steps @ (t[4] - t[0]) > 0)  # every segment still runs neck -> pelvis
    assert np.allclose(out.part("left_leg")[0], t[4]) and np.allclose(out.part("left_arm")[0], t[1])
    assert np.allclose(neck_offset(out), neck_offset(POSE))
    # the neck dragged: the head comes along
    up = stretched(POSE, "torso", 0, torso[0] + [5.0, 30.0])
    assert np.allclose(neck_offset(up), neck_offset(POSE))


def test_the_root_handle_moves_and_turns_the_whole_figure_rigidly():
    out = transformed(POSE, offset=(40.0, -12.0), angle=np.radians(90))
    assert np.allclose(segment_lengths(out), segment_lengths(POSE))
    assert np.allclose(out.part("torso")[4], POSE.part("torso")[4] + [40.0, -12.0])
    neck = out.part("torso")[0] - out.part("torso")[4]
    assert neck[0] < 0 and abs(neck[1]) < 1e-9  # upright turned a quarter anticlockwise
    assert np.linalg.norm(neck_offset(out)) == pytest.approx(np.linalg.norm(neck_offset(POSE)))


def test_mirror_exchanges_the_limbs_across_the_torso_and_twice_is_the_pose():
    pose = rotated(POSE, "left_arm", 4, [150.0, 80.0]).with_depth("left_arm", 0, 1)
    out = mirrored(pose)
    assert out.part("right_arm")[4, 0] == pytest.approx(-pose.part("left_arm")[4, 0])
    assert out.depth[2, 0] == 1 and out.depth[1, 0] == 0
    assert np.allclose(segment_lengths(out)[[1, 2]], segment_lengths(pose)[[2, 1]])
    again = mirrored(out)
    assert np.allclose(again.parts, pose.parts) and np.array_equal(again.depth, pose.depth)


def test_a_pasted_limb_hangs_from_its_joint_mirrored_when_asked():
    shape = POSE.part("left_arm") + [300.0, 300.0]  # copied from anywhere
    out = with_limb_shape(POSE, "right_arm", shape, depth=[1, 0, 0, -1], mirror=True)
    arm = out.part("right_arm")
    assert np.allclose(arm[0], POSE.part("torso")[1])
    assert arm[4, 0] < arm[0, 0]  # a left arm's pose, mirrored onto the right
    assert out.depth[2].tolist() == [1, 0, 0, -1]
    with pytest.raises(ValueError):
        with_limb_shape(POSE, "torso", shape)
