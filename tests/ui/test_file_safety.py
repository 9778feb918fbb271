"""Issue 15 in the window: a project open elsewhere is opened read-only or anyway as the user
answers, a save over a file changed on disk or read-only asks first, autosave failures are
shown, and text from a file is shown as plain text in every message box."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QLabel, QMessageBox

from stickanimator.document.autosave import AUTOSAVE_FAILURES_SHOWN, RecoveredProject
from stickanimator.io.stickfile import dumps_project
from stickanimator.ui.dialogs import SettingsDialog
from stickanimator.ui.files import InUseAnswer, OverwriteAnswer

from .conftest import draw, make_document

MARKUP = '<a href="http://x">link</a><b>bold</b>'


def a_project(tmp_path: Path, name: str = "walk.stick") -> Path:
    doc = make_document(tmp_path / "maker-autosave")
    path = doc.save(tmp_path / name)
    doc.new()
    doc.autosave.discard()
    return path


def draw_torso(qtbot, window) -> None:
    """One stroke on the sketch, as the user draws: the document has unsaved work."""
    draw(qtbot, window.sketch, [(0, 92), (2, 60), (0, 20), (-1, -20)])
    assert window.doc.is_dirty


def test_a_project_open_in_another_window_opens_read_only_and_saves_as(
    qtbot, window, answers, tmp_path
):
    path = a_project(tmp_path)
    other = make_document(tmp_path / "other-autosave")
    other.open(path)  # another window has it
    answers.file_in_use = InUseAnswer.CANCEL
    assert not window.files.open_path(path)
    assert "already open in another StickAnimator window" in answers.asked[-1]
    assert window.doc.file_path is None
    answers.file_in_use = InUseAnswer.READ_ONLY
    assert window.files.open_path(path)
    assert window.doc.is_read_only and "read-only" in window.statusBar().currentMessage()
    draw_torso(qtbot, window)
    before = path.read_bytes()
    copy = tmp_path / "mine.stick"
    answers.save_path = str(copy)
    window.named_actions["save"].trigger()  # Save on a read-only project asks for a name
    assert path.read_bytes() == before
    assert copy.read_text("utf-8") == dumps_project(window.doc.project)
    assert not window.doc.is_read_only and window.doc.file_path == copy
    other.new()


def test_open_anyway_opens_it_editable(qtbot, window, answers, tmp_path):
    path = a_project(tmp_path)
    other = make_document(tmp_path / "other-autosave")
    other.open(path)
    answers.file_in_use = InUseAnswer.ANYWAY
    assert window.files.open_path(path)
    assert not window.doc.is_read_only
    draw_torso(qtbot, window)
    window.named_actions["save"].trigger()
    assert path.read_text("utf-8") == dumps_project(window.doc.project)
    other.new()


def test_a_file_changed_on_disk_asks_overwrite_save_as_or_cancel(qtbot, window, answers, tmp_path):
    path = a_project(tmp_path)
    assert window.files.open_path(path)
    draw_torso(qtbot, window)
    raw = json.loads(path.read_text("utf-8"))
    raw["settings"]["fps"] = 24
    path.write_text(json.dumps(raw), encoding="utf-8")  # saved by another program meanwhile
    elsewhere = path.read_bytes()
    answers.overwrite = OverwriteAnswer.CANCEL
    window.named_actions["save"].trigger()
    assert "changed on disk" in answers.asked[-1] and "Overwrite it" in answers.asked[-1]
    assert path.read_bytes() == elsewhere and window.doc.is_dirty
    answers.overwrite = OverwriteAnswer.SAVE_AS
    answers.save_path = str(tmp_path / "kept.stick")
    window.named_actions["save"].trigger()
    assert path.read_bytes() == elsewhere and window.doc.file_path == tmp_path / "kept.stick"
    assert not window.doc.is_dirty


def test_overwrite_replaces_the_file_changed_on_disk(qtbot, window, answers, tmp_path):
    path = a_project(tmp_path)
    assert window.files.open_path(path)
    draw_torso(qtbot, window)
    path.write_text(path.read_text("utf-8").replace('"fps": 30', '"fps": 24'), encoding="utf-8")
    answers.overwrite = OverwriteAnswer.OVERWRITE
    window.named_actions["save"].trigger()
    assert path.read_text("utf-8") == dumps_project(window.doc.project)
    assert not window.doc.is_dirty


def test_saving_over_a_read_only_file_asks_first(qtbot, window, answers, tmp_path):
    path = a_project(tmp_path)
    path.chmod(0o444)
    assert window.files.open_path(path)
    draw_torso(qtbot, window)
    before = path.read_bytes()
    answers.overwrite = OverwriteAnswer.CANCEL
    window.named_actions["save"].trigger()
    assert "read-only" in answers.asked[-1] and path.read_bytes() == before
    answers.overwrite = OverwriteAnswer.OVERWRITE
    window.named_actions["save"].trigger()
    assert path.read_text("utf-8") == dumps_project(window.doc.project)


def test_autosave_failures_show_a_warning_then_a_dialog(qtbot, window, answers, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    window.doc.autosave.session.folder = blocker / "autosave"  # cannot be made
    draw_torso(qtbot, window)
    window.doc.autosave.timer.timeout.emit()  # the autosave timer fires
    assert "Autosave failed (Not a directory)" in window.statusBar().currentMessage()
    assert answers.errors == []
    for _ in range(AUTOSAVE_FAILURES_SHOWN - 1):
        window.doc.autosave.timer.timeout.emit()
    assert len(answers.errors) == 1
    shown = answers.errors[0]
    assert str(window.doc.autosave.path) in shown and "Not a directory" in shown
    window.doc.autosave.timer.timeout.emit()
    assert len(answers.errors) == 1  # once, not on every tick


# -- plain text ---------------------------------------------------------------------------------
@pytest.fixture
def shown_boxes(monkeypatch):
    """Message boxes that would open: recorded instead of run."""
    boxes: list[QMessageBox] = []

    def record(box):
        boxes.append(box)
        return int(QMessageBox.StandardButton.Cancel)

    monkeypatch.setattr(QMessageBox, "exec", record)
    return boxes


def assert_plain(box: QMessageBox) -> None:
    label = box.findChild(QLabel, "qt_msgbox_label")
    assert box.textFormat() == Qt.TextFormat.PlainText
    assert label.textFormat() == Qt.TextFormat.PlainText  # no link is live, nothing bold
    assert '<a href="http:' in label.text() and "<b>bold</b>" in label.text()


def test_markup_in_an_avatar_path_is_shown_as_text(qtbot, window, tmp_path, shown_boxes):
    path = a_project(tmp_path)
    raw = json.loads(path.read_text("utf-8"))
    raw["avatar"] = {"path": f"{MARKUP}.glb", "mapping": {}}
    raw["future_field"] = MARKUP  # unknown fields are kept, and never shown as markup
    path.write_text(json.dumps(raw), encoding="utf-8")
    assert window.files.open_path(path)
    (warning,) = window.doc.warnings  # what the window shows in its error dialog:
    type(window).show_error(window, warning)
    (box,) = shown_boxes
    assert "default avatar is shown" in box.text()
    assert_plain(box)
    box.grab().save(str(tmp_path / "warning.png"))


def test_every_question_shows_file_text_as_plain_text(qtbot, window, tmp_path, shown_boxes):
    win = type(window)
    entry = RecoveredProject(tmp_path / "x.stick", Path(f"/home/{MARKUP}.stick"), 0.0)
    assert not win.ask_recover(window, entry.description)
    win.ask_file_in_use(window, f"{MARKUP}.stick is already open in another window.")
    win.ask_overwrite(window, f"{MARKUP}.stick was changed on disk.")
    window.doc.save(tmp_path / f"{MARKUP.replace('/', '_')}.stick")
    window.doc.paste_keys({})  # nothing to do: the name is what matters below
    win.ask_save_changes(window)
    assert len(shown_boxes) == 4
    for box in shown_boxes[:3]:
        assert_plain(box)
    assert shown_boxes[3].textFormat() == Qt.TextFormat.PlainText
    assert "<b>bold<" in shown_boxes[3].text()


def test_the_duration_box_offers_what_the_reader_takes(window):
    from stickanimator.core.project import MAX_DURATION_FRAMES

    dialog = SettingsDialog(window.doc.settings, window)
    assert dialog.duration.maximum() == MAX_DURATION_FRAMES
