"""What the document tells its views: the typed change event and the answer to an edit."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Change:
    """One `ProjectDocument.changed` event.

    keys: the frames whose keys were added, removed or edited (empty: none; None: every frame
    may have changed, e.g. after Open or an fps change). settings: a Settings field changed.
    avatar: the avatar or its mapping changed. file: the file path or the clean state changed.
    reference: the reference picture under the sketch, or its placement, changed.
    Views re-read what the event names from the document; it carries no data of its own.
    """

    keys: frozenset[int] | None = frozenset()
    settings: bool = False
    avatar: bool = False
    file: bool = False
    reference: bool = False

    @classmethod
    def everything(cls) -> Change:
        return cls(keys=None, settings=True, avatar=True, file=True, reference=True)

    @property
    def poses_changed(self) -> bool:
        """True when any frame's pose may differ: keys were edited (every in-between
        depends on the keys) or a setting changed (duration, interpolation, proportions,
        fps). An avatar or file change alone leaves the figures as they are."""
        return self.keys is None or bool(self.keys) or self.settings

    def touches_frame(self, frame: int) -> bool:
        """True when the keys at `frame` may have changed (an in-between can change too
        whenever `keys` is not empty: ask the document again)."""
        return self.keys is None or frame in self.keys


@dataclass(frozen=True)
class EditResult:
    """The answer to a document edit: `accepted` when one command was pushed; `reason` is a
    sentence for the status bar either way (why nothing happened, or a note about what did).
    `unchanged`: refused only because the edit would leave the project as it is (the user
    asked for what is already there; nothing to report as a failure)."""

    accepted: bool
    reason: str = ""
    unchanged: bool = False

    def __bool__(self) -> bool:
        return self.accepted


def refused(reason: str) -> EditResult:
    return EditResult(False, reason)


DONE = EditResult(True, "")
UNCHANGED = EditResult(False, "Nothing changed.", unchanged=True)
