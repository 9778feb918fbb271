"""What the window's controllers share: the window they act for, its document, and the way
an edit's answer reaches the status bar."""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtCore import QObject

from .messages import edit_message

if TYPE_CHECKING:
    from ..document.change import EditResult
    from ..document.document import ProjectDocument
    from .main_window import MainWindow


class Controller(QObject):
    """One concern of the main window (files, editing, playback, the avatar). Questions to
    the user go through the window's `ask_*` methods (tests answer them there)."""

    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self.window = window

    @property
    def doc(self) -> ProjectDocument:
        doc = self.window.doc
        if doc is None:
            raise RuntimeError("the window has no document yet")
        return doc

    @property
    def has_document(self) -> bool:
        return self.window.doc is not None

    def report(self, result: EditResult, done: str = "") -> bool:
        """Put a document edit's answer in the status bar (its reason when refused, else
        `done` and the document's note); True when the edit was made."""
        text = edit_message(result, done)
        if text:
            self.window.show_message(text)
        return result.accepted
