"""The desktop-app behaviour of the main window: title and prompts, recent files, examples,

drag and drop, exports with progress, About, errors in dialogs, crash recovery, start-up."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import uuid

import numpy as np
import pytest
from PySide6.QtCore import QMimeData, QPoint, QPointF, Qt, QUrl
from PySide6.QtGui import QDropEvent
from PySide6.QtWidgets import QMessageBox

from stickanimator.core.pose import Pose
from stickanimator.core.project import Project
from stickanimator.io.stickfile import write_project
from stickanimator.resources import resource_path
from stickanimator.ui.exports import EXPORTS

from .conftest import FIGURE, draw_figure

pytestmark = pytest.mark.gui


def child_env(tmp_path) -> dict:
    """The environment for an app started in a child process: its settings, data and
    autosave under tmp_path, never the user's."""
    return dict(
        os.environ,
        XDG_CONFIG_HOME=str(tmp_path / "config"),
        XDG_DATA_HOME=str(tmp_path / "data"),
        XDG_STATE_HOME=str(tmp_path / "state"),
        STICKANIMATOR_AUTOSAVE_DIR=str(tmp_path / "autosave"),
    )


def standing() -> Pose:
    """A drawn figure (the wave example's first key)."""
    from stickanimator.io.stickfile import read_project

    return read_project(resource_path("examples", "wave.stick")).keys[0]


def test_prompt_before_closing_over_unsaved_work(qtbot, window, answers):
    draw_figure(qtbot, window, FIGURE[:1])
    assert window.isWindowModified()
    answers.save_changes = QMessageBox.StandardButton.Cancel
    assert not window.close()
    assert window.isVisible()
    answers.save_changes = QMessageBox.StandardButton.Discard
    window.files.new_project()  # the same prompt guards New
    assert window.doc.key_frames() == []
    assert not window.isWindowModified()


def test_save_prompt_then_save_as(qtbot, window, answers, tmp_path):
    draw_figure(qtbot, window, FIGURE[:1])
    answers.save_changes = QMessageBox.StandardButton.Save
    answers.save_path = str(tmp_path / "kept.stick")
    assert window.files.maybe_save()
    assert (tmp_path / "kept.stick").exists()
    assert window.windowTitle().startswith("kept[*]")


def test_recent_files_and_layout_are_remembered(qtbot, window, answers, tmp_path, settings):
    path = tmp_path / "one.stick"
    write_project(Project(keys={0: standing()}), path)
    assert window.files.open_path(path)
    window.recent_menu.aboutToShow.emit()
    assert "one.stick" in [a.text() for a in window.recent_menu.actions()]
    window.close()
    assert not settings.value("window/geometry").isEmpty()
    assert settings.value("files/recent")[0] == str(path.resolve())


def test_open_example_and_save_it_elsewhere(qtbot, window, answers, tmp_path):
    titles = [a.text() for a in window.examples_menu.actions()]
    assert "Wave" in titles and "Jumping jacks" in titles
    wave = next(a for a in window.examples_menu.actions() if a.text() == "Wave")
    wave.trigger()
    assert len(window.doc.key_frames()) >= 5
    window.state.set_frame(20)
    window.editing.add_key()
    answers.save_path = str(tmp_path / "my-wave.stick")
    assert window.files.save()  # never over the shipped example: Save asks where
    assert (tmp_path / "my-wave.stick").exists()
    assert str(resource_path("examples")) not in " ".join(window.files.recent_files())


def test_drop_a_stick_file(qtbot, window, tmp_path):
    path = tmp_path / "dropped.stick"
    write_project(Project(keys={0: standing(), 12: standing()}), path)
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(path))])
    event = QDropEvent(
        QPointF(200, 200),
        Qt.DropAction.CopyAction,
        mime,
        Qt.MouseButton.LeftButton,
        Qt.KeyboardModifier.NoModifier,
    )
    window.dropEvent(event)
    qtbot.waitUntil(lambda: window.doc.key_frames() == [0, 12], timeout=2000)
    assert window.windowTitle().startswith("dropped[*]")


def test_export_frames_json_with_progress_and_cancel(qtbot, window, tmp_path):
    exports = {e.label: e for e in EXPORTS}
    assert "Frames JSON…" in exports
    export = exports["Frames JSON…"]
    labels = [a.text() for a in window.export_menu.actions()]
    assert labels == [e.label for e in EXPORTS]
    draw_figure(qtbot, window)
    out = tmp_path / "frames.json"
    assert not window.files.run_export(export, out, cancel_at=0.3)
    assert not out.exists()
    assert "cancelled" in window.statusBar().currentMessage()
    assert window.files.run_export(export, out)
    data = json.loads(out.read_text("utf-8"))
    assert data["format"] == "stickanimator-frames"
    assert data["frame_count"] == window.doc.frame_count
    if data["avatar"] is not None:  # when the avatar exporter is installed
        assert len(data["avatar"]["world_positions"]) == window.doc.frame_count


def test_about_lists_licences(qtbot, window):
    from stickanimator.ui.dialogs import AboutDialog, about_html

    text = about_html("0.1.0")
    assert "MIT" in text and "LGPL-3.0" in text
    dialog = AboutDialog("0.1.0", window)
    assert "StickAnimator 0.1.0" in dialog.browser.toPlainText()
    dialog.close()


def test_errors_show_in_a_dialog_and_the_log(qtbot, caplog):
    from stickanimator.ui.dialogs import ExceptionHook

    hook = ExceptionHook()
    shown = []
    hook.show = lambda text, details: shown.append((text, details))
    try:
        raise RuntimeError("boom")
    except RuntimeError:
        with caplog.at_level(logging.ERROR, logger="stickanimator"):
            hook(*sys.exc_info())
    assert shown and "boom" in shown[0][0] and "Traceback" in shown[0][1]
    assert "boom" in caplog.text


def test_crash_recovery_is_offered(qtbot, window, answers, tmp_path):
    folder = tmp_path / "crashed"
    folder.mkdir()
    session = uuid.uuid4().hex
    write_project(
        Project(keys={0: standing(), 30: standing()}), folder / f"{session}.stick", backup=False
    )
    (folder / f"{session}.json").write_text(json.dumps({"original": None, "saved_at": 0}))
    found = window.doc.autosave.find_recovered(folder)
    assert len(found) == 1
    answers.recover = True
    assert window.offer_recovery(found[0])
    assert window.doc.key_frames() == [0, 30]
    assert window.isWindowModified()


def test_timeline_drag_moves_a_key_in_one_command(qtbot, window):
    from .conftest import drag

    draw_figure(qtbot, window, FIGURE[:1])
    count = window.doc.undo_stack.count()
    timeline = window.timeline
    drag(
        qtbot, timeline, [QPoint(round(timeline.x_of(0)), 37), QPoint(round(timeline.x_of(24)), 37)]
    )
    assert window.doc.key_frames() == [24]
    assert window.doc.undo_stack.count() == count + 1
    # Escape cancels a key drag
    drag(
        qtbot,
        timeline,
        [QPoint(round(timeline.x_of(24)), 37), QPoint(round(timeline.x_of(50)), 37)],
        key=Qt.Key.Key_Escape,
    )
    assert window.doc.key_frames() == [24]


def test_copy_paste_duplicate_delete_keys(qtbot, window):
    draw_figure(qtbot, window, FIGURE[:2])
    window.named_actions["copy"].trigger()
    window.state.set_frame(30)
    window.named_actions["paste"].trigger()
    assert window.doc.key_frames() == [0, 30]
    assert window.doc.key(30) == window.doc.key(0)
    window.state.set_selected_keys({30})
    window.state.set_frame(50)
    window.named_actions["duplicate"].trigger()
    assert window.doc.key_frames() == [0, 30, 50]
    window.state.set_selected_keys({30, 50})
    window.named_actions["delete_keys"].trigger()
    assert window.doc.key_frames() == [0]
    window.named_actions["next_key"].setEnabled(True)
    window.state.set_frame(10)
    window.named_actions["prev_key"].trigger()
    assert window.state.frame == 0


def test_run_app_shows_the_window_and_opens_a_project(tmp_path):
    path = tmp_path / "start.stick"
    write_project(Project(keys={0: standing(), 5: standing()}), path)
    script = (
        "import sys\n"
        "from PySide6.QtCore import QTimer\n"
        "from stickanimator import app\n"
        "qapp = app.create_application(sys.argv)\n"
        "def check():\n"
        "    w = qapp.activeWindow() or qapp.topLevelWidgets()[0]\n"
        "    doc = next(x for x in qapp.topLevelWidgets() if hasattr(x, 'doc')).doc\n"
        "    print('KEYS', doc.key_frames() if doc else None)\n"
        "    print('SHOWN', round(app.TIMINGS['window_shown'], 3))\n"
        "    qapp.quit()\n"
        "QTimer.singleShot(2500, check)\n"
        f"sys.exit(app.run_app(sys.argv, {str(path)!r}))\n"
    )
    env = child_env(tmp_path)
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert "KEYS [0, 5]" in done.stdout, done.stdout + done.stderr
    assert "Traceback" not in done.stderr


def test_project_settings_dialog(qtbot, window):
    from stickanimator.ui.dialogs import SettingsDialog

    dialog = SettingsDialog(window.doc.settings, window)
    dialog.duration.setValue(240)
    dialog.interpolation.setCurrentText("linear")
    changes = dialog.changes(window.doc.settings)
    assert changes == {"duration_frames": 240, "interpolation": "linear"}
    window.doc.set_settings(**changes)
    assert window.state.frame_count == 240
    assert window.timeline_panel.frame_box.maximum() == 239
    window.named_actions["undo"].trigger()
    assert window.state.frame_count == 180
    dialog.close()


def test_the_mapping_editor_shows_the_default_avatars_parts(qtbot, window, answers):
    from stickanimator.ui.mapping_editor import PASSES, ROLE_ORDER

    shown = {}

    def look(editor):
        shown["rows"] = {
            editor.table.item(r, 0).text(): editor.cells[r][1].text()
            for r in range(len(ROLE_ORDER))
        }
        shown["check"], shown["ok"] = editor.check.text(), editor.ok_button.text()
        return True

    answers.edit_mapping = look
    window.avatar_control.edit_mapping()
    assert set(shown["rows"]) == {"Torso", "Head", "Left arm", "Right arm", "Left leg", "Right leg"}
    assert all(joints != "(not picked)" for joints in shown["rows"].values())
    assert shown["check"] == PASSES
    assert shown["ok"] == "Close"  # the built-in avatar's mapping is not changed
    assert window.doc.avatar_ref is None and not window.doc.undo_stack.canUndo()


def test_user_guide_opens(qtbot, window):
    from stickanimator.ui.dialogs import GuideDialog

    window.named_actions["guide"].trigger()
    guides = [w for w in window.findChildren(GuideDialog)]
    assert guides and "Drawing a pose" in guides[0].browser.toPlainText()
    guides[0].close()


def test_drop_an_avatar_on_the_3d_view(qtbot, window, answers):
    from PySide6.QtWidgets import QApplication

    from ..conftest import asset

    figure = asset("gltf", "rigged_figure.glb")
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(figure))])
    event = QDropEvent(
        QPointF(50, 50),
        Qt.DropAction.CopyAction,
        mime,
        Qt.MouseButton.LeftButton,
        Qt.KeyboardModifier.NoModifier,
    )
    QApplication.sendEvent(window.avatar_view, event)
    qtbot.waitUntil(lambda: window.doc.avatar_session.avatar.name == "rigged_figure", timeout=3000)
    assert answers.mapping_shown == 1


def test_onion_skin_shows_the_neighbouring_keys(qtbot, window):
    draw_figure(qtbot, window)
    window.state.set_frame(40)
    window.editing.add_key()
    window.doc.move_point(40, "left_arm", 4, (60.0, 120.0))
    window.state.set_frame(20)
    sketch = window.sketch
    assert not sketch._onion_prev.isVisible()
    qtbot.keyClick(sketch, Qt.Key.Key_O)
    assert window.state.onion
    assert sketch._onion_prev.isVisible() and sketch._onion_next.isVisible()
    assert sketch._onion_prev.pose() == window.doc.key(0)
    assert sketch._onion_next.pose() == window.doc.key(40)
    window.state.set_frame(40)
    assert sketch._onion_prev.isVisible() and not sketch._onion_next.isVisible()


def test_curves_show_the_selected_point_over_time(qtbot, window):
    draw_figure(qtbot, window)
    window.state.set_frame(60)
    window.editing.add_key()
    window.doc.move_point(60, "left_arm", 4, (60.0, 120.0))
    window.state.set_selection(("left_arm", 4))
    qtbot.wait(20)
    frames, xy = window.curves.series()
    assert len(frames) == window.doc.frame_count
    assert np.allclose(xy[60], (60.0, 120.0))
    assert 10.0 < xy[30, 1] < 120.0  # an in-between
    key_x, _ = window.curves.keys_y.getData()
    assert list(key_x) == [0, 60]
    assert "left arm, point 4" in window.curves.title.text()


#: the app in a child process that says "ready" once its document is loaded: by then the
#: SIGINT handler is installed (run_app installs it before the event loop starts)
READY_CHILD = """
import sys
from stickanimator import app

load = app.load_document

def load_and_tell(window, path):
    load(window, path)
    print("ready", flush=True)

app.load_document = load_and_tell
sys.exit(app.run_app([]))
"""


def test_ctrl_c_in_the_terminal_closes_the_window_cleanly(tmp_path):
    import selectors
    import signal

    env = child_env(tmp_path)
    child = subprocess.Popen(
        [sys.executable, "-c", READY_CHILD],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    with selectors.DefaultSelector() as waiting:  # the handshake, not a guess at a delay
        waiting.register(child.stdout, selectors.EVENT_READ)
        if not waiting.select(timeout=120):
            child.kill()
            pytest.fail("the app did not get ready within 120 s")
    assert child.stdout.readline().strip() == "ready", child.stderr.read()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=30)
    assert child.returncode == 0, err
    assert "Traceback" not in err
    assert (tmp_path / "config" / "StickAnimator" / "StickAnimator.conf").exists()


def test_the_cursor_says_what_a_press_would_do(qtbot, window):
    from stickanimator.core.pose import PART_INDEX

    from .conftest import view_pos

    sketch = window.sketch
    viewport = sketch.viewport()

    def hover(xy):
        target = view_pos(sketch, xy)
        qtbot.mouseMove(viewport, pos=target + QPoint(1, 0))  # the first move only enters
        qtbot.mouseMove(viewport, pos=target)
        qtbot.wait(20)  # a loaded machine may merge the two moves: move once more
        qtbot.mouseMove(viewport, pos=target)
        return viewport.cursor().shape()

    assert hover((150, -100)) == Qt.CursorShape.CrossCursor
    draw_figure(qtbot, window)
    assert hover(sketch.pose.parts[PART_INDEX["left_arm"], 4]) == Qt.CursorShape.SizeAllCursor
    assert hover(sketch.pose.head_center) == Qt.CursorShape.OpenHandCursor
    leg = sketch.pose.part("left_leg")
    assert hover((leg[1] + leg[2]) / 2) == Qt.CursorShape.PointingHandCursor
    assert hover((200, 100)) == Qt.CursorShape.ArrowCursor


class FakeClock:
    """A playback clock the test moves by hand (`Player.clock`)."""

    def __init__(self) -> None:
        self.now = 0

    def start(self) -> None:
        self.now = 0

    def elapsed(self) -> int:
        return self.now


def test_clicking_the_timeline_while_playing_plays_on_from_there(qtbot, window):
    draw_figure(qtbot, window, FIGURE[:1])
    clock = window.player.clock = FakeClock()
    window.named_actions["play"].trigger()
    clock.now = 1000  # one second of a 30 fps project
    qtbot.waitUntil(lambda: window.state.frame == 30, timeout=3000)
    timeline = window.timeline
    qtbot.mouseClick(timeline, Qt.MouseButton.LeftButton, pos=QPoint(round(timeline.x_of(120)), 12))
    assert window.state.frame == 120 and window.player.playing
    assert clock.now == 0  # the click restarted the clock from frame 120
    clock.now = 100  # three frames on
    qtbot.waitUntil(lambda: window.state.frame == 123, timeout=3000)
    assert window.player.playing
    window.named_actions["play"].trigger()


def test_drawing_while_playing_pauses_first(qtbot, window):
    window.named_actions["play"].trigger()
    qtbot.wait(150)
    draw_figure(qtbot, window, FIGURE[:1])
    assert not window.player.playing
    assert window.doc.key_frames() == [window.state.frame]


def test_k_while_playing_pauses_and_keys_the_frame_on_screen(qtbot, window):
    """K during playback: as an edit in the sketch, playback stops first, and the key is the
    frame the playhead shows (it kept playing, and the playhead ran on past the new key)."""
    draw_figure(qtbot, window, FIGURE[:1])
    clock = window.player.clock = FakeClock()
    window.named_actions["play"].trigger()
    clock.now = 1000  # one second of a 30 fps project
    qtbot.waitUntil(lambda: window.state.frame == 30, timeout=3000)
    qtbot.keyClick(window.sketch.viewport(), Qt.Key.Key_K)
    assert not window.player.playing
    assert 30 in window.doc.key_frames() and window.state.frame == 30
    clock.now = 2000
    qtbot.wait(100)
    assert window.state.frame == 30
