"""The timeline: a ruler in seconds and frames, keys marked by their easing, the playhead,
the playback range with in and out markers, zoom and pan, and key editing by mouse (select,
drag to move with one command on release, context menu), plus the transport bar
(play/pause, loop, speed, previous/next key, frame number, the easing legend).
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from typing import TYPE_CHECKING

from PySide6.QtCore import QEvent, QPointF, QRectF, QSize, Qt, Signal
from PySide6.QtGui import QColor, QFont, QPainter, QPen, QPolygonF
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QSizePolicy,
    QSpinBox,
    QToolButton,
    QToolTip,
    QVBoxLayout,
    QWidget,
)

from ..core.anatomy import PLAYBACK_SPEEDS
from ..core.pose import EASINGS
from ..document.timing import EASING_LABELS, easing_label, speed_label
from .document_view import DocumentView
from .messages import edit_message, plural

if TYPE_CHECKING:
    from PySide6.QtGui import QAction
    from PySide6.QtWidgets import QWidget

    from ..document.change import Change
    from ..document.document import ProjectDocument
    from .state import EditorState

MARGIN = 14  # pixels left and right of frames 0 and last
KEY_HIT = 5  # pixels: the key's mark itself; beside it, a press scrubs
KEY_Y = 37  # the key track's centre line
RANGE_TOP, RANGE_BOTTOM = 50, 64  # the playback range bar, with its in and out markers
MARKER_HIT = 7  # pixels either side of a range marker that grab it
MAX_PIXELS_PER_FRAME = 48.0
ZOOM_STEP = 1.25  # per wheel notch with Ctrl


class ZoomedFrames(QWidget):
    """Frames 0 .. frame_count - 1 along the width between the margins, zoomed (1: every
    frame fits) and panned (`first_visible`: the frame at the left margin). Ctrl+wheel
    zooms about the mouse, the wheel pans; `x_of`/`frame_at` convert, a click rounding to
    the nearest whole frame at any zoom."""

    def __init__(self, state: EditorState, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._state = state
        self._zoom = 1.0
        self._first = 0.0

    # -- geometry: zoom and pan --------------------------------------------------------------
    @property
    def zoom(self) -> float:
        """How many times wider than "every frame fits" the frames are drawn (1 or more)."""
        return self._zoom

    @property
    def first_visible(self) -> float:
        return self._first

    def _span(self) -> int:
        return max(self._state.frame_count - 1, 1)

    def _track_width(self) -> float:
        return max(self.width() - 2 * MARGIN, 1)

    def pixels_per_frame(self) -> float:
        return self._track_width() / self._span() * self._zoom

    def _max_zoom(self) -> float:
        fit = self._track_width() / self._span()
        return max(1.0, MAX_PIXELS_PER_FRAME / fit)

    def _set_view(self, zoom: float, first: float) -> None:
        self._zoom = min(max(zoom, 1.0), self._max_zoom())
        visible = self._track_width() / self.pixels_per_frame()
        self._first = min(max(first, 0.0), max(self._span() - visible, 0.0))

    def set_zoom(self, zoom: float, about_x: float | None = None) -> None:
        """Zoom keeping the frame under `about_x` (pixels; the middle by default) in place."""
        x = self.width() / 2 if about_x is None else about_x
        anchor = self._frame_float(x)
        self._zoom = min(max(zoom, 1.0), self._max_zoom())
        self._set_view(self._zoom, anchor - (x - MARGIN) / self.pixels_per_frame())
        self.update()

    def pan_by_frames(self, frames: float) -> None:
        self._set_view(self._zoom, self._first + frames)
        self.update()

    def show_frame(self, frame: int) -> None:
        """Pan so that `frame` is on screen (the playhead while playing zoomed in)."""
        visible = self._track_width() / self.pixels_per_frame()
        if not self._first <= frame <= self._first + visible:
            self._set_view(self._zoom, frame - visible / 2)
            self.update()

    def _frame_float(self, x: float) -> float:
        return (x - MARGIN) / self.pixels_per_frame() + self._first

    def x_of(self, frame: float) -> float:
        return MARGIN + (frame - self._first) * self.pixels_per_frame()

    def frame_at(self, x: float) -> int:
        frame = round(self._frame_float(x))
        return min(max(frame, 0), self._state.frame_count - 1)

    def resizeEvent(self, event) -> None:  # noqa: N802
        super().resizeEvent(event)
        self._set_view(self._zoom, self._first)

    def wheelEvent(self, event) -> None:  # noqa: N802
        delta = event.angleDelta()
        notches = (delta.y() or delta.x()) / 120
        if not notches:
            return
        if event.modifiers() & Qt.KeyboardModifier.ControlModifier:
            self.set_zoom(self._zoom * ZOOM_STEP**notches, event.position().x())
        else:  # a notch pans a tenth of what is shown, up or left going back in time
            visible = self._track_width() / self.pixels_per_frame()
            self.pan_by_frames(-notches * visible / 10)
        event.accept()


class TimelineWidget(ZoomedFrames, DocumentView):
    """Frames 0 .. frame_count - 1 along the width, zoomed and panned (Ctrl+wheel zooms about
    the mouse, the wheel or a middle-button drag pans). Keys are marked by their easing,
    the playback range is a bar with draggable in and out markers. Emits `message` for the
    status bar and asks its owner for the key menu through `contextMenuRequested`."""

    message = Signal(str)
    contextMenuRequested = Signal(object, int)  # global QPoint, frame under the mouse

    def __init__(self, state: EditorState, parent: QWidget | None = None) -> None:
        super().__init__(state, parent)
        self._doc: ProjectDocument | None = None
        self._keys: list[int] = []
        self._fps = 30
        self._drag: dict | None = None
        self._range = (0, 0)  # the playback range as last read
        self.setMinimumHeight(RANGE_BOTTOM + 4)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        self.setFocusPolicy(Qt.FocusPolicy.ClickFocus)
        self.setMouseTracking(False)
        self.setAccessibleName("Timeline")
        self._shown_frame = 0
        state.frameChanged.connect(self._frame_changed)
        state.selectedKeysChanged.connect(self.update)

    def _frame_changed(self, frame: int) -> None:
        """Repaint only the strips under the old and the new playhead (all of it when the
        playhead leaves a zoomed view, which then follows it)."""
        self.show_frame(frame)
        for f in (self._shown_frame, frame):
            x = int(self.x_of(f))
            self.update(x - 8, 0, 16, self.height())
        self._shown_frame = frame

    def sizeHint(self) -> QSize:  # noqa: N802
        return QSize(600, RANGE_BOTTOM + 6)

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

    @property
    def playback_range(self) -> tuple[int, int]:
        """(first, last) frame Play plays, as last read from the document."""
        return self._range

    def refresh(self, *_args: object) -> None:
        self._keys = self.doc.key_frames()
        settings = self.doc.settings
        self._fps = settings.fps
        self._range = settings.playback.frames(settings.duration_frames, self._keys)
        self._state.set_selected_keys(set(self._state.selected_keys) & set(self._keys))
        self._set_view(self._zoom, self._first)
        self.update()

    def key_at(self, x: float) -> int | None:
        near = [k for k in self._keys if abs(self.x_of(k) - x) <= KEY_HIT]
        return min(near, key=lambda k: abs(self.x_of(k) - x)) if near else None

    def marker_at(self, x: float, y: float) -> str | None:
        """ "start" or "end" when (x, y) grabs that range marker, else None."""
        if not RANGE_TOP - 2 <= y <= RANGE_BOTTOM + 2:
            return None
        start, end = self._range
        hits = [(abs(self.x_of(f) - x), name) for name, f in (("end", end), ("start", start))]
        distance, name = min(hits)
        return name if distance <= MARKER_HIT else None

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
        # frames whose marks can reach into the rectangle (a mark is 5 px wide, a label
        # starts 3 px right of its line and runs further right)
        first = self.frame_at(rect.left() - 8)
        last = self.frame_at(rect.right() + 8)
        small = QFont(self.font())
        small.setPointSizeF(max(7.0, small.pointSizeF() * 0.8))
        painter.setFont(small)
        painter.setClipRect(QRectF(MARGIN - 8, 0, w - 2 * MARGIN + 16, h))
        # ticks: every frame when there is room, every second labelled
        px_per_frame = self.pixels_per_frame()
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
            painter.drawLine(QPointF(x, 14), QPointF(x, RANGE_TOP - 2))
            painter.drawText(QPointF(x + 3, 12), f"{f // fps}s · {f}")
        # key track
        track = QRectF(MARGIN, 28, w - 2 * MARGIN, 18)
        painter.fillRect(track.intersected(QRectF(rect)), QColor(232, 232, 228))
        self._paint_range(painter)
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
                    self._paint_key(painter, k + drag["delta"], QColor(0, 0, 0), True, k)
                else:
                    self._paint_key(painter, k, QColor(0, 0, 0), k in selected)
        # playhead
        x = self.x_of(self._state.frame)
        painter.setPen(QPen(QColor(220, 40, 40), 2))
        painter.drawLine(QPointF(x, 14), QPointF(x, RANGE_TOP - 2))
        painter.setBrush(QColor(220, 40, 40))
        painter.drawPolygon(QPolygonF([QPointF(x - 5, 14), QPointF(x + 5, 14), QPointF(x, 21)]))

    def _paint_range(self, painter: QPainter) -> None:
        start, end = self._shown_range()
        x0, x1 = self.x_of(start), self.x_of(end)
        loop = self._doc is not None and self.doc.settings.playback.loop
        colour = QColor(60, 130, 200) if loop else QColor(120, 120, 120)
        bar = QRectF(x0, RANGE_TOP + 4, max(x1 - x0, 1.0), RANGE_BOTTOM - RANGE_TOP - 8)
        painter.fillRect(bar, QColor(colour.red(), colour.green(), colour.blue(), 70))
        painter.setPen(QPen(colour, 2))
        painter.setBrush(colour)
        # in: a bracket opening right; out: one opening left
        for x, facing in ((x0, 1), (x1, -1)):
            painter.drawLine(QPointF(x, RANGE_TOP), QPointF(x, RANGE_BOTTOM))
            painter.drawPolygon(
                QPolygonF(
                    [
                        QPointF(x, RANGE_TOP),
                        QPointF(x + 6 * facing, RANGE_TOP),
                        QPointF(x, RANGE_TOP + 6),
                    ]
                )
            )

    def _shown_range(self) -> tuple[int, int]:
        if self._drag and self._drag.get("marker"):
            start, end = self._range
            frame = self._drag["frame"]
            return (frame, end) if self._drag["marker"] == "start" else (start, frame)
        return self._range

    def _easing_of(self, frame: int) -> str | None:
        pose = self._doc.key(frame) if self._doc is not None else None
        return pose.easing if pose is not None else None

    def _paint_key(
        self,
        painter: QPainter,
        frame: int,
        colour: QColor,
        selected: bool,
        source: int | None = None,
    ) -> None:
        """The key's mark at `frame`, shaped by the easing of the key at `source` (the key
        itself unless it is being dragged there)."""
        easing = self._easing_of(frame if source is None else source)
        x = self.x_of(frame)
        painter.setPen(QPen(QColor(230, 120, 20) if selected else colour, 2 if selected else 1))
        painter.setBrush(colour)
        paint_easing_mark(painter, easing, QPointF(x, KEY_Y))

    # -- tooltips -----------------------------------------------------------------------------
    def event(self, event) -> bool:
        if event.type() == QEvent.Type.ToolTip and self._doc is not None:
            pos = event.pos()
            text = self.tooltip_at(pos.x(), pos.y())
            if text:
                QToolTip.showText(event.globalPos(), text, self)
            else:
                QToolTip.hideText()
                event.ignore()
            return True
        return super().event(event)

    def tooltip_at(self, x: float, y: float) -> str:
        marker = self.marker_at(x, y)
        if marker is not None:
            frame = self._range[0 if marker == "start" else 1]
            return (
                f"Playback {'start' if marker == 'start' else 'end'}: frame {frame}. "
                "Drag to move it."
            )
        key = self.key_at(x) if 24 <= y < RANGE_TOP - 2 else None
        if key is None:
            return ""
        easing = self._easing_of(key)
        shown = self.doc.settings.interpolation if easing is None else easing
        return (
            f"Key at frame {key}: {easing_label(easing)}"
            + (f" ({shown})" if easing is None else "")
            + f" — {EASING_HELP[shown]}. Right-click or press E to change it."
        )

    # -- mouse -----------------------------------------------------------------------------
    def mousePressEvent(self, event) -> None:  # noqa: N802
        if self._doc is None:
            return
        x, y = event.position().x(), event.position().y()
        if event.button() == Qt.MouseButton.MiddleButton:
            self._drag = {"pan": x, "first": self._first}
            return
        if event.button() == Qt.MouseButton.RightButton:
            key = self.key_at(x)
            if key is not None and key not in self._state.selected_keys:
                self._state.set_selected_keys({key})
            self.contextMenuRequested.emit(event.globalPosition().toPoint(), self.frame_at(x))
            return
        if event.button() != Qt.MouseButton.LeftButton:
            return
        marker = self.marker_at(x, y)
        if marker is not None:
            start, end = self._range
            self._drag = {"marker": marker, "frame": start if marker == "start" else end}
            return
        key = self.key_at(x) if 24 <= y < RANGE_TOP - 2 else None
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
        x = event.position().x()
        if "pan" in self._drag:
            self._set_view(
                self._zoom, self._drag["first"] - (x - self._drag["pan"]) / self.pixels_per_frame()
            )
            self.update()
            return
        frame = self.frame_at(x)
        if self._drag.get("marker"):
            start, end = self._range
            if self._drag["marker"] == "start":
                frame = min(frame, end - 1) if end > 0 else 0
            else:
                frame = max(frame, start + 1)
            frame = min(max(frame, 0), self._state.frame_count - 1)
            if frame != self._drag["frame"]:
                self._drag["frame"] = frame
                self.update()
            return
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
        if drag and drag.get("marker"):
            self._drop_marker(drag["marker"], drag["frame"])
            return
        if not drag or "pan" in drag or drag.get("scrub") or not drag["delta"]:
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

    def _drop_marker(self, marker: str, frame: int) -> None:
        """One undo step per marker drag, on release."""
        if frame == self._range[0 if marker == "start" else 1]:
            self.update()
            return
        result = self.doc.set_playback(**{marker: frame})
        name = "starts" if marker == "start" else "ends"
        self.message.emit(edit_message(result, f"Playback {name} at frame {frame}."))
        self.update()

    def keyPressEvent(self, event) -> None:  # noqa: N802
        if event.key() == Qt.Key.Key_Escape and self._drag is not None:
            self._drag = None
            self.message.emit("Cancelled.")
            self.update()
            return
        super().keyPressEvent(event)


#: What each easing does, for tooltips and the legend.
EASING_HELP: dict[str, str] = {
    "spline": "a smooth curve through the keys",
    "linear": "constant speed to the next key",
    "smooth": "eases out of this key and into the next",
    "hold": "the pose holds until the next key",
    "bspline": "a smooth curve that passes near the keys",
}


def paint_easing_mark(painter: QPainter, easing: str | None, centre: QPointF) -> None:
    """A key's mark, shaped by its easing: a diamond for the spline (and the project's
    default), a triangle for linear, a circle for smooth, a square for hold."""
    x, y = centre.x(), centre.y()
    if easing == "hold":
        painter.drawRect(QRectF(x - 5, y - 5, 10, 10))
    elif easing == "smooth":
        painter.drawEllipse(centre, 5.5, 5.5)
    elif easing == "linear":
        painter.drawPolygon(
            QPolygonF([QPointF(x, y - 6), QPointF(x + 6, y + 5), QPointF(x - 6, y + 5)])
        )
    else:
        painter.drawPolygon(
            QPolygonF([QPointF(x, y - 7), QPointF(x + 5, y), QPointF(x, y + 7), QPointF(x - 5, y)])
        )


class EasingLegend(QWidget):
    """The marks and their names, beside the transport bar."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setToolTip(
            "How the motion leaves each key. Right-click a key or press E to change it."
        )
        self.setAccessibleName("Easing legend")
        self._entries = [(e, EASING_LABELS[e].split(" (")[0]) for e in EASINGS]
        metrics = self.fontMetrics()
        self._width = sum(metrics.horizontalAdvance(name) + 26 for _, name in self._entries)
        self.setFixedSize(self._width, 20)

    def paintEvent(self, _event) -> None:  # noqa: N802
        painter = QPainter(self)
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        x = 8.0
        metrics = self.fontMetrics()
        for easing, name in self._entries:
            painter.setPen(QPen(QColor(0, 0, 0), 1))
            painter.setBrush(QColor(0, 0, 0))
            painter.save()
            painter.translate(x, 10)
            painter.scale(0.8, 0.8)
            paint_easing_mark(painter, easing, QPointF(0, 0))
            painter.restore()
            painter.setPen(QColor(60, 60, 60))
            painter.drawText(QPointF(x + 8, 14), name)
            x += metrics.horizontalAdvance(name) + 26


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


class TimelinePanel(QWidget, DocumentView):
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
        bar.addSpacing(8)
        bar.addWidget(QLabel("Speed"))
        self.speed_box = QComboBox()
        self.speed_box.setAccessibleName("Playback speed")
        self.speed_box.setToolTip("Playback speed (a factor of real time)")
        for speed in PLAYBACK_SPEEDS:
            self.speed_box.addItem(speed_label(speed), speed)
        self.speed_box.activated.connect(self._speed_chosen)
        bar.addWidget(self.speed_box)
        bar.addStretch(1)
        self.legend = EasingLegend()
        bar.addWidget(self.legend)
        for name in ("add_key", "delete_keys", "onion"):
            bar.addWidget(tool_button(actions[name]))
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addLayout(bar)
        layout.addWidget(self.timeline)
        layout.addStretch(1)
        state.frameChanged.connect(self._show_frame)

    def set_document(self, doc: ProjectDocument) -> None:
        self._doc = doc
        self.timeline.set_document(doc)
        doc.changed.connect(self._on_changed)
        self._on_changed(None)

    def _on_changed(self, change: Change | None) -> None:
        if change is not None and not change.settings:
            if change.keys is None or change.keys:
                self._show_frame(self._state.frame)  # the frame may have become a key
            return  # only the duration sets the frame box's range
        self.frame_box.blockSignals(True)
        self.frame_box.setRange(0, self.doc.frame_count - 1)
        self.frame_box.blockSignals(False)
        speed = self.doc.settings.playback.speed
        index = self.speed_box.findData(speed)
        if index < 0:  # a speed from the file that the box does not offer
            self.speed_box.addItem(speed_label(speed), speed)
            index = self.speed_box.count() - 1
        self.speed_box.setCurrentIndex(index)
        self._show_frame(self._state.frame)

    def _speed_chosen(self, index: int) -> None:
        speed = float(self.speed_box.itemData(index))
        result = self.doc.set_playback(speed=speed)
        self.timeline.message.emit(edit_message(result, f"Playing at {speed_label(speed)}."))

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
                kind = "in-between" if self.doc.key_frames() else "no keys yet"
            self.time_label.setText(f"{frame / fps:5.2f} s of {total / fps:.2f} s · {kind}")
