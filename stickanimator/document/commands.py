"""One QUndoCommand per user edit of a project.

A command names what it changes by frame number and part name, never by object reference,
and keeps the values before and after (poses and settings are immutable values). `redo()`
and `undo()` hand those values to the document, which is the only code that touches the
project. The document computes the new values and refuses impossible edits before it
pushes; a command therefore never fails. Merging (`id()`/`mergeWith()`) uses `MergeId`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from enum import IntEnum
from typing import TYPE_CHECKING

from PySide6.QtGui import QUndoCommand

from ..core.anatomy import label_title
from ..core.pose import Pose
from ..core.project import AvatarRef, Settings, settings_outcome

if TYPE_CHECKING:
    from .document import ProjectDocument


class MergeId(IntEnum):
    """`QUndoCommand.id()` of the commands that merge with the previous one of the same id.
    Commands not listed return -1 (Qt's "never merge")."""

    EYES = 1  # consecutive eye edits on the same frame
    FPS = 2  # a frame-rate spin box
    DURATION = 3  # a duration spin box


def part_title(name: str) -> str:
    """'left_arm' -> 'Left Arm'."""
    return label_title(name)


def _plural(count: int, one: str, many: str) -> str:
    return one if count == 1 else f"{many.format(n=count)}"


def same_pose(a: Pose | None, b: Pose | None) -> bool:
    if a is None or b is None:
        return a is b
    return a == b


class DocumentCommand(QUndoCommand):
    """Base: a command on one ProjectDocument."""

    def __init__(self, doc: ProjectDocument, text: str) -> None:
        super().__init__(text)
        self._doc = doc

    def is_noop(self) -> bool:
        return False


# -- key edits ----------------------------------------------------------------------------------
class KeysCommand(DocumentCommand):
    """Sets some frames to given poses (None: no key there). `before` is read from the
    document when the command is made, before it is pushed."""

    def __init__(self, doc: ProjectDocument, text: str, after: Mapping[int, Pose | None]) -> None:
        super().__init__(doc, text)
        keys = doc._keys
        self.after: dict[int, Pose | None] = {int(f): p for f, p in after.items()}
        self.before: dict[int, Pose | None] = {f: keys.get(f) for f in self.after}

    @property
    def frames(self) -> frozenset[int]:
        return frozenset(self.after)

    def redo(self) -> None:
        self._doc._apply_keys(self.after)

    def undo(self) -> None:
        self._doc._apply_keys(self.before)

    def is_noop(self) -> bool:
        return all(same_pose(self.before[f], self.after[f]) for f in self.after)

    def _absorb(self, other: KeysCommand) -> None:
        """Compose with a later command: keep our `before`, take its `after`."""
        for frame, pose in other.after.items():
            if frame not in self.before:
                self.before[frame] = other.before[frame]
            self.after[frame] = pose
        self.setObsolete(self.is_noop())


class AddStrokeCommand(KeysCommand):
    """A drawn stroke became `part` of the key at `frame` (a key is made at an in-between)."""

    def __init__(self, doc: ProjectDocument, frame: int, part: str, pose: Pose) -> None:
        super().__init__(doc, f"Draw {part_title(part)}", {frame: pose})
        self.frame, self.part = int(frame), part


class MovePointCommand(KeysCommand):
    """One dragged point (a whole drag is one command, pushed on release)."""

    def __init__(self, doc: ProjectDocument, frame: int, part: str, index: int, pose: Pose) -> None:
        super().__init__(doc, f"Move {part_title(part)} Point", {frame: pose})
        self.frame, self.part, self.index = int(frame), part, int(index)


class SetEyesCommand(KeysCommand):
    """Where the eyes look; consecutive edits on the same frame merge into one."""

    def __init__(self, doc: ProjectDocument, frame: int, pose: Pose) -> None:
        super().__init__(doc, "Move Eyes", {frame: pose})
        self.frame = int(frame)

    def id(self) -> int:
        return int(MergeId.EYES)

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 (Qt's name)
        if not isinstance(other, SetEyesCommand) or other.frame != self.frame:
            return False
        self._absorb(other)
        return True


class ErasePartCommand(KeysCommand):
    def __init__(self, doc: ProjectDocument, frame: int, part: str, pose: Pose) -> None:
        super().__init__(doc, f"Erase {part_title(part)}", {frame: pose})
        self.frame, self.part = int(frame), part


class ClearPoseCommand(KeysCommand):
    def __init__(self, doc: ProjectDocument, frame: int, pose: Pose) -> None:
        super().__init__(doc, "Clear Pose", {frame: pose})
        self.frame = int(frame)


class SwapSidesCommand(KeysCommand):
    def __init__(self, doc: ProjectDocument, frame: int, pair: str, pose: Pose) -> None:
        super().__init__(doc, f"Swap Left and Right {pair.title()}", {frame: pose})
        self.frame, self.pair = int(frame), pair


class SetDepthCommand(KeysCommand):
    def __init__(
        self, doc: ProjectDocument, frame: int, part: str, segment: int, pose: Pose
    ) -> None:
        super().__init__(doc, f"Set {part_title(part)} Depth", {frame: pose})
        self.frame, self.part, self.segment = int(frame), part, int(segment)


class AddKeyCommand(KeysCommand):
    def __init__(self, doc: ProjectDocument, frame: int, pose: Pose) -> None:
        super().__init__(doc, "Add Key", {frame: pose})
        self.frame = int(frame)


class DeleteKeysCommand(KeysCommand):
    def __init__(self, doc: ProjectDocument, frames: Iterable[int]) -> None:
        frames = sorted(set(int(f) for f in frames))
        super().__init__(
            doc, _plural(len(frames), "Delete Key", "Delete {n} Keys"), dict.fromkeys(frames)
        )


class MoveKeysCommand(KeysCommand):
    """Keys moved by `moves` {src: dst}. A key moved onto a frame that holds a key not being
    moved replaces it; undo brings it back."""

    def __init__(self, doc: ProjectDocument, moves: Mapping[int, int]) -> None:
        keys = doc._keys
        after: dict[int, Pose | None] = {int(src): None for src in moves}
        for src, dst in moves.items():
            after[int(dst)] = keys[int(src)]
        super().__init__(doc, _plural(len(moves), "Move Key", "Move {n} Keys"), after)
        self.moves = {int(s): int(d) for s, d in moves.items()}


class DuplicateKeyCommand(KeysCommand):
    """A copy of the key at `src` on `dst` (replacing a key there)."""

    def __init__(self, doc: ProjectDocument, src: int, dst: int) -> None:
        super().__init__(doc, "Duplicate Key", {dst: doc._keys[int(src)]})
        self.src, self.dst = int(src), int(dst)


class PasteKeysCommand(KeysCommand):
    """Poses pasted on frames (replacing keys there)."""

    def __init__(self, doc: ProjectDocument, poses: Mapping[int, Pose]) -> None:
        super().__init__(doc, _plural(len(poses), "Paste Key", "Paste {n} Keys"), poses)


# -- settings -----------------------------------------------------------------------------------
_SETTING_TEXT = {
    "fps": "Change Frame Rate",
    "duration_frames": "Change Duration",
    "interpolation": "Change Interpolation",
    "proportions": "Change Proportions",
}
_SETTING_MERGE = {"fps": MergeId.FPS, "duration_frames": MergeId.DURATION}


class SetSettingsCommand(DocumentCommand):
    """fps, duration, interpolation, proportions, root motion. Keeps the whole key set before
    and after because an fps or duration change can move or drop keys. A spin box's edits of
    fps or duration merge: the merged command goes from the first old state to the newest
    value, recomputed from that first state (so a key dropped by a short duration on the way
    comes back when the duration grows again)."""

    def __init__(self, doc: ProjectDocument, changes: Mapping[str, object]) -> None:
        changes = dict(changes)
        settings_after, keys_after = settings_outcome(doc.settings, doc._keys, changes)
        if len(changes) == 1:
            (name,) = changes
            if name == "root_motion":
                text = "Turn Root Motion " + ("On" if changes[name] else "Off")
            else:
                text = _SETTING_TEXT[name]
        else:
            text = "Change Settings"
        super().__init__(doc, text)
        self.changes = changes
        self.settings_before: Settings = doc.settings
        self.keys_before: dict[int, Pose] = dict(doc._keys)
        self.settings_after, self.keys_after = settings_after, keys_after
        self._merge_id = (
            int(_SETTING_MERGE[name]) if len(changes) == 1 and name in _SETTING_MERGE else -1
        )

    def keys_changed(self) -> bool:
        a, b = self.keys_before, self.keys_after
        return a.keys() != b.keys() or any(a[f] is not b[f] for f in a)

    def redo(self) -> None:
        self._doc._apply_state(self.settings_after, self.keys_after, self._changed_frames())

    def undo(self) -> None:
        self._doc._apply_state(self.settings_before, self.keys_before, self._changed_frames())

    def _changed_frames(self) -> frozenset[int] | None:
        if self.settings_after.fps != self.settings_before.fps:
            return None  # every key moved
        return frozenset(self.keys_before.keys() ^ self.keys_after.keys())

    def is_noop(self) -> bool:
        return self.settings_before == self.settings_after and not self.keys_changed()

    def id(self) -> int:
        return self._merge_id

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 (Qt's name)
        if not isinstance(other, SetSettingsCommand) or other.id() != self.id():
            return False
        # Qt has already run other.redo(); recompute from our first state and show that.
        self.changes = dict(other.changes)
        self.settings_after, self.keys_after = settings_outcome(
            self.settings_before, self.keys_before, self.changes
        )
        self._doc._apply_state(self.settings_after, self.keys_after, None)
        self.setObsolete(self.is_noop())
        return True


# -- avatar -------------------------------------------------------------------------------------
class SetAvatarCommand(DocumentCommand):
    """Load an avatar file (ref) or go back to the default avatar (None). The mapping
    overrides belong to the old avatar's joints, so they go with it (and come back on undo)."""

    def __init__(self, doc: ProjectDocument, ref: AvatarRef | None) -> None:
        super().__init__(doc, "Use Default Avatar" if ref is None else "Load Avatar")
        self.before: AvatarRef | None = doc._project.avatar
        self.after: AvatarRef | None = ref

    def redo(self) -> None:
        self._doc._apply_avatar(self.after)

    def undo(self) -> None:
        self._doc._apply_avatar(self.before)

    def is_noop(self) -> bool:
        return self.before == self.after


class SetMappingCommand(SetAvatarCommand):
    """Override which joints play a role (or give a role back to the detected chain)."""

    def __init__(self, doc: ProjectDocument, ref: AvatarRef) -> None:
        super().__init__(doc, ref)
        self.setText("Reset Mapping" if not ref.mapping else "Override Mapping")
