"""The project document and its undo commands (QtCore + QtGui only, never QtWidgets)."""

from .autosave import RecoveredProject, default_autosave_dir
from .change import Change, EditResult
from .commands import MergeId
from .document import ProjectDocument

__all__ = [
    "Change",
    "EditResult",
    "MergeId",
    "ProjectDocument",
    "RecoveredProject",
    "default_autosave_dir",
]
