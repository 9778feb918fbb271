"""The edit controller: keys (add, delete, copy, paste, duplicate), swapping sides, the
timeline's menu and the project settings. Every edit is the document's answer; this only
chooses what to ask and reports what it answered."""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import QPoint
from PySide6.QtGui import QAction, QActionGroup
from PySide6.QtWidgets import QMenu

from ..core.anatomy import ATTACH_POINT, PART_INDEX, label, label_capitalised
from ..core.facing import COMMON_FACINGS, wrap_degrees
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
        #: a copied limb: (part it came from, its points (5, 2), its depth flags (4,))
        self.limb_clipboard: tuple[str, np.ndarray, np.ndarray] | None = None

    def _target_keys(self) -> list[int]:
        state = self.window.state
        if state.selected_keys:
            return sorted(state.selected_keys)
        return [state.frame] if self.doc.is_key(state.frame) else []

    def add_key(self) -> None:
        """K: the playhead's pose becomes a key. Playback stops first, as for an edit in the
        sketch: the key is the frame on screen, and the playhead stays on it."""
        self.window.player.pause()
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
        self.window.player.pause()  # from the frame on screen, as `add_key`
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

    # -- facing, mirror, limb copy and paste (issues 10 and 12) ---------------------------------
    def set_facing(self, yaw: float | None) -> None:
        """The facing of the playhead's key (None: Auto, guessed from the drawing)."""
        frame = self.window.state.frame
        name = "Auto (guessed)" if yaw is None else facing_label(yaw)
        self.report(self.doc.set_facing(frame, yaw), f"Frame {frame} faces {name}.")

    def current_facing(self) -> float | None:
        """The facing set at the playhead's key, or None (guessed, or not a key)."""
        if not self.has_document:
            return None
        key = self.doc.key(self.window.state.frame)
        return None if key is None else key.facing

    def cycle_facing(self) -> None:
        """The next common facing after the one shown (Front, Three-quarter right, Profile
        right, Back, Profile left, Three-quarter left, then Auto again)."""
        values = list(COMMON_FACINGS.values())
        current = self.current_facing()
        if current is None:
            self.set_facing(values[0])
            return
        at = int(np.argmin(np.abs(wrap_degrees(np.array(values) - current))))
        self.set_facing(values[at + 1] if at + 1 < len(values) else None)

    def fill_facing_menu(self, menu: QMenu) -> None:
        """The Facing menu: Auto and the common facings, the key's own checked."""
        menu.clear()
        current = self.current_facing()
        group = QActionGroup(menu)
        choices: list[tuple[str, float | None]] = [("Auto (guess from the drawing)", None)]
        choices += [(facing_label(v), v) for v in COMMON_FACINGS.values()]
        for text, value in choices:
            action = QAction(text, menu, checkable=True)
            action.setChecked(
                value == current
                if value is None or current is None
                else abs(float(wrap_degrees(value - current))) < 1e-6
            )
            action.triggered.connect(functools.partial(self.set_facing, value))
            group.addAction(action)
            menu.addAction(action)
        menu.addSeparator()
        menu.addAction(self.window.named_actions["cycle_facing"])

    def mirror_pose(self) -> None:
        self.report(self.doc.mirror_pose(self.window.state.frame), "Mirrored the pose.")

    def copy_limb(self, part: str) -> None:
        pose = self.doc.pose_at(self.window.state.frame)
        if not pose.has(part):
            self.window.show_message(f"The {label(part)} is not drawn on this frame.")
            return
        self.limb_clipboard = (part, pose.part(part), pose.depth[PART_INDEX[part]].copy())
        self.window.show_message(f"Copied the {label(part)}.")

    def paste_limb(self, part: str, mirror: bool = False) -> None:
        if self.limb_clipboard is None:
            self.window.show_message("Copy a limb first (Edit ▸ Copy Limb).")
            return
        source, shape, depth = self.limb_clipboard
        done = f"Pasted the {label(source)} onto the {label(part)}" + (
            ", mirrored." if mirror else "."
        )
        self.report(self.doc.paste_limb(self.window.state.frame, part, shape, depth, mirror), done)

    def fill_limb_menu(self, menu: QMenu, kind: str) -> None:
        """Copy Limb, Paste Limb or Paste Limb Mirrored: one entry per limb."""
        menu.clear()
        for part in ATTACH_POINT:  # the limbs, in part order
            if kind == "copy":
                action = menu.addAction(
                    label_capitalised(part), functools.partial(self.copy_limb, part)
                )
            else:
                mirror = kind == "paste_mirrored"
                action = menu.addAction(
                    label_capitalised(part), functools.partial(self.paste_limb, part, mirror)
                )
                action.setEnabled(self.limb_clipboard is not None)


def facing_label(yaw: float) -> str:
    """ "Profile right" for 90; a yaw between the common ones in degrees."""
    for name, value in COMMON_FACINGS.items():
        if abs(float(wrap_degrees(value - yaw))) < 1e-6:
            return name.capitalize()
    return f"{yaw:.0f}°"
