"""What belongs to the editor and not to the document: the current frame, the selected point
and keys, view toggles, and real-time playback.

Views share one `EditorState`; none of this is saved in the project or put on the undo stack.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from typing import Protocol

from PySide6.QtCore import QElapsedTimer, QObject, Qt, QTimer, Signal


def neighbour_keys(keys: list[int], frame: int) -> tuple[int | None, int | None]:
    """The last key before `frame` and the first after it in the sorted `keys` (None where
    there is none); `frame` itself does not count."""
    before = bisect_left(keys, frame)
    after = bisect_right(keys, frame)
    return (keys[before - 1] if before else None, keys[after] if after < len(keys) else None)


class EditorState(QObject):
    """The playhead, the selection and the view toggles, with one signal each."""

    frameChanged = Signal(int)
    #: (part name, point index) or None
    selectionChanged = Signal(object)
    selectedKeysChanged = Signal()
    onionChanged = Signal(bool)

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._frame = 0
        self._frame_count = 1
        self._selection: tuple[str, int] | None = None
        self._selected_keys: frozenset[int] = frozenset()
        self._onion = False

    # -- frame -----------------------------------------------------------------------------
    @property
    def frame(self) -> int:
        return self._frame

    @property
    def frame_count(self) -> int:
        return self._frame_count

    def set_frame_count(self, count: int) -> None:
        self._frame_count = max(1, int(count))
        if self._frame >= self._frame_count:
            self.set_frame(self._frame_count - 1)

    def set_frame(self, frame: int) -> None:
        frame = min(max(int(frame), 0), self._frame_count - 1)
        if frame != self._frame:
            self._frame = frame
            self.frameChanged.emit(frame)

    # -- selection -------------------------------------------------------------------------
    @property
    def selection(self) -> tuple[str, int] | None:
        return self._selection

    def set_selection(self, selection: tuple[str, int] | None) -> None:
        if selection != self._selection:
            self._selection = selection
            self.selectionChanged.emit(selection)

    @property
    def selected_keys(self) -> frozenset[int]:
        return self._selected_keys

    def set_selected_keys(self, frames) -> None:
        frames = frozenset(int(f) for f in frames)
        if frames != self._selected_keys:
            self._selected_keys = frames
            self.selectedKeysChanged.emit()

    # -- toggles ---------------------------------------------------------------------------
    @property
    def onion(self) -> bool:
        return self._onion

    def set_onion(self, on: bool) -> None:
        if bool(on) != self._onion:
            self._onion = bool(on)
            self.onionChanged.emit(self._onion)


class Clock(Protocol):
    """What the player reads time from (QElapsedTimer; tests give it a clock they move)."""

    def start(self) -> None: ...

    def elapsed(self) -> int: ...  # milliseconds since start()


class Player(QObject):
    """Plays the animation in real time times `speed`: the frame shown is the one the wall
    clock says, so a slow repaint drops frames instead of slowing the clip down. It plays
    the frames `set_range(first, last)` (all of them by default), once or in a `loop`.
    `clock` can be replaced (a test's clock that it moves by hand)."""

    playingChanged = Signal(bool)

    def __init__(self, state: EditorState, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._state = state
        self._fps = 30
        self.loop = True
        self._speed = 1.0
        self._range: tuple[int, int] | None = None  # None: every frame
        self._timer = QTimer(self)
        self._timer.setTimerType(Qt.TimerType.PreciseTimer)
        self._timer.timeout.connect(self._tick)
        self.clock: Clock = QElapsedTimer()
        self._start_frame = 0
        #: frames actually shown since play started (for the playback benchmark)
        self.frames_shown = 0
        self._ticking = False
        # a frame set by someone else while playing (a click on the timeline) plays on from there
        state.frameChanged.connect(self._frame_changed)

    @property
    def playing(self) -> bool:
        return self._timer.isActive()

    def set_fps(self, fps: int) -> None:
        self._fps = max(1, int(fps))
        if self.playing:
            self._restart_clock()
            self._timer.setInterval(max(1, int(1000 / self._fps / 2)))

    @property
    def speed(self) -> float:
        return self._speed

    def set_speed(self, speed: float) -> None:
        """A factor of real time (settings.playback.speed)."""
        if speed > 0 and speed != self._speed:
            self._speed = float(speed)
            if self.playing:
                self._restart_clock()

    def set_range(self, first: int, last: int) -> None:
        """Play frames first..last (clamped to the animation when played)."""
        self._range = (int(first), int(max(first, last)))

    def frames(self) -> tuple[int, int]:
        """(first, last) frame played, inside the animation."""
        last_frame = self._state.frame_count - 1
        if self._range is None:
            return 0, last_frame
        first = min(self._range[0], last_frame)
        return first, min(max(self._range[1], first), last_frame)

    def play(self) -> None:
        if self.playing:
            return
        first, last = self.frames()
        if not first <= self._state.frame < last:
            self._state.set_frame(first)
        self.frames_shown = 0
        self._restart_clock()
        # tick at twice the frame rate so a frame is never shown late by a whole period
        self._timer.start(max(1, int(1000 / self._fps / 2)))
        self.playingChanged.emit(True)

    def pause(self) -> None:
        if self.playing:
            self._timer.stop()
            self.playingChanged.emit(False)

    def toggle(self) -> None:
        self.pause() if self.playing else self.play()

    def _restart_clock(self) -> None:
        self._start_frame = self._state.frame
        self.clock.start()

    def _tick(self) -> None:
        first, last = self.frames()
        frame = self._start_frame + int(self.clock.elapsed() * self._fps * self._speed / 1000)
        if frame > last:
            if not self.loop:
                self._state.set_frame(last)
                self.pause()
                return
            frame = first + (frame - first) % (last - first + 1)
        if frame != self._state.frame:
            self.frames_shown += 1
            self._ticking = True
            try:
                self._state.set_frame(frame)
            finally:
                self._ticking = False

    def _frame_changed(self, _frame: int) -> None:
        if self.playing and not self._ticking:
            self._restart_clock()
