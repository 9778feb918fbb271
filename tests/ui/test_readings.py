"""Next Depth Reading (issue 9): the selected part cycles through the lifting's readings, most
likely first, one undo step each, stored as that part's four depth flags."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt

from stickanimator.core.anatomy import PART_INDEX
from stickanimator.core.lift import drawing_noise, readings

from .conftest import draw, draw_figure, view_pos

#: a left arm drawn short (foreshortened): it has depth, so it can be read several ways
SHORT_ARM = [(0, 75), (15, 65), (25, 52), (32, 40)]


def select_elbow(qtbot, window, part="left_arm"):
    view = window.sketch
    elbow = window.doc.pose_at(window.state.frame).part(part)[2]
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=view_pos(view, elbow))
    qtbot.wait(20)
    assert window.state.selection is not None and window.state.selection[0] == part


def test_next_reading_cycles_stores_the_flags_and_undoes(qtbot, window, tmp_path):
    draw_figure(qtbot, window)
    draw(qtbot, window.sketch, SHORT_ARM)  # redraw the left arm short
    qtbot.wait(20)
    action = window.named_actions["next_reading"]
    assert not action.isEnabled()  # nothing selected
    select_elbow(qtbot, window)
    doc = window.doc
    pose = doc.key(0)
    ev = doc.evaluator
    noise = drawing_noise(ev.key_arrays.parts)  # the strokes' noise, as the app reads it
    options = readings(
        pose.parts, ev.true_lengths, PART_INDEX["left_arm"], doc.settings.proportions, noise
    )
    assert len(options) > 1 and action.isEnabled()
    assert window.statusBar().currentMessage() == (
        f"Left arm: depth reading 1 of {len(options)}; R shows the next."
    )
    assert not np.any(pose.depth[PART_INDEX["left_arm"]])  # no flags: reading 1 is shown
    steps = doc.undo_stack.count()
    files = [tmp_path / "0.stick"]
    doc.save(files[0])
    for n in range(1, len(options) + 1):
        qtbot.keyClick(window, Qt.Key.Key_R)
        shown = n % len(options)
        flags = doc.key(0).depth[PART_INDEX["left_arm"]]
        assert np.array_equal(flags, options[shown])
        assert window.statusBar().currentMessage() == (
            f"Left arm: depth reading {shown + 1} of {len(options)}."
        )
        assert doc.undo_stack.count() == steps + n  # one step each
        assert doc.undo_stack.undoText() == "Set Left Arm Depth Reading"
        files.append(tmp_path / f"{n}.stick")
        doc.save(files[-1])
    # the other parts are untouched
    assert not np.any(np.delete(doc.key(0).depth, PART_INDEX["left_arm"], axis=0))
    for n in range(len(options), 0, -1):
        window.named_actions["undo"].trigger()
        doc.save(tmp_path / "undone.stick")
        assert (tmp_path / "undone.stick").read_bytes() == files[n - 1].read_bytes()
    window.named_actions["redo"].trigger()
    doc.save(tmp_path / "redone.stick")
    assert (tmp_path / "redone.stick").read_bytes() == files[1].read_bytes()


def test_flags_that_match_no_reading_start_at_the_first(qtbot, window):
    draw_figure(qtbot, window)
    draw(qtbot, window.sketch, SHORT_ARM)
    select_elbow(qtbot, window)
    doc = window.doc
    options = window.readings.readings()
    odd = next(
        f
        for f in ([1, -1, 1, -1], [-1, 1, -1, 1], [1, 1, -1, -1])
        if not any(np.array_equal(f, o) for o in options)
    )
    assert doc.set_part_depths(0, "left_arm", odd).accepted
    qtbot.keyClick(window, Qt.Key.Key_R)
    assert np.array_equal(doc.key(0).depth[PART_INDEX["left_arm"]], options[0])


def test_a_part_with_one_reading_disables_the_action(qtbot, window):
    from ..core.test_lift_sparse import figure

    # every part at its full length: lying flat, one reading
    assert window.doc.paste_keys({0: figure(), 10: figure()}).accepted
    qtbot.wait(20)
    select_elbow(qtbot, window, "right_leg")
    options = window.readings.readings()
    assert len(options) == 1
    assert not window.named_actions["next_reading"].isEnabled()
    steps = window.doc.undo_stack.count()
    window.readings.next_reading()
    assert window.doc.undo_stack.count() == steps
    assert "only one depth reading" in window.statusBar().currentMessage()


def test_bad_flags_are_refused_with_a_sentence(qtbot, window):
    draw_figure(qtbot, window)
    result = window.doc.set_part_depths(0, "left_arm", [1, 2, 0, 0])
    assert not result.accepted and "-1, 0 or 1" in result.reason
    assert not window.doc.set_part_depths(0, "tail", [0, 0, 0, 0]).accepted


def test_a_drag_that_changes_a_part_says_the_readings_it_left(qtbot, window):
    """Pressing a hand chooses the arm and drags it: the status bar says how many readings
    the arm has once the drag is over, not how many it had before the drag (the arm at a new
    key, its forearm turned about the elbow, reads fewer ways than the arm it came from)."""
    from .conftest import drag

    draw_figure(qtbot, window)
    doc, view = window.doc, window.sketch
    window.state.set_frame(30)  # an in-between: the drag makes it a key
    qtbot.wait(20)
    window.state.set_selection(("left_arm", 4))
    before = len(window.readings.readings())  # the arm as it was, before the drag
    window.state.set_selection(None)
    hand = doc.pose_at(30).part("left_arm")[4]
    drag(qtbot, view.viewport(), [view_pos(view, hand), view_pos(view, (90, 70))])
    qtbot.wait(20)
    assert doc.is_key(30) and window.state.selection == ("left_arm", 4)
    options = window.readings.readings()
    assert 1 < len(options) != before
    assert window.statusBar().currentMessage() == (
        f"Left arm: depth reading 1 of {len(options)}; R shows the next."
    )
    qtbot.keyClick(window, Qt.Key.Key_R)  # and R agrees with it
    assert window.statusBar().currentMessage() == (f"Left arm: depth reading 2 of {len(options)}.")
