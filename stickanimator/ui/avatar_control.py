"""The avatar controller: importing an avatar, going back to the default one, the mapping
dialog, and the avatar following a drag before the document changes (the document's
`AvatarSession.preview`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from PySide6.QtCore import QTimer

from .controller import Controller

if TYPE_CHECKING:
    from ..document.avatar_session import DragPreview
    from .main_window import MainWindow


class AvatarController(Controller):
    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self._preview: DragPreview | None = None
        # a burst of mouse moves poses the avatar once, when the event queue is empty
        self._preview_timer = QTimer(self, singleShot=True, interval=0)
        self._preview_timer.timeout.connect(self._pose_preview)

    # -- avatar files ----------------------------------------------------------------------
    def import_avatar_dialog(self) -> None:
        path = self.window.ask_avatar_path()
        if path:
            self.import_avatar(path)

    def import_avatar(self, path: str | Path) -> bool:
        """Use the avatar in `path`; a refused file leaves the current avatar, with the reason."""
        self.window.settings.setValue("files/last_dir", str(Path(path).parent))
        error = self._set_avatar(path)
        if error:
            self.window.show_error(f"{error} The current avatar stays.")
            return False
        self.window.show_message(f"Now animating {Path(path).name}.")
        self.window.show_mapping_dialog()
        return True

    def use_default_avatar(self) -> None:
        error = self._set_avatar(None)
        if error:
            self.window.show_error(error)

    def _set_avatar(self, path: str | Path | None) -> str | None:
        """The document's answer to an avatar change: None when it took it, else why not."""
        try:
            result = self.doc.set_avatar(path)
        except OSError as exc:
            return f"{Path(path or '').name} could not be read: {exc.strerror or exc}."
        if result.accepted or result.unchanged:
            return None
        return result.reason

    def avatar_changed(self) -> None:
        self.window.named_actions["mapping"].setEnabled(self.doc.avatar_session.avatar is not None)

    def show_mapping(self) -> None:
        if self.has_document and self.doc.avatar_session.avatar is not None:
            self.window.show_mapping_dialog()

    # -- drag preview ----------------------------------------------------------------------
    def on_preview(self) -> None:
        """The sketch shows a dragged pose: pose the avatar for it too."""
        if not self._preview_timer.isActive():
            self._preview_timer.start()

    def _pose_preview(self) -> None:
        sketch = self.window.sketch
        pose = sketch.pose
        if pose is None or not self.has_document or not sketch.dragging:
            return
        if self._preview is None:
            self._preview = self.doc.avatar_session.preview()
            if self._preview is None:  # no avatar at all
                return
        motion = self._preview.motion(self.window.state.frame, pose)
        self.window.avatar_view.show_motion(motion)

    def end_preview(self) -> None:
        self._preview_timer.stop()
        self._preview = None
        self.window.avatar_view.refresh_pose()

    def drop_preview(self) -> None:
        """The document changed: a preview built before it is out of date."""
        self._preview = None
