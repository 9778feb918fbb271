"""The reference under the sketch, as a user works it: Load from the menu, Ctrl+Shift-drag
it, the placement dialog's slider, a video following the timeline, Remove, and Trace Pose /
Trace Every N Frames (without the video extra: one sentence saying how to install it; with
it, on a real photo). Real mouse events; undo and redo back to byte-identical files."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt
from PySide6.QtWidgets import QApplication

from stickanimator.ui.reference import REFERENCE_Z, pixmap_from_rgb
from tests.reference_media import VIDEO_FPS, frame_number, make_picture, make_video

from .conftest import drag, draw_figure, view_pos

pytestmark = pytest.mark.gui

HAS_EXTRA = importlib.util.find_spec("mediapipe") is not None
MEDIA = Path(__file__).resolve().parents[2] / ".." / "shared" / "media"
CTRL_SHIFT = Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier


def load(window, path) -> None:
    window.ask_reference_path = lambda: str(path)
    window.named_actions["load_reference"].trigger()


def saved(window, path: Path) -> bytes:
    window.doc.save(path)
    return path.read_bytes()


def red_of(pixmap) -> int:
    image = pixmap.toImage()
    return image.pixelColor(image.width() // 2, image.height() // 2).red()


def status(window) -> str:
    return window.statusBar().currentMessage()


def test_load_from_the_menu_shows_the_picture_under_the_figure(qtbot, window, tmp_path):
    draw_figure(qtbot, window)
    load(window, make_picture(tmp_path / "ref.png", (80, 120)))
    layer = window.reference.layer
    qtbot.waitUntil(lambda: layer.shown_seconds is not None, timeout=3000)
    item = layer.item
    assert item.isVisible() and item.zValue() == REFERENCE_Z
    assert item.zValue() < min(i.zValue() for i in window.sketch.scene().items() if i is not item)
    assert (item.pixmap().width(), item.pixmap().height()) == (80, 120)
    assert item.opacity() == pytest.approx(0.5)
    # the picture is centred on the canvas origin at 480 units high
    rect = item.sceneBoundingRect()
    assert rect.height() == pytest.approx(480.0) and rect.center().x() == pytest.approx(0.0)
    assert window.doc.undo_stack.undoText() == "Load Reference"
    assert "Loaded the reference" in status(window)


def test_ctrl_shift_drag_moves_it_in_one_undo_step(qtbot, window, tmp_path):
    draw_figure(qtbot, window)
    load(window, make_picture(tmp_path / "ref.png", (200, 200)))
    doc, view = window.doc, window.sketch
    before = saved(window, tmp_path / "p.stick")
    pose = doc.pose_at(0)
    steps = doc.undo_stack.count()
    start, end = view_pos(view, (150.0, 150.0)), view_pos(view, (190.0, 110.0))
    qtbot.mousePress(view.viewport(), Qt.MouseButton.LeftButton, CTRL_SHIFT, start)
    for t in np.linspace(0, 1, 9)[1:]:
        p = QPoint(round(start.x() + (end.x() - start.x()) * t),
                   round(start.y() + (end.y() - start.y()) * t))  # fmt: skip
        qtbot.mouseMove(view.viewport(), p)
        QApplication.processEvents()
    qtbot.mouseRelease(view.viewport(), Qt.MouseButton.LeftButton, CTRL_SHIFT, end)
    assert doc.undo_stack.count() == steps + 1
    assert doc.undo_stack.undoText() == "Move Reference"
    dx, dy = doc.reference.offset
    scale = 1.0 / view.transform().m11()
    assert dx == pytest.approx(40.0, abs=2 * scale) and dy == pytest.approx(-40.0, abs=2 * scale)
    assert doc.pose_at(0) == pose  # no stroke, no point moved
    assert window.reference.layer.item.sceneBoundingRect().center().x() == pytest.approx(dx)
    moved = saved(window, tmp_path / "p.stick")
    doc.undo_stack.undo()
    assert saved(window, tmp_path / "p.stick") == before
    doc.undo_stack.redo()
    assert saved(window, tmp_path / "p.stick") == moved


def test_a_plain_drag_on_the_reference_still_draws(qtbot, window, tmp_path):
    load(window, make_picture(tmp_path / "ref.png", (400, 400)))
    offset = window.doc.reference.offset
    drag(qtbot, window.sketch.viewport(),
         [view_pos(window.sketch, p) for p in ((0, 92), (2, 60), (0, 20), (-1, -20))])  # fmt: skip
    assert window.doc.pose_at(0).has("torso")
    assert window.doc.reference.offset == offset


def test_dialog_slider_held_is_one_step_and_remove_is_another(qtbot, window, tmp_path):
    load(window, make_picture(tmp_path / "ref.png"))
    doc = window.doc
    before = saved(window, tmp_path / "p.stick")
    window.named_actions["reference_settings"].trigger()
    dialog = window.reference.dialog
    qtbot.waitExposed(dialog)
    slider = dialog.opacity
    steps = doc.undo_stack.count()
    y = slider.height() // 2
    handle = QPoint(round(slider.width() * 0.5), y)
    drag(qtbot, slider, [handle, QPoint(round(slider.width() * 0.9), y),
                         QPoint(round(slider.width() * 0.8), y)])  # fmt: skip
    assert doc.undo_stack.count() == steps + 1
    assert doc.undo_stack.undoText() == "Change Reference Opacity"
    assert 0.7 < doc.reference.opacity < 0.9
    assert window.reference.layer.item.opacity() == pytest.approx(doc.reference.opacity)
    dialog.scale.stepUp()
    dialog.scale.stepUp()
    assert doc.undo_stack.count() == steps + 3  # two clicks, two steps
    qtbot.mouseClick(dialog.remove, Qt.MouseButton.LeftButton)
    assert doc.reference is None and not window.reference.layer.item.isVisible()
    assert not dialog.scale.isEnabled()
    for _ in range(4):
        doc.undo_stack.undo()
    assert saved(window, tmp_path / "p.stick") == before
    assert dialog.opacity.value() == 50  # the dialog follows the document
    dialog.close()


def test_a_video_follows_the_timeline(qtbot, window, tmp_path):
    load(window, make_video(tmp_path / "clip.mp4"))
    layer, state = window.reference.layer, window.state
    fps = window.doc.settings.fps  # 30; the clip is 10 fps: project frame f shows f/3
    for frame in (0, 9, 10, 30, 57, 12, 3):
        state.set_frame(frame)
        qtbot.waitUntil(lambda f=frame: layer.shown_seconds == f / fps, timeout=3000)
        index = int(frame / fps * VIDEO_FPS)
        assert frame_number(layer.picture_at(frame)) == index
        # the shown pixmap is that frame, not a neighbour (compared through the same path,
        # since the display may hold fewer colour bits than the video)
        shown = red_of(layer.item.pixmap())
        video = layer.media
        assert shown == red_of(pixmap_from_rgb(video.frame(index))), frame
        for other in (index - 1, index + 1):
            if 0 <= other < video.frame_count:
                assert shown != red_of(pixmap_from_rgb(video.frame(other))), (frame, other)
    state.set_frame(75)  # past the clip's 2 s: blank
    qtbot.waitUntil(lambda: layer.shown_seconds == 75 / fps, timeout=3000)
    assert layer.item.pixmap().isNull()


def test_a_missing_reference_opens_with_a_warning_and_is_kept(qtbot, window, answers, tmp_path):
    load(window, make_picture(tmp_path / "ref.png"))
    original = saved(window, tmp_path / "p.stick")
    (tmp_path / "ref.png").unlink()
    window.doc.open(tmp_path / "p.stick")
    assert any("ref.png" in e and "missing" in e for e in answers.errors)
    assert not window.reference.layer.item.isVisible()
    assert saved(window, tmp_path / "p.stick") == original


def test_trace_without_a_reference_says_to_load_one(qtbot, window):
    window.named_actions["trace_pose"].trigger()
    message = status(window)
    if HAS_EXTRA:
        assert "Load a reference" in message
    else:
        assert "pip install 'stickanimator[video]'" in message
    assert window.doc.undo_stack.count() == 0


@pytest.mark.skipif(HAS_EXTRA, reason="the video extra is installed here")
def test_without_the_video_extra_both_traces_say_how_to_install_it(qtbot, window, tmp_path):
    load(window, make_video(tmp_path / "clip.mp4"))
    steps = window.doc.undo_stack.count()
    for name in ("trace_pose", "trace_every"):
        window.named_actions[name].trigger()
        message = status(window)
        assert message.startswith("Tracing photos and videos needs the video extra")
        assert "pip install 'stickanimator[video]'" in message and message.count(". ") == 0
    assert window.doc.undo_stack.count() == steps


needs_detector = pytest.mark.skipif(
    not HAS_EXTRA or not MEDIA.is_dir(), reason="needs the video extra and ../shared/media"
)


@needs_detector
def test_trace_pose_on_a_photo_makes_one_undoable_key_on_the_person(qtbot, window, tmp_path):
    photo = MEDIA / "p02_arms_raised_y.jpg"
    load(window, photo)
    doc = window.doc
    qtbot.waitUntil(lambda: window.reference.layer.shown_seconds is not None, timeout=3000)
    before = saved(window, tmp_path / "p.stick")
    window.state.set_frame(12)
    window.named_actions["trace_pose"].trigger()
    assert doc.undo_stack.undoText() == "Trace Pose", status(window)
    pose = doc.key(12)
    assert pose is not None and pose.has("torso")
    assert pose.has("left_arm") and pose.has("right_arm")
    # the figure lies on the picture: inside its rectangle, arms raised above the shoulders
    ref = doc.reference
    half = np.array([1080, 720]) * ref.scale / 2
    points = pose.parts[pose.drawn].reshape(-1, 2)
    assert np.all(np.abs(points - ref.offset) <= half + 1e-6)
    for arm in ("left_arm", "right_arm"):
        assert pose.part(arm)[4, 1] > pose.part("torso")[1, 1]
    assert "Traced the pose on frame 12" in status(window)
    traced = saved(window, tmp_path / "p.stick")
    doc.undo_stack.undo()
    assert saved(window, tmp_path / "p.stick") == before
    doc.undo_stack.redo()
    assert saved(window, tmp_path / "p.stick") == traced


@needs_detector
def test_trace_every_n_frames_of_a_video_is_one_command_and_cancel_makes_none(
    qtbot, window, tmp_path
):
    load(window, MEDIA / "v02_dance_front_synthetic.mp4")
    doc = window.doc
    steps = doc.undo_stack.count()
    window.ask_trace_range = lambda first, last: (5, 35, 10)
    window.named_actions["trace_every"].trigger()
    assert doc.undo_stack.count() == steps + 1, status(window)
    keys = doc.key_frames()
    assert keys[0] >= 5 and keys[-1] <= 35 and {5, 15, 25, 35} <= set(keys)
    assert doc.undo_stack.undoText() == f"Trace {len(keys)} Keys"
    doc.undo_stack.undo()
    assert doc.key_frames() == []

    def cancel_soon(_value):
        if window.progress is not None:
            window.progress.cancel()

    window.ask_trace_range = lambda first, last: (0, 60, 10)
    original = window.reference._trace_range

    def traced_with_cancel(*args):
        from PySide6.QtCore import QTimer

        QTimer.singleShot(0, lambda: cancel_soon(0))
        return original(*args)

    window.reference._trace_range = traced_with_cancel
    window.named_actions["trace_every"].trigger()
    assert "cancelled" in status(window)
    assert doc.undo_stack.count() == steps + 1 and doc.key_frames() == []


def test_the_tracer_s_placement_is_where_the_sketch_draws_the_picture(qtbot, window, tmp_path):
    """Picture pixels map to the canvas points the pixmap item covers, so a traced key lies
    on the person the user sees."""
    from stickanimator.ui.reference import placement_of

    load(window, make_picture(tmp_path / "ref.png", (80, 120)))
    window.doc.set_reference_placement(offset=(35.0, -12.0), scale=1.7)
    layer = window.reference.layer
    placement = placement_of(window.doc.reference, (80, 120))
    item = layer.item
    for u, v in ((0, 0), (80, 120), (40, 60), (13, 101)):
        scene = item.mapToScene(u, v)
        canvas = placement.to_canvas(np.array([u, v], float))
        assert canvas == pytest.approx([scene.x(), -scene.y()], abs=1e-9)
    assert placement.to_canvas(np.array([40.0, 60.0])) == pytest.approx([35.0, -12.0])
