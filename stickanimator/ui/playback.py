"""The playback controller: play, the playback range, loop and speed (the document's
settings.playback, synced to the Player), stepping through frames and keys, and the keys'
easing (the timeline's menu and the E shortcut)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6.QtWidgets import QStyle

from ..core.pose import EASINGS
from ..document.timing import easing_label
from .controller import Controller
from .messages import plural
from .state import neighbour_keys

if TYPE_CHECKING:
    from PySide6.QtWidgets import QMenu

#: The easing actions' names in the window's table, None (the project's default) first.
EASING_ACTIONS: dict[str | None, str] = {
    None: "easing_default",
    **{easing: f"easing_{easing}" for easing in EASINGS},
}


class PlaybackController(Controller):
    def sync(self) -> None:
        """The Player, the Loop action and the timeline follow settings.playback."""
        if not self.has_document:
            return
        doc, player = self.doc, self.window.player
        playback = doc.settings.playback
        player.set_range(*playback.frames(doc.frame_count, doc.key_frames()))
        player.set_speed(playback.speed)
        player.loop = playback.loop
        loop = self.window.named_actions["loop"]
        if loop.isChecked() != playback.loop:
            loop.blockSignals(True)
            loop.setChecked(playback.loop)
            loop.blockSignals(False)

    def set_loop(self, on: bool) -> None:
        """Loop the playback range (one undo step); a looped range's in-betweens become
        cyclic, so its last key flows into its first."""
        if not self.has_document:
            return
        done = "Looping the playback range." if on else "Playing the range once."
        if not self.report(self.doc.set_playback(loop=bool(on)), done):
            self.sync()

    def play_to_last_key(self) -> None:
        self.report(self.doc.set_playback(end=None), "Playing up to the last key.")

    def on_playing(self, playing: bool) -> None:
        """The Play action shows what pressing it would do."""
        pixmap = (
            QStyle.StandardPixmap.SP_MediaPause if playing else QStyle.StandardPixmap.SP_MediaPlay
        )
        action = self.window.named_actions["play"]
        action.setIcon(self.window.style().standardIcon(pixmap))
        action.setText("&Pause" if playing else "&Play")

    def step(self, delta: int) -> None:
        state = self.window.state
        state.set_frame(state.frame + delta)

    def first_frame(self) -> None:
        self.window.state.set_frame(0)

    def last_frame(self) -> None:
        state = self.window.state
        state.set_frame(state.frame_count - 1)

    def prev_key(self) -> None:
        state = self.window.state
        previous, _ = neighbour_keys(self.doc.key_frames(), state.frame)
        if previous is not None:
            state.set_frame(previous)

    def next_key(self) -> None:
        state = self.window.state
        _, following = neighbour_keys(self.doc.key_frames(), state.frame)
        if following is not None:
            state.set_frame(following)

    # -- easing ----------------------------------------------------------------------------
    def _target_keys(self) -> list[int]:
        state = self.window.state
        if state.selected_keys:
            return sorted(state.selected_keys)
        return [state.frame] if self.doc.is_key(state.frame) else []

    def set_easing(self, easing: str | None) -> None:
        """The selected keys (or the key at the playhead) ease this way: one undo step."""
        frames = self._target_keys()
        if not frames:
            self.window.show_message("Select a key to set its easing.")
            return
        done = f"{plural(len(frames), 'key')}: {easing_label(easing)}."
        self.report(self.doc.set_easing(frames, easing), done)

    def cycle_easing(self) -> None:
        """E: the next easing after the first selected key's (default, spline, linear,
        smooth, hold, then the default again)."""
        frames = self._target_keys()
        if not frames:
            self.window.show_message("Select a key to set its easing.")
            return
        pose = self.doc.key(frames[0])
        order = list(EASING_ACTIONS)
        current = order.index(pose.easing if pose is not None else None)
        self.set_easing(order[(current + 1) % len(order)])

    def add_easing_menu(self, menu: QMenu) -> None:
        """The "Easing" submenu of the timeline's key menu, the current easing checked."""
        frames = self._target_keys()
        sub = menu.addMenu("&Easing")
        sub.setEnabled(bool(frames))
        pose = self.doc.key(frames[0]) if frames else None
        current = pose.easing if pose is not None else None
        for easing, name in EASING_ACTIONS.items():
            action = self.window.named_actions[name]
            action.setCheckable(True)
            action.setChecked(easing == current)
            sub.addAction(action)
        menu.addAction(self.window.named_actions["play_to_last_key"])
