"""The timeline and its transport bar: what a repaint paints, keys dropped on keys, the frame
box and the keyboard."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QRect
from PySide6.QtGui import QImage, QPainter, QRegion

from stickanimator.resources import resource_path

pytestmark = pytest.mark.gui


def standing():
    from stickanimator.io.stickfile import read_project

    return read_project(resource_path("examples", "wave.stick")).keys[0]


def long_animation(window, frames=18_000, keys=2_100):
    doc = window.doc
    doc.set_settings(duration_frames=frames)
    pose = standing()
    doc.paste_keys({round(i * (frames - 1) / (keys - 1)): pose for i in range(keys)})
    return doc


def rendered(widget, rect: QRect | None = None) -> QImage:
    """`rect` of the widget (all of it by default) painted by one paint event for `rect`."""
    rect = rect or widget.rect()
    image = QImage(rect.size(), QImage.Format.Format_ARGB32)
    image.fill(0)
    painter = QPainter(image)
    widget.render(painter, QPoint(0, 0), QRegion(rect))  # rect's corner lands at (0, 0)
    painter.end()
    return image


def pixels(image: QImage) -> np.ndarray:
    """(H, W, 4) int copy of an ARGB32 image."""
    data = np.frombuffer(image.constBits(), np.uint8, image.sizeInBytes())
    return data.reshape(image.height(), image.bytesPerLine() // 4, 4)[:, : image.width()].astype(
        int
    )


def test_a_playhead_strip_repaint_paints_only_the_keys_in_it(qtbot, window, monkeypatch):
    long_animation(window)
    timeline = window.timeline
    painted = []
    original = type(timeline)._paint_key
    monkeypatch.setattr(
        type(timeline),
        "_paint_key",
        lambda self, painter, frame, *a: (
            painted.append(frame),
            original(self, painter, frame, *a),
        ),
    )
    x = round(timeline.x_of(9000))
    rendered(timeline, QRect(x - 8, 0, 16, timeline.height()))
    assert painted, "the keys under the strip are painted"
    assert len(painted) < 100  # of 2,100 (about 2.3 keys a pixel)
    assert all(abs(timeline.x_of(f) - x) <= 17 for f in painted)


@pytest.mark.parametrize("frame", [0, 30, 1234, 9000, 17_999])
def test_a_strip_repaint_looks_like_the_same_strip_of_a_full_repaint(qtbot, window, frame):
    long_animation(window)
    timeline = window.timeline
    window.state.set_selected_keys({window.doc.key_frames()[3]})
    full = rendered(timeline)
    x = round(timeline.x_of(frame))
    strip = QRect(x - 8, 0, 16, timeline.height()).intersected(timeline.rect())
    part = rendered(timeline, strip)
    # text rasterised under another clip may differ by a level or two; a mark left out
    # (a key, a tick, a label) differs by far more
    assert np.abs(pixels(part) - pixels(full.copy(strip))).max() <= 8


def test_a_key_dropped_on_another_key_replaces_it_and_undo_brings_it_back(qtbot, window):
    from .conftest import drag

    doc = window.doc
    pose = standing()
    doc.paste_keys({0: pose, 30: pose.with_point("left_arm", 4, (90.0, 40.0))})
    replaced = doc.key(30)
    timeline = window.timeline
    drag(
        qtbot, timeline, [QPoint(round(timeline.x_of(0)), 37), QPoint(round(timeline.x_of(30)), 37)]
    )
    assert doc.key_frames() == [30]
    assert doc.key(30) == pose
    message = window.statusBar().currentMessage()
    assert "Moved 1 key by +30 frames." in message
    assert "Replaced the key on frame 30." in message
    assert window.state.selected_keys == {30}
    doc.undo_stack.undo()
    assert doc.key_frames() == [0, 30]
    assert doc.key(30) == replaced


def test_space_in_the_frame_box_plays_and_pauses(qtbot, window):
    from PySide6.QtCore import Qt

    box = window.timeline_panel.frame_box
    window.state.set_frame(12)
    box.setFocus()
    qtbot.waitUntil(box.hasFocus)
    qtbot.keyClick(box, Qt.Key.Key_Space)
    assert window.player.playing
    qtbot.keyClick(box, Qt.Key.Key_Space)
    assert not window.player.playing
    assert box.text() == str(window.state.frame)  # not blanked by a typed space
    # digits are still typed as usual
    box.selectAll()
    qtbot.keyClicks(box, "40")
    qtbot.keyClick(box, Qt.Key.Key_Return)
    assert window.state.frame == 40


def test_the_frame_label_says_key_as_soon_as_the_frame_becomes_one(qtbot, window):
    """Making a key at the playhead (drawing, dragging, pasting) or deleting it updates the
    transport bar's "key / in-between / no keys yet" at once, not at the next frame change."""
    label = window.timeline_panel.time_label
    doc = window.doc
    doc.delete_keys(doc.key_frames())
    window.state.set_frame(15)
    assert label.text().endswith("no keys yet")
    doc.paste_keys({0: standing()})
    assert label.text().endswith("in-between")
    doc.paste_keys({15: standing()})
    assert label.text().endswith("· key")
    doc.undo_stack.undo()
    assert label.text().endswith("in-between")
