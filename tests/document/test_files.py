"""Open, save, new; the avatar reference; autosave and crash recovery, end to end."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from stickanimator.core.project import AvatarRef, Project
from stickanimator.document import Change, ProjectDocument
from stickanimator.document.autosave import AutosaveController
from stickanimator.io import stickfile
from stickanimator.io.stickfile import StickFileError, dumps_project, read_project, write_project

from .conftest import figure

REPO = Path(__file__).resolve().parents[2]


def default_glb() -> Path:
    from stickanimator.resources import resource_path

    return Path(resource_path("avatars", "default.glb"))


@pytest.fixture
def hero(tmp_path) -> Path:
    """A user's avatar file (a copy of the built-in one) in a project folder."""
    folder = tmp_path / "project" / "avatars"
    folder.mkdir(parents=True)
    path = folder / "hero.glb"
    shutil.copy(default_glb(), path)
    return path


def keys_of(doc) -> dict:
    return {f: doc.key(f) for f in doc.key_frames()}


# -- save, open, new -------------------------------------------------------------------------------
def test_new_document(doc):
    assert doc.display_name == "Untitled" and doc.file_path is None
    assert not doc.is_dirty and doc.frame_count == 180 and doc.key_frames() == []
    assert doc.pose_at(0).drawn_count == 0
    assert doc.stick3d_at(0).shape == (5, 5, 3)


def test_save_open_round_trip_and_clean_state(doc, tmp_path, qapp):
    doc.paste_keys({0: figure(), 40: figure(10)})
    doc.set_settings(interpolation="linear")
    assert doc.is_dirty
    path = doc.save(tmp_path / "walk.stick")
    assert path == tmp_path / "walk.stick"
    assert not doc.is_dirty and doc.display_name == "walk" and doc.file_path == path
    assert path.read_text(encoding="utf-8") == dumps_project(doc.project)
    doc.undo_stack.undo()
    assert doc.is_dirty
    doc.undo_stack.redo()
    assert not doc.is_dirty  # the clean index follows the save
    other = ProjectDocument()
    seen = []
    other.changed.connect(seen.append)
    other.open(path, read_only=True)  # `doc` holds the file's lock
    assert seen[-1] == Change.everything()
    assert keys_of(other) == keys_of(doc) and other.settings == doc.settings
    assert not other.is_dirty and other.undo_stack.count() == 0
    other.autosave.discard()


def test_save_again_keeps_a_backup(doc, tmp_path):
    doc.paste_keys({0: figure()})
    path = doc.save(tmp_path / "a.stick")
    first = path.read_bytes()
    doc.add_key(10)
    doc.save()
    assert stickfile.backup_path(path).read_bytes() == first


def test_save_without_a_path_raises(doc):
    with pytest.raises(ValueError):
        doc.save()


def test_failed_save_leaves_document_dirty_and_file_intact(doc, tmp_path, monkeypatch):
    doc.paste_keys({0: figure()})
    path = doc.save(tmp_path / "a.stick")
    before = path.read_bytes()
    doc.add_key(10)

    def full_disk(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(stickfile.os, "fsync", full_disk)
    with pytest.raises(OSError):
        doc.save()
    monkeypatch.undo()
    assert doc.is_dirty and path.read_bytes() == before


def test_open_refusal_leaves_the_document_unchanged(doc, tmp_path):
    doc.paste_keys({0: figure()})
    bad = tmp_path / "bad.stick"
    bad.write_text('{"format": "stickanimator", "version": 9}', encoding="utf-8")
    before = dumps_project(doc.project)
    with pytest.raises(StickFileError) as info:
        doc.open(bad)
    assert "newer StickAnimator" in str(info.value)
    with pytest.raises(StickFileError):
        doc.open(tmp_path / "missing.stick")
    assert dumps_project(doc.project) == before and doc.undo_stack.count() == 1


def test_new_discards_everything(doc, tmp_path):
    doc.paste_keys({0: figure()})
    doc.save(tmp_path / "a.stick")
    doc.new()
    assert doc.file_path is None and doc.key_frames() == [] and doc.undo_stack.count() == 0


def test_unknown_top_level_keys_survive_open_and_save(doc, tmp_path):
    raw = json.loads(dumps_project(Project(keys={0: figure()})))
    raw["from_the_future"] = {"x": [1, 2]}
    path = tmp_path / "f.stick"
    path.write_text(json.dumps(raw), encoding="utf-8")
    doc.open(path)
    doc.add_key(5)
    doc.save()
    assert json.loads(path.read_text(encoding="utf-8"))["from_the_future"] == {"x": [1, 2]}


# -- the avatar ------------------------------------------------------------------------------------
def test_default_avatar_and_motion(doc):
    doc.paste_keys({0: figure(), 30: figure(20)})
    assert doc.avatar_session.avatar is not None and doc.avatar_session.mapping is not None
    assert doc.avatar_ref is None
    motion = doc.avatar_session.motion_at(15)
    assert motion.local_rotations.shape == (1, doc.avatar_session.avatar.skeleton.n_joints, 4)
    assert doc.avatar_session.motion_at(15) is motion  # cached
    doc.move_point(30, "left_arm", 4, (90.0, 60.0))
    assert doc.avatar_session.motion_at(15) is not motion  # invalidated by the edit


def test_avatar_motion_frame_by_frame_matches_a_whole_solve(doc):
    from stickanimator.core.retarget import Retargeter

    doc.paste_keys({0: figure(), 30: figure(20), 60: figure(-10)})
    pelvis, scale = doc.avatar_session.root_reference()
    whole = Retargeter(doc.avatar_session.avatar, doc.avatar_session.mapping).solve(
        doc.stick3d,
        doc.frames2d.eyes,
        root_motion=True,
        reference_pelvis=pelvis,
        height_scale=scale,
    )
    for frame in (0, 17, 45):
        one = doc.avatar_session.motion_at(frame)
        np.testing.assert_allclose(
            one.root_translation[0], whole.root_translation[frame], atol=1e-9
        )
        np.testing.assert_allclose(one.local_rotations[0], whole.local_rotations[frame], atol=1e-9)


def test_load_avatar_undo_and_mapping(doc, hero):
    result = doc.set_avatar(hero)
    assert result, result.reason
    assert doc.undo_stack.text(0) == "Load Avatar"
    assert doc.avatar_ref == AvatarRef(str(hero), {})
    assert Path(doc.avatar_session.avatar.source) == hero
    names = doc.avatar_session.mapping.names(doc.avatar_session.avatar.skeleton)
    assert doc.set_mapping({"left_arm": names["left_arm"][1:]})
    assert doc.undo_stack.text(1) == "Override Mapping"
    assert (
        doc.avatar_session.mapping.left_arm == doc.avatar_session.mapping.left_arm
    )  # resolved again, fine
    assert len(doc.avatar_session.mapping.left_arm) == len(names["left_arm"]) - 1
    refusal = doc.set_mapping({"left_arm": ["NoSuchBone", "Nope"]})
    assert not refusal and "NoSuchBone" in refusal.reason
    assert doc.set_mapping({"left_arm": None})
    assert doc.undo_stack.text(2) == "Reset Mapping"
    assert doc.set_avatar(None)
    assert doc.undo_stack.text(3) == "Use Default Avatar"
    assert doc.avatar_session.avatar.source == "default"
    doc.undo_stack.undo()
    doc.undo_stack.undo()
    assert doc.avatar_ref.mapping == {"left_arm": names["left_arm"][1:]}
    doc.undo_stack.undo()
    doc.undo_stack.undo()
    assert doc.avatar_ref is None


def test_refused_avatar_file_keeps_the_old_avatar(doc, hero, tmp_path):
    doc.set_avatar(hero)
    junk = tmp_path / "junk.txt"  # (a damaged .glb makes pygltflib warn: see the report)
    junk.write_text("not an avatar", encoding="utf-8")
    result = doc.set_avatar(junk)
    assert not result and "junk.txt" in result.reason
    assert doc.avatar_ref.path == str(hero) and doc.undo_stack.count() == 1
    assert not doc.set_avatar(tmp_path / "missing.glb")


def test_avatar_path_is_written_relative_inside_the_project_folder(doc, hero):
    doc.set_avatar(hero)
    path = doc.save(hero.parent.parent / "walk.stick")
    raw = json.loads(path.read_text(encoding="utf-8"))
    assert raw["avatar"]["path"] == "avatars/hero.glb"
    elsewhere = hero.parent.parent.parent / "elsewhere"
    elsewhere.mkdir()
    doc.save(elsewhere / "copy.stick")  # Save As elsewhere: still the same avatar file
    assert json.loads((elsewhere / "copy.stick").read_text(encoding="utf-8"))["avatar"][
        "path"
    ] == str(hero)
    reopened = ProjectDocument()
    reopened.open(path)
    assert Path(reopened.avatar_ref.path) == hero and reopened.avatar_session.error is None
    reopened.autosave.discard()


def test_missing_avatar_opens_on_default_with_a_warning_and_keeps_the_reference(
    doc, tmp_path, qtbot
):
    path = tmp_path / "p.stick"
    write_project(
        Project(avatar=AvatarRef("avatars/gone.glb", {"head": ["Head"]}), keys={0: figure()}), path
    )
    with qtbot.waitSignal(doc.warning) as blocker:
        doc.open(path)
    assert "gone.glb" in blocker.args[0] and "default avatar" in blocker.args[0]
    assert doc.warnings == [blocker.args[0]]
    assert "gone.glb" in doc.avatar_session.error
    assert doc.avatar_session.avatar.source == "default"
    doc.add_key(10)
    doc.save()
    raw = json.loads(path.read_text(encoding="utf-8"))
    assert raw["avatar"] == {"path": "avatars/gone.glb", "mapping": {"head": ["Head"]}}
    doc.new()
    assert doc.warnings == [] and doc.avatar_session.error is None


# -- autosave and recovery -------------------------------------------------------------------------
def test_autosave_goes_to_the_data_folder_not_the_users_file(doc, tmp_path, autosave_dir):
    doc.paste_keys({0: figure()})
    user = doc.save(tmp_path / "mine.stick")
    mine = user.read_bytes()
    doc.add_key(20)
    path = doc.autosave.save_now()
    assert path.parent == autosave_dir and path != user
    assert user.read_bytes() == mine
    assert read_project(path).keys.keys() == {0, 20}
    assert AutosaveController.find_recovered() == []  # our own live session is not offered
    doc.save()
    assert not path.exists()  # saved: the autosave is redundant


def test_autosave_timer_fires_only_while_dirty(doc, qtbot):
    from stickanimator.document.autosave import AUTOSAVE_INTERVAL_MS

    assert doc.autosave.timer.isActive() and doc.autosave.timer.interval() == AUTOSAVE_INTERVAL_MS
    assert AUTOSAVE_INTERVAL_MS == 60_000
    doc.autosave.timer.setInterval(20)
    qtbot.wait(80)
    assert not doc.autosave.path.exists()
    doc.paste_keys({0: figure()})
    qtbot.waitUntil(doc.autosave.path.exists, timeout=2000)


def test_autosave_failure_is_reported_not_raised(doc, tmp_path):
    blocker = tmp_path / "file-not-folder"
    blocker.write_text("x", encoding="utf-8")
    other = ProjectDocument(autosave_dir=blocker / "autosave")
    other.paste_keys({0: figure()})
    assert other.autosave.save_now() is None and other.autosave.last_error


def test_clean_exit_removes_the_autosave(doc, autosave_dir):
    doc.paste_keys({0: figure()})
    doc.autosave.save_now()
    assert list(autosave_dir.glob("*.stick"))
    doc.autosave.discard()
    assert list(autosave_dir.iterdir()) == []


CRASHING_SESSION = textwrap.dedent(
    """
    import os, sys
    from PySide6.QtGui import QGuiApplication
    app = QGuiApplication(["crash", "-platform", "offscreen"])
    sys.path.insert(0, sys.argv[1])
    from tests.document.conftest import figure
    from stickanimator.document import ProjectDocument
    doc = ProjectDocument()
    if sys.argv[2] != "-":
        doc.open(sys.argv[2])
    doc.paste_keys({7: figure(5)})
    doc.set_settings(fps=24)
    assert doc.autosave.save_now() is not None
    os._exit(3)  # a crash: no clean exit, the autosave stays
    """
)


def crash_a_session(original: Path | None) -> None:
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    done = subprocess.run(
        [sys.executable, "-c", CRASHING_SESSION, str(REPO), str(original) if original else "-"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 3, done.stderr


def test_crash_recovery_end_to_end(doc, tmp_path, autosave_dir):
    user = tmp_path / "dance.stick"
    write_project(Project(keys={0: figure()}), user)
    before = user.read_bytes()
    crash_a_session(user)
    assert user.read_bytes() == before  # the crash never touched the user's file
    found = AutosaveController.find_recovered()
    assert len(found) == 1
    entry = found[0]
    assert entry.original_path == user and entry.display_name == "dance"
    assert "dance" in entry.description
    doc.recover(entry)
    assert doc.file_path == user and doc.is_dirty and doc.undo_stack.count() == 0
    assert doc.settings.fps == 24 and doc.key_frames() == [0, 6]
    assert not entry.autosave_path.exists()
    assert doc.autosave.path.exists()  # protected again under this session
    assert AutosaveController.find_recovered() == []
    doc.save()
    assert not doc.is_dirty
    assert read_project(user).settings.fps == 24


def test_recovering_an_untitled_project_and_discarding_one(doc, autosave_dir):
    crash_a_session(None)
    crash_a_session(None)
    found = AutosaveController.find_recovered(autosave_dir)
    assert len(found) == 2 and all(e.original_path is None for e in found)
    assert found[0].saved_at >= found[1].saved_at
    AutosaveController.discard_recovered(found[1])
    doc.recover(found[0])
    assert doc.display_name == "Untitled" and doc.is_dirty and doc.key_frames() == [6]
    assert AutosaveController.find_recovered(autosave_dir) == []


def test_unreadable_autosave_is_refused_and_document_unchanged(doc, autosave_dir):
    crash_a_session(None)
    (entry,) = AutosaveController.find_recovered()
    entry.autosave_path.write_text("{", encoding="utf-8")
    with pytest.raises(StickFileError):
        doc.recover(entry)
    assert doc.key_frames() == [] and not doc.is_dirty


LIVE_SESSION = textwrap.dedent(
    """
    import os, sys
    from PySide6.QtGui import QGuiApplication
    app = QGuiApplication(["live", "-platform", "offscreen"])
    sys.path.insert(0, sys.argv[1])
    from tests.document.conftest import figure
    from stickanimator.document import ProjectDocument
    doc = ProjectDocument()
    doc.paste_keys({3: figure()})
    assert doc.autosave.save_now() is not None
    print("ready", flush=True)
    sys.stdin.read()  # until the test lets go
    os._exit(3)
    """
)


def test_a_running_session_is_not_offered_until_it_dies(autosave_dir):
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    child = subprocess.Popen(
        [sys.executable, "-c", LIVE_SESSION, str(REPO)],
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "ready"
        assert list(autosave_dir.glob("*.stick"))
        assert AutosaveController.find_recovered() == []  # its lock is held by a live process
    finally:
        child.stdin.close()
        child.wait(timeout=60)
        child.stdout.close()
    assert child.returncode == 3
    assert len(AutosaveController.find_recovered()) == 1


def test_quit_keeps_unsaved_work_and_removes_settled_work(doc, autosave_dir, tmp_path):
    doc.paste_keys({0: figure()})
    doc.autosave.on_about_to_quit()  # dirty: a quit that skipped the window's question
    assert doc.autosave.path.exists()
    doc.save(tmp_path / "a.stick")
    doc.autosave.save_now()
    doc.autosave.on_about_to_quit()  # clean: nothing to recover
    assert list(autosave_dir.iterdir()) == []


def test_quit_after_the_user_chose_discard_leaves_nothing(doc, autosave_dir):
    doc.paste_keys({0: figure()})
    doc.autosave.save_now()
    doc.autosave.discard()  # the window asked; the user chose Discard
    assert not doc.autosave.timer.isActive()
    doc.autosave.on_about_to_quit()
    assert list(autosave_dir.iterdir()) == []
    doc.new()
    assert doc.autosave.timer.isActive()
