"""The project document: the one place where a project changes, always through an undo command.

`ProjectDocument` owns the `Project`, its `QUndoStack`, the file path and clean state, the
autosave session and the evaluation caches (2D and 3D frames from `core.animation.Evaluator`,
avatar poses from `core.retarget`). Views connect to `changed(Change)` and re-read.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoStack

from ..core.anatomy import DEPTH_FLAGS, N_SEGMENTS, PAIRS, PART_INDEX, PART_NAMES, label
from ..core.pose import Pose
from ..core.project import AvatarRef, Project, Settings
from ..io.stickfile import (
    StickFileError,
    read_project,
    with_absolute_avatar,
    with_avatar_relative_to,
    write_project,
)
from . import commands as cmd
from .autosave import AutosaveController, RecoveredProject, discard_recovered
from .avatar_session import AvatarSession
from .change import DONE, UNCHANGED, Change, EditResult, refused


class ProjectDocument(QObject):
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
        self._file_path: Path | None = None
        self._forced_dirty = False  # a recovered autosave is unsaved work with a clean stack
        self._warnings: list[str] = []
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
        return self._file_path

    @property
    def is_dirty(self) -> bool:
        return self._forced_dirty or not self._stack.isClean()

    @property
    def display_name(self) -> str:
        return self._file_path.stem if self._file_path is not None else "Untitled"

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
    def _invalidate(self, frames: Iterable[int] | None) -> None:
        self._sorted_keys = None
        self._pose_cache.clear()
        self._avatar.invalidate()
        if frames is None or self._pending is None:
            self._pending = None
        else:
            self._pending.update(frames)

    def _apply_keys(self, poses: Mapping[int, Pose | None]) -> None:
        keys = self._keys
        for frame, pose in poses.items():
            if pose is None:
                keys.pop(frame, None)
            else:
                keys[frame] = pose
        self._invalidate(poses.keys())
        self.changed.emit(Change(keys=frozenset(poses)))

    def _apply_state(
        self, settings: Settings, keys: Mapping[int, Pose], changed: frozenset[int] | None
    ) -> None:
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

    def _apply_avatar(self, ref: AvatarRef | None) -> None:
        self._project.avatar = ref
        self._avatar.invalidate()
        self.changed.emit(Change(avatar=True))

    def _push(self, command: cmd.DocumentCommand, note: str = "") -> EditResult:
        if command.is_noop():
            return UNCHANGED
        self._stack.push(command)
        return EditResult(True, note) if note else DONE

    # -- edits of a pose ------------------------------------------------------------------------
    def _check_frame(self, frame: int) -> str | None:
        if not 0 <= int(frame) < self.frame_count:
            return f"Frame {int(frame)} is outside the animation (0 to {self.frame_count - 1})."
        return None

    def _base_pose(self, frame: int) -> Pose:
        """The pose an edit at `frame` starts from: the key there, else the in-between
        (which becomes a key in the same command), else an empty figure."""
        key = self._keys.get(frame)
        if key is not None:
            return key
        if not self._keys:
            return Pose()
        return self.pose_at(frame)

    def add_stroke(self, frame: int, points):
        """Add a drawn stroke (N, 2), canvas units +y up, to the pose at `frame`. Returns the
        engine's `core.strokes.StrokeResult`; when accepted, one command was pushed."""
        from ..core.strokes import StrokeBuilder, StrokeResult

        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return StrokeResult(False, None, problem, self.pose_at(frame))
        result = StrokeBuilder(self._base_pose(frame)).add(points)
        if result.accepted and result.part is not None:
            self._stack.push(cmd.AddStrokeCommand(self, frame, result.part, result.pose))
        return result

    def move_point(self, frame: int, part: str, index: int, xy) -> EditResult:
        """Move point `index` (0..4) of `part` to `xy` (2,), canvas units. Moving a limb's
        point 0 or the torso's shoulder/pelvis keeps the figure joined (Pose.with_point)."""
        frame = int(frame)
        problem = self._check_frame(frame) or _check_part(part)
        if problem:
            return refused(problem)
        if not 0 <= int(index) < 5:
            return refused(f"Point {index} does not exist; a part has points 0 to 4.")
        xy = np.asarray(xy, dtype=float).reshape(-1)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            return refused("The point must be two finite numbers.")
        base = self._base_pose(frame)
        if not base.has(part):
            return refused(f"The {label(part)} is not drawn on this frame.")
        pose = base.with_point(part, int(index), xy)
        return self._push(cmd.MovePointCommand(self, frame, part, int(index), pose))

    def set_eyes(self, frame: int, eyes) -> EditResult:
        """Where the eyes look, (2,) in [-1, 1] (clamped). Consecutive calls on one frame merge."""
        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        eyes = np.asarray(eyes, dtype=float).reshape(-1)
        if eyes.shape != (2,) or not np.all(np.isfinite(eyes)):
            return refused("The eyes need two finite numbers.")
        pose = self._base_pose(frame).with_eyes(eyes)
        return self._push(cmd.SetEyesCommand(self, frame, pose))

    def erase_part(self, frame: int, part: str) -> EditResult:
        frame = int(frame)
        problem = self._check_frame(frame) or _check_part(part)
        if problem:
            return refused(problem)
        base = self._base_pose(frame)
        if not base.has(part):
            return refused(f"The {label(part)} is not drawn on this frame.")
        return self._push(cmd.ErasePartCommand(self, frame, part, base.without_part(part)))

    def clear_pose(self, frame: int) -> EditResult:
        """Remove every part at `frame` (the key stays, empty, with its head)."""
        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        return self._push(cmd.ClearPoseCommand(self, frame, self._base_pose(frame).cleared()))

    def swap_sides(self, frame: int, pair: str) -> EditResult:
        """Swap left and right of "arms" or "legs" at `frame`."""
        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        if pair not in PAIRS:
            return refused(
                f'"{pair}" is not a pair; use {" or ".join(map(repr, PAIRS))}.'.replace("'", '"')
            )
        pose = self._base_pose(frame).swapped(pair)
        return self._push(cmd.SwapSidesCommand(self, frame, pair, pose))

    def set_depth(self, frame: int, part: str, segment: int, flag: int) -> EditResult:
        """Depth direction of one segment (0..3): 0 infer, +1 toward the viewer, -1 away."""
        frame = int(frame)
        problem = self._check_frame(frame) or _check_part(part)
        if problem:
            return refused(problem)
        if not 0 <= int(segment) < N_SEGMENTS:
            return refused(
                f"Segment {segment} does not exist; a part has segments 0 to {N_SEGMENTS - 1}."
            )
        if int(flag) not in DEPTH_FLAGS:
            return refused("The depth direction must be -1, 0 or 1.")
        base = self._base_pose(frame)
        if not base.has(part):
            return refused(f"The {label(part)} is not drawn on this frame.")
        pose = base.with_depth(part, int(segment), int(flag))
        return self._push(cmd.SetDepthCommand(self, frame, part, int(segment), pose))

    # -- edits of keys -----------------------------------------------------------------------------
    def add_key(self, frame: int) -> EditResult:
        """Make the in-between at `frame` a key (an empty figure when there are no keys)."""
        frame = int(frame)
        problem = self._check_frame(frame)
        if problem:
            return refused(problem)
        if frame in self._keys:
            return refused(f"Frame {frame} is already a key.")
        return self._push(cmd.AddKeyCommand(self, frame, self._base_pose(frame)))

    def delete_keys(self, frames: Iterable[int]) -> EditResult:
        frames = sorted({int(f) for f in frames} & self._keys.keys())
        if not frames:
            return refused("There is no key to delete there.")
        return self._push(cmd.DeleteKeysCommand(self, frames))

    def move_key(self, src: int, dst: int) -> EditResult:
        """Move one key; a key already on `dst` is replaced (undo brings it back)."""
        src, dst = int(src), int(dst)
        return self._move({src: dst})

    def move_keys(self, frames: Iterable[int], delta: int) -> EditResult:
        """Move keys by `delta` frames together; keys they land on are replaced."""
        frames = sorted({int(f) for f in frames})
        return self._move({f: f + int(delta) for f in frames})

    def _move(self, moves: dict[int, int]) -> EditResult:
        missing = [src for src in moves if src not in self._keys]
        if missing:
            return refused(f"Frame {missing[0]} is not a key.")
        if not moves or all(src == dst for src, dst in moves.items()):
            return UNCHANGED
        outside = [dst for dst in moves.values() if not 0 <= dst < self.frame_count]
        if outside:
            return refused(
                f"Frame {outside[0]} is outside the animation (0 to {self.frame_count - 1})."
            )
        replaced = sorted(set(moves.values()) & (self._keys.keys() - moves.keys()))
        note = _replaced_note(replaced)
        return self._push(cmd.MoveKeysCommand(self, moves), note)

    def duplicate_key(self, src: int, dst: int) -> EditResult:
        """A copy of the key at `src` on `dst`; a key already on `dst` is replaced."""
        src, dst = int(src), int(dst)
        if src not in self._keys:
            return refused(f"Frame {src} is not a key.")
        problem = self._check_frame(dst)
        if problem:
            return refused(problem)
        if src == dst:
            return refused("A key cannot be duplicated onto itself.")
        note = _replaced_note([dst] if dst in self._keys else [])
        return self._push(cmd.DuplicateKeyCommand(self, src, dst), note)

    def paste_keys(self, poses: Mapping[int, Pose]) -> EditResult:
        """Put poses on frames as keys (replacing keys there). Frames outside the animation
        are left out, and the reason says so."""
        inside = {int(f): p for f, p in poses.items() if 0 <= int(f) < self.frame_count}
        for pose in inside.values():
            if not isinstance(pose, Pose):
                return refused("Only poses can be pasted as keys.")
        dropped = len(poses) - len(inside)
        if not inside:
            return refused("The pasted keys would all be outside the animation.")
        note = (
            f"{dropped} key{'s' if dropped > 1 else ''} past the end of the animation left out."
            if dropped
            else ""
        )
        return self._push(cmd.PasteKeysCommand(self, inside), note)

    # -- settings and avatar -----------------------------------------------------------------------
    def set_settings(self, **changes) -> EditResult:
        """Change fps, duration_frames, interpolation, proportions and/or root_motion.
        Raises ValueError for an unknown setting or a bad value. A new fps keeps the
        animation's timing (keys and duration rescaled, see `core.project.settings_outcome`);
        a shorter duration drops the keys past its end (undo restores them). Consecutive
        fps (or duration) changes merge into one command."""
        if not changes:
            return UNCHANGED
        command = cmd.SetSettingsCommand(self, changes)
        dropped = len(command.keys_before) - len(command.keys_after)
        note = f"{dropped} key{'s' if dropped > 1 else ''} removed." if dropped > 0 else ""
        return self._push(command, note)

    def set_avatar(self, path: str | os.PathLike | None) -> EditResult:
        """Use an avatar file, or the default avatar (None). A file that cannot be used is
        refused with the reason and the old avatar stays."""
        if path is None:
            return self._push(cmd.SetAvatarCommand(self, None))
        ref = AvatarRef(str(Path(path).expanduser().absolute()), {})
        problem = self._avatar_problem(ref)
        if problem:
            return refused(problem)
        return self._push(cmd.SetAvatarCommand(self, ref))

    def _avatar_problem(self, ref: AvatarRef) -> str | None:
        from ..io.avatar import AvatarError  # scipy and pygltflib: not at start-up

        try:
            self._avatar.check(ref)
        except AvatarError as error:
            return str(error)
        return None

    def set_mapping(self, overrides: Mapping[str, list[str] | None]) -> EditResult:
        """Override roles' joint chains: {role: [joint names]}. Roles not named keep their
        override; a role given None or [] goes back to the detected chain."""
        ref = self._project.avatar
        if ref is None:
            return refused(
                "The default avatar's mapping cannot be changed; load an avatar file first."
            )
        mapping = {role: list(names) for role, names in ref.mapping.items()}
        for role, names in overrides.items():
            if names:
                mapping[str(role)] = [str(n) for n in names]
            else:
                mapping.pop(str(role), None)
        new_ref = AvatarRef(ref.path, mapping)
        problem = self._avatar_problem(new_ref)
        if problem:
            return refused(problem)
        return self._push(cmd.SetMappingCommand(self, new_ref))

    # -- files -------------------------------------------------------------------------------------
    def _reset(
        self, project: Project, path: Path | None, dirty: bool, read_from: Path | None = None
    ) -> None:
        """Replace everything. A relative avatar path is made absolute against the file the
        project was read from, so Save As elsewhere keeps pointing at the same file."""
        if read_from is not None:
            project = with_absolute_avatar(project, read_from)
        self._stack.clear()
        self.autosave.restart()
        self._project = project
        self._file_path = path
        self._forced_dirty = dirty
        self._evaluator = None
        self._pending = set()
        self._invalidate(None)
        self._avatar.reload()
        self._warnings = []
        self._check_avatar_file()
        self.changed.emit(Change.everything())

    def _check_avatar_file(self) -> None:
        if self._project.avatar is None:
            return
        problem = self._avatar.error
        if problem:
            self._warn(
                f"{problem} The default avatar is shown; the project keeps its reference to "
                "the file, so saving does not lose it."
            )

    def _warn(self, message: str) -> None:
        self._warnings.append(message)
        self.warning.emit(message)

    def new(self) -> None:
        """An empty, untitled project (the current autosave is discarded)."""
        self._reset(Project(), None, dirty=False)

    def open(self, path: str | os.PathLike) -> None:
        """Open a .stick file. Raises StickFileError (the document is unchanged). A missing
        or unusable avatar file opens on the default avatar with a warning."""
        path = Path(path).absolute()
        project = read_project(path)
        self._reset(project, path, dirty=False, read_from=path)

    def save(self, path: str | os.PathLike | None = None) -> Path:
        """Save to `path` (Save As) or to the current file. Atomic, keeping the previous file
        as name.stick.bak. Raises OSError (or ValueError without any path); on failure the
        document is unchanged and still dirty."""
        if path is None:
            if self._file_path is None:
                raise ValueError("The project has no file yet; choose where to save it.")
            target = self._file_path
        else:
            target = Path(path).absolute()
        write_project(self._project_for(target), target, backup=True)
        self._file_path = target
        self._forced_dirty = False
        self.autosave.saved()
        was_clean = self._stack.isClean()
        self._stack.setClean()
        if was_clean:  # no cleanChanged from Qt: say so ourselves
            self.changed.emit(Change(file=True))
        return target

    def _project_for(self, target: Path) -> Project:
        """The project as written to `target` (`stickfile.with_avatar_relative_to`)."""
        return with_avatar_relative_to(self._project, target)

    def _on_clean_changed(self, _clean: bool) -> None:
        self.changed.emit(Change(file=True))

    # -- recovery --------------------------------------------------------------------------------
    def recover(self, entry: RecoveredProject) -> None:
        """Open a recovered autosave: the project it holds, under its original file name
        (not written until the user saves), dirty. Raises StickFileError when the autosave
        itself is unreadable (the document is unchanged). The old autosave files are
        replaced by this document's own at once."""
        project = read_project(entry.autosave_path)
        self._reset(project, entry.original_path, dirty=True, read_from=entry.autosave_path)
        discard_recovered(entry)
        self.autosave.save_now()


def _check_part(part: str) -> str | None:
    if part not in PART_INDEX:
        return f'"{part}" is not a part; use one of {", ".join(PART_NAMES)}.'
    return None


def _replaced_note(frames: list[int]) -> str:
    if not frames:
        return ""
    listed = ", ".join(str(f) for f in frames)
    if len(frames) == 1:
        return f"Replaced the key on frame {listed}."
    return f"Replaced the keys on frames {listed}."


__all__ = ["ProjectDocument", "Change", "EditResult", "StickFileError"]
