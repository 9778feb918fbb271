"""`DocumentMixin`: what the edit mixins (edits.py, timing.py, reference_edits.py,
avatar_edits.py) use of `ProjectDocument`, declared once for the type checker.

ProjectDocument inherits every mixin and defines these members; at run time this class is
empty, so the mixins share no state of their own.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from PySide6.QtCore import SignalInstance

    from ..core.animation import Evaluator
    from ..core.pose import Pose
    from ..core.project import Project, Settings
    from .avatar_session import AvatarSession
    from .change import EditResult
    from .commands import DocumentCommand, MergeId


class DocumentMixin:
    """The members of ProjectDocument that its edit mixins call (see document.py)."""

    if TYPE_CHECKING:  # provided by ProjectDocument
        _project: Project
        _avatar: AvatarSession
        changed: SignalInstance

        @property
        def _keys(self) -> dict[int, Pose]: ...

        @property
        def settings(self) -> Settings: ...

        @property
        def frame_count(self) -> int: ...

        @property
        def evaluator(self) -> Evaluator: ...

        @property
        def gesture_id(self) -> int | None: ...

        def pose_at(self, frame: int) -> Pose: ...

        def set_settings(self, **changes: object) -> EditResult: ...

        def _warn(self, message: str) -> None: ...

        def _push(self, command: DocumentCommand, note: str = "") -> EditResult: ...

        def _edit(
            self,
            text: str,
            after: Mapping[int, Pose | None],
            note: str = "",
            merge: MergeId | None = None,
        ) -> EditResult: ...
