"""The timeline: a ruler in seconds and frames, keys as black marks, the playhead, and key
editing by mouse (select, drag to move with one command on release, context menu), plus the
transport bar (play/pause, loop, previous/next key, frame number).
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from typing import TYPE_CHECKING

from PySide6.QtCore import QEvent, QPointF, QRectF, QSize, Qt, Signal
from PySide6.QtGui import QColor, QFont, QPainter, QPen, QPolygonF
from PySide6.QtWidgets import (
    QHBoxLayout,
    QLabel,
    QSizePolicy,
    QSpinBox,
    QToolButton,
    QVBoxLayout,
    QWidget,
)

from .messages import edit_message, plural

if TYPE_CHECKING:
    from PySide6.QtGui import QAction
    from PySide6.QtWidgets import QWidget

    from ..document.change import Change
    from ..document.document import ProjectDocument
    from .state import EditorState

MARGIN = 14  # pixels left and right of frames 0 and last
KEY_HIT = 5  # pixels: the key's diamond itself; beside it, a press scrubs


class TimelineWidget(QWidget):
    """Frames 0 .. frame_count - 1 along the width. Emits `message` for the status bar and
    asks its owner for the key menu through `contextMenuRequested`."""

    message = Signal(str)
    contextMenuRequested = Signal(object, int)  # global QPoint, frame under the mouse

    def __init__(self, state: EditorState, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._state = state
        self._doc: ProjectDocument | None = None
        self._keys: list[int] = []
        self._fps = 30
        self._drag: dict | None = None
        self.setMinimumHeight(56)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        self.setFocusPolicy(Qt.FocusPolicy.ClickFocus)
        self.setAccessibleName("Timeline")
        self._shown_frame = 0
        state.frameChanged.connect(self._frame_changed)
        state.selectedKeysChanged.connect(self.update)

    def _frame_changed(self, frame: int) -> None:
        """Repaint only the strips under the old and the new playhead."""
        for f in (self._shown_frame, frame):
            x = int(self.x_of(f))
            self.update(x - 8, 0, 16, self.height())
        self._shown_frame = frame

    def sizeHint(self) -> QSize:  # noqa: N802
        return QSize(600, 60)

    @property
    def doc(self) -> ProjectDocument:
        """The document shown (set_document); views are not used before they have one."""
        if self._doc is None:
            raise RuntimeError("the view has no document yet")
        return self._doc

    def set_document(self, doc: ProjectDocument) -> None:
        if self._doc is not None:
            self.doc.changed.disconnect(self.refresh)
        self._doc = doc
        doc.changed.connect(self._on_changed)
        self.refresh()

    def _on_changed(self, change: Change) -> None:
        if change.keys is None or change.keys or change.settings:  # keys or fps labels
            self.refresh()

    @property
    def key_frames(self) -> list[int]:
        """The document's key frames as last read (sorted; re-read on every change)."""
        return self._keys

    def refresh(self, *_args: object) -> None:
        self._keys = self.doc.key_frames()
        self._fps = self.doc.settings.fps
        self._state.set_selected_keys(set(self._state.selected_keys) & set(self._keys))
        self.update()

    # -- geometry --------------------------------------------------------------------------
    def x_of(self, frame: float) -> float:
        span = max(self._state.frame_count - 1, 1)
        return MARGIN + frame * (self.width() - 2 * MARGIN) / span

    def frame_at(self, x: float) -> int:
        span = max(self._state.frame_count - 1, 1)
        frame = round((x - MARGIN) * span / max(self.width() - 2 * MARGIN, 1))
        return min(max(frame, 0), self._state.frame_count - 1)

    def key_at(self, x: float) -> int | None:
        near = [k for k in self._keys if abs(self.x_of(k) - x) <= KEY_HIT]
        return min(near, key=lambda k: abs(self.x_of(k) - x)) if near else None

    # -- painting --------------------------------------------------------------------------
    def paintEvent(self, event) -> None:  # noqa: N802
        """Paint only what lies in the damaged rectangle: playback repaints two 16-pixel
        strips per frame, and a 10-minute animation has 18,000 ticks and thousands of keys."""
        painter = QPainter(self)
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        w, h = self.width(), self.height()
        rect = event.rect()
        painter.fillRect(rect, QColor(246, 246, 244))
        count = self._state.frame_count
        fps = max(self._fps, 1)
        # frames whose marks can reach into the rectangle (a diamond is 5 px wide, a label
        # starts 3 px right of its line and runs further right)
        first = self.frame_at(rect.left() - 8)
        last = self.frame_at(rect.right() + 8)
        small = QFont(self.font())
        small.setPointSizeF(max(7.0, small.pointSizeF() * 0.8))
        painter.setFont(small)
        # ticks: every frame when there is room, every second labelled
        px_per_frame = (w - 2 * MARGIN) / max(count - 1, 1)
        step = 1 if px_per_frame >= 4 else (5 if px_per_frame * 5 >= 4 else fps)
        painter.setPen(QPen(QColor(190, 190, 190), 1))
        for f in range(-(-first // step) * step, last + 1, step):
            x = self.x_of(f)
            painter.drawLine(QPointF(x, 16), QPointF(x, 21))
        painter.setPen(QPen(QColor(90, 90, 90), 1))
        label_width = painter.fontMetrics().horizontalAdvance(f"{count // fps}s · {count}") + 3
        label_first = self.frame_at(rect.left() - label_width)
        for f in range(-(-label_first // fps) * fps, last + 1, fps):
            x = self.x_of(f)
            painter.drawLine(QPointF(x, 14), QPointF(x, h - 4))
            painter.drawText(QPointF(x + 3, 12), f"{f // fps}s · {f}")
        # key track
        track = QRectF(MARGIN, 28, w - 2 * MARGIN, 18)
        painter.fillRect(track.intersected(QRectF(rect)), QColor(232, 232, 228))
        selected = self._state.selected_keys
        drag = self._drag if self._drag and self._drag.get("delta") else None
        if drag is None:
            for k in self._keys[bisect_left(self._keys, first) : bisect_right(self._keys, last)]:
                self._paint_key(painter, k, QColor(0, 0, 0), k in selected)
        else:  # a drag in progress repaints everything: the moved keys can be anywhere
            moving = set(drag["frames"])
            for k in self._keys:
                if k in moving:
                    self._paint_key(painter, k, QColor(0, 0, 0, 60), False)
                    self._paint_key(painter, k + drag["delta"], QColor(0, 0, 0), True)
                else:
                    self._paint_key(painter, k, QColor(0, 0, 0), k in selected)
        # playhead
        x = self.x_of(self._state.frame)
        painter.setPen(QPen(QColor(220, 40, 40), 2))
        painter.drawLine(QPointF(x, 14), QPointF(x, h))
        painter.setBrush(QColor(220, 40, 40))
        painter.drawPolygon(QPolygonF([QPointF(x - 5, 14), QPointF(x + 5, 14), QPointF(x, 21)]))

    def _paint_key(self, painter: QPainter, frame: int, colour: QColor, selected: bool) -> None:
        x, y = self.x_of(frame), 37
        diamond = QPolygonF(
            [QPointF(x, y - 7), QPointF(x + 5, y), QPointF(x, y + 7), QPointF(x - 5, y)]
        )
        painter.setPen(QPen(QColor(230, 120, 20) if selected else colour, 2 if selected else 1))
        painter.setBrush(colour)
        painter.drawPolygon(diamond)

    # -- mouse -----------------------------------------------------------------------------
    def mousePressEvent(self, event) -> None:  # noqa: N802
        if self._doc is None:
            return
        x = event.position().x()
        if event.button() == Qt.MouseButton.RightButton:
            key = self.key_at(x)
            if key is not None and key not in self._state.selected_keys:
                self._state.set_selected_keys({key})
            self.contextMenuRequested.emit(event.globalPosition().toPoint(), self.frame_at(x))
            return
        if event.button() != Qt.MouseButton.LeftButton:
            return
        key = self.key_at(x) if event.position().y() >= 24 else None
        toggle = bool(event.modifiers() & Qt.KeyboardModifier.ControlModifier)
        if key is not None:
            selected = set(self._state.selected_keys)
            if toggle:
                selected ^= {key}
            elif key not in selected:
                selected = {key}
            self._state.set_selected_keys(selected)
            self._drag = {"start": key, "frames": sorted(selected), "delta": 0}
            self._state.set_frame(key)
        else:
            if not toggle:
                self._state.set_selected_keys(())
            self._drag = {"scrub": True}
            self._state.set_frame(self.frame_at(x))

    def mouseMoveEvent(self, event) -> None:  # noqa: N802
        if self._drag is None:
            return
        frame = self.frame_at(event.position().x())
        if self._drag.get("scrub"):
            self._state.set_frame(frame)
            return
        frames = self._drag["frames"]
        if not frames:
            return
        # keep the moved keys inside the timeline
        delta = frame - self._drag["start"]
        delta = max(delta, -min(frames))
        delta = min(delta, self._state.frame_count - 1 - max(frames))
        if delta != self._drag["delta"]:
            self._drag["delta"] = delta
            self.update()

    def mouseReleaseEvent(self, event) -> None:  # noqa: N802
        drag, self._drag = self._drag, None
        if not drag or drag.get("scrub") or not drag["delta"]:
            self.update()
            return
        frames, delta = drag["frames"], drag["delta"]
        # keys dropped on other keys replace them (undo brings them back): the document decides
        if len(frames) == 1:
            result = self.doc.move_key(frames[0], frames[0] + delta)
        else:
            result = self.doc.move_keys(frames, delta)
        if result.accepted:
            self._state.set_selected_keys({f + delta for f in frames})
            self._state.set_frame(drag["start"] + delta)
        self.message.emit(
            edit_message(result, f"Moved {plural(len(frames), 'key')} by {delta:+d} frames.")
        )
        self.update()

    def keyPressEvent(self, event) -> None:  # noqa: N802
        if event.key() == Qt.Key.Key_Escape and self._drag is not None:
            self._drag = None
            self.message.emit("Cancelled.")
            self.update()
            return
        super().keyPressEvent(event)


def tool_button(action) -> QToolButton:
    button = QToolButton()
    button.setDefaultAction(action)
    button.setAutoRaise(True)
    return button


class FrameSpinBox(QSpinBox):
    """The frame number box. A frame number has no spaces: Space is left to the window's
    Play shortcut, so it plays and pauses here too instead of blanking the field."""

    def event(self, event) -> bool:
        if (
            event.type() == QEvent.Type.ShortcutOverride
            and event.key() == Qt.Key.Key_Space
            and not event.modifiers()
        ):
            event.ignore()  # not ours: the shortcut may have it
            return True
        return super().event(event)

    def keyPressEvent(self, event) -> None:  # noqa: N802
        if event.key() == Qt.Key.Key_Space and not event.modifiers():
            event.ignore()
            return
        super().keyPressEvent(event)


class TimelinePanel(QWidget):
    """The transport bar above the timeline. Actions come from the main window, so the menu,
    the shortcut and the button are one thing."""

    def __init__(
        self, state: EditorState, actions: dict[str, QAction], parent: QWidget | None = None
    ) -> None:
        super().__init__(parent)
        self._state = state
        self._doc: ProjectDocument | None = None
        self.timeline = TimelineWidget(state)
        bar = QHBoxLayout()
        bar.setContentsMargins(4, 2, 4, 0)
        for name in ("first_frame", "prev_key", "play", "next_key", "last_frame", "loop"):
            bar.addWidget(tool_button(actions[name]))
        bar.addSpacing(12)
        bar.addWidget(QLabel("Frame"))
        self.frame_box = FrameSpinBox()
        self.frame_box.setAccessibleName("Frame")
        self.frame_box.setKeyboardTracking(False)
        self.frame_box.valueChanged.connect(state.set_frame)
        bar.addWidget(self.frame_box)
        self.time_label = QLabel()
        self.time_label.setMinimumWidth(150)
        bar.addWidget(self.time_label)
        bar.addStretch(1)
        for name in ("add_key", "delete_keys", "onion"):
            bar.addWidget(tool_button(actions[name]))
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addLayout(bar)
        layout.addWidget(self.timeline)
        layout.addStretch(1)
        state.frameChanged.connect(self._show_frame)

    @property
    def doc(self) -> ProjectDocument:
        """The document shown (set_document); views are not used before they have one."""
        if self._doc is None:
            raise RuntimeError("the view has no document yet")
        return self._doc

    def set_document(self, doc: ProjectDocument) -> None:
        self._doc = doc
        self.timeline.set_document(doc)
        doc.changed.connect(self._on_changed)
        self._on_changed(None)

    def _on_changed(self, change: Change | None) -> None:
        if change is not None and not change.settings:
            return  # only the duration sets the frame box's range
        self.frame_box.blockSignals(True)
        self.frame_box.setRange(0, self.doc.frame_count - 1)
        self.frame_box.blockSignals(False)
        self._show_frame(self._state.frame)

    def _show_frame(self, frame: int) -> None:
        self.frame_box.blockSignals(True)
        self.frame_box.setValue(frame)
        self.frame_box.blockSignals(False)
        if self._doc is not None:
            fps = self.doc.settings.fps
            total = self.doc.frame_count
            if self.doc.is_key(frame):
                kind = "key"
            else:
                kind = "in-between" if self.timeline.key_frames else "no keys yet"
            self.time_label.setText(f"{frame / fps:5.2f} s of {total / fps:.2f} s · {kind}")
