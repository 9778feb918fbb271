"""The project document: the one place where a project changes, always through an undo command.

`ProjectDocument` owns the `Project`, its `QUndoStack`, the file path and clean state, the
autosave session and the evaluation caches (2D and 3D frames from `core.animation.Evaluator`,
avatar poses from `core.retarget`). Views connect to `changed(Change)` and re-read.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoStack

from ..core.pose import Pose
from ..core.project import AvatarRef, Project, Settings
from ..io.stickfile import (
    StickFileError,
    with_avatar_relative_to,
    with_reference_relative_to,
)
from . import commands as cmd
from .autosave import AutosaveController, RecoveredProject, discard_recovered
from .avatar_edits import AvatarEdits
from .avatar_session import AvatarSession, PreparedAvatar
from .change import DONE, UNCHANGED, Change, EditResult
from .edits import DepthReadingEdits, KeyEdits
from .projectfile import FileInUse, ProjectFile, SaveConflict, fingerprint, read_whole
from .reference_edits import ReferenceEdits
from .timing import TimingEdits


class ProjectDocument(
    QObject, KeyEdits, DepthReadingEdits, ReferenceEdits, TimingEdits, AvatarEdits
):
    """A project being edited. See docs/architecture.md, "Document", for the whole API.

    Frames are integers 0..frame_count-1; queries outside are clamped to that range, edits
    outside it are refused. Every edit method pushes exactly one command or returns a
    refusal (`EditResult.accepted` False with a sentence in `reason`).
    """

    changed = Signal(object)  # Change
    warning = Signal(str)  # a message for the user that is not an error (missing avatar)

    def __init__(
        self, parent: QObject | None = None, autosave_dir: str | os.PathLike | None = None
    ):
        super().__init__(parent)
        self._project = Project()
        self._file = ProjectFile()  # the lock and fingerprint of the file on disk
        self._forced_dirty = False  # a recovered autosave is unsaved work with a clean stack
        self._warnings: list[str] = []
        self._gesture: int | None = None  # see gesture()
        self._gesture_count = 0
        self._stack = QUndoStack(self)
        self._stack.cleanChanged.connect(self._on_clean_changed)
        # evaluation caches
        self._evaluator = None
        self._pending: set[int] | None = set()  # key frames changed since the evaluator saw them
        self._sorted_keys: list[int] | None = None  # key_frames(), until the keys change
        self._pose_cache: dict[int, Pose] = {}
        self._avatar = AvatarSession(self)
        #: autosave beside the document: the timer, the write on quit, the clean exit
        self.autosave = AutosaveController(
            self, Path(autosave_dir) if autosave_dir is not None else None, self
        )

    # -- state ----------------------------------------------------------------------------------
    @property
    def _keys(self) -> dict[int, Pose]:
        return self._project.keys

    @property
    def project(self) -> Project:
        """A copy of the project data (poses are immutable values; editing the copy does
        nothing to the document)."""
        return self._project.copy()

    @property
    def settings(self) -> Settings:
        return self._project.settings

    @property
    def frame_count(self) -> int:
        return self._project.settings.duration_frames

    @property
    def undo_stack(self) -> QUndoStack:
        return self._stack

    @property
    def file_path(self) -> Path | None:
        return self._file.path

    @property
    def is_dirty(self) -> bool:
        return self._forced_dirty or not self._stack.isClean()

    @property
    def display_name(self) -> str:
        path = self._file.path
        return path.stem if path is not None else "Untitled"

    @property
    def warnings(self) -> list[str]:
        """Messages about the open project (e.g. its avatar file is missing)."""
        return list(self._warnings)

    # -- keys -----------------------------------------------------------------------------------
    def key_frames(self) -> list[int]:
        """The key frames in order (a copy of a list kept until the keys change: views ask
        on every playback frame)."""
        if self._sorted_keys is None:
            self._sorted_keys = sorted(self._keys)
        return list(self._sorted_keys)

    def is_key(self, frame: int) -> bool:
        return int(frame) in self._keys

    def key(self, frame: int) -> Pose | None:
        return self._keys.get(int(frame))

    # -- evaluation (cached) -----------------------------------------------------------------------
    def _clamp(self, frame: int) -> int:
        return min(max(int(frame), 0), self.frame_count - 1)

    @property
    def evaluator(self):
        """The engine's `Evaluator`, brought up to date with the keys (see core.animation)."""
        from ..core.animation import Evaluator

        s = self._project.settings
        if self._evaluator is None:
            self._evaluator = Evaluator(
                self._keys, s.duration_frames, s.interpolation, s.proportions
            )
        elif self._pending is None:
            self._evaluator.set_keys(self._keys)
        elif self._pending:
            self._evaluator.set_keys(self._keys, changed_frames=self._pending)
        self._pending = set()
        # a looped playback range makes its in-betweens cyclic (settings.playback)
        self._evaluator.set_cycle(s.playback.cycle(s.duration_frames, self.key_frames()))
        return self._evaluator

    def pose_at(self, frame: int) -> Pose:
        """The key at `frame`, else the in-between (depth flags 0)."""
        frame = self._clamp(frame)
        key = self._keys.get(frame)
        if key is not None:
            return key
        pose = self._pose_cache.get(frame)
        if pose is None:
            pose = self.evaluator.pose_at(frame)
            self._pose_cache[frame] = pose
        return pose

    def stick3d_at(self, frame: int) -> np.ndarray:
        """(5, 5, 3) the lifted figure at `frame`, canvas units, +z toward the viewer."""
        return self.evaluator.stick3d_at(self._clamp(frame))

    @property
    def frames2d(self):
        """Every frame in 2D (`core.interpolate.Frames2D`, arrays of length frame_count)."""
        return self.evaluator.frames2d

    @property
    def stick3d(self) -> np.ndarray:
        """(F, 5, 5, 3) every frame lifted to 3D."""
        return self.evaluator.stick3d

    # -- avatar -----------------------------------------------------------------------------------
    @property
    def avatar_session(self) -> AvatarSession:
        """The project's avatar: loading with the fallback, mapping, retargeter, motion per
        frame, drag preview (see document.avatar_session)."""
        return self._avatar

    @property
    def avatar_ref(self) -> AvatarRef | None:
        """The project's avatar reference as kept in the project (None: the default); its
        path is absolute."""
        return self._project.avatar

    # -- what commands call (the only code that changes the project) -------------------------------
    def keys_snapshot(self) -> dict[int, Pose]:
        """Every key, frame -> pose (a copy; poses are immutable values)."""
        return dict(self._keys)

    @property
    def gesture_id(self) -> int | None:
        """The live gesture edits belong to (`gesture`), or None outside one."""
        return self._gesture

    @contextmanager
    def gesture(self) -> Iterator[None]:
        """Edits made inside are one live gesture of one control (a spin box held down, a
        slider dragged): consecutive edits of the same kind merge into one undo step. Edits
        outside a gesture never merge."""
        outer = self._gesture
        self._gesture_count += 1
        self._gesture = self._gesture_count
        try:
            yield
        finally:
            self._gesture = outer

    def _invalidate(self, frames: Iterable[int] | None) -> None:
        self._sorted_keys = None
        self._pose_cache.clear()
        self._avatar.invalidate()
        if frames is None or self._pending is None:
            self._pending = None
        else:
            self._pending.update(frames)

    def write_keys(self, poses: Mapping[int, Pose | None]) -> None:
        """Undo commands only: set frames to poses (None removes the key)."""
        keys = self._keys
        for frame, pose in poses.items():
            if pose is None:
                keys.pop(frame, None)
            else:
                keys[frame] = pose
        self._invalidate(poses.keys())
        self.changed.emit(Change(keys=frozenset(poses)))

    def write_state(
        self, settings: Settings, keys: Mapping[int, Pose], changed: frozenset[int] | None
    ) -> None:
        """Undo commands only: new settings and the whole key set (`changed`: the frames
        whose keys differ, None for every frame)."""
        old = self._project.settings
        self._project.settings = settings
        self._project.keys = dict(keys)
        if self._evaluator is not None and (
            (old.duration_frames, old.interpolation, old.proportions)
            != (settings.duration_frames, settings.interpolation, settings.proportions)
        ):
            self._evaluator.set_options(
                frame_count=settings.duration_frames,
                mode=settings.interpolation,
                proportions=settings.proportions,
            )
            self._pending = None
        self._invalidate(changed)
        self.changed.emit(Change(keys=changed, settings=True))

    def write_avatar(self, ref: AvatarRef | None) -> None:
        """Undo commands only: the avatar reference (None: the default avatar)."""
        self._project.avatar = ref
        self._avatar.invalidate()
        self.changed.emit(Change(avatar=True))

    def _edit(
        self,
        text: str,
        after: Mapping[int, Pose | None],
        note: str = "",
        merge: cmd.MergeId | None = None,
    ) -> EditResult:
        """Push one key edit (refused as unchanged when it changes nothing)."""
        return self._push(cmd.KeysCommand(self, text, after, merge), note)

    def _push(self, command: cmd.DocumentCommand, note: str = "") -> EditResult:
        if command.is_noop():
            return UNCHANGED
        self._stack.push(command)
        return EditResult(True, note) if note else DONE

    # -- settings and avatar -----------------------------------------------------------------------
    def set_settings(self, **changes) -> EditResult:
        """Change fps, duration_frames, interpolation, proportions and/or root_motion.
        Raises ValueError for an unknown setting or a bad value. A new fps keeps the
        animation's timing (keys and duration rescaled, see `core.project.settings_outcome`);
        a shorter duration drops the keys past its end (undo restores them). Consecutive
        fps (or duration) changes merge into one command only within one `gesture`."""
        if not changes:
            return UNCHANGED
        command = cmd.SetSettingsCommand(self, changes)
        dropped = len(command.keys_before) - len(command.keys_after)
        note = (
            f"Removed {dropped} key{'s' if dropped > 1 else ''} past the new end; "
            "Ctrl+Z restores them."
            if dropped > 0
            else ""
        )
        return self._push(command, note)

    # -- files -------------------------------------------------------------------------------------
    @property
    def is_read_only(self) -> bool:
        """Opened read-only (another window has the file): Save needs a new name."""
        return self._file.read_only

    def _reset(self, project: Project, dirty: bool, avatar: PreparedAvatar | None = None) -> None:
        """Replace everything (the file is adopted just before), in one step that cannot
        fail: the project and its avatar are read and checked before (`_read`)."""
        self._stack.clear()
        self.autosave.restart()
        self._project = project
        self._forced_dirty = dirty
        self._evaluator = None
        self._pending = set()
        self._invalidate(None)
        self._avatar.reload(avatar)
        self._warnings = []
        problem = self._avatar.error if self._project.avatar is not None else None
        if problem:
            self._warn(
                f"{problem} The default avatar is shown; the project keeps its reference to "
                "the file, so saving does not lose it."
            )
        self._check_reference_file()
        self.changed.emit(Change.everything())

    def _read(self, path: Path) -> tuple[Project, PreparedAvatar]:
        """Read a project (`projectfile.read_whole`) and load its avatar, changing nothing.
        Raises StickFileError."""
        project = read_whole(path)
        return project, self._avatar.prepare(project.avatar)

    def _warn(self, message: str) -> None:
        self._warnings.append(message)
        self.warning.emit(message)

    def new(self) -> None:
        """An empty, untitled project (the current autosave is discarded)."""
        self._file.release()
        self._reset(Project(), dirty=False)

    def open(
        self,
        path: str | os.PathLike,
        *,
        read_only: bool = False,
        anyway: bool = False,
        lock: bool = True,
    ) -> None:
        """Open a .stick file. Nothing changes until it is read whole: on StickFileError
        (one sentence) the document, its undo stack and its autosave are as they were. A
        missing or unusable avatar file opens on the default avatar with a warning.

        The file is locked while it is open here; FileInUse when another window or process
        has it open, unless `read_only` (saving it needs a new name) or `anyway` (open it
        unlocked). `lock` False: no lock at all (the bundled examples)."""
        path = Path(path).absolute()
        known = fingerprint(path)  # before reading: a change made meanwhile is seen at save
        project, avatar = self._read(path)
        held = self._file.lock_for_open(path) if lock and not (read_only or anyway) else None
        self._file.adopt(path, held, known, read_only)
        self._reset(project, dirty=False, avatar=avatar)

    def save(self, path: str | os.PathLike | None = None, *, overwrite: bool = False) -> Path:
        """Save to `path` (Save As) or the current file, atomically, keeping name.stick.bak.
        Raises SaveConflict (file changed on disk, or read-only) unless `overwrite`, FileInUse,
        OSError, ValueError (no usable path); then the document is unchanged and dirty."""
        if path is None:
            if self._file.path is None or self._file.read_only:
                raise ValueError("The project has no file of its own yet; choose where to save it.")
            target = self._file.path
        else:
            target = Path(path).absolute()
        self._file.write(self._project_for(target), target, overwrite)
        self._forced_dirty = False
        self.autosave.saved()
        was_clean = self._stack.isClean()
        self._stack.setClean()
        if was_clean:  # no cleanChanged from Qt: say so ourselves
            self.changed.emit(Change(file=True))
        return target

    def close_file(self) -> None:
        """The window closes: other windows may have the file now (its lock goes)."""
        self._file.adopt(self._file.path, None, self._file.known, self._file.read_only)

    def _project_for(self, target: Path) -> Project:
        """The project as written to `target` (`stickfile.with_avatar_relative_to`, and the
        same for the reference)."""
        return with_reference_relative_to(with_avatar_relative_to(self._project, target), target)

    def _on_clean_changed(self, _clean: bool) -> None:
        self.changed.emit(Change(file=True))

    # -- recovery --------------------------------------------------------------------------------
    def recover(self, entry: RecoveredProject) -> None:
        """Open a recovered autosave: the project it holds, under its original file name
        (not written until the user saves), dirty. Raises StickFileError when the autosave
        itself is unreadable (the document is unchanged). The work is written to this
        document's own autosave first; only then are the old autosave files deleted (when
        that write fails, they stay to be offered again)."""
        project, avatar = self._read(entry.autosave_path)
        self._file.adopt_if_free(entry.original_path)
        self._reset(project, dirty=True, avatar=avatar)
        if self.autosave.save_now() is not None:
            discard_recovered(entry)


__all__ = ["ProjectDocument", "Change", "EditResult", "FileInUse", "SaveConflict", "StickFileError"]
