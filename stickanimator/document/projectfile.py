"""The open project's file on disk: the lock that tells other windows and processes the file
is open here, and the fingerprint that tells a save whether the file changed on disk since it
was read or last written.

The document raises `FileInUse` and `SaveConflict` and the window asks the user (ui/files.py):
open read-only or anyway, overwrite or save under a new name. No widgets here.
"""

from __future__ import annotations

import enum
import hashlib
import os
import socket
import stat
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import QLockFile

from ..core.project import Project
from ..io.limits import UnreadableFile, read_regular_file, shown
from ..io.stickfile import (
    MAX_FILE_BYTES,
    StickFileError,
    read_project,
    with_absolute_avatar,
    with_absolute_reference,
    write_project,
)


def read_whole(path: Path) -> Project:
    """The project in `path`, its avatar's and reference's paths made absolute against the
    file, so Save As elsewhere keeps pointing at the same files. Raises StickFileError (one
    sentence), also for an avatar path that cannot be resolved (``~nobody/hero.glb``)."""
    project = read_project(path)
    try:
        return with_absolute_reference(with_absolute_avatar(project, path), path)
    except (OSError, RuntimeError) as error:
        raise StickFileError(f"its avatar path cannot be used ({error})", path=path) from None


def lock_path(path: Path) -> Path:
    """The lock beside a project: ``.name.stick.lock`` in the project's folder."""
    return path.with_name(f".{path.name}.lock")


class FileInUse(Exception):
    """Another window or process holds the project's lock. str is one sentence."""

    def __init__(self, path: Path, pid: int, host: str) -> None:
        here = host in ("", socket.gethostname())
        where = "this computer" if here else f"the computer {shown(host, 80)}"
        if pid == os.getpid():
            who = "another StickAnimator window"
        else:
            who = f"another StickAnimator (process {pid})" if pid else "another StickAnimator"
        super().__init__(
            f"{shown(path.name, 200)} is already open in {who} on {where}; changes saved in "
            "one window would overwrite the other's."
        )
        self.path = path
        self.pid = pid


class Conflict(enum.Enum):
    """Why saving over a file asks first."""

    CHANGED_ON_DISK = "changed on disk"
    READ_ONLY_FILE = "read-only file"


class SaveConflict(Exception):
    """Saving would overwrite something the user may want: the file changed on disk since it
    was opened or saved here, or it is read-only. str is one sentence; save again with
    ``overwrite=True`` to go ahead."""

    def __init__(self, kind: Conflict, path: Path) -> None:
        name = shown(path.name, 200)
        if kind is Conflict.CHANGED_ON_DISK:
            text = f"{name} was changed on disk since it was opened or saved here."
        else:
            text = f"{name} is a read-only file."
        super().__init__(text)
        self.kind = kind
        self.path = path


@dataclass(frozen=True)
class Fingerprint:
    """What a file looked like when it was read or written: time, size and a hash."""

    mtime_ns: int
    size: int
    digest: str


def fingerprint(path: Path) -> Fingerprint | None:
    """The file's fingerprint now, or None when it cannot be read."""
    try:
        info = os.stat(path)
        data = read_regular_file(path, MAX_FILE_BYTES)
    except (OSError, UnreadableFile):
        return None
    return Fingerprint(info.st_mtime_ns, info.st_size, hashlib.sha256(data).hexdigest())


def changed_since(path: Path, known: Fingerprint) -> bool:
    """Whether `path` no longer holds what `known` describes. A file that is gone has not
    changed in a way a save could lose; one only touched (same bytes) has not changed."""
    try:
        info = os.stat(path)
    except OSError:
        return False
    if (info.st_mtime_ns, info.st_size) == (known.mtime_ns, known.size):
        return False
    if info.st_size != known.size:
        return True
    now = fingerprint(path)
    return now is None or now.digest != known.digest


def _read_only(path: Path) -> bool:
    """Whether `path` is a file marked read-only (no owner write permission, or none for
    this user); a missing file is not."""
    try:
        info = os.stat(path)
    except OSError:
        return False
    return not info.st_mode & stat.S_IWUSR or not os.access(path, os.W_OK)


def take_lock(path: Path) -> QLockFile | None:
    """Lock `path` for this document. A lock left by a process that is gone is stale and
    taken over. Raises FileInUse when a live window or process holds it; None when no lock
    can be made there (a read-only folder): the file opens unlocked."""
    lock = QLockFile(str(lock_path(path)))
    lock.setStaleLockTime(0)  # stale only when its process is gone
    if lock.tryLock(0):
        return lock
    if lock.error() == QLockFile.LockError.LockFailedError:
        pid, host, _app = lock.getLockInfo()
        raise FileInUse(path, int(pid or 0), str(host or ""))
    return None


class ProjectFile:
    """The document's file: its path, the lock held on it, its fingerprint, read-only."""

    def __init__(self) -> None:
        self.path: Path | None = None
        self.read_only = False
        self.known: Fingerprint | None = None
        self._lock: QLockFile | None = None

    @property
    def locked(self) -> bool:
        return self._lock is not None

    def adopt(
        self, path: Path | None, lock: QLockFile | None, known: Fingerprint | None, read_only: bool
    ) -> None:
        """The document now shows `path` (None: untitled): hold `lock`, release the old."""
        if self._lock is not None and self._lock is not lock:
            self._lock.unlock()
        self.path, self._lock, self.known, self.read_only = path, lock, known, read_only

    def release(self) -> None:
        self.adopt(None, None, None, False)

    def check_overwrite(self, target: Path) -> None:
        """Raise SaveConflict when writing `target` would overwrite a change made elsewhere
        or a read-only file."""
        if target == self.path and self.known is not None and changed_since(target, self.known):
            raise SaveConflict(Conflict.CHANGED_ON_DISK, target)
        if _read_only(target):
            raise SaveConflict(Conflict.READ_ONLY_FILE, target)

    def lock_for_open(self, path: Path) -> QLockFile | None:
        """The lock to hold after opening `path`: the one held when it is this file (opened
        again), else a new one (FileInUse when another window has it open)."""
        if path == self.path and self._lock is not None:
            return self._lock
        return take_lock(path)

    def lock_for_save(self, target: Path) -> QLockFile | None:
        """The lock to hold after saving to `target`: the one held when it is this file,
        else a new one (FileInUse when another window has `target` open)."""
        if target == self.path:
            return self._lock
        return take_lock(target)

    def write(self, project: Project, target: Path, overwrite: bool) -> None:
        """Save `project` to `target` (`io.stickfile.write_project`, with the backup) and
        hold `target` from now on. Raises SaveConflict (unless `overwrite`), FileInUse,
        OSError, ValueError; then nothing changed here."""
        if not overwrite:
            self.check_overwrite(target)
        held = self.lock_for_save(target)
        try:
            write_project(project, target, backup=True)
        except BaseException:
            if held is not None and held is not self._lock:
                held.unlock()
            raise
        self.adopt(target, held, fingerprint(target), read_only=False)

    def adopt_if_free(self, path: Path | None) -> None:
        """Hold `path` (a recovered project's file) when no other window has it; when one
        has, the changed-on-disk check of the next save still guards it."""
        try:
            held = take_lock(path) if path is not None else None
        except FileInUse:
            held = None
        self.adopt(path, held, fingerprint(path) if path is not None else None, False)
