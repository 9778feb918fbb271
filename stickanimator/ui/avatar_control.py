"""The avatar controller: importing an avatar, going back to the default one, the mapping
dialog, and the avatar following a drag before the document changes (the document's
`AvatarSession.preview`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from PySide6.QtCore import QTimer

from .controller import Controller

if TYPE_CHECKING:
    from ..core.mapping import Mapping
    from ..core.skeleton import Avatar
    from ..document.avatar_session import DragPreview
    from .main_window import MainWindow
    from .mapping_editor import MappingEditor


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
        """Use the avatar in `path`; a refused file leaves the current avatar, with the reason.
        A rig refused as not humanoid is offered to the mapping editor first: where the person
        picks chains that stand like a person, the avatar is used with them."""
        self.window.settings.setValue("files/last_dir", str(Path(path).parent))
        error = self._set_avatar(path)
        if error:
            offer = self._offer_mapping(Path(path))
            if offer is None:  # not offered, or the person cancelled
                self.window.show_error(f"{error} The current avatar stays.")
            return bool(offer)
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

    # -- the mapping editor ----------------------------------------------------------------
    def _editor(self, avatar: Avatar, detected: Mapping | None, **kwargs: Any) -> MappingEditor:
        from .mapping_editor import MappingEditor

        frame = self.window.state.frame
        return MappingEditor(
            avatar,
            detected,
            stick3d=self.doc.stick3d_at(frame),
            eyes=np.asarray(self.doc.pose_at(frame).eyes, dtype=float),
            parent=self.window,
            **kwargs,
        )

    def edit_mapping(self) -> None:
        """Open the mapping editor on the avatar shown; OK saves its chains as the project's
        mapping overrides (one undo step)."""
        session = self.doc.avatar_session
        ref = self.doc.avatar_ref
        if session.avatar is None or session.mapping is None:
            return
        detected: Mapping | None = session.mapping
        if ref is not None and ref.mapping and session.error is None:
            detected = _detected(ref.path)  # for Reset and the confidence column
        editor = self._editor(
            session.avatar, detected, current=session.mapping, title=session.avatar.name
        )
        if ref is None or session.error is not None:
            editor.ok_button.setText("Close")  # the built-in avatar's mapping is fixed
            editor.ok_button.setToolTip("Load an avatar file to change its mapping.")
        if not self.window.ask_mapping(editor) or ref is None or session.error is not None:
            return
        result = self.doc.set_mapping(editor.overrides())
        if not result.unchanged:  # OK on the mapping as it was: nothing to say
            self.report(result, "The avatar's mapping is saved.")

    def _offer_mapping(self, path: Path) -> bool | None:
        """The file loads but detection finds no humanoid in it: let the person pick the
        chains. True when they did and the avatar is now used; False when it still could not
        be used (that was said); None when it was not offered or the person cancelled."""
        from ..core.mapping import NotHumanoidError, find_humanoid
        from ..io.avatar import AvatarError, load_avatar

        try:
            avatar = load_avatar(path)
        except (AvatarError, OSError):
            return None  # not readable at all: nothing to map
        try:
            find_humanoid(avatar)
        except NotHumanoidError as exc:
            reason = exc.reason
        else:
            return None  # refused for another reason than its shape
        editor = self._editor(avatar, None, refusal=reason, title=path.name)
        if not self.window.ask_mapping(editor):
            return None
        overrides = {role: names for role, names in editor.overrides().items() if names}
        try:
            result = self.doc.set_avatar(path, mapping=overrides)
        except OSError as exc:
            self.window.show_error(f"{path.name} could not be read: {exc.strerror or exc}.")
            return False
        if not result.accepted:
            self.window.show_error(f"{result.reason} The current avatar stays.")
            return False
        self.window.show_message(f"Now animating {path.name} with the chains you picked.")
        return True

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


def _detected(path: str) -> Mapping | None:
    """What detection alone finds in the avatar file (None where it finds no humanoid)."""
    from ..io.avatar import AvatarError, load_avatar, load_humanoid

    try:
        return load_humanoid(load_avatar(path))[1]
    except AvatarError:
        return None
