"""The reference picture or video under the sketch, and keys traced from it: the edits
(each one undo command) that `ProjectDocument` inherits, and the command they push.

The reference is kept in the project by path (absolute in memory, relative when written, as
the avatar's path is), with its opacity, scale and offset; a missing file is kept and
written back, with a warning, as a missing avatar is.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Protocol

import numpy as np
from PySide6.QtGui import QImage, QUndoCommand

from ..core.pose import Pose
from ..core.project import ReferenceRef
from ..io.reference_media import (
    ReferenceMedia,
    ReferenceMediaError,
    ReferencePicture,
    open_reference,
)
from .change import UNCHANGED, Change, EditResult, refused
from .commands import DocumentCommand, MergeId
from .mixin import DocumentMixin

#: A new reference is scaled so that its height is this many canvas units (about the height
#: of a figure drawn at 100 % zoom, with room round it).
REFERENCE_FIT_HEIGHT = 480.0
DEFAULT_OPACITY = 0.5

#: The undo text of a placement change by what it changes.
PLACEMENT_TEXT = {
    "opacity": "Change Reference Opacity",
    "scale": "Scale Reference",
    "offset": "Move Reference",
}


def open_reference_media(path: str | os.PathLike) -> ReferenceMedia:
    """The reference file as frames: what Pillow or PyAV reads (`io.reference_media`), else
    a picture Qt's image readers know. Raises ReferenceMediaError with one sentence."""
    try:
        return open_reference(path)
    except ReferenceMediaError:
        image = QImage(os.fspath(path))
        if image.isNull():
            raise
    image = image.convertToFormat(QImage.Format.Format_RGB888)
    width, height, stride = image.width(), image.height(), image.bytesPerLine()
    rows = np.frombuffer(image.constBits(), np.uint8, count=stride * height)
    rgb = rows.reshape(height, stride)[:, : width * 3].reshape(height, width, 3)
    return ReferencePicture(rgb.copy())


class ReferenceTarget(Protocol):
    """What the reference command reads from and writes to the document."""

    @property
    def reference(self) -> ReferenceRef | None: ...

    @property
    def gesture_id(self) -> int | None: ...

    def write_reference(self, ref: ReferenceRef | None) -> None: ...


class SetReferenceCommand(DocumentCommand):
    """Load, remove or place the reference. Placement changes of one live gesture (a slider
    held, a drag of the picture) merge (`MergeId.REFERENCE`), keeping the first state."""

    def __init__(
        self,
        doc: ReferenceTarget,
        ref: ReferenceRef | None,
        text: str,
        merge: MergeId | None = None,
    ) -> None:
        # DocumentCommand's state without its key-edit target: this one needs only these
        QUndoCommand.__init__(self, text)
        self._merge = merge
        self.gesture = doc.gesture_id
        self._target = doc
        self.before: ReferenceRef | None = doc.reference
        self.after: ReferenceRef | None = ref

    def redo(self) -> None:
        self._target.write_reference(self.after)

    def undo(self) -> None:
        self._target.write_reference(self.before)

    def is_noop(self) -> bool:
        return self.before == self.after

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 (Qt's name)
        if not (self.merges_with(other) and isinstance(other, SetReferenceCommand)):
            return False
        self.after = other.after
        self.setText(other.text() if other.text() == self.text() else "Change Reference")
        self.setObsolete(self.is_noop())
        return True


class ReferenceEdits(DocumentMixin):
    """The reference edits of `ProjectDocument`: load, place, remove, and keys traced."""

    @property
    def reference(self) -> ReferenceRef | None:
        """The reference under the sketch (its path absolute), or None."""
        return self._project.reference

    def write_reference(self, ref: ReferenceRef | None) -> None:
        """Undo commands only: the reference (None: none)."""
        self._project.reference = ref
        self.changed.emit(Change(reference=True))

    def set_reference(self, path: str | os.PathLike) -> EditResult:
        """Show a picture or video under the sketch, fitted to REFERENCE_FIT_HEIGHT canvas
        units and centred, at half opacity. A file that cannot be shown is refused with one
        sentence and the old reference stays."""
        absolute = Path(path).expanduser().absolute()
        try:
            media = open_reference_media(absolute)
        except ReferenceMediaError as error:
            return refused(_sentence(str(error)))
        media.close()
        scale = REFERENCE_FIT_HEIGHT / max(media.size[1], 1)
        ref = ReferenceRef(str(absolute), DEFAULT_OPACITY, scale, (0.0, 0.0))
        return self._push(SetReferenceCommand(self, ref, "Load Reference"))

    def set_reference_placement(
        self,
        *,
        opacity: float | None = None,
        scale: float | None = None,
        offset: tuple[float, float] | None = None,
    ) -> EditResult:
        """Change the reference's opacity [0, 1], scale (canvas units per picture pixel)
        and/or offset (x, y) of its centre in canvas units. Within one `gesture` the changes
        merge into one undo step."""
        ref = self._project.reference
        if ref is None:
            return refused("There is no reference picture; load one first.")
        given = {"opacity": opacity, "scale": scale, "offset": offset}
        changes = [name for name, value in given.items() if value is not None]
        if not changes:
            return UNCHANGED
        try:
            new = ref.with_changes(
                opacity=None if opacity is None else float(opacity),
                scale=None if scale is None else float(scale),
                offset=None if offset is None else (float(offset[0]), float(offset[1])),
            )
        except (ValueError, TypeError, IndexError) as error:
            return refused(_sentence(str(error)))
        text = PLACEMENT_TEXT[changes[0]] if len(changes) == 1 else "Change Reference"
        command = SetReferenceCommand(self, new, text, MergeId.REFERENCE)
        return self._push(command)

    def remove_reference(self) -> EditResult:
        if self._project.reference is None:
            return refused("There is no reference picture to remove.")
        return self._push(SetReferenceCommand(self, None, "Remove Reference"))

    def trace_keys(self, poses: Mapping[int, Pose]) -> EditResult:
        """Keys traced from the reference, frame -> pose, as one command ("Trace Pose" or
        "Trace 12 Keys"); keys already on those frames are replaced (undo restores them)."""
        outside = [f for f in poses if not 0 <= int(f) < self.frame_count]
        if outside:
            return refused(
                f"Frame {outside[0]} is outside the animation (0 to {self.frame_count - 1})."
            )
        if not poses:
            return refused("No key was traced.")
        text = "Trace Pose" if len(poses) == 1 else f"Trace {len(poses)} Keys"
        return self._edit(text, {int(f): p for f, p in poses.items()})

    def _check_reference_file(self) -> None:
        """On open: a reference file that cannot be shown is kept, with a warning."""
        ref = self._project.reference
        if ref is None:
            return
        try:
            open_reference_media(ref.path).close()
        except ReferenceMediaError as error:
            self._warn(
                f"{_sentence(str(error))} The project keeps its reference to the file, so "
                "saving does not lose it."
            )


def _sentence(text: str) -> str:
    text = text.strip()
    if not text:
        return text
    text = text[0].upper() + text[1:]
    return text if text.endswith((".", "!", "?")) else text + "."
