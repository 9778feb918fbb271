"""First checks: the window opens on an empty pose and a full figure can be drawn."""

from __future__ import annotations

import numpy as np
import pytest

from .conftest import draw_figure

pytestmark = pytest.mark.gui


def test_draw_figure(qtbot, window):
    assert window.sketch.pose is not None
    assert window.sketch.pose.drawn_count == 0
    draw_figure(qtbot, window)
    pose = window.doc.key(0)
    assert pose.drawn_count == 5, window.statusBar().currentMessage()


def test_a_torso_drawn_from_inside_the_head_is_a_torso(qtbot, window):
    """Many people start the body inside the head; the drag leaves the head, so it draws
    the torso (clipped at the head circle) instead of turning the head."""
    from .conftest import RIGHT_ARM, draw

    doc = window.doc
    draw(qtbot, window.sketch, [(0, 118), (0, 100), (1, 60), (0, 0)])
    key = doc.key(0)
    assert key is not None and key.has("torso") and key.drawn_count == 1
    assert np.allclose(key.eyes, 0.0)  # the head was not turned
    neck = key.part("torso")[0]
    assert np.linalg.norm(neck - key.head_center) == pytest.approx(key.head_radius, abs=1e-6)
    assert doc.undo_stack.count() == 1
    draw(qtbot, window.sketch, RIGHT_ARM)
    assert doc.key(0).has("right_arm")


def test_a_drag_inside_the_head_turns_it(qtbot, window):
    from .conftest import draw

    doc = window.doc
    draw(qtbot, window.sketch, [(0, 120), (8, 126), (12, 128)])
    key = doc.key(0)
    assert key is not None and key.eyes[0] > 0.2 and key.eyes[1] > 0.1
    assert not key.has("torso")


def test_a_part_is_shown_as_a_smooth_curve_through_its_five_points():
    from stickanimator.ui.geometry import smooth_curve

    pts = np.array([[0, 0], [10, 20], [30, 25], [45, 10], [60, 0]], float)
    segments = smooth_curve(pts, samples=50)
    assert segments.shape == (4, 51, 2)
    # each segment runs from one point to the next, and the pieces join up
    assert np.allclose(segments[:, 0], pts[:-1]) and np.allclose(segments[:, -1], pts[1:])
    # smooth: no kink at the inner points (tangent directions agree across a join)
    for i in range(3):
        before = segments[i, -1] - segments[i, -2]
        after = segments[i + 1, 1] - segments[i + 1, 0]
        cos = before @ after / np.linalg.norm(before) / np.linalg.norm(after)
        assert cos > 0.99


def test_a_drag_edits_the_frame_it_started_on_even_if_the_playhead_moves(qtbot, window):
    """A keyboard shortcut can move the playhead mid-drag; the release must not land the
    edit on another key (found in review)."""
    from PySide6.QtCore import QPoint, Qt

    from stickanimator.core.pose import PART_INDEX

    from .conftest import view_pos

    draw_figure(qtbot, window)
    doc = window.doc
    doc.duplicate_key(0, 30)
    before30 = doc.key(30)
    view = window.sketch
    hand = view.pose.parts[PART_INDEX["left_arm"], 4]
    start = view_pos(view, hand)
    qtbot.mousePress(view.viewport(), Qt.MouseButton.LeftButton, pos=start)
    for step in range(1, 7):
        qtbot.mouseMove(view.viewport(), pos=start + QPoint(3 * step, -3 * step))
    window.state.set_frame(30)  # e.g. Right arrow pressed during the drag
    qtbot.mouseRelease(view.viewport(), Qt.MouseButton.LeftButton, pos=start + QPoint(18, -18))
    assert doc.key(30) == before30
    assert not np.allclose(doc.key(0).part("left_arm")[4], hand)


def test_a_press_beside_a_key_on_the_timeline_scrubs_instead_of_moving_it(qtbot, window):
    from PySide6.QtCore import QPoint

    from .conftest import drag

    draw_figure(qtbot, window)
    timeline = window.timeline
    x0 = round(timeline.x_of(0))
    drag(qtbot, timeline, [QPoint(x0 + 7, 37), QPoint(x0 + 200, 37)])
    assert window.doc.key_frames() == [0]
    assert window.state.frame > 10


def test_after_the_first_pose_the_hint_says_how_to_make_the_next_key(qtbot, window):
    draw_figure(qtbot, window)
    hint = window.sketch._hint
    assert hint.isVisible() and "timeline" in hint.text()
    window.doc.duplicate_key(0, 30)
    window.sketch.refresh()
    assert not hint.isVisible()


@pytest.mark.parametrize("key", ["ZoomIn", "ZoomOut"])
def test_the_hint_stays_centred_above_the_head_at_every_zoom(qtbot, window, key):
    """The hint keeps its size on screen; zooming the sketch (Ctrl++ / Ctrl+-) must not
    push it off to one side of the head or onto it."""
    from PySide6.QtCore import Qt

    from .conftest import view_pos

    view, hint = window.sketch, window.sketch._hint
    code = Qt.Key.Key_Plus if key == "ZoomIn" else Qt.Key.Key_Minus
    for _ in range(3):
        qtbot.keyClick(window, code, Qt.KeyboardModifier.ControlModifier)
    scale = view.transform().m11()
    assert (scale > 1.5) if key == "ZoomIn" else (scale < 0.7)
    assert hint.isVisible() and "body" in hint.text()
    pose = view.pose
    top = view_pos(view, (pose.head_center[0], pose.head_center[1] + pose.head_radius))
    left_top = view.mapFromScene(hint.pos())
    rect = hint.boundingRect()
    assert abs(left_top.x() + rect.width() / 2 - top.x()) <= 2  # centred on the head
    bottom = left_top.y() + rect.height()
    assert 0 < top.y() - bottom <= 34  # above the head, not on it
