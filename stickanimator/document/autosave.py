"""Autosave files and crash recovery, in the user's data folder (never next to the project).

Each running document owns one session: ``<id>.stick`` (the project), ``<id>.json`` (what it
was: the user's file, when) and ``<id>.lock`` (a QLockFile held while the session lives). After
a crash the lock is stale, and `find_recovered` offers the session; a clean exit deletes it.
"""

from __future__ import annotations

import json
import logging
import os
import re
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from PySide6.QtCore import QCoreApplication, QLockFile, QObject, QTimer, Signal

from ..core.project import Project
from ..io.stickfile import write_project

log = logging.getLogger("stickanimator")

_SESSION_NAME = re.compile(r"[0-9a-f]{32}")

#: Autosave interval while the document is dirty.
AUTOSAVE_INTERVAL_MS = 60_000
#: After this many failed autosaves in a row the window says so in a dialog (the first
#: failure is a status-bar warning).
AUTOSAVE_FAILURES_SHOWN = 3
#: Overrides the autosave folder (tests, portable installs).
ENV_AUTOSAVE_DIR = "STICKANIMATOR_AUTOSAVE_DIR"


def default_autosave_dir() -> Path:
    """$STICKANIMATOR_AUTOSAVE_DIR, else `<user data folder>/StickAnimator/autosave`."""
    override = os.environ.get(ENV_AUTOSAVE_DIR)
    if override:
        return Path(override)
    import platformdirs

    return Path(platformdirs.user_data_dir("StickAnimator", appauthor=False)) / "autosave"


@dataclass(frozen=True)
class RecoveredProject:
    """An autosave left by a session that did not exit cleanly."""

    autosave_path: Path
    original_path: Path | None  # the user's file it belonged to, None when never saved
    saved_at: float  # seconds since the epoch

    @property
    def display_name(self) -> str:
        return self.original_path.stem if self.original_path else "Untitled"

    @property
    def description(self) -> str:
        """A sentence-sized description for the recovery question."""
        when = time.strftime("%Y-%m-%d %H:%M", time.localtime(self.saved_at))
        where = f" ({self.original_path})" if self.original_path else ""
        return f"{self.display_name}{where}, autosaved {when}"

    def files(self) -> list[Path]:
        stem = self.autosave_path.with_suffix("")
        return [self.autosave_path, stem.with_suffix(".json"), stem.with_suffix(".lock")]


class AutosaveSession:
    """One document's autosave files. Nothing is written until the first `save`."""

    def __init__(self, folder: Path | None = None) -> None:
        self.folder = Path(folder) if folder is not None else default_autosave_dir()
        self.id = uuid.uuid4().hex
        self._lock: QLockFile | None = None

    @property
    def path(self) -> Path:
        return self.folder / f"{self.id}.stick"

    @property
    def exists(self) -> bool:
        return self.path.exists()

    def save(self, project: Project, original: Path | None) -> Path:
        """Write the project and its description. Raises OSError."""
        if original is not None and Path(original).resolve() == self.path.resolve():
            raise OSError("refusing to autosave over the project's own file")
        self.folder.mkdir(parents=True, exist_ok=True)
        if self._lock is None:
            lock = QLockFile(str(self.folder / f"{self.id}.lock"))
            lock.setStaleLockTime(0)  # stale only when its process is gone
            if not lock.tryLock(0):
                raise OSError(f"could not lock the autosave in {self.folder}")
            self._lock = lock
        write_project(project, self.path, backup=False)
        meta = {
            "original": str(original) if original is not None else None,
            "saved_at": time.time(),
            "pid": os.getpid(),
        }
        temp = self.folder / f".{self.id}.json.tmp"
        temp.write_text(json.dumps(meta), encoding="utf-8")
        os.replace(temp, self.folder / f"{self.id}.json")
        return self.path

    def discard(self) -> None:
        """Delete this session's files (a save made them redundant, or a clean exit)."""
        for name in (f"{self.id}.stick", f"{self.id}.json"):
            _remove(self.folder / name)
        if self._lock is not None:
            self._lock.unlock()
            self._lock = None


def find_recovered(folder: Path | None = None) -> list[RecoveredProject]:
    """Autosaves whose session is gone (crashed), newest first. A running session (this
    process's or another's) holds its lock and is not offered."""
    folder = Path(folder) if folder is not None else default_autosave_dir()
    if not folder.is_dir():
        return []
    found = []
    for stick in folder.glob("*.stick"):
        if not _SESSION_NAME.fullmatch(stick.stem):
            continue  # not one of ours
        lock = QLockFile(str(stick.with_suffix(".lock")))
        lock.setStaleLockTime(0)
        if not lock.tryLock(0):
            continue  # a live session
        lock.unlock()
        original, saved_at = None, stick.stat().st_mtime
        try:
            meta = json.loads(stick.with_suffix(".json").read_text(encoding="utf-8"))
            original = Path(meta["original"]) if meta.get("original") else None
            saved_at = float(meta.get("saved_at", saved_at))
        except (OSError, ValueError, TypeError, KeyError):
            pass  # the project itself is what matters; describe it by its file date
        found.append(RecoveredProject(stick, original, saved_at))
    found.sort(key=lambda r: r.saved_at, reverse=True)
    return found


def discard_recovered(entry: RecoveredProject) -> None:
    """Delete a recovered autosave the user does not want."""
    for path in entry.files():
        _remove(path)


def _remove(path: Path) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass
    except OSError as error:  # a file that cannot go stays; deleting is never worth a crash
        log.warning("could not delete %s: %s", path, error)


class AutosaveSource(Protocol):
    """What autosave reads from its document."""

    @property
    def is_dirty(self) -> bool: ...

    @property
    def file_path(self) -> Path | None: ...

    @property
    def project(self) -> Project: ...


class AutosaveController(QObject):
    """Autosave beside a document: a timer that writes the project every `interval_ms`
    while it has unsaved changes, the write on a quit that skipped the window's question,
    and the clean exit that deletes the session (`discard`).

    `failed(path, reason, count)` is emitted on each failed write: where it tried to write,
    why (a phrase), and how many writes in a row have failed."""

    failed = Signal(str, str, int)

    def __init__(
        self,
        source: AutosaveSource,
        folder: Path | None = None,
        parent: QObject | None = None,
        interval_ms: int = AUTOSAVE_INTERVAL_MS,
    ) -> None:
        super().__init__(parent)
        self._source = source
        self.session = AutosaveSession(folder)
        self.timer = QTimer(self)
        self.timer.setInterval(interval_ms)
        self.timer.timeout.connect(self._tick)
        self.timer.start()
        self.last_error: str | None = None
        self.failures = 0  # failed writes in a row
        self._settled = False  # discard() was called: the user has decided
        app = QCoreApplication.instance()
        if app is not None:
            app.aboutToQuit.connect(self.on_about_to_quit)

    @property
    def path(self) -> Path:
        """Where the document autosaves (in the user's data folder)."""
        return self.session.path

    def restart(self) -> None:
        """A new project is in the document: its old autosave goes, autosaving goes on."""
        self.session.discard()
        self._settled = False
        self.timer.start()

    def _tick(self) -> None:
        if self._source.is_dirty:
            self.save_now()

    def save_now(self) -> Path | None:
        """Write the autosave now (never over the user's file). Returns its path, or None
        when it failed (the reason is in `last_error`; editing goes on)."""
        try:
            path = self.session.save(self._source.project, self._source.file_path)
        except (OSError, ValueError) as error:
            reason = (error.strerror if isinstance(error, OSError) else None) or str(error)
            self.last_error = reason
            self.failures += 1
            log.warning("autosave to %s failed: %s", self.path, error)
            self.failed.emit(str(self.path), reason, self.failures)
            return None
        self.last_error = None
        self.failures = 0
        return path

    def saved(self) -> None:
        """The user's file now holds the work: the autosave is redundant."""
        self.session.discard()

    def discard(self) -> None:
        """A clean exit (the user saved or chose to discard): delete the autosave and stop
        autosaving (until `restart`)."""
        self._settled = True
        self.timer.stop()
        self.session.discard()

    def on_about_to_quit(self) -> None:
        """The application quits. Unless the window already settled it, unsaved work is
        autosaved and kept for recovery rather than lost: a quit that skipped the window (a
        logout, a signal) is not a clean exit."""
        if self._source.is_dirty and not self._settled:
            self.save_now()
        else:
            self.discard()

    @staticmethod
    def find_recovered(folder: str | os.PathLike | None = None) -> list[RecoveredProject]:
        """Autosaves left by sessions that did not exit cleanly, newest first."""
        return find_recovered(Path(folder) if folder is not None else None)

    @staticmethod
    def discard_recovered(entry: RecoveredProject) -> None:
        discard_recovered(entry)
