"""Every command: its Edit ▸ Undo text, what it does, its undo and redo, its merging."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.core.pose import Pose
from stickanimator.core.project import rescale_frame
from stickanimator.document import Change, EditResult, MergeId
from stickanimator.io.stickfile import dumps_project

from .conftest import TORSO, figure, limb_strokes


def saved(doc) -> str:
    return dumps_project(doc.project)


def with_keys(doc, keys: dict[int, Pose]) -> None:
    """Start a test from given keys (pasted, then the stack cleared so undo stops there)."""
    doc.paste_keys(keys)
    doc.undo_stack.clear()


def top(doc):
    return doc.undo_stack.command(doc.undo_stack.count() - 1)


def check_round_trip(doc, edit, text: str):
    """The edit pushes one command with `text`; undo gives back the same bytes, redo too."""
    before = saved(doc)
    count = doc.undo_stack.count()
    result = edit(doc)
    assert result.accepted, result.reason
    assert doc.undo_stack.count() == count + 1
    assert doc.undo_stack.text(count) == text
    after = saved(doc)
    assert after != before
    doc.undo_stack.undo()
    assert saved(doc) == before
    doc.undo_stack.redo()
    assert saved(doc) == after
    return top(doc)


# -- texts and round trips ------------------------------------------------------------------------
EDITS = [
    ("Draw Right Arm", lambda d: d.add_stroke(20, limb_strokes()[1])),
    ("Move Left Arm Point", lambda d: d.move_point(0, "left_arm", 4, (60.0, 10.0))),
    ("Move Torso Point", lambda d: d.move_point(15, "torso", 1, (5.0, 70.0))),
    ("Move Eyes", lambda d: d.set_eyes(0, (0.5, -0.5))),
    ("Erase Right Leg", lambda d: d.erase_part(0, "right_leg")),
    ("Clear Pose", lambda d: d.clear_pose(10)),
    ("Swap Left and Right Arms", lambda d: d.swap_sides(10, "arms")),
    ("Swap Left and Right Legs", lambda d: d.swap_sides(0, "legs")),
    ("Set Left Leg Depth", lambda d: d.set_depth(0, "left_leg", 2, 1)),
    ("Add Key", lambda d: d.add_key(5)),
    ("Delete Key", lambda d: d.delete_keys([10])),
    ("Delete 2 Keys", lambda d: d.delete_keys([0, 10, 11])),
    ("Delete 3 Keys", lambda d: d.delete_keys(range(100))),
    ("Move Key", lambda d: d.move_key(10, 12)),
    ("Move 2 Keys", lambda d: d.move_keys([0, 10], 3)),
    ("Duplicate Key", lambda d: d.duplicate_key(0, 30)),
    ("Paste Key", lambda d: d.paste_keys({40: figure(3)})),
    ("Paste 2 Keys", lambda d: d.paste_keys({40: figure(3), 41: figure(4)})),
    ("Change Frame Rate", lambda d: d.set_settings(fps=24)),
    ("Change Duration", lambda d: d.set_settings(duration_frames=300)),
    ("Change Interpolation", lambda d: d.set_settings(interpolation="linear")),
    ("Change Proportions", lambda d: d.set_settings(proportions="cartoon")),
    ("Turn Root Motion Off", lambda d: d.set_settings(root_motion=False)),
    ("Change Settings", lambda d: d.set_settings(fps=60, interpolation="bspline")),
]


@pytest.mark.parametrize("text, edit", EDITS, ids=[t for t, _ in EDITS])
def test_text_and_round_trip(doc, text, edit):
    with_keys(doc, {0: figure(), 10: figure(20), 20: figure(3).without_part("right_arm")})
    check_round_trip(doc, edit, text)


def test_draw_stroke_commands_name_each_part(doc):
    names = []
    for stroke in [TORSO, *limb_strokes()]:
        result = doc.add_stroke(0, stroke)
        assert result.accepted, result.reason
        names.append(doc.undo_stack.text(doc.undo_stack.count() - 1))
    assert names == [
        "Draw Torso",
        "Draw Left Arm",
        "Draw Right Arm",
        "Draw Left Leg",
        "Draw Right Leg",
    ]
    refused = doc.add_stroke(0, limb_strokes()[0])
    assert not refused.accepted and "complete" in refused.reason
    assert doc.undo_stack.count() == 5


def test_stroke_at_an_in_between_makes_a_key_in_the_same_command(doc):
    with_keys(
        doc, {0: figure().without_part("right_leg"), 20: figure(10).without_part("right_leg")}
    )
    in_between = doc.pose_at(10)
    result = doc.add_stroke(10, limb_strokes()[3] + in_between.part("torso")[4])
    assert result.accepted, result.reason
    assert doc.key_frames() == [0, 10, 20]
    assert doc.undo_stack.count() == 1
    key = doc.key(10)
    np.testing.assert_allclose(key.part("torso"), in_between.part("torso"))
    doc.undo_stack.undo()
    assert doc.key_frames() == [0, 20]


def test_first_stroke_with_no_keys_uses_an_empty_figure(doc):
    assert doc.add_stroke(3, TORSO).accepted
    assert doc.key_frames() == [3]
    assert doc.key(3).drawn.tolist() == [True, False, False, False, False]


def test_refused_stroke_pushes_nothing(doc):
    result = doc.add_stroke(0, [[300.0, 300.0], [400.0, 400.0]])
    assert not result.accepted and result.reason
    assert doc.undo_stack.count() == 0 and doc.key_frames() == []


def test_move_point_at_an_in_between_creates_the_key(doc):
    with_keys(doc, {0: figure(), 20: figure(10)})
    assert doc.move_point(10, "right_arm", 4, (-70.0, 0.0))
    assert doc.key_frames() == [0, 10, 20]
    assert doc.undo_stack.count() == 1
    np.testing.assert_allclose(doc.key(10).part("right_arm")[4], (-70.0, 0.0))


def test_move_point_keeps_the_figure_joined(doc):
    with_keys(doc, {0: figure()})
    doc.move_point(0, "torso", 1, (3.0, 75.0))
    pose = doc.key(0)
    np.testing.assert_allclose(pose.part("left_arm")[0], (3.0, 75.0))
    np.testing.assert_allclose(pose.part("right_arm")[0], (3.0, 75.0))


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda d: d.move_point(0, "tail", 0, (0, 0)), "not a part"),
        (lambda d: d.move_point(0, "left_arm", 7, (0, 0)), "points 0 to 4"),
        (lambda d: d.move_point(0, "left_arm", 2, (np.nan, 0)), "finite"),
        (lambda d: d.move_point(999, "left_arm", 2, (0, 0)), "outside the animation"),
        (lambda d: d.move_point(0, "left_arm", 2, d.key(0).part("left_arm")[2]), "Nothing changed"),
        (lambda d: d.erase_part(5, "left_leg"), "not drawn"),
        (lambda d: d.set_depth(5, "torso", 0, 1), "not drawn"),
        (lambda d: d.set_depth(0, "torso", 4, 1), "segments 0 to 3"),
        (lambda d: d.set_depth(0, "torso", 0, 2), "-1, 0 or 1"),
        (lambda d: d.swap_sides(0, "eyes"), "not a pair"),
        (lambda d: d.set_eyes(0, (np.inf, 0)), "finite"),
        (lambda d: d.add_key(0), "already a key"),
        (lambda d: d.delete_keys([3, 4]), "no key"),
        (lambda d: d.move_key(3, 4), "not a key"),
        (lambda d: d.move_key(0, 0), "Nothing changed"),
        (lambda d: d.move_key(0, 180), "outside"),
        (lambda d: d.move_keys([0, 10], -1), "outside"),
        (lambda d: d.duplicate_key(0, 0), "onto itself"),
        (lambda d: d.duplicate_key(0, -1), "outside"),
        (lambda d: d.duplicate_key(1, 2), "not a key"),
        (lambda d: d.paste_keys({500: figure()}), "outside"),
        (lambda d: d.set_settings(), "Nothing changed"),
        (lambda d: d.set_settings(fps=30), "Nothing changed"),
        (lambda d: d.set_mapping({"head": ["Head"]}), "default avatar"),
    ],
)
def test_refusals_push_nothing_and_say_why(doc, edit, words):
    partial = figure().without_part("left_leg").without_part("torso")
    with_keys(doc, {0: figure(), 5: partial, 10: figure(5)})
    before = saved(doc)
    result = edit(doc)
    assert isinstance(result, EditResult)
    assert not result.accepted and not result
    assert words in result.reason
    assert doc.undo_stack.count() == 0
    assert saved(doc) == before


def test_bad_setting_values_raise_value_error(doc):
    with pytest.raises(ValueError):
        doc.set_settings(fps=0)
    with pytest.raises(ValueError):
        doc.set_settings(interpolation="cubic")
    with pytest.raises(ValueError):
        doc.set_settings(tempo=3)
    for bad in (True, 2.5, float("inf"), float("nan"), "30"):
        with pytest.raises(ValueError):
            doc.set_settings(fps=bad)
    with pytest.raises(ValueError):
        doc.set_settings(root_motion=1)
    assert doc.undo_stack.count() == 0
    assert doc.set_settings(fps=np.int64(24), duration_frames=90.0)
    assert doc.settings.fps == 24 and type(doc.settings.fps) is int
    assert type(doc.settings.duration_frames) is int


# -- keys onto keys --------------------------------------------------------------------------------
def test_move_key_onto_a_key_replaces_it_and_undo_restores(doc):
    a, b = figure(), figure(30)
    with_keys(doc, {0: a, 10: b})
    result = doc.move_key(0, 10)
    assert result and "Replaced the key on frame 10" in result.reason
    assert doc.key_frames() == [10] and doc.key(10) == a
    doc.undo_stack.undo()
    assert doc.key(0) == a and doc.key(10) == b


def test_move_keys_through_each_other(doc):
    poses = {10: figure(1), 11: figure(2), 12: figure(3), 20: figure(4)}
    with_keys(doc, poses)
    assert doc.move_keys([10, 11, 12], 1)  # each lands on the next one's old frame
    assert doc.key_frames() == [11, 12, 13, 20]
    assert [doc.key(f) for f in (11, 12, 13)] == [poses[10], poses[11], poses[12]]
    result = doc.move_keys([11, 12, 13], 7)  # 13 lands on 20, which is not moving
    assert "frame 20" in result.reason
    assert doc.key_frames() == [18, 19, 20] and doc.key(20) == poses[12]
    doc.undo_stack.undo()
    doc.undo_stack.undo()
    assert {f: doc.key(f) for f in doc.key_frames()} == poses


def test_duplicate_and_paste_replace_occupants(doc):
    a, b = figure(), figure(30)
    with_keys(doc, {0: a, 10: b})
    assert "frame 10" in doc.duplicate_key(0, 10).reason
    assert doc.key(10) == a
    doc.undo_stack.undo()
    assert doc.key(10) == b
    result = doc.paste_keys({10: figure(7), 179: figure(8), 180: figure(9), 400: figure(1)})
    assert "2 keys past the end" in result.reason
    assert doc.key_frames() == [0, 10, 179]
    assert doc.undo_stack.text(doc.undo_stack.count() - 1) == "Paste 2 Keys"


def test_fps_change_rescales_keys_and_keeps_the_later_on_collision(doc):
    poses = {0: figure(0), 1: figure(1), 2: figure(2), 3: figure(3), 179: figure(4)}
    with_keys(doc, poses)
    result = doc.set_settings(fps=10)
    assert result
    # round(f / 3): 0->0, 1->0 (1 wins), 2->1, 3->1 (3 wins); 179 -> 60 clamped to 59
    assert doc.frame_count == 60 and doc.settings.fps == 10
    assert doc.key_frames() == [0, 1, 59]
    assert doc.key(0) == poses[1] and doc.key(1) == poses[3] and doc.key(59) == poses[179]
    doc.undo_stack.undo()
    assert {f: doc.key(f) for f in doc.key_frames()} == poses and doc.frame_count == 180


def test_fps_change_with_explicit_duration(doc):
    with_keys(doc, {0: figure(), 100: figure(3), 150: figure(4)})
    doc.set_settings(fps=60, duration_frames=250)
    assert doc.frame_count == 250
    assert doc.key_frames() == [0, 200]  # 300 is past the end: dropped


def test_rescale_frame_rounds_halves_up():
    assert [rescale_frame(f, 2, 1) for f in range(6)] == [0, 1, 1, 2, 2, 3]
    assert rescale_frame(179, 30, 60) == 358


def test_shorter_duration_drops_keys_and_undo_restores(doc):
    poses = {0: figure(), 100: figure(3), 150: figure(4)}
    with_keys(doc, poses)
    result = doc.set_settings(duration_frames=120)
    assert result.reason == "Removed 1 key past the new end; Ctrl+Z restores them."
    assert doc.key_frames() == [0, 100]
    doc.undo_stack.undo()
    assert doc.key_frames() == [0, 100, 150]


# -- merging: only within one live gesture -------------------------------------------------------
def test_eye_edits_on_one_frame_merge_within_one_gesture(doc):
    with_keys(doc, {0: figure()})
    before = saved(doc)
    with doc.gesture():
        for x in (0.1, 0.2, 0.3):
            doc.set_eyes(0, (x, 0.0))
    assert doc.undo_stack.count() == 1
    assert top(doc).id() == MergeId.EYES
    np.testing.assert_allclose(doc.key(0).eyes, (0.3, 0.0))
    doc.undo_stack.undo()
    assert saved(doc) == before


def test_two_separate_eye_drags_are_two_undo_steps(doc):
    """Each eye drag ends in one set_eyes on release: two drags on one frame must undo
    one at a time."""
    with_keys(doc, {0: figure()})
    doc.set_eyes(0, (0.2, 0.0))
    doc.set_eyes(0, (0.5, 0.1))
    assert doc.undo_stack.count() == 2
    doc.undo_stack.undo()
    np.testing.assert_allclose(doc.key(0).eyes, (0.2, 0.0))


def test_eye_edits_at_an_in_between_merge_and_undo_removes_the_key(doc):
    with_keys(doc, {0: figure(), 20: figure(4)})
    with doc.gesture():
        doc.set_eyes(10, (0.5, 0.5))
        doc.set_eyes(10, (0.7, 0.5))
    assert doc.undo_stack.count() == 1 and doc.is_key(10)
    doc.undo_stack.undo()
    assert not doc.is_key(10)


def test_eye_edits_on_other_frames_do_not_merge(doc):
    with_keys(doc, {0: figure(), 10: figure(3)})
    with doc.gesture():
        doc.set_eyes(0, (0.1, 0.0))
        doc.set_eyes(10, (0.1, 0.0))
    assert doc.undo_stack.count() == 2


def test_eye_edits_merging_back_to_the_start_leave_no_command(doc):
    with_keys(doc, {0: figure()})
    with doc.gesture():
        doc.set_eyes(0, (0.4, 0.0))
        doc.set_eyes(0, (0.0, 0.0))
    assert doc.undo_stack.count() == 0


def test_two_gestures_do_not_merge_with_each_other(doc):
    with_keys(doc, {0: figure()})
    for x in (0.1, 0.6):
        with doc.gesture():
            doc.set_eyes(0, (x, 0.0))
    assert doc.undo_stack.count() == 2


def test_fps_control_merges_from_the_first_state_within_one_gesture(doc):
    poses = {0: figure(), 1: figure(1), 90: figure(2)}
    with_keys(doc, poses)
    with doc.gesture():
        for fps in (29, 28, 10, 30):  # down past a collision and back
            doc.set_settings(fps=fps)
    assert doc.undo_stack.count() == 0  # back where it started: no command left
    assert {f: doc.key(f) for f in doc.key_frames()} == poses
    with doc.gesture():
        doc.set_settings(fps=20)
        doc.set_settings(fps=60)
    assert doc.undo_stack.count() == 1
    assert doc.key_frames() == [0, 2, 180] and doc.frame_count == 360
    doc.undo_stack.undo()
    assert {f: doc.key(f) for f in doc.key_frames()} == poses


def test_duration_control_merge_brings_dropped_keys_back(doc):
    with_keys(doc, {0: figure(), 150: figure(2)})
    with doc.gesture():
        doc.set_settings(duration_frames=100)
        assert doc.key_frames() == [0]
        doc.set_settings(duration_frames=200)
    assert doc.undo_stack.count() == 1
    assert doc.key_frames() == [0, 150] and doc.frame_count == 200
    doc.undo_stack.undo()
    assert doc.frame_count == 180 and doc.key_frames() == [0, 150]


def test_two_settings_dialog_oks_are_two_undo_steps(doc):
    """The settings dialog sends its changes once, on OK: two OKs are two decisions."""
    with_keys(doc, {0: figure()})
    doc.set_settings(fps=24)
    doc.set_settings(fps=12)
    assert doc.undo_stack.count() == 2
    doc.undo_stack.undo()
    assert doc.settings.fps == 24


def test_discrete_settings_do_not_merge(doc):
    with doc.gesture():
        doc.set_settings(interpolation="linear")
        doc.set_settings(interpolation="bspline")
        doc.set_settings(fps=24)
        doc.set_settings(duration_frames=100)
    assert doc.undo_stack.count() == 4


def test_no_merge_into_the_saved_command(doc, tmp_path):
    with_keys(doc, {0: figure()})
    with doc.gesture():
        doc.set_eyes(0, (0.1, 0.0))
        doc.save(tmp_path / "a.stick")
        doc.set_eyes(0, (0.2, 0.0))
    assert doc.undo_stack.count() == 2
    doc.undo_stack.undo()
    assert not doc.is_dirty


def test_merge_ids_are_one_enum():
    assert {m.name for m in MergeId} == {"EYES", "FPS", "DURATION", "REFERENCE"}
    assert len({int(m) for m in MergeId}) == len(MergeId)


# -- the change signal -----------------------------------------------------------------------------
def test_change_names_the_frames(doc, qtbot):
    with_keys(doc, {0: figure(), 10: figure(2)})
    seen: list[Change] = []
    doc.changed.connect(seen.append)
    doc.move_key(0, 5)
    assert seen == [Change(keys=frozenset({0, 5})), Change(file=True)]  # now dirty
    doc.set_settings(interpolation="linear")
    assert seen[-1] == Change(keys=frozenset(), settings=True)
    doc.set_settings(fps=60)
    assert seen[-1] == Change(keys=None, settings=True)
    doc.undo_stack.undo()
    assert seen[-1] == Change(keys=None, settings=True)
    assert Change(keys=None).touches_frame(3) and not Change().touches_frame(3)


def test_evaluation_follows_every_edit(doc):
    from stickanimator.core.animation import Evaluator

    with_keys(doc, {0: figure(), 30: figure(40)})
    doc.stick3d_at(15)  # evaluate everything once, so later edits update in place
    doc.move_point(30, "left_arm", 4, (80.0, 40.0))
    doc.add_key(50)
    doc.move_key(0, 5)
    doc.set_settings(interpolation="linear")
    doc.undo_stack.undo()
    fresh = Evaluator(doc.project.keys, doc.frame_count, "spline", "adult")
    for frame in (0, 3, 10, 20, 40, 60, 179):
        assert doc.pose_at(frame) == fresh.pose_at(frame), frame
        np.testing.assert_allclose(doc.stick3d_at(frame), fresh.stick3d_at(frame), equal_nan=True)


def test_queries_outside_the_animation_are_clamped(doc):
    with_keys(doc, {0: figure(), 179: figure(9)})
    assert doc.pose_at(-5) == doc.key(0)
    assert doc.pose_at(10_000) == doc.key(179)
    assert doc.stick3d_at(10_000).shape == (5, 5, 3)


def test_clearing_the_only_key_still_evaluates(doc):
    """A user clears the only pose: every frame is a head without parts."""
    with_keys(doc, {0: figure()})
    assert doc.clear_pose(0)
    assert doc.pose_at(5).drawn_count == 0
    assert np.isnan(doc.stick3d_at(5)).all()


def test_key_frames_follow_every_kind_of_change(doc, monkeypatch):
    """key_frames() is kept sorted between changes (views ask on every playback frame), so
    it must be renewed by key edits, undo, settings that drop or move keys, and new/open."""
    import stickanimator.document.document as document_module

    pose = figure()
    with_keys(doc, {40: pose, 10: pose})
    assert doc.key_frames() == [10, 40]
    calls = []
    monkeypatch.setattr(
        document_module, "sorted", lambda v: (calls.append(1), sorted(v))[1], raising=False
    )
    doc.key_frames()
    doc.key_frames().append(99)  # a copy: the caller cannot change the document's list
    assert doc.key_frames() == [10, 40]
    assert calls == []  # asked again without a change: nothing sorted
    doc.move_key(40, 5)
    assert doc.key_frames() == [5, 10]
    doc.undo_stack.undo()
    assert doc.key_frames() == [10, 40]
    doc.set_settings(duration_frames=30)  # drops the key on 40
    assert doc.key_frames() == [10]
    doc.undo_stack.undo()
    doc.set_settings(fps=60)  # keys keep their timing
    assert doc.key_frames() == [20, 80]
    doc.new()
    assert doc.key_frames() == []
