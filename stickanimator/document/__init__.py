"""The project document and its undo commands (QtCore + QtGui only, never QtWidgets).

Names load on first use, so `document.avatar_session` (plain Python) serves the scripting
API and the CLI without importing Qt.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .autosave import RecoveredProject, default_autosave_dir
    from .avatar_session import AvatarSession
    from .change import Change, EditResult
    from .commands import MergeId
    from .document import ProjectDocument

_WHERE = {
    "AvatarSession": "avatar_session",
    "Change": "change",
    "EditResult": "change",
    "MergeId": "commands",
    "ProjectDocument": "document",
    "RecoveredProject": "autosave",
    "default_autosave_dir": "autosave",
}


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f".{_WHERE[name]}", __name__), name)


__all__ = [
    "AvatarSession",
    "Change",
    "EditResult",
    "MergeId",
    "ProjectDocument",
    "RecoveredProject",
    "default_autosave_dir",
]
