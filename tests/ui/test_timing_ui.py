"""Issue 12, timing in the window: easing per key from the key menu and E, the easing marks,
the playback range markers, loop and speed, a loop with no pop at its seam, timeline zoom
and pan with frame-exact clicks, Ctrl+Y, the undo messages and the duration message. Real
mouse and key events, through the document's commands, undo and redo back to the same
bytes."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt, QTimer
from PySide6.QtGui import QWheelEvent
from PySide6.QtWidgets import QApplication

from stickanimator.io.stickfile import dumps_project
from stickanimator.ui.timeline import KEY_Y, RANGE_BOTTOM, RANGE_TOP

from .conftest import FIGURE, drag, draw_figure

pytestmark = pytest.mark.gui
RANGE_Y = (RANGE_TOP + RANGE_BOTTOM) // 2


def status(window) -> str:
    return window.statusBar().currentMessage()


def saved(window) -> str:
    return dumps_project(window.doc.project)


def wave(qtbot, window, frames=(0, 10, 20, 30)):
    """A figure drawn by hand on frame 0, then keys with the left hand elsewhere."""
    draw_figure(qtbot, window, FIGURE)
    base = window.doc.key(0)
    hands = [(70.0, 10.0), (80.0, 60.0), (40.0, 90.0), (75.0, 30.0)]
    window.doc.paste_keys(
        {f: base.with_point("left_arm", 4, hands[i % 4]) for i, f in enumerate(frames) if f}
    )


def key_point(timeline, frame) -> QPoint:
    return QPoint(round(timeline.x_of(frame)), KEY_Y)


def choose_from_menu(path: list[str]) -> None:
    """When the next popup menu opens, trigger the entry at `path` (submenu titles, then
    the action's text without its & marks)."""

    def pick(menu, names):
        for action in menu.actions():
            if action.text().replace("&", "") == names[0]:
                if len(names) == 1:
                    action.trigger()
                    while QApplication.activePopupWidget() is not None:
                        QApplication.activePopupWidget().close()
                    return
                pick(action.menu(), names[1:])
                return
        menu.close()
        raise AssertionError(f"no menu entry {names[0]!r}")

    def look():
        menu = QApplication.activePopupWidget()
        if menu is None:
            QTimer.singleShot(20, look)
            return
        pick(menu, path)

    QTimer.singleShot(50, look)


def test_easing_from_the_key_menu_and_the_e_key_undoes_to_the_same_bytes(qtbot, window):
    wave(qtbot, window)
    doc, timeline = window.doc, window.timeline
    before = saved(window)
    count = doc.undo_stack.count()
    # right-click the key on frame 20: Easing ▸ Hold (Step)
    choose_from_menu(["Easing", "Hold (Step)"])
    qtbot.mouseClick(timeline, Qt.MouseButton.RightButton, pos=key_point(timeline, 20))
    qtbot.waitUntil(lambda: doc.key(20).easing == "hold", timeout=3000)
    assert doc.undo_stack.count() == count + 1
    assert doc.undo_stack.text(count) == "Set Easing to Hold"
    assert [doc.key(f).easing for f in (0, 10, 30)] == [None, None, None]
    # select frames 0 and 10 with clicks and press E: both take the next easing (spline)
    qtbot.mouseClick(timeline, Qt.MouseButton.LeftButton, pos=key_point(timeline, 0))
    qtbot.mouseClick(
        timeline,
        Qt.MouseButton.LeftButton,
        Qt.KeyboardModifier.ControlModifier,
        key_point(timeline, 10),
    )
    assert window.state.selected_keys == {0, 10}
    qtbot.keyClick(window, Qt.Key.Key_E)
    assert (doc.key(0).easing, doc.key(10).easing) == ("spline", "spline")
    assert doc.undo_stack.count() == count + 2  # one command for both keys
    qtbot.keyClick(window, Qt.Key.Key_E)
    assert (doc.key(0).easing, doc.key(10).easing) == ("linear", "linear")
    after = saved(window)
    for _ in range(3):
        qtbot.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert saved(window) == before
    for _ in range(3):
        qtbot.keyClick(window, Qt.Key.Key_Y, Qt.KeyboardModifier.ControlModifier)
    assert saved(window) == after


def test_each_easing_has_its_own_mark(qtbot, window):
    wave(qtbot, window)
    doc, timeline = window.doc, window.timeline
    for frame, easing in ((10, "linear"), (20, "smooth"), (30, "hold")):
        assert doc.set_easing([frame], easing)
    window.state.set_frame(5)
    image = timeline.grab().toImage()

    def dark(frame, dx, dy):
        x, y = round(timeline.x_of(frame)) + dx, KEY_Y + dy
        return brightness(image.pixel(x, y)) < 100

    # a square fills its corners; a circle and a diamond do not; a triangle is wide at the
    # bottom and a point at the top
    assert dark(30, 4, 4) and dark(30, -4, -4)
    assert not dark(20, 5, -5) and dark(20, 5, 0) and dark(20, 0, 5)
    assert not dark(0, 4, 4) and dark(0, 0, 6)
    assert dark(10, -5, 4) and dark(10, 5, 4) and not dark(10, -4, -4)
    tip = timeline.tooltip_at(timeline.x_of(30), KEY_Y)
    assert "Hold" in tip and "frame 30" in tip
    assert "Project Default (spline)" in timeline.tooltip_at(timeline.x_of(0), KEY_Y)


def brightness(rgb: int) -> int:
    return ((rgb >> 16) & 255) // 3 + ((rgb >> 8) & 255) // 3 + (rgb & 255) // 3


def test_range_markers_drag_one_undo_step_each_and_the_player_plays_only_the_range(qtbot, window):
    wave(qtbot, window)
    doc, timeline = window.doc, window.timeline
    assert timeline.playback_range == (0, 30)  # new projects play up to the last key
    before = saved(window)
    count = doc.undo_stack.count()
    x = round(timeline.x_of(30))
    drag(qtbot, timeline, [QPoint(x, RANGE_Y), QPoint(round(timeline.x_of(45)), RANGE_Y)])
    assert doc.settings.playback.end == 45
    drag(
        qtbot,
        timeline,
        [QPoint(round(timeline.x_of(0)), RANGE_Y), QPoint(round(timeline.x_of(8)), RANGE_Y)],
    )
    assert doc.settings.playback.start == 8
    assert doc.undo_stack.count() == count + 2
    assert [doc.undo_stack.text(count + i) for i in (0, 1)] == [
        "Set Playback End",
        "Set Playback Start",
    ]
    assert timeline.playback_range == (8, 45)
    assert "Playback start" in timeline.tooltip_at(timeline.x_of(8), RANGE_Y)
    # the player plays 8..45, once, at half speed (the speed box)
    box = window.timeline_panel.speed_box
    box.setFocus()
    index = box.findData(0.5)
    box.setCurrentIndex(index)
    box.activated.emit(index)
    assert doc.settings.playback.speed == 0.5
    clock = FakeClock()
    window.player.clock = clock
    window.state.set_frame(100)
    window.player.play()
    assert window.state.frame == 8
    clock.ms = 1000  # 15 frames at 30 fps times 0.5
    qtbot.waitUntil(lambda: window.state.frame == 23, timeout=2000)
    clock.ms = 10_000
    qtbot.waitUntil(lambda: not window.player.playing, timeout=2000)
    assert window.state.frame == 45  # not looped: it stops on the last frame of the range
    after = saved(window)
    for _ in range(3):
        window.named_actions["undo"].trigger()
    assert saved(window) == before
    for _ in range(3):
        window.named_actions["redo"].trigger()
    assert saved(window) == after


class FakeClock:
    def __init__(self) -> None:
        self.ms = 0

    def start(self) -> None:
        self.ms = 0

    def elapsed(self) -> int:
        return self.ms


def steps(parts: np.ndarray) -> np.ndarray:
    return np.nan_to_num(np.abs(np.diff(parts, axis=0))).reshape(len(parts) - 1, -1).max(axis=1)


def test_a_looped_range_plays_from_its_last_frame_into_its_first_with_no_pop(qtbot, window):
    wave(qtbot, window)
    doc, timeline = window.doc, window.timeline
    drag(
        qtbot,
        timeline,
        [QPoint(round(timeline.x_of(30)), RANGE_Y), QPoint(round(timeline.x_of(39)), RANGE_Y)],
    )
    plain = np.array(doc.frames2d.parts[:40])
    before = saved(window)
    qtbot.keyClick(window, Qt.Key.Key_L)  # Loop: one undo step
    assert doc.settings.playback.loop and window.named_actions["loop"].isChecked()
    assert doc.evaluator.cycle == (0, 39)
    assert doc.undo_stack.text(doc.undo_stack.index() - 1) == "Turn Loop On"
    # play across the seam with a clock the test moves, and record what is shown
    clock = FakeClock()
    window.player.clock = clock
    window.state.set_frame(0)
    window.player.play()
    shown = []
    for ms in range(0, 2400, 33):
        clock.ms = ms
        qtbot.wait(2)
        window.player._tick()
        shown.append(window.state.frame)
    window.player.pause()
    assert max(shown) == 39 and 0 in shown[shown.index(39) :]
    order = [f for i, f in enumerate(shown) if i == 0 or f != shown[i - 1]]
    played = np.array([doc.frames2d.parts[f] for f in order])
    inside = steps(np.array(doc.frames2d.parts[:40])).max()
    seam = np.nan_to_num(np.abs(played[1:] - played[:-1])).reshape(len(played) - 1, -1)
    wraps = [i for i in range(len(order) - 1) if order[i + 1] < order[i]]
    assert wraps, "the loop wrapped"
    for i in wraps:
        assert seam[i].max() <= inside + 1e-9
    # without the loop the same range pops at the seam
    assert np.nan_to_num(np.abs(plain[39] - plain[0])).max() > 1.5 * inside
    window.named_actions["undo"].trigger()
    assert saved(window) == before and doc.evaluator.cycle is None


def wheel(widget, x: float, notches: float, modifiers=Qt.KeyboardModifier.NoModifier) -> None:
    pos = QPointF(x, KEY_Y)
    event = QWheelEvent(
        pos,
        widget.mapToGlobal(pos),
        QPoint(0, 0),
        QPoint(0, round(120 * notches)),
        Qt.MouseButton.NoButton,
        modifiers,
        Qt.ScrollPhase.NoScrollPhase,
        False,
    )
    QApplication.sendEvent(widget, event)


def test_ctrl_wheel_zooms_about_the_mouse_and_clicks_land_on_exact_frames(qtbot, window):
    doc, timeline = window.doc, window.timeline
    doc.set_settings(duration_frames=1800)  # a minute at 30 fps
    qtbot.wait(10)
    ctrl = Qt.KeyboardModifier.ControlModifier
    for notches in (0, 3, 6, 10):
        if notches:
            x = timeline.width() * 0.4
            under = timeline._frame_float(x)
            wheel(timeline, x, 3 if notches > 3 else notches, ctrl)
            assert abs(timeline._frame_float(x) - under) < 1e-6  # zoomed about the mouse
        ppf = timeline.pixels_per_frame()
        first = int(np.ceil(timeline.first_visible))
        visible = int((timeline.width() - 30) / ppf)
        frames = np.linspace(first, first + visible, 7).astype(int)
        for frame in frames:
            qtbot.mouseClick(
                timeline, Qt.MouseButton.LeftButton, pos=QPoint(round(timeline.x_of(frame)), 12)
            )
            if ppf > 1.05:  # a pixel per frame or more: every click is exact
                assert window.state.frame == frame, (notches, ppf, frame)
            else:  # zoomed out: within the frames under the pixel
                assert abs(window.state.frame - frame) <= 1 / ppf
    assert timeline.zoom == pytest.approx(1.25**9)
    # the wheel pans, and a middle-button drag too
    first = timeline.first_visible
    wheel(timeline, 100, -2)
    assert timeline.first_visible > first
    first = timeline.first_visible
    drag(
        qtbot,
        timeline,
        [QPoint(300, KEY_Y), QPoint(200, KEY_Y)],
        button=Qt.MouseButton.MiddleButton,
    )
    assert timeline.first_visible == pytest.approx(first + 100 / timeline.pixels_per_frame())
    assert doc.undo_stack.count() == 1  # only the duration: zooming edits nothing


def test_ctrl_y_redoes_and_undo_says_what_it_did(qtbot, window):
    draw_figure(qtbot, window, FIGURE)
    doc = window.doc
    assert doc.move_point(0, "left_arm", 4, (90.0, 20.0))
    moved = saved(window)
    qtbot.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert status(window) == "Undid Move Left Arm Point"
    assert not np.allclose(doc.key(0).part("left_arm")[4], (90.0, 20.0))
    qtbot.keyClick(window, Qt.Key.Key_Y, Qt.KeyboardModifier.ControlModifier)
    assert status(window) == "Redid Move Left Arm Point"
    assert saved(window) == moved
    qtbot.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    qtbot.keyClick(
        window,
        Qt.Key.Key_Z,
        Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier,
    )
    assert saved(window) == moved


def test_a_shorter_duration_says_how_many_keys_it_removed(qtbot, window, monkeypatch):
    from stickanimator.ui import dialogs

    wave(qtbot, window, frames=(0, 10, 100, 150))
    before = saved(window)

    def accept(dialog):
        dialog.duration.setValue(60)
        return True

    monkeypatch.setattr(dialogs.SettingsDialog, "exec", accept)
    window.named_actions["settings"].trigger()
    assert window.doc.frame_count == 60
    assert status(window) == "Removed 2 keys past the new end; Ctrl+Z restores them."
    qtbot.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert saved(window) == before


def test_screenshot_of_the_easing_marks_and_the_range_markers(qtbot, window):
    """The timeline with a key of each easing and a looped range, for docs/user-guide.md."""
    from .test_screenshots import ARTIFACTS

    wave(qtbot, window, frames=(0, 12, 24, 36, 48))
    doc = window.doc
    for frame, easing in ((12, "linear"), (24, "smooth"), (36, "hold"), (48, "spline")):
        assert doc.set_easing([frame], easing)
    doc.set_settings(duration_frames=72)
    assert doc.set_playback(start=6, end=60, loop=True)
    window.state.set_selected_keys({24})
    window.state.set_frame(30)
    panel = window.timeline_panel
    panel.resize(900, 110)
    qtbot.wait(50)
    ARTIFACTS.mkdir(exist_ok=True)
    image = panel.grab().toImage()
    assert image.save(str(ARTIFACTS / "timeline-easing-range.png"))
    # what the picture must show: the looped range's blue bar between its markers
    timeline = window.timeline
    origin = timeline.mapTo(panel, QPoint(0, 0))
    colour = image.pixelColor(origin + QPoint(round(timeline.x_of(30)), RANGE_Y))
    assert colour.blue() > colour.red() + 30
