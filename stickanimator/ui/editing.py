"""The edit controller: keys (add, delete, copy, paste, duplicate), swapping sides, the
timeline's menu and the project settings. Every edit is the document's answer; this only
chooses what to ask and reports what it answered."""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtCore import QPoint
from PySide6.QtWidgets import QMenu

from .controller import Controller
from .dialogs import SettingsDialog
from .messages import plural

if TYPE_CHECKING:
    from ..core.pose import Pose
    from .main_window import MainWindow


class EditController(Controller):
    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self.clipboard: dict[int, Pose] = {}  # offset from the first copied key -> pose

    def _target_keys(self) -> list[int]:
        state = self.window.state
        if state.selected_keys:
            return sorted(state.selected_keys)
        return [state.frame] if self.doc.is_key(state.frame) else []

    def add_key(self) -> None:
        frame = self.window.state.frame
        self.report(self.doc.add_key(frame), f"Frame {frame} is now a key.")

    def add_key_at(self, frame: int) -> None:
        self.window.state.set_frame(frame)
        self.add_key()

    def delete_keys(self) -> None:
        frames = self._target_keys()
        if self.report(self.doc.delete_keys(frames), f"Deleted {plural(len(frames), 'key')}."):
            self.window.state.set_selected_keys(())

    def copy_keys(self) -> None:
        frames = self._target_keys()
        if frames:
            first = frames[0]
            self.clipboard = {}
            for f in frames:
                pose = self.doc.key(f)
                if pose is not None:
                    self.clipboard[f - first] = pose
            self.window.show_message(f"Copied {plural(len(frames), 'key')}.")
            self.window.update_enabled()

    def paste_keys(self) -> None:
        """Paste the copied keys from the playhead on; the document leaves out those that
        would land past the end and says so."""
        if not self.clipboard:
            return
        start = self.window.state.frame
        poses = {start + off: pose for off, pose in self.clipboard.items()}
        result = self.doc.paste_keys(poses)
        pasted = [f for f in poses if self.doc.is_key(f)] if result.accepted else []
        if self.report(result, f"Pasted {plural(len(pasted), 'key')} at frame {start}."):
            self.window.state.set_selected_keys(pasted)

    def duplicate_key(self) -> None:
        frames = self._target_keys()
        if len(frames) != 1:
            return
        doc, state = self.doc, self.window.state
        src, dst = frames[0], state.frame
        if dst == src or doc.is_key(dst):
            free = [f for f in range(src + 1, doc.frame_count) if not doc.is_key(f)]
            if not free:
                self.window.show_message("No free frame after this key to duplicate it to.")
                return
            dst = free[0]
        done = f"Duplicated the key at frame {src} to frame {dst}."
        if self.report(doc.duplicate_key(src, dst), done):
            state.set_selected_keys({dst})
            state.set_frame(dst)

    def swap(self, pair: str) -> None:
        self.doc.swap_sides(self.window.state.frame, pair)

    def timeline_menu(self, global_pos: QPoint, frame: int) -> None:
        menu = QMenu(self.window)
        if not self.doc.is_key(frame):
            menu.addAction(f"Add Key at Frame {frame}", lambda: self.add_key_at(frame))
        actions = self.window.named_actions
        menu.addActions([actions[n] for n in ("copy", "paste", "duplicate", "delete_keys")])
        self.window.playback.add_easing_menu(menu)
        menu.exec(global_pos)

    def settings_dialog(self) -> None:
        settings = self.doc.settings
        dialog = SettingsDialog(settings, self.window)
        if dialog.exec():
            changes = dialog.changes(settings)
            if changes:
                try:  # a duration that drops keys says how many, and that undo restores them
                    self.report(self.doc.set_settings(**changes))
                except ValueError as exc:
                    self.window.show_error(str(exc))
