"""Issue 15, the document's part: open changes nothing until the new project is read whole,
recovery writes before it deletes, one lock per open project file, changes on disk and
read-only files are caught before a save overwrites them, autosave failures are reported."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from stickanimator.core.anatomy import DURATION_MAX
from stickanimator.core.project import MAX_DURATION_FRAMES
from stickanimator.document.autosave import AUTOSAVE_FAILURES_SHOWN, find_recovered
from stickanimator.document.document import ProjectDocument
from stickanimator.document.projectfile import Conflict, FileInUse, SaveConflict, lock_path
from stickanimator.io.stickfile import StickFileError, dumps_project

from .conftest import figure


def saved_project(tmp_path: Path, name: str = "walk.stick", avatar: str | None = None) -> Path:
    """A small project written by one document (which is then closed)."""
    doc = ProjectDocument()
    doc.paste_keys({0: figure(), 20: figure(12)})
    path = doc.save(tmp_path / name)
    doc.autosave.discard()
    doc.new()  # releases the lock
    if avatar is not None:
        raw = json.loads(path.read_text(encoding="utf-8"))
        raw["avatar"] = {"path": avatar, "mapping": {}}
        path.write_text(json.dumps(raw), encoding="utf-8")
    return path


def open_with_work(tmp_path: Path) -> tuple[ProjectDocument, Path, bytes]:
    """A document with an unsaved edit on top of a saved file, autosaved."""
    doc = ProjectDocument()
    path = saved_project(tmp_path, "mine.stick")
    doc.open(path)
    doc.paste_keys({40: figure(5)})
    assert doc.autosave.save_now() is not None
    return doc, path, doc.autosave.path.read_bytes()


def unreadable_avatar_paths(tmp_path: Path) -> list[str]:
    paths = [str(tmp_path / ("a" * 300 + ".glb"))]  # a name over 255 bytes: ENAMETOOLONG
    if os.geteuid() != 0:  # root enters any folder
        shut = tmp_path / "shut"
        shut.mkdir()
        (shut / "hero.glb").write_bytes(b"glTF")
        shut.chmod(0)
        paths.append(str(shut / "hero.glb"))
    return paths


# -- 1. open changes nothing until the new project is fully read -------------------------------
def test_a_failed_open_leaves_document_undo_and_autosave_untouched(qapp, tmp_path):
    doc, mine, autosaved = open_with_work(tmp_path)
    before = dumps_project(doc.project)
    bad = tmp_path / "broken.stick"
    bad.write_text('{"format": "stickanimator", "version": 1, "settings": [}', encoding="utf-8")
    with pytest.raises(StickFileError) as caught:
        doc.open(bad)
    assert "not valid JSON" in str(caught.value) and "\n" not in str(caught.value)
    assert dumps_project(doc.project) == before and doc.file_path == mine
    assert doc.undo_stack.count() == 1 and doc.is_dirty
    assert doc.autosave.path.read_bytes() == autosaved
    doc.autosave.discard()


def test_an_avatar_path_the_system_refuses_opens_on_the_default_avatar(qapp, tmp_path):
    for avatar in unreadable_avatar_paths(tmp_path):
        path = saved_project(tmp_path, "hero.stick", avatar=avatar)
        doc = ProjectDocument()
        doc.open(path)  # no OSError, no traceback
        try:
            assert doc.file_path == path and doc.avatar_ref is not None
            assert len(doc.warnings) == 1 and "default avatar is shown" in doc.warnings[0]
            assert doc.avatar_session.avatar is not None  # the built-in one
            assert doc.save() == path
            kept = json.loads(path.read_text("utf-8"))["avatar"]["path"]
            assert os.path.normpath(path.parent / kept) == avatar
        finally:
            doc.autosave.discard()
            doc.new()
    for folder in tmp_path.iterdir():
        if folder.is_dir():
            folder.chmod(0o755)


def test_an_avatar_that_fails_to_load_is_checked_before_the_swap(qapp, tmp_path, monkeypatch):
    """A NaN or oversized avatar raises inside the loader; the document is replaced only
    after the avatar was tried, and the failure is a warning, never an exception."""
    from stickanimator.document import avatar_session

    doc, _mine, autosaved = open_with_work(tmp_path)
    avatar = tmp_path / "big.glb"
    avatar.write_bytes(b"glTF")
    path = saved_project(tmp_path, "big.stick", avatar=str(avatar))
    seen: list[int] = []

    def exploding(self, ref):
        seen.append(doc.undo_stack.count())  # the old project is still there
        raise MemoryError

    monkeypatch.setattr(avatar_session.AvatarSession, "_loaded", exploding)
    doc.open(path)
    assert seen == [1] and doc.undo_stack.count() == 0 and doc.file_path == path
    assert "could not be read (MemoryError)" in doc.warnings[0]
    assert autosaved  # the old autosave went only with the swap
    doc.autosave.discard()


def test_render_with_an_unreadable_avatar_path_says_one_sentence(tmp_path):
    """A project avatar whose path cannot even be read (a name too long for the file system):
    one warning saying so, and the render made on the default avatar, as the app shows it."""
    path = saved_project(tmp_path, "hero.stick", avatar=str(tmp_path / ("b" * 300 + ".glb")))
    env = dict(os.environ, STICKANIMATOR_AUTOSAVE_DIR=str(tmp_path / "autosave"))
    out = tmp_path / "x.png"
    result = subprocess.run(
        [sys.executable, "-m", "stickanimator", "render", str(path), "--frame", "0", "-o",
         str(out)],
        capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr and len(lines) == 1
    assert "could not be read" in lines[0] and "default avatar" in lines[0]
    assert out.stat().st_size > 1000


# -- 2. recover writes before it deletes ------------------------------------------------------
def crashed_autosave(tmp_path: Path, autosave_dir: Path) -> Path:
    """An autosave left behind by a session that died: its lock is stale."""
    doc = ProjectDocument(autosave_dir=autosave_dir)
    doc.paste_keys({0: figure(), 30: figure(8)})
    written = doc.autosave.save_now()
    assert written is not None
    doc.autosave.session._lock.unlock()  # what a kill -9 leaves: files, no live lock
    doc.autosave.session._lock = None
    return written


def test_recover_keeps_the_old_autosave_when_the_new_one_cannot_be_written(
    qapp, tmp_path, autosave_dir, monkeypatch
):
    old = crashed_autosave(tmp_path, autosave_dir)
    old_bytes = old.read_bytes()
    (entry,) = find_recovered(autosave_dir)
    doc = ProjectDocument(autosave_dir=autosave_dir)
    from stickanimator.document.autosave import AutosaveSession

    def full_disk(self, project, original):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(AutosaveSession, "save", full_disk)
    doc.recover(entry)  # the failure between writing and deleting
    assert old.read_bytes() == old_bytes and doc.is_dirty
    monkeypatch.undo()
    assert doc.autosave.failures == 1


def test_recover_writes_the_new_autosave_before_deleting_the_old(qapp, tmp_path, autosave_dir):
    old = crashed_autosave(tmp_path, autosave_dir)
    (entry,) = find_recovered(autosave_dir)
    doc = ProjectDocument(autosave_dir=autosave_dir)
    order: list[str] = []
    from stickanimator.document import document as document_module

    real_discard = document_module.discard_recovered

    def discard(e):
        order.append("delete" if doc.autosave.path.exists() else "delete before the write")
        real_discard(e)

    document_module.discard_recovered = discard
    try:
        doc.recover(entry)
    finally:
        document_module.discard_recovered = real_discard
    assert order == ["delete"] and not old.exists()
    assert dumps_project(doc.project) == doc.autosave.path.read_text("utf-8")
    doc.autosave.discard()


# -- 3. a lock per open project file ----------------------------------------------------------
def test_a_second_document_on_the_same_file_is_told(qapp, tmp_path):
    path = saved_project(tmp_path)
    first, second = ProjectDocument(), ProjectDocument()
    first.open(path)
    assert lock_path(path).exists()
    with pytest.raises(FileInUse) as caught:
        second.open(path)
    assert "already open in another StickAnimator window" in str(caught.value)
    assert second.file_path is None  # unchanged
    second.open(path, read_only=True)
    assert second.is_read_only
    with pytest.raises(ValueError):
        second.save()  # read-only: only Save As
    copy = second.save(tmp_path / "copy.stick")
    assert not second.is_read_only and lock_path(copy).exists()
    first.open(path)  # the same file again in the same document: its own lock
    assert first.file_path == path
    first.new()  # the lock goes with the file
    assert not lock_path(path).exists()
    second.open(path)  # free now
    for doc in (first, second):
        doc.autosave.discard()
        doc.new()


def test_save_as_onto_a_file_open_elsewhere_is_refused(qapp, tmp_path):
    path = saved_project(tmp_path)
    first, second = ProjectDocument(), ProjectDocument()
    first.open(path)
    second.paste_keys({0: figure()})
    with pytest.raises(FileInUse):
        second.save(path)
    assert second.is_dirty and second.file_path is None
    first.new()


CHILD = textwrap.dedent(
    """
    import sys
    from PySide6.QtCore import QCoreApplication
    from stickanimator.document.document import ProjectDocument
    app = QCoreApplication([])
    doc = ProjectDocument(autosave_dir=sys.argv[2])
    doc.open(sys.argv[1])
    print("open", flush=True)
    sys.stdin.readline()
    """
)


def test_a_project_open_in_another_process_is_told_and_its_stale_lock_taken_over(qapp, tmp_path):
    path = saved_project(tmp_path)
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path), str(tmp_path / "child-autosave")],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert child.stdout is not None and child.stdout.readline().strip() == "open"
        doc = ProjectDocument()
        with pytest.raises(FileInUse) as caught:
            doc.open(path)
        assert f"process {child.pid}" in str(caught.value)
        child.kill()  # kill -9: the lock file stays, its process is gone
        child.wait(30)
        assert lock_path(path).exists()
        doc.open(path)  # the stale lock is taken over
        assert doc.file_path == path and not doc.is_read_only
        doc.new()
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(30)
        for pipe in (child.stdin, child.stdout):
            if pipe is not None:
                pipe.close()


# -- 4. changed on disk, 7. read-only files ---------------------------------------------------
def test_a_file_changed_on_disk_is_not_overwritten_without_asking(qapp, tmp_path):
    path = saved_project(tmp_path)
    doc = ProjectDocument()
    doc.open(path)
    doc.paste_keys({40: figure(3)})
    elsewhere = path.read_text("utf-8").replace('"duration_frames": 180', '"duration_frames": 90')
    path.write_text(elsewhere, encoding="utf-8")  # another program saved meanwhile
    with pytest.raises(SaveConflict) as caught:
        doc.save()
    assert caught.value.kind is Conflict.CHANGED_ON_DISK and "changed on disk" in str(caught.value)
    assert path.read_text("utf-8") == elsewhere and doc.is_dirty
    doc.save(overwrite=True)
    assert path.read_text("utf-8") == dumps_project(doc.project)
    doc.paste_keys({50: figure(2)})
    doc.save()  # what this document wrote is what is there: no question
    os.utime(path, (1, 1))  # touched only, same bytes: not a change
    doc.paste_keys({60: figure(1)})
    doc.save()
    doc.autosave.discard()
    doc.new()


def test_saving_over_a_read_only_file_asks_first(qapp, tmp_path):
    path = saved_project(tmp_path)
    path.chmod(0o444)
    doc = ProjectDocument()
    doc.open(path)
    doc.paste_keys({40: figure(3)})
    before = path.read_bytes()
    with pytest.raises(SaveConflict) as caught:
        doc.save()
    assert caught.value.kind is Conflict.READ_ONLY_FILE and path.read_bytes() == before
    doc.save(overwrite=True)
    assert path.read_text("utf-8") == dumps_project(doc.project)
    doc.autosave.discard()
    doc.new()


def test_an_avatar_path_that_cannot_be_resolved_is_one_sentence(qapp, tmp_path):
    doc, mine, autosaved = open_with_work(tmp_path)
    path = saved_project(tmp_path, "tilde.stick", avatar="~no-such-user-here/hero.glb")
    with pytest.raises(StickFileError) as caught:
        doc.open(path)
    assert "avatar path cannot be used" in str(caught.value)
    assert doc.file_path == mine and doc.undo_stack.count() == 1
    assert doc.autosave.path.read_bytes() == autosaved
    doc.autosave.discard()


# -- 5. autosave failures are counted and reported --------------------------------------------
def test_autosave_failures_are_signalled_with_where_and_why(qapp, tmp_path):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("x")
    doc = ProjectDocument(autosave_dir=blocker / "autosave")
    seen: list[tuple[str, str, int]] = []
    doc.autosave.failed.connect(lambda *args: seen.append(args))
    doc.paste_keys({0: figure()})
    for _ in range(AUTOSAVE_FAILURES_SHOWN):
        assert doc.autosave.save_now() is None
    assert [count for _path, _why, count in seen] == [1, 2, 3]
    where, why, _count = seen[0]
    assert where == str(doc.autosave.path) and why == "Not a directory"


# -- 8. the duration the dialog offers is the duration the reader takes ------------------------
def test_the_longest_duration_is_the_readers_limit():
    assert DURATION_MAX == MAX_DURATION_FRAMES == 36_000
