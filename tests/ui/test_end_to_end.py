"""A whole session through the real widgets: draw a figure, fix a point, add keys, scrub,

flip a depth, play, undo and redo it all, save, close, reopen."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt

from stickanimator.core.pose import PART_INDEX
from stickanimator.ui.sketch import INBETWEEN, INK

from .conftest import drag, draw_figure, install_answers, make_document, view_pos

pytestmark = pytest.mark.gui


def timeline_pos(window, frame: int) -> QPoint:
    timeline = window.timeline
    return QPoint(round(timeline.x_of(frame)), 12)


def click_timeline(qtbot, window, frame: int) -> None:
    qtbot.mouseClick(window.timeline, Qt.MouseButton.LeftButton, pos=timeline_pos(window, frame))


def drag_point(qtbot, window, part: str, index: int, to, **kwargs) -> None:
    view = window.sketch
    start = view.pose.parts[PART_INDEX[part], index]
    drag(qtbot, view.viewport(), [view_pos(view, start), view_pos(view, to)], **kwargs)


def colours_near(widget, point: QPoint, radius: int = 3) -> list:
    image = widget.grab().toImage()
    return [
        image.pixelColor(point.x() + dx, point.y() + dy)
        for dx in range(-radius, radius + 1)
        for dy in range(-radius, radius + 1)
    ]


def snapshot(doc) -> dict:
    return {f: doc.key(f) for f in doc.key_frames()}


def test_a_whole_session(qtbot, window, answers, tmp_path, settings):
    doc = window.doc
    stack = doc.undo_stack
    # -- draw a full figure on frame 0 -------------------------------------------------------
    draw_figure(qtbot, window)
    assert doc.key_frames() == [0]
    assert doc.key(0).drawn_count == 5
    assert stack.count() == 5
    assert window.isWindowModified()
    assert window.windowTitle() == "Untitled[*] — StickAnimator"

    # -- fix a point by a Shift drag (stretch): one command, the point where it was dropped ------
    drag_point(
        qtbot, window, "left_arm", 4, (80.0, 40.0), modifier=Qt.KeyboardModifier.ShiftModifier
    )
    assert stack.count() == 6
    assert np.allclose(doc.key(0).part("left_arm")[4], (80.0, 40.0), atol=1.5)
    assert "Undo" in window.named_actions["undo"].text()

    # -- Escape in the middle of a drag leaves no trace --------------------------------------
    before = doc.key(0)
    drag_point(qtbot, window, "right_leg", 4, (-90.0, -60.0), key=Qt.Key.Key_Escape)
    assert stack.count() == 6
    assert doc.key(0) == before
    assert window.sketch.pose == before

    # -- two more keys: dragging on an in-between makes it a key; K adds one ---------------------
    click_timeline(qtbot, window, 45)
    assert window.state.frame == 45
    assert not window.sketch.is_key
    drag_point(qtbot, window, "left_arm", 4, (60.0, 120.0))
    assert doc.key_frames() == [0, 45]
    click_timeline(qtbot, window, 90)
    qtbot.keyClick(window.sketch, Qt.Key.Key_K)
    assert doc.key_frames() == [0, 45, 90]
    # Ctrl on a foot reaches it there with two-bone IK
    ik = Qt.KeyboardModifier.ControlModifier
    drag_point(qtbot, window, "right_leg", 4, (-70.0, -100.0), modifier=ik)
    assert np.allclose(doc.key(90).part("right_leg")[4], (-70.0, -100.0), atol=1.5)

    # -- scrub: the in-betweens show in light grey ------------------------------------------
    timeline = window.timeline
    drag(qtbot, timeline, [timeline_pos(window, 0), timeline_pos(window, 70)], steps=20)
    assert window.state.frame == 70
    assert not window.sketch.is_key
    assert window.sketch._figure._color == INBETWEEN
    foot_45, foot_90 = doc.key(45).part("right_leg")[4], doc.key(90).part("right_leg")[4]
    foot_70 = window.sketch.pose.part("right_leg")[4]
    assert not np.allclose(foot_70, foot_45) and not np.allclose(foot_70, foot_90)
    torso = window.sketch.pose.part("torso")
    darkest = min(
        c.red()
        for c in colours_near(
            window.sketch.viewport(), view_pos(window.sketch, (torso[2] + torso[3]) / 2)
        )
    )
    assert darkest in range(140, 215)  # grey ink, not black
    click_timeline(qtbot, window, 45)
    assert window.sketch._figure._color == INK

    # -- flip a depth: a click on a segment, coloured toward -------------------------------------
    click_timeline(qtbot, window, 0)
    leg = doc.key(0).part("left_leg")
    middle = (leg[1] + leg[2]) / 2
    spot = view_pos(window.sketch, middle)
    qtbot.mouseClick(window.sketch.viewport(), Qt.MouseButton.LeftButton, pos=spot)
    assert doc.key(0).depth[PART_INDEX["left_leg"], 1] == 1
    qtbot.wait(20)
    warmest = max(c.red() - c.blue() for c in colours_near(window.sketch.viewport(), spot))
    assert warmest > 100  # warm = toward the viewer

    # -- play with Space, then pause ----------------------------------------------------------
    qtbot.keyClick(window.sketch, Qt.Key.Key_Space)
    assert window.player.playing
    qtbot.wait(400)
    assert window.state.frame > 3
    qtbot.keyClick(window.sketch, Qt.Key.Key_Space)
    assert not window.player.playing

    # -- undo everything, redo everything --------------------------------------------------------
    final = snapshot(doc)
    count = stack.count()
    for _ in range(count):
        window.named_actions["undo"].trigger()
    assert doc.key_frames() == []
    assert window.sketch.pose.drawn_count == 0
    for _ in range(count):
        window.named_actions["redo"].trigger()
    assert snapshot(doc) == final

    # -- save, close, reopen ----------------------------------------------------------------------
    path = tmp_path / "session.stick"
    answers.save_path = str(path)
    window.named_actions["save"].trigger()
    assert path.exists()
    assert not window.isWindowModified()
    assert window.windowTitle() == "session[*] — StickAnimator"
    assert window.close()

    from stickanimator.ui.main_window import MainWindow

    again = MainWindow(settings)
    install_answers(again, answers)
    again.show()
    qtbot.waitExposed(again)
    again.activateWindow()
    again.set_document(make_document(tmp_path / "autosave2"))
    assert str(path.resolve()) in again.files.recent_files()
    assert again.files.open_path(path)
    assert snapshot(again.doc) == final
    assert again.windowTitle() == "session[*] — StickAnimator"
    assert not again.isWindowModified()
    again.state.set_frame(0)
    assert again.sketch.pose == final[0]
    again.close()
