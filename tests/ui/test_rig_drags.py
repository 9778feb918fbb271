"""Editing the figure like a rig, with real mouse events: FK drags keep lengths, Shift
stretches, Ctrl reaches with IK, the root handle moves and turns the whole figure, the head is
dragged by its rim, Mirror Pose and Copy/Paste Limb, and the facing control. Each is one
document command, undone and redone back to the same bytes; a cancelled drag leaves nothing."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt
from PySide6.QtTest import QTest

from stickanimator.core.anatomy import PART_INDEX, PART_NAMES, label_capitalised
from stickanimator.core.facing import BACK, COMMON_FACINGS
from stickanimator.io.stickfile import dumps_project

from .conftest import drag, draw_figure, view_pos

pytestmark = pytest.mark.gui

SHIFT = Qt.KeyboardModifier.ShiftModifier
CTRL = Qt.KeyboardModifier.ControlModifier


def lengths(pose) -> np.ndarray:
    """Every drawn segment's length and the head's distance from the neck."""
    seg = [np.linalg.norm(np.diff(pose.part(n), axis=0), axis=1) for n in PART_NAMES]
    neck = np.linalg.norm(pose.head_center - pose.part("torso")[0])
    return np.r_[np.concatenate(seg), neck]


def undo_redo_same_bytes(doc, before: str) -> None:
    after = dumps_project(doc.project)
    assert after != before
    doc.undo_stack.undo()
    assert dumps_project(doc.project) == before
    doc.undo_stack.redo()
    assert dumps_project(doc.project) == after


def menu_action(window, submenu: str, text: str):
    """The action `text` of Edit ▸ `submenu`, its menu filled as when it is opened."""
    edit = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Edit")
    menu = next(a.menu() for a in edit.actions() if a.text() == submenu)
    menu.aboutToShow.emit()
    return next(a for a in menu.actions() if a.text() == text)


def canvas_delta(view, a: QPoint, b: QPoint) -> np.ndarray:
    return view._canvas(b.toPointF()) - view._canvas(a.toPointF())


@pytest.fixture
def figure(qtbot, window):
    draw_figure(qtbot, window)
    assert window.doc.key(0).drawn_count == 5
    return window


@pytest.mark.parametrize(
    "part, index", [("left_arm", 2), ("left_arm", 4), ("right_leg", 3), ("torso", 1), ("torso", 0)]
)
def test_an_fk_drag_turns_the_segment_and_keeps_every_length(qtbot, figure, part, index):
    doc, view = figure.doc, figure.sketch
    start, before, count = doc.key(0), dumps_project(doc.project), doc.undo_stack.count()
    point = start.parts[PART_INDEX[part], index]
    drag(qtbot, view.viewport(), [view_pos(view, point), view_pos(view, point + (25.0, 18.0))])
    after = doc.key(0)
    assert doc.undo_stack.count() == count + 1
    assert doc.undo_stack.undoText().startswith("Rotate ")
    assert np.allclose(lengths(after), lengths(start), atol=1e-9, rtol=0)
    assert not np.allclose(after.parts[PART_INDEX[part], index], point)
    undo_redo_same_bytes(doc, before)


def test_shift_stretches_a_point_to_where_it_is_dropped(qtbot, figure):
    doc, view = figure.doc, figure.sketch
    start, before = doc.key(0), dumps_project(doc.project)
    elbow = start.part("left_arm")[2]
    a, b = view_pos(view, elbow), view_pos(view, elbow + (20.0, 25.0))
    drag(qtbot, view.viewport(), [a, b], modifier=SHIFT)
    assert doc.undo_stack.undoText() == "Stretch Left Arm"
    assert np.allclose(doc.key(0).part("left_arm")[2], elbow + canvas_delta(view, a, b))
    undo_redo_same_bytes(doc, before)


def test_shift_on_the_pelvis_stretches_the_torso_without_folding_it(qtbot, figure):
    doc, view = figure.doc, figure.sketch
    start = doc.key(0)
    pelvis = start.part("torso")[4]
    # drag the pelvis up past the neck: the torso turns over whole, it never folds
    drag(
        qtbot,
        view.viewport(),
        [view_pos(view, pelvis), view_pos(view, pelvis + (0.0, 60.0))],
        modifier=SHIFT,
    )
    torso = doc.key(0).part("torso")
    steps = np.diff(torso, axis=0)
    # every step goes the same way along the torso (no segment doubles back)
    assert np.all(steps @ (torso[4] - torso[0]) > 0)


def test_ctrl_on_a_hand_reaches_the_target_with_two_bone_ik(qtbot, figure):
    doc, view = figure.doc, figure.sketch
    start, before = doc.key(0), dumps_project(doc.project)
    hand = start.part("left_arm")[4]
    a, b = view_pos(view, hand), view_pos(view, hand + (-20.0, 15.0))
    drag(qtbot, view.viewport(), [a, b], modifier=CTRL)
    after = doc.key(0)
    assert doc.undo_stack.undoText() == "Reach Left Arm"
    assert np.linalg.norm(after.part("left_arm")[4] - (hand + canvas_delta(view, a, b))) <= 1e-6
    assert np.allclose(lengths(after), lengths(start), atol=1e-9, rtol=0)
    undo_redo_same_bytes(doc, before)


def test_the_root_handle_moves_the_whole_figure_and_ctrl_turns_it(qtbot, figure):
    doc, view = figure.doc, figure.sketch
    start, before = doc.key(0), dumps_project(doc.project)
    pelvis = start.part("torso")[4]
    a, b = view_pos(view, pelvis), view_pos(view, pelvis + (60.0, 30.0))
    drag(qtbot, view.viewport(), [a, b])
    moved = doc.key(0)
    assert doc.undo_stack.undoText() == "Move Figure"
    delta = canvas_delta(view, a, b)
    assert np.allclose(moved.parts, start.parts + delta, equal_nan=True)
    assert np.allclose(moved.head_center, start.head_center + delta)
    undo_redo_same_bytes(doc, before)
    # Ctrl: the figure turns about the pelvis, which stays put, every length kept
    before = dumps_project(doc.project)
    pelvis = moved.part("torso")[4]
    drag(
        qtbot,
        view.viewport(),
        [view_pos(view, pelvis), view_pos(view, pelvis + (40.0, 0.0))],
        modifier=CTRL,
    )
    turned = doc.key(0)
    assert doc.undo_stack.undoText() == "Rotate Figure"
    assert np.allclose(turned.part("torso")[4], pelvis)
    assert np.allclose(lengths(turned), lengths(moved), atol=1e-9, rtol=0)
    up = turned.part("torso")[0] - turned.part("torso")[4]
    assert up[0] > 0.25 * np.linalg.norm(up)  # dragged right: clockwise, the neck leans right
    undo_redo_same_bytes(doc, before)


def test_the_head_is_dragged_by_its_rim_and_a_press_inside_still_turns_the_eyes(qtbot, figure):
    doc, view = figure.doc, figure.sketch
    start, before = doc.key(0), dumps_project(doc.project)
    rim = start.head_center + (start.head_radius, 0.0)
    drag(qtbot, view.viewport(), [view_pos(view, rim), view_pos(view, rim + (30.0, -10.0))])
    after = doc.key(0)
    assert doc.undo_stack.undoText() == "Move Head"
    neck = after.part("torso")[0]
    assert np.isclose(
        np.linalg.norm(after.head_center - neck), np.linalg.norm(start.head_center - neck)
    )
    assert after.head_center[0] > start.head_center[0] + 5
    assert np.array_equal(after.parts, start.parts, equal_nan=True)
    undo_redo_same_bytes(doc, before)
    # inside the head: the eyes
    centre = after.head_center
    drag(qtbot, view.viewport(), [view_pos(view, centre), view_pos(view, centre + (8.0, 0.0))])
    assert doc.undo_stack.undoText() == "Move Eyes"
    assert doc.key(0).eyes[0] > 0
    # dragging the neck point carries the head
    head_before = doc.key(0).head_center
    neck = doc.key(0).part("torso")[0]
    drag(qtbot, view.viewport(), [view_pos(view, neck), view_pos(view, neck + (15.0, 0.0))])
    assert doc.key(0).head_center[0] > head_before[0] + 5


def test_a_cancelled_drag_leaves_no_trace_and_the_avatar_follows_during_a_drag(
    qtbot, figure, monkeypatch
):
    doc, view = figure.doc, figure.sketch
    count, before = doc.undo_stack.count(), dumps_project(doc.project)
    shown = []
    original = figure.avatar_view.show_motion
    monkeypatch.setattr(figure.avatar_view, "show_motion", lambda m: (shown.append(m), original(m)))
    pelvis = doc.key(0).part("torso")[4]
    a = view_pos(view, pelvis)
    qtbot.mousePress(view.viewport(), Qt.MouseButton.LeftButton, pos=a)
    for step in range(1, 8):
        QTest.mouseMove(view.viewport(), a + QPoint(5 * step, 0))
        qtbot.wait(5)
    qtbot.waitUntil(lambda: bool(shown), timeout=3000)
    assert view.dragging and not np.allclose(view.pose.part("torso")[4], pelvis)
    qtbot.keyClick(view, Qt.Key.Key_Escape)
    qtbot.mouseRelease(view.viewport(), Qt.MouseButton.LeftButton, pos=a + QPoint(35, 0))
    assert doc.undo_stack.count() == count
    assert dumps_project(doc.project) == before
    assert np.allclose(view.pose.part("torso")[4], pelvis)


def test_mirror_pose_and_copy_paste_limb_are_one_command_each(qtbot, figure):
    doc, view, actions = figure.doc, figure.sketch, figure.named_actions
    # bend the left arm so that the two arms differ
    elbow = doc.key(0).part("left_arm")[2]
    drag(qtbot, view.viewport(), [view_pos(view, elbow), view_pos(view, elbow + (0.0, 30.0))])
    start, before, count = doc.key(0), dumps_project(doc.project), doc.undo_stack.count()
    actions["mirror_pose"].trigger()
    assert doc.undo_stack.count() == count + 1 and doc.undo_stack.undoText() == "Mirror Pose"
    mirrored = doc.key(0)
    axis_x = start.part("torso")[4, 0]
    assert np.allclose(mirrored.part("right_arm")[:, 1], start.part("left_arm")[:, 1], atol=2.0)
    assert mirrored.part("right_arm")[4, 0] < axis_x < start.part("left_arm")[4, 0]
    undo_redo_same_bytes(doc, before)
    doc.undo_stack.undo()
    # copy the left arm, paste it mirrored onto the right arm: a symmetric pair
    before, index = dumps_project(doc.project), doc.undo_stack.index()
    menu_action(figure, "Cop&y Limb", label_capitalised("left_arm")).trigger()
    menu_action(figure, "Paste Limb Mi&rrored", label_capitalised("right_arm")).trigger()
    assert doc.undo_stack.index() == index + 1 and doc.undo_stack.undoText() == "Paste Right Arm"
    pose = doc.key(0)
    left, right = pose.part("left_arm"), pose.part("right_arm")
    torso = pose.part("torso")
    up = (torso[0] - torso[4]) / np.linalg.norm(torso[0] - torso[4])
    across = np.array([up[1], -up[0]])
    assert np.allclose((left - left[0]) @ up, (right - right[0]) @ up, atol=1e-9)
    assert np.allclose((left - left[0]) @ across, -((right - right[0]) @ across), atol=1e-9)
    undo_redo_same_bytes(doc, before)


def test_the_facing_control_sets_and_cycles_the_keys_facing(qtbot, figure):
    doc = figure.doc
    before = dumps_project(doc.project)
    assert doc.key(0).facing is None
    values = list(COMMON_FACINGS.values())
    seen = []
    for _ in range(len(values) + 1):
        qtbot.keyClick(figure.sketch, Qt.Key.Key_F, Qt.KeyboardModifier.ShiftModifier)
        seen.append(doc.key(0).facing)
    assert seen == [*values, None]  # Front, three-quarter right, ..., then Auto again
    assert "Set Facing" in doc.undo_stack.undoText()
    while doc.undo_stack.canUndo() and doc.undo_stack.undoText().startswith("Set Facing"):
        doc.undo_stack.undo()
    assert dumps_project(doc.project) == before
    # the Facing menu: Back on a figure drawn facing the viewer turns its names round
    menu = next(a.menu() for a in figure.menuBar().actions() if a.text() == "&Edit")
    facing_menu = next(a.menu() for a in menu.actions() if a.text() == "&Facing")
    facing_menu.aboutToShow.emit()
    back = next(a for a in facing_menu.actions() if a.text() == "Back")
    left_before = doc.key(0).part("left_arm").copy()
    back.trigger()
    assert doc.key(0).facing == BACK
    assert np.allclose(doc.key(0).part("right_arm"), left_before)
    facing_menu.aboutToShow.emit()
    assert next(a for a in facing_menu.actions() if a.text() == "Back").isChecked()
    # the sketch shows it: a hollow nose on the head, and the tooltip says so
    assert figure.sketch._figure.facing() == (BACK, False)
    assert "Back (set)" in figure.sketch._figure.toolTip()
    undo_redo_same_bytes(doc, before)


def test_the_avatar_preview_waits_a_move_when_the_loop_is_busy_and_always_catches_up(qtbot):
    import time

    from stickanimator.ui.sketch_tools import PreviewPacer

    emitted: list[int] = []
    pacer = PreviewPacer(lambda: emitted.append(1))
    pacer.moved()
    assert len(emitted) == 1
    time.sleep(0.05)  # the loop was busy (a slow preview) for more than a frame
    pacer.moved()
    assert len(emitted) == 1  # this move only repaints the sketch
    pacer.moved()
    assert len(emitted) == 2  # the next one previews: never two skips in a row
    time.sleep(0.05)
    pacer.moved()
    assert len(emitted) == 2
    qtbot.waitUntil(lambda: len(emitted) == 3, timeout=1000)  # no move followed: caught up
    time.sleep(0.05)
    pacer.moved()
    pacer.reset()  # the drag ended: nothing pending fires afterwards
    qtbot.wait(100)
    assert len(emitted) == 3
