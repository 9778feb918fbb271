"""The undo commands: a project change as data (what it was before, what it is after), done
and undone through the document's public write interface (`CommandTarget`).

A command names what it changes by frame number and part name, never by object reference,
and keeps the values before and after (poses and settings are immutable values). The
document computes the new values and refuses impossible edits before it pushes; a command
therefore never fails. Key edits differ only in their text, so one `KeysCommand` carries
them all, its text from `key_edit_text`. Merging (`id()`/`mergeWith()`, ids in `MergeId`)
happens only between commands of one live gesture (`ProjectDocument.gesture`): two
separate drags or two separate OKs of a dialog stay two undo steps.
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import IntEnum
from typing import Protocol

from PySide6.QtGui import QUndoCommand

from ..core.anatomy import label_title
from ..core.pose import Pose
from ..core.project import AvatarRef, Playback, Settings, settings_outcome


class MergeId(IntEnum):
    """`QUndoCommand.id()` of the commands that merge with the previous one of the same id
    within one gesture. Commands not listed return -1 (Qt's "never merge")."""

    EYES = 1  # eye edits on the same frame
    FPS = 2  # a frame-rate control
    DURATION = 3  # a duration control
    REFERENCE = 20  # the reference picture's opacity, scale or offset (a control or a drag)


class CommandTarget(Protocol):
    """What commands read from and write to the document: its public write interface.
    The `write_*` methods are the only code that changes a project."""

    @property
    def settings(self) -> Settings: ...

    @property
    def avatar_ref(self) -> AvatarRef | None: ...

    @property
    def gesture_id(self) -> int | None: ...

    def key(self, frame: int) -> Pose | None: ...

    def keys_snapshot(self) -> dict[int, Pose]: ...

    def write_keys(self, poses: Mapping[int, Pose | None]) -> None: ...

    def write_state(
        self, settings: Settings, keys: Mapping[int, Pose], changed: frozenset[int] | None
    ) -> None: ...

    def write_avatar(self, ref: AvatarRef | None) -> None: ...


#: The undo text of each key edit; {part}, {pair} and {n} are filled in.
KEY_EDIT_TEXT: dict[str, tuple[str, str]] = {  # (one, several)
    "draw": ("Draw {part}", "Draw {part}"),
    "move_point": ("Move {part} Point", "Move {part} Point"),
    "eyes": ("Move Eyes", "Move Eyes"),
    "erase": ("Erase {part}", "Erase {part}"),
    "clear": ("Clear Pose", "Clear Pose"),
    "swap": ("Swap Left and Right {pair}", "Swap Left and Right {pair}"),
    "depth": ("Set {part} Depth", "Set {part} Depth"),
    "add_key": ("Add Key", "Add Key"),
    "delete_keys": ("Delete Key", "Delete {n} Keys"),
    "move_keys": ("Move Key", "Move {n} Keys"),
    "duplicate": ("Duplicate Key", "Duplicate Key"),
    "paste": ("Paste Key", "Paste {n} Keys"),
    # -- issue 10 and 12 (editing): facing, whole-pose drags, mirror, limb paste --
    "facing": ("Set Facing", "Set Facing"),
    "facing_swap": ("Set Facing (Left and Right Swapped)", "Set Facing (Left and Right Swapped)"),
    "move_figure": ("Move Figure", "Move Figure"),
    "rotate_figure": ("Rotate Figure", "Rotate Figure"),
    "move_head": ("Move Head", "Move Head"),
    "rotate_part": ("Rotate {part}", "Rotate {part}"),
    "stretch_part": ("Stretch {part}", "Stretch {part}"),
    "reach_part": ("Reach {part}", "Reach {part}"),
    "mirror": ("Mirror Pose", "Mirror Pose"),
    "paste_limb": ("Paste {part}", "Paste {part}"),
}


def key_edit_text(kind: str, *, part: str = "", pair: str = "", count: int = 1) -> str:
    """The undo text of a key edit, e.g. ("erase", part="left_arm") -> "Erase Left Arm"."""
    one, several = KEY_EDIT_TEXT[kind]
    return (one if count == 1 else several).format(
        part=label_title(part) if part else "", pair=pair.title(), n=count
    )


def same_pose(a: Pose | None, b: Pose | None) -> bool:
    if a is None or b is None:
        return a is b
    return a == b


class DocumentCommand(QUndoCommand):
    """Base: a command on one document, made inside the gesture that was live then."""

    def __init__(self, doc: CommandTarget, text: str, merge: MergeId | None = None) -> None:
        super().__init__(text)
        self._doc = doc
        self._merge = merge
        self.gesture = doc.gesture_id

    def is_noop(self) -> bool:
        return False

    def id(self) -> int:
        return int(self._merge) if self._merge is not None and self.gesture is not None else -1

    def merges_with(self, other: QUndoCommand) -> bool:
        """Qt asks only when the ids match; merge only within the same live gesture."""
        return (
            isinstance(other, DocumentCommand)
            and other.gesture is not None
            and other.gesture == self.gesture
        )


class KeysCommand(DocumentCommand):
    """Sets some frames to given poses (None: no key there). `before` is read from the
    document when the command is made, before it is pushed. `frame` names the frame a
    one-frame edit is on (eye edits merge only on the same frame)."""

    def __init__(
        self,
        doc: CommandTarget,
        text: str,
        after: Mapping[int, Pose | None],
        merge: MergeId | None = None,
    ) -> None:
        super().__init__(doc, text, merge)
        self.after: dict[int, Pose | None] = {int(f): p for f, p in after.items()}
        self.before: dict[int, Pose | None] = {f: doc.key(f) for f in self.after}

    @property
    def frames(self) -> frozenset[int]:
        return frozenset(self.after)

    def redo(self) -> None:
        self._doc.write_keys(self.after)

    def undo(self) -> None:
        self._doc.write_keys(self.before)

    def is_noop(self) -> bool:
        return all(same_pose(self.before[f], self.after[f]) for f in self.after)

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 (Qt's name)
        if not (
            self.merges_with(other)
            and isinstance(other, KeysCommand)
            and other.frames == self.frames
        ):
            return False
        # compose: keep our `before`, take its `after`
        for frame, pose in other.after.items():
            self.after[frame] = pose
        self.setObsolete(self.is_noop())
        return True


# -- settings -----------------------------------------------------------------------------------
_SETTING_TEXT = {
    "fps": "Change Frame Rate",
    "duration_frames": "Change Duration",
    "interpolation": "Change Interpolation",
    "proportions": "Change Proportions",
}
_SETTING_MERGE = {"fps": MergeId.FPS, "duration_frames": MergeId.DURATION}


def _settings_text(changes: Mapping[str, object], before: Settings) -> str:
    if len(changes) != 1:
        return "Change Settings"
    ((name, value),) = changes.items()
    if name == "playback" and isinstance(value, Playback):
        return _playback_text(before.playback, value)
    if name == "root_motion":
        return "Turn Root Motion " + ("On" if value else "Off")
    return _SETTING_TEXT[name]


class SetSettingsCommand(DocumentCommand):
    """fps, duration, interpolation, proportions, root motion. Keeps the whole key set before
    and after because an fps or duration change can move or drop keys. Within one gesture
    (a live control), fps or duration edits merge: the merged command goes from the first
    old state to the newest value, recomputed from that first state (so a key dropped by a
    short duration on the way comes back when the duration grows again)."""

    def __init__(self, doc: CommandTarget, changes: Mapping[str, object]) -> None:
        changes = dict(changes)
        keys = doc.keys_snapshot()
        settings_after, keys_after = settings_outcome(doc.settings, keys, changes)
        merge = _SETTING_MERGE.get(next(iter(changes))) if len(changes) == 1 else None
        super().__init__(doc, _settings_text(changes, doc.settings), merge)
        self.changes = changes
        self.settings_before: Settings = doc.settings
        self.keys_before: dict[int, Pose] = keys
        self.settings_after, self.keys_after = settings_after, keys_after

    def keys_changed(self) -> bool:
        a, b = self.keys_before, self.keys_after
        return a.keys() != b.keys() or any(a[f] is not b[f] for f in a)

    def redo(self) -> None:
        self._doc.write_state(self.settings_after, self.keys_after, self._changed_frames())

    def undo(self) -> None:
        self._doc.write_state(self.settings_before, self.keys_before, self._changed_frames())

    def _changed_frames(self) -> frozenset[int] | None:
        if self.settings_after.fps != self.settings_before.fps:
            return None  # every key moved
        return frozenset(self.keys_before.keys() ^ self.keys_after.keys())

    def is_noop(self) -> bool:
        return self.settings_before == self.settings_after and not self.keys_changed()

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 (Qt's name)
        if not (self.merges_with(other) and isinstance(other, SetSettingsCommand)):
            return False
        # Qt has already run other.redo(); recompute from our first state and show that.
        self.changes = dict(other.changes)
        self.settings_after, self.keys_after = settings_outcome(
            self.settings_before, self.keys_before, self.changes
        )
        self._doc.write_state(self.settings_after, self.keys_after, None)
        self.setObsolete(self.is_noop())
        return True


def _playback_text(before: Playback, after: Playback) -> str:
    """The undo text of a playback change: the one field that changed, else all of them."""
    texts = {
        "start": "Set Playback Start",
        "end": "Set Playback End",
        "speed": "Change Playback Speed",
        "loop": "Turn Loop " + ("On" if after.loop else "Off"),
    }
    changed = [name for name in texts if getattr(before, name) != getattr(after, name)]
    return texts[changed[0]] if len(changed) == 1 else "Change Playback Range"


# -- avatar -------------------------------------------------------------------------------------
class SetAvatarCommand(DocumentCommand):
    """Load an avatar file or go back to the default one (None), or change the mapping
    overrides (`text` "Override Mapping" / "Reset Mapping"). The overrides belong to the old
    avatar's joints, so a new avatar drops them (and undo brings them back)."""

    def __init__(self, doc: CommandTarget, ref: AvatarRef | None, text: str = "") -> None:
        text = text or ("Use Default Avatar" if ref is None else "Load Avatar")
        super().__init__(doc, text)
        self.before: AvatarRef | None = doc.avatar_ref
        self.after: AvatarRef | None = ref

    def redo(self) -> None:
        self._doc.write_avatar(self.after)

    def undo(self) -> None:
        self._doc.write_avatar(self.before)

    def is_noop(self) -> bool:
        return self.before == self.after


# -- a part's depth reading ---------------------------------------------------------------------
class PartDepthsCommand(KeysCommand):
    """The four depth flags of one part at one frame, set together: one reading of the lifting
    (`core.lift.readings`), chosen by the user; an in-between becomes a key in the same step."""

    TEXT = "Set {part} Depth Reading"

    def __init__(self, doc: CommandTarget, frame: int, part: str, pose: Pose) -> None:
        super().__init__(doc, self.TEXT.format(part=label_title(part)), {int(frame): pose})
        self.part = part
