"""Starting the app after a crash: recovery is offered whether or not a file was named on
the command line, before the file is opened."""

from __future__ import annotations

import json
import uuid

import pytest

from stickanimator.app import start_session
from stickanimator.core.project import Project
from stickanimator.document.autosave import ENV_AUTOSAVE_DIR
from stickanimator.io.stickfile import write_project
from stickanimator.resources import resource_path

pytestmark = pytest.mark.gui


def standing():
    from stickanimator.io.stickfile import read_project

    return read_project(resource_path("examples", "wave.stick")).keys[0]


@pytest.fixture
def crashed(tmp_path, monkeypatch):
    """A project file (keys 0 and 5) and, in the autosave folder, the autosave (keys 0, 30
    and 60) a crashed run left of it; `original` says whose autosave it is."""
    path = tmp_path / "start.stick"
    write_project(Project(keys={0: standing(), 5: standing()}), path)
    folder = tmp_path / "crashed"
    folder.mkdir()
    monkeypatch.setenv(ENV_AUTOSAVE_DIR, str(folder))

    def crash(original):
        session = uuid.uuid4().hex
        keys = {0: standing(), 30: standing(), 60: standing()}
        write_project(Project(keys=keys), folder / f"{session}.stick", backup=False)
        description = {"original": str(original) if original else None, "saved_at": 0}
        (folder / f"{session}.json").write_text(json.dumps(description))

    return path, crash


def asked_to_recover(window, answer: bool) -> list[str]:
    asked = []
    window.ask_recover = lambda description: (asked.append(description), answer)[1]
    return asked


def test_opening_a_file_after_a_crash_offers_recovery_first(qtbot, window, crashed):
    path, crash = crashed
    crash(None)
    asked = asked_to_recover(window, False)
    start_session(window, path)
    assert len(asked) == 1
    assert window.doc.key_frames() == [0, 5]  # declined: the file opens
    assert window.doc.autosave.find_recovered() == []  # and the declined autosave is gone


def test_recovered_work_of_the_file_asked_for_is_kept(qtbot, window, crashed):
    path, crash = crashed
    crash(path)
    asked = asked_to_recover(window, True)
    start_session(window, path)
    assert len(asked) == 1
    assert window.doc.key_frames() == [0, 30, 60]  # the newer, unsaved work of that file
    assert window.doc.file_path.resolve() == path.resolve()
    assert window.isWindowModified()


def test_recovered_work_of_another_project_is_not_dropped_silently(qtbot, window, crashed, answers):
    from PySide6.QtWidgets import QMessageBox

    path, crash = crashed
    crash(None)
    asked_to_recover(window, True)
    answers.save_changes = QMessageBox.StandardButton.Cancel
    start_session(window, path)
    assert window.doc.key_frames() == [0, 30, 60]  # the user kept it rather than open the file


def test_without_a_file_recovery_is_offered_too(qtbot, window, crashed):
    _path, crash = crashed
    crash(None)
    asked = asked_to_recover(window, True)
    start_session(window, None)
    assert len(asked) == 1
    assert window.doc.key_frames() == [0, 30, 60]
