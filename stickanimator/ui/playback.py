"""The playback controller: play, loop, stepping through frames and keys."""

from __future__ import annotations

from PySide6.QtWidgets import QStyle

from .controller import Controller
from .state import neighbour_keys


class PlaybackController(Controller):
    def set_loop(self, on: bool) -> None:
        self.window.player.loop = bool(on)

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
