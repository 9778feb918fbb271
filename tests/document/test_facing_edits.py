"""Facing through the document: a profile walk drawn stroke by stroke, Swap and Back turning the
avatar round, set_facing swapping the names to agree, limb names from the keys either side, and
the whole-pose edits (set_pose, mirror, paste limb) as single undoable commands."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.facing import BACK, RIGHT, side_votes
from stickanimator.core.kinematics import mirrored, translated
from stickanimator.io.stickfile import dumps_project

from ..core.mocap import relative_depth
from .conftest import TORSO, limb_strokes

SHOULDER, HIP = (0.0, 71.25), (0.0, 0.0)
STRIDE, KEY_STEP = 60, 15  # a stride every 60 frames, a key every 15: contact, passing, ...


def poly(*corners, n: int = 12) -> np.ndarray:
    c = np.asarray(corners, dtype=float)
    t = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))]
    s = np.linspace(0.0, t[-1], n)
    return np.c_[np.interp(s, t, c[:, 0]), np.interp(s, t, c[:, 1])]


def chain(root, lengths, angles) -> np.ndarray:
    """Corners of a limb from `root`: bones of `lengths` at `angles` (degrees from straight
    down, positive toward the screen's right)."""
    points = [np.asarray(root, dtype=float)]
    for length, angle in zip(lengths, np.radians(angles), strict=True):
        points.append(points[-1] + length * np.array([np.sin(angle), -np.cos(angle)]))
    return poly(*points)


def walk_strokes(swing: float) -> list[np.ndarray]:
    """A key of a walk seen from the side, facing the screen's right, with true bone lengths:
    legs `swing` degrees either side of straight down with the knees bent forward (the shin
    behind the thigh), arms swinging against them with the elbows bent back (the forearm
    ahead). Drawn torso, arm, leg, arm, leg."""
    arm = -0.6 * swing
    return [
        TORSO,
        chain(SHOULDER, (32, 30), (arm, arm + 30)),
        chain(HIP, (52, 50), (swing, swing - 20)),
        chain(SHOULDER, (32, 30), (-arm, -arm + 30)),
        chain(HIP, (52, 50), (-swing, -swing - 20)),
    ]


def draw(doc, frame: int, strokes) -> None:
    if doc.key_frames():
        assert doc.clear_pose(frame).accepted  # a new key, empty, to draw on
    for stroke in strokes:
        result = doc.add_stroke(frame, stroke)
        assert result.accepted, result.reason


def draw_walk(doc) -> list[int]:
    frames = list(range(0, 2 * STRIDE + 1, KEY_STEP))  # two strides
    for f in frames:
        draw(doc, f, walk_strokes(25.0 * np.cos(2 * np.pi * f / STRIDE)))
    return frames


def joints(session, role: str) -> list[int]:
    avatar, mapping = session.avatar, session.mapping
    names = avatar.skeleton.names
    return [names.index(n) for n in mapping.names(avatar.skeleton)[role]]


def hips_yaw(session, world: np.ndarray) -> np.ndarray:
    left, right = joints(session, "left_leg")[0], joints(session, "right_leg")[0]
    across = world[:, left] - world[:, right]
    return np.degrees(np.arctan2(-across[:, 2], across[:, 0]))


def test_a_profile_walk_drawn_stroke_by_stroke_walks_along_its_facing(doc):
    frames = draw_walk(doc)
    # the facing is guessed as profile, toward the side the knees point
    assert np.all(doc.evaluator.key_facing == RIGHT)
    # the legs pass each other: the left foot is ahead at one contact and behind at the next
    ahead = np.array([doc.key(f).part("left_leg")[4, 0] for f in frames])
    other = np.array([doc.key(f).part("right_leg")[4, 0] for f in frames])
    contacts = ahead[::2]  # frames 0, 30, 60, ...
    assert np.all(np.sign(contacts) == np.resize([1, -1], len(contacts)))
    assert np.all(np.sign(other[::2]) == -np.sign(contacts))
    # the avatar turns to the screen's right and swings its feet along its facing (x)
    session = doc.avatar_session
    world = session.motion().world_positions
    assert np.all(np.abs(hips_yaw(session, world) - RIGHT) <= 20.0)
    hips = (
        world[:, joints(session, "left_leg")[0]] / 2 + world[:, joints(session, "right_leg")[0]] / 2
    )
    feet = {s: world[:, joints(session, f"{s}_leg")[-1]] - hips for s in ("left", "right")}
    leg = float(np.linalg.norm(feet["left"][0]))
    for foot in feet.values():
        # forward and back along the facing (the drawing swings a foot by half a leg), not
        # sideways
        assert np.ptp(foot[:, 0]) > 0.4 * leg
        assert np.ptp(foot[:, 2]) < 0.25 * np.ptp(foot[:, 0])
    # the feet never cross the body's midline sideways (the avatar's left is -z facing +x)
    assert np.all(feet["left"][:, 2] < 0) and np.all(feet["right"][:, 2] > 0)
    # and the left foot is ahead where the drawing has it ahead
    at_keys = feet["left"][frames, 0] - feet["right"][frames, 0]
    assert np.all(np.sign(at_keys[::2]) == np.sign(contacts))


def front_figure(doc, frame: int = 0) -> None:
    draw(doc, frame, [TORSO, *limb_strokes(8.0)])


def test_swapping_both_pairs_on_a_front_key_turns_the_avatar_round_uncrossed(doc):
    front_figure(doc)
    session = doc.avatar_session
    assert abs(hips_yaw(session, session.motion().world_positions)[0]) <= 20.0
    doc.swap_sides(0, "arms")
    doc.swap_sides(0, "legs")
    world = session.motion().world_positions[0]
    assert abs(hips_yaw(session, world[None])[0]) >= 160.0
    # the left arm is drawn on the screen's left now, and the avatar's left shoulder and
    # hand are there too: nothing crosses
    for index in (0, -1):
        assert world[joints(session, "left_arm")[index], 0] < 0
        assert world[joints(session, "right_arm")[index], 0] > 0


def test_a_figure_drawn_from_behind_and_marked_back_is_the_front_pose_mirrored(doc, qapp):
    from stickanimator.document import ProjectDocument

    front_figure(doc)
    behind = ProjectDocument()
    try:
        # the same pose seen from behind: the drawing mirrored, named by screen side
        strokes = [TORSO, *limb_strokes(8.0)]
        draw(behind, 0, [s * [-1.0, 1.0] for s in strokes])
        assert side_votes(behind.key(0).parts[None])[0] > 0  # named as if facing the viewer
        before = dumps_project(behind.project)
        result = behind.set_facing(0, BACK)
        assert result.accepted
        assert behind.undo_stack.undoText() == "Set Facing (Left and Right Swapped)"
        assert behind.key(0).facing == BACK
        f3, b3 = doc.stick3d_at(0)[None], behind.stick3d_at(0)[None]
        assert np.allclose(b3[..., 0], -f3[..., 0], atol=1e-9)
        assert np.allclose(b3[..., 1], f3[..., 1], atol=1e-9)
        assert np.allclose(relative_depth(b3), -relative_depth(f3), atol=1e-6)
        after = dumps_project(behind.project)
        assert '"facing": 180.0' in after
        behind.undo_stack.undo()
        assert dumps_project(behind.project) == before
        behind.undo_stack.redo()
        assert dumps_project(behind.project) == after
        # back to Auto: the guess (the names say back now) and no second swap
        assert behind.set_facing(0, None).accepted
        assert behind.key(0).facing is None
        assert abs(behind.evaluator.key_facing[0]) == BACK
    finally:
        behind.autosave.discard()
        behind.deleteLater()


def test_turning_a_key_within_its_half_leaves_the_names(doc):
    front_figure(doc)
    names = doc.key(0).parts.copy()
    assert doc.set_facing(0, 45.0).accepted
    assert doc.undo_stack.undoText() == "Set Facing"
    assert np.array_equal(doc.key(0).parts, names, equal_nan=True)
    refused = doc.set_facing(0, float("nan"))
    assert not refused.accepted and "finite" in refused.reason


def test_an_arm_drawn_from_the_hand_by_the_hip_is_an_arm(doc):
    draw(doc, 0, [TORSO])
    hand_first = poly((8.0, 4.0), (20.0, 40.0), SHOULDER)
    result = doc.add_stroke(0, hand_first)
    assert result.accepted and result.part in ("left_arm", "right_arm")


def test_a_stroke_at_a_key_with_neighbours_takes_the_name_of_the_limb_it_continues(doc):
    """The legs swing through each other: at the third key the left leg (ahead at the first)
    is behind. Screen side would name the leg ahead "left" again; the keys before it carry
    the left leg on backwards, so it keeps its name."""
    for frame, swing in ((0, 25.0), (10, 10.0), (20, -5.0)):
        draw(doc, frame, walk_strokes(swing))
    ahead = {
        f: doc.key(f).part("left_leg")[1, 0] - doc.key(f).part("right_leg")[1, 0]
        for f in (0, 10, 20)
    }
    assert ahead[0] > 0 and ahead[10] > 0 and ahead[20] < 0
    # a single key has no neighbours: screen side decides there (left on the screen's right)
    single = doc.key(0)
    assert single.part("left_leg")[1, 0] > single.part("right_leg")[1, 0]


@pytest.mark.parametrize(
    "edit, text",
    [
        (lambda d: d.set_pose(0, translated(d.key(0), (30.0, 5.0)), "move_figure"), "Move Figure"),
        (lambda d: d.mirror_pose(0), "Mirror Pose"),
        (
            lambda d: d.paste_limb(0, "right_arm", d.key(0).part("left_arm"), mirror=True),
            "Paste Right Arm",
        ),
        (lambda d: d.set_facing(0, RIGHT), "Set Facing"),
    ],
)
def test_each_pose_edit_is_one_command_undone_and_redone_to_the_same_bytes(doc, edit, text):
    front_figure(doc)
    count, before = doc.undo_stack.count(), dumps_project(doc.project)
    assert edit(doc).accepted
    assert doc.undo_stack.count() == count + 1 and doc.undo_stack.undoText() == text
    after = dumps_project(doc.project)
    assert after != before
    doc.undo_stack.undo()
    assert dumps_project(doc.project) == before
    doc.undo_stack.redo()
    assert dumps_project(doc.project) == after


def test_mirror_pose_exchanges_the_limbs_across_the_torso(doc):
    front_figure(doc)
    pose = doc.key(0)
    assert doc.mirror_pose(0).accepted
    assert doc.key(0) == mirrored(pose)
    assert np.allclose(doc.key(0).part("left_arm")[:, 0], -pose.part("right_arm")[:, 0])


def test_pose_edits_refuse_bad_requests_and_change_nothing(doc):
    front_figure(doc)
    count = doc.undo_stack.count()
    assert not doc.set_pose(999, doc.key(0)).accepted
    assert not doc.set_pose(0, "a pose").accepted  # type: ignore[arg-type]
    assert doc.set_pose(0, doc.key(0)).unchanged
    assert not doc.paste_limb(0, "torso", doc.key(0).part("left_arm")).accepted
    assert not doc.paste_limb(0, "left_leg", np.full((5, 2), np.nan)).accepted
    assert not doc.mirror_pose(-1).accepted
    assert doc.undo_stack.count() == count
