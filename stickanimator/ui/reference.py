"""The reference picture or video under the sketch's figure, drawn from the document.

`ReferenceLayer` keeps a pixmap item below every figure in the sketch's scene, placed by the
project's `ReferenceRef` (centre offset, scale in canvas units per picture pixel, opacity).
A video follows the timeline: frame f shows the video at f / project fps. Frames are decoded
on a worker thread (the latest request wins, so scrubbing never queues up), from the io
layer's LRU cache when they are there. Dragging the picture with Ctrl+Shift moves it: the
drag's edits are one live gesture of the document, so they are one undo step.
"""

from __future__ import annotations

import threading
from contextlib import ExitStack
from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import QEvent, QObject, QPointF, Qt, Signal
from PySide6.QtGui import QImage, QMouseEvent, QPixmap
from PySide6.QtWidgets import QGraphicsItem, QGraphicsPixmapItem

from .geometry import canvas_from_scene, scene_from_canvas

if TYPE_CHECKING:
    from ..core.project import ReferenceRef
    from ..core.tracing import Placement
    from ..document.change import Change
    from ..document.document import ProjectDocument
    from ..io.reference_media import ReferenceMedia
    from .sketch import SketchView
    from .state import EditorState

#: Below every figure of the sketch (they sit at 0).
REFERENCE_Z = -1000.0
#: Holding these while pressing on the reference drags it instead of drawing.
MOVE_MODIFIERS = Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier


def pixmap_from_rgb(rgb: np.ndarray) -> QPixmap:
    """(H, W, 3) uint8 RGB -> QPixmap (a copy)."""
    rgb = np.ascontiguousarray(rgb)
    height, width = rgb.shape[:2]
    image = QImage(rgb.data, width, height, 3 * width, QImage.Format.Format_RGB888)
    return QPixmap.fromImage(image.copy())


def placement_of(ref: ReferenceRef, size: tuple[int, int]) -> Placement:
    """The tracer's pixel -> canvas mapping for a picture of `size` (W, H) placed by `ref`:
    its centre at `ref.offset`, `ref.scale` canvas units per pixel."""
    from ..core.tracing import Placement  # scipy: not with the window

    width, height = size
    x0 = width / 2 - ref.offset[0] / ref.scale
    y0 = height / 2 + ref.offset[1] / ref.scale
    return Placement(ref.scale, (x0, y0))


class _FrameLoader(QObject):
    """Decodes the newest requested time on a worker thread and hands the frame back to
    the GUI thread (`loaded`, a queued signal)."""

    loaded = Signal(float, object)  # seconds, (H, W, 3) uint8 or None

    def __init__(self, media: ReferenceMedia) -> None:
        super().__init__()
        self._media = media
        self._wanted: float | None = None
        self._stop = False
        self._ready = threading.Condition()
        self._thread = threading.Thread(target=self._run, name="reference-decoder", daemon=True)
        self._thread.start()

    def request(self, seconds: float) -> None:
        with self._ready:
            self._wanted = seconds
            self._ready.notify()

    def _run(self) -> None:
        while True:
            with self._ready:
                while self._wanted is None and not self._stop:
                    self._ready.wait()
                if self._stop:
                    return
                seconds, self._wanted = self._wanted, None
            assert seconds is not None
            try:
                rgb = self._media.frame_at(seconds)
            except Exception:  # a file that breaks while shown: show nothing for that frame
                rgb = None
            self.loaded.emit(seconds, rgb)

    def stop(self) -> None:
        with self._ready:
            self._stop = True
            self._ready.notify()
        self._thread.join(timeout=2.0)


class ReferenceLayer(QObject):
    """The reference item of one sketch view. `message` carries a status-bar sentence."""

    message = Signal(str)
    #: a frame of the reference is on screen (seconds into it); tests and screenshots wait
    shown = Signal(float)

    def __init__(self, sketch: SketchView, state: EditorState) -> None:
        super().__init__(sketch)
        self._sketch = sketch
        self._state = state
        self._doc: ProjectDocument | None = None
        self.item = QGraphicsPixmapItem()
        self.item.setZValue(REFERENCE_Z)
        self.item.setTransformationMode(Qt.TransformationMode.SmoothTransformation)
        self.item.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIsSelectable, False)
        self.item.setVisible(False)
        sketch.scene().addItem(self.item)
        self.media: ReferenceMedia | None = None
        self._path: str | None = None  # the file `media` was opened from
        self._loader: _FrameLoader | None = None
        self._wanted: float | None = None
        self.shown_seconds: float | None = None
        self._drag: ExitStack | None = None
        self._drag_start = np.zeros(2)
        self._drag_offset = (0.0, 0.0)
        state.frameChanged.connect(self._show_frame)
        sketch.viewport().installEventFilter(self)

    # -- document ------------------------------------------------------------------------------
    def set_document(self, doc: ProjectDocument) -> None:
        if self._doc is not None:
            self._doc.changed.disconnect(self._on_changed)
        self._doc = doc
        doc.changed.connect(self._on_changed)
        self._reload()

    def _on_changed(self, change: Change) -> None:
        if change.reference and change.file:  # a project opened: look at the file again
            self._close_media()
            self._path = None
        if change.reference or change.settings:
            self._reload()

    @property
    def reference(self) -> ReferenceRef | None:
        return self._doc.reference if self._doc is not None else None

    def _reload(self) -> None:
        """Open the file when the reference's path changed, then place and show it."""
        from ..document.reference_edits import open_reference_media
        from ..io.reference_media import ReferenceMediaError

        ref = self.reference
        path = ref.path if ref is not None else None
        if path != self._path:
            self._close_media()
            self._path = path
            if path is not None:
                try:
                    self.media = open_reference_media(path)
                except ReferenceMediaError:
                    self.media = None  # the document warned when it opened; nothing to draw
                if self.media is not None and self.media.is_video:
                    self._loader = _FrameLoader(self.media)
                    self._loader.loaded.connect(self._on_loaded)
        if ref is None or self.media is None:
            self.item.setVisible(False)
            self.item.setPixmap(QPixmap())
            return
        width, height = self.media.size
        top_left = scene_from_canvas(
            (ref.offset[0] - width * ref.scale / 2, ref.offset[1] + height * ref.scale / 2)
        )
        self.item.setPos(top_left)
        self.item.setScale(ref.scale)
        self.item.setOpacity(ref.opacity)
        self.item.setVisible(True)
        self._wanted = None  # the frame rate may have changed: ask again
        self._show_frame(self._state.frame)

    def _close_media(self) -> None:
        if self._loader is not None:
            self._loader.stop()
            self._loader = None
        if self.media is not None:
            self.media.close()
            self.media = None
        self.shown_seconds = None

    def close(self) -> None:
        """Stop the decoder (the window is closing)."""
        self._close_media()

    # -- frames ----------------------------------------------------------------------------------
    def seconds_at(self, frame: int) -> float:
        fps = self._doc.settings.fps if self._doc is not None else 30
        return int(frame) / fps

    def _show_frame(self, frame: int) -> None:
        media = self.media
        if media is None or self.reference is None:
            return
        seconds = self.seconds_at(frame)
        if not media.is_video:
            if self.shown_seconds is None:
                self._put(0.0, media.frame_at(0.0))
            return
        if seconds == self._wanted:
            return
        self._wanted = seconds
        cached = media.cached(seconds)
        if cached is not None:
            self._put(seconds, cached)
        elif self._loader is not None:
            self._loader.request(seconds)

    def _on_loaded(self, seconds: float, rgb: np.ndarray | None) -> None:
        if seconds == self._wanted:  # an older answer would step the picture backwards
            self._put(seconds, rgb)

    def _put(self, seconds: float, rgb: np.ndarray | None) -> None:
        # past the video's end the picture is blank: the clip is over there
        self.item.setPixmap(pixmap_from_rgb(rgb) if rgb is not None else QPixmap())
        self.shown_seconds = seconds
        self.shown.emit(seconds)

    def picture_at(self, frame: int) -> np.ndarray | None:
        """The reference's (H, W, 3) RGB picture at `frame` (decoded now when needed), or
        None without a reference or past a video's end."""
        if self.media is None:
            return None
        return self.media.frame_at(self.seconds_at(frame))

    def placement(self) -> Placement | None:
        ref, media = self.reference, self.media
        if ref is None or media is None:
            return None
        return placement_of(ref, media.size)

    def contains(self, xy: np.ndarray) -> bool:
        """Whether the canvas point `xy` lies on the picture."""
        ref, media = self.reference, self.media
        if ref is None or media is None:
            return False
        half = np.array(media.size, float) * ref.scale / 2
        return bool(np.all(np.abs(np.asarray(xy, float) - np.array(ref.offset)) <= half))

    # -- dragging it with Ctrl+Shift ---------------------------------------------------------------
    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 (Qt's name)
        if not isinstance(event, QMouseEvent):
            return False
        kind = event.type()
        if kind == QEvent.Type.MouseButtonPress:
            return self._press(event)
        if kind == QEvent.Type.MouseMove and self._drag is not None:
            self._move(event)
            return True
        if kind == QEvent.Type.MouseButtonRelease and self._drag is not None:
            self._move(event)
            self._drag.close()
            self._drag = None
            return True
        return False

    def _canvas(self, event: QMouseEvent) -> np.ndarray:
        inverse, _ok = self._sketch.viewportTransform().inverted()
        return canvas_from_scene(inverse.map(QPointF(event.position())))

    def _press(self, event: QMouseEvent) -> bool:
        doc = self._doc
        if (
            doc is None
            or event.button() != Qt.MouseButton.LeftButton
            or (event.modifiers() & MOVE_MODIFIERS) != MOVE_MODIFIERS
        ):
            return False
        xy = self._canvas(event)
        ref = self.reference
        if ref is None or not self.contains(xy):
            return False
        self._drag = ExitStack()
        self._drag.enter_context(doc.gesture())  # the whole drag is one undo step
        self._drag_start = xy
        self._drag_offset = ref.offset
        self.message.emit("Moving the reference picture.")
        return True

    def _move(self, event: QMouseEvent) -> None:
        if self._doc is None:
            return
        delta = self._canvas(event) - self._drag_start
        offset = (self._drag_offset[0] + float(delta[0]), self._drag_offset[1] + float(delta[1]))
        self._doc.set_reference_placement(offset=offset)


__all__ = ["ReferenceLayer", "pixmap_from_rgb", "placement_of"]
