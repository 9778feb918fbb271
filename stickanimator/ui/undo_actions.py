"""Edit ▸ Undo and Redo for a document's stack: Ctrl+Z, Ctrl+Y or Ctrl+Shift+Z, and the
status bar says what was undone or redone ("Undid Move Left Arm Point")."""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtGui import QAction, QKeySequence, QUndoStack
from PySide6.QtWidgets import QWidget

REDO_SHORTCUTS = ("Ctrl+Y", "Ctrl+Shift+Z")


def make_undo_actions(
    parent: QWidget, stack: QUndoStack, say: Callable[[str], None]
) -> tuple[QAction, QAction]:
    """The Undo and Redo actions of `stack`; `say` gets "Undid …" / "Redid …"."""
    undo = stack.createUndoAction(parent, "&Undo")
    undo.setShortcut(QKeySequence.StandardKey.Undo)
    redo = stack.createRedoAction(parent, "&Redo")
    shortcuts = [QKeySequence(s) for s in REDO_SHORTCUTS]
    for standard in QKeySequence.keyBindings(QKeySequence.StandardKey.Redo):
        if standard not in shortcuts:
            shortcuts.append(standard)
    redo.setShortcuts(shortcuts)

    # Qt's own slot has run when these do: the command undone is the one at the index now,
    # the one redone is just before it
    def undone() -> None:
        text = stack.text(stack.index())
        if text:
            say(f"Undid {text}")

    def redone() -> None:
        text = stack.text(stack.index() - 1)
        if text:
            say(f"Redid {text}")

    undo.triggered.connect(undone)
    redo.triggered.connect(redone)
    return undo, redo
