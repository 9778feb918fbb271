"""The curves panel: how the selected point's x and y move over time, keys marked, so a user
sees the in-betweens, and edits them: dragging a key's mark up or down changes that channel
of the point on that key, with the curve following live, and one undo step on release.
pyqtgraph is imported here only, after the window is on screen."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from ..core.anatomy import PART_NAMES, label
from .document_view import DocumentView
from .messages import edit_message

if TYPE_CHECKING:
    from PySide6.QtWidgets import QWidget

    from ..core.animation import Evaluator
    from ..document.change import Change
    from ..document.document import ProjectDocument
    from .state import EditorState


class KeyHandles(pg.ScatterPlotItem):
    """The key marks of one channel (0: x, 1: y); a mark dragged vertically is that key's
    value. The drag is previewed on a copy of the evaluator and sent as one `move_point`."""

    def __init__(self, panel: CurvesPanel, channel: int) -> None:
        super().__init__(size=10, brush=pg.mkBrush(0, 0, 0), symbol="d")
        self._panel = panel
        self.channel = channel
        self._frame: int | None = None
        self.setToolTip("Drag a key up or down to change its value")

    def mouseDragEvent(self, ev) -> None:  # noqa: N802 (pyqtgraph's name)
        if ev.button() != Qt.MouseButton.LeftButton:
            ev.ignore()
            return
        if ev.isStart():
            hits = self.pointsAt(ev.buttonDownPos())
            if len(hits) == 0:
                ev.ignore()
                return
            self._frame = int(round(hits[0].pos().x()))
            # the axes hold still during the drag: refitting them to the previewed curve
            # would move the value under the mouse, and the key away from it
            self._panel.plot.plotItem.vb.disableAutoRange()
        if self._frame is None:
            ev.ignore()
            return
        ev.accept()
        value = float(ev.pos().y())
        if ev.isFinish():
            frame, self._frame = self._frame, None
            self._panel.commit_drag(frame, self.channel, value)
        else:
            self._panel.preview_drag(self._frame, self.channel, value)


class StillLegend(pg.LegendItem):
    """The x/y legend, fixed in the plot's corner: pyqtgraph's own moves with the mouse, and
    it took the drags meant for the key marks under it."""

    def hoverEvent(self, ev) -> None:  # noqa: N802 (pyqtgraph's name)
        pass  # claims no drag, so a press over it reaches the key marks

    def mouseDragEvent(self, ev) -> None:  # noqa: N802 (pyqtgraph's name)
        ev.ignore()


class CurvesPanel(QWidget, DocumentView):
    message = Signal(str)

    def __init__(self, state: EditorState, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._state = state
        self._doc: ProjectDocument | None = None
        self._preview: Evaluator | None = None  # a drag's scratch copy of the evaluator
        pg.setConfigOptions(antialias=True, background="w", foreground="k")
        self.title = QLabel()
        self.title.setContentsMargins(6, 2, 6, 0)
        self.plot = pg.PlotWidget()
        self.plot.setMinimumHeight(120)
        self.plot.showGrid(x=True, y=True, alpha=0.2)
        self.plot.setLabel("bottom", "frame")
        self.plot.setLabel("left", "canvas units")
        legend = StillLegend(offset=(6, 6))
        legend.setParentItem(self.plot.plotItem.vb)
        self.plot.plotItem.legend = legend  # as addLegend does: named curves are listed
        self.plot.setMouseEnabled(x=True, y=False)
        self.curve_x = self.plot.plot(pen=pg.mkPen((200, 60, 40), width=2), name="x")
        self.curve_y = self.plot.plot(pen=pg.mkPen((40, 90, 200), width=2), name="y")
        self.keys_x = KeyHandles(self, 0)
        self.keys_y = KeyHandles(self, 1)
        self.plot.addItem(self.keys_x)
        self.plot.addItem(self.keys_y)
        self.playhead = pg.InfiniteLine(angle=90, pen=pg.mkPen((220, 40, 40), width=1.5))
        self.plot.addItem(self.playhead)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.title)
        layout.addWidget(self.plot)
        # a burst of document changes redraws once
        self._pending = QTimer(self, singleShot=True, interval=0)
        self._pending.timeout.connect(self._rebuild)
        # the playhead line repaints the whole plot: follow the frame at most 10 times a second
        self._playhead_timer = QTimer(self, singleShot=True, interval=100)
        self._playhead_timer.timeout.connect(lambda: self.playhead.setValue(self._state.frame))
        state.frameChanged.connect(self._frame_changed)
        state.selectionChanged.connect(self._schedule)

    def _frame_changed(self, _frame: int) -> None:
        if not self._playhead_timer.isActive():
            self._playhead_timer.start()

    def _schedule(self, *_args: object) -> None:
        self._pending.start()

    def _on_changed(self, change: Change) -> None:
        if change.poses_changed:
            self._schedule()

    def set_document(self, doc: ProjectDocument) -> None:
        self._doc = doc
        doc.changed.connect(self._on_changed)
        self._rebuild()

    def series(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(frames (F,), xy (F, 2)) of the selected point over the whole clip, NaN where the
        part is not drawn; None without a selection."""
        selection = self._state.selection
        if self._doc is None or selection is None:
            return None
        name, index = selection
        parts = self.doc.frames2d.parts  # (F, 5, 5, 2), cached by the document
        frames = np.arange(len(parts))
        return frames, np.array(parts[:, PART_NAMES.index(name), index], dtype=float)

    # -- editing ----------------------------------------------------------------------------
    def _dragged_point(self, frame: int, channel: int, value: float):
        """(part, index, xy) the key at `frame` gets when `channel` of the selected point is
        `value`; None without a selection or a key there."""
        selection, pose = self._state.selection, self.doc.key(frame)
        if selection is None or pose is None or not pose.has(selection[0]):
            return None
        name, index = selection
        xy = np.array(pose.part(name)[index], dtype=float)
        xy[channel] = value
        return name, index, xy

    def preview_drag(self, frame: int, channel: int, value: float) -> None:
        """Show the curves as they will be with the key at `value` (nothing is edited: a copy
        of the evaluator re-evaluates the frames around the key)."""
        moved = self._dragged_point(frame, channel, value)
        if moved is None:
            return
        name, index, xy = moved
        if self._preview is None:
            self._preview = self.doc.evaluator.copy()
        keys = self.doc.keys_snapshot()
        keys[frame] = keys[frame].with_point(name, index, xy)
        self._preview.set_keys(keys, changed_frames={frame})
        series = np.array(self._preview.frames2d.parts[:, PART_NAMES.index(name), index])
        self._show(np.arange(len(series)), series, keys)

    def commit_drag(self, frame: int, channel: int, value: float) -> None:
        """The drag's release: one `move_point` on the document (one undo step)."""
        self._preview = None
        self.plot.enableAutoRange(axis="y", enable=True)  # held still during the drag
        moved = self._dragged_point(frame, channel, value)
        if moved is None:
            self._rebuild()
            return
        name, index, xy = moved
        result = self.doc.move_point(frame, name, index, xy)
        if not result.accepted:
            self._rebuild()
        axis = "xy"[channel]
        text = edit_message(
            result,
            f"{label(name).capitalize()} point {index} {axis} on frame {frame}: {value:.1f}.",
        )
        if text:
            self.message.emit(text)

    def _rebuild(self) -> None:
        self.playhead.setValue(self._state.frame)
        data, selection = self.series(), self._state.selection
        if data is None or selection is None:
            self.title.setText("Click a point in the sketch to see how it moves over time.")
            for item in (self.curve_x, self.curve_y):
                item.setData([], [])
            self.keys_x.setData([], [])
            self.keys_y.setData([], [])
            if self._doc is not None:
                self.plot.setXRange(0, max(self.doc.frame_count - 1, 1), padding=0.02)
            self.plot.setYRange(-150, 150)
            return
        frames, xy = data
        name, index = selection
        self.title.setText(
            f"{label(name)}, point {index}: x and y over time (drag a key to change it)"
        )
        self._show(frames, xy, self.doc.key_frames())
        self.plot.setXRange(0, max(len(frames) - 1, 1), padding=0.02)
        self.plot.enableAutoRange(axis="y", enable=True)
        self.title.setAlignment(Qt.AlignmentFlag.AlignLeft)

    def _show(self, frames: np.ndarray, xy: np.ndarray, key_frames) -> None:
        self.curve_x.setData(frames, xy[:, 0], connect="finite")
        self.curve_y.setData(frames, xy[:, 1], connect="finite")
        keys = np.array(sorted(key_frames), dtype=int)
        keys = keys[keys < len(frames)]
        finite = np.isfinite(xy[keys, 0]) if len(keys) else np.zeros(0, bool)
        self.keys_x.setData(keys[finite], xy[keys[finite], 0])
        self.keys_y.setData(keys[finite], xy[keys[finite], 1])
