"""The sketch editor: draw the five strokes, drag points, turn the head, set depth.

The view reads the pose of the current frame from the document and draws it; edits go back
as document calls (one undo command each). While a point or the eyes are dragged the view
shows a preview pose of its own and sends one command on release; Escape drops the preview.
Hit tests run in canvas coordinates (+y up) on the pose's numbers, not on Qt items.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt, Signal
from PySide6.QtGui import QAction, QActionGroup, QColor, QPainter, QPainterPath, QPen
from PySide6.QtWidgets import (
    QGraphicsItem,
    QGraphicsPathItem,
    QGraphicsScene,
    QGraphicsView,
    QMenu,
)

from ..core.anatomy import (
    ATTACH_POINT,
    DEPTH_AUTO,
    DEPTH_AWAY,
    DEPTH_TOWARD,
    N_POINTS,
    PART_INDEX,
    PART_NAMES,
    label,
    label_capitalised,
)
from ..core.pose import Pose
from .document_view import DocumentView
from .geometry import (
    canvas_from_scene,
    distance_to_polyline,
    eye_positions,
    eyes_from_drag,
    scene_from_canvas,
    smooth_curve,
)
from .messages import edit_message
from .sketch_tools import (
    LEFT_SIDE,
    RIGHT_SIDE,
    ROOT_COLOUR,
    Drag,
    PreviewPacer,
    facing_name,
    head_drag,
    is_root,
    nose_triangle,
    on_head_rim,
    point_drag,
    side_legend,
    side_of,
)
from .state import neighbour_keys

if TYPE_CHECKING:
    from PySide6.QtGui import QAction
    from PySide6.QtWidgets import QWidget

    from ..document.change import Change
    from ..document.document import ProjectDocument
    from .state import EditorState

INK = QColor(20, 20, 20)
INBETWEEN = QColor(175, 175, 175)
TOWARD = QColor(226, 100, 30)  # warm: the segment's far end comes toward the viewer
AWAY = QColor(45, 110, 214)  # cool: it goes away
SELECTED = QColor(230, 40, 90)
ONION_PREV = QColor(220, 70, 70, 110)
ONION_NEXT = QColor(40, 160, 80, 110)
RAW = QColor(90, 90, 90)

DEPTH_NAMES = {DEPTH_AUTO: "Automatic", DEPTH_TOWARD: "Toward the viewer", DEPTH_AWAY: "Away"}
#: a click on a segment cycles its depth flag in this order
NEXT_DEPTH = {DEPTH_AUTO: DEPTH_TOWARD, DEPTH_TOWARD: DEPTH_AWAY, DEPTH_AWAY: DEPTH_AUTO}

HANDLE_RADIUS = 4.5  # screen pixels
HIT_RADIUS = 8.0  # screen pixels
CLICK_SLOP = 4.0  # screen pixels a press may wander and still be a click
#: the modes in which the pose shown is a drag's preview
DRAG_MODES = ("point", "head", "eyes")


def next_step_hint(pose: Pose | None, key_count: int = 0) -> str:
    """What to do next, in the words of the drawing rules: the next part to draw, and after
    the first pose, how to make the second (empty once there are two keys)."""
    if pose is None:
        return ""
    if pose.is_complete:
        if key_count == 1:
            return "Pose done. Click further along the timeline, then drag a point to make the next key."
        return ""
    if not pose.has("torso"):
        return "Draw the body: start just below the head and pull downwards."
    arms = pose.has("left_arm") + pose.has("right_arm")
    legs = pose.has("left_leg") + pose.has("right_leg")
    if arms < 2:
        return "Draw an arm: start at the shoulder and pull outwards."
    if legs < 2:
        return "Draw a leg: start at the bottom of the body and pull downwards."
    return ""


def handle_points(pose: Pose) -> list[tuple[str, int]]:
    """The draggable points: every torso point, and limb points 1-4 (a limb's point 0 is the
    torso's joint and is dragged there)."""
    out: list[tuple[str, int]] = []
    for p, name in enumerate(PART_NAMES):
        if pose.drawn[p]:
            out.extend((name, i) for i in range(0 if name == "torso" else 1, N_POINTS))
    return out


class FigureItem(QGraphicsItem):
    """Draws one pose. Its geometry (paths, handles, the sampled curves the hit tests use) is
    built in `set_pose`; colours and the selected handle are applied in `paint`, so restyling
    or selecting rebuilds nothing."""

    def __init__(self, *, color: QColor = INK, width: float = 3.0, handles: bool = True):
        super().__init__()
        self._color = QColor(color)
        self._width = width
        self._handles = handles
        self._depth_colours = True
        self._pose: Pose | None = None
        self._segments: list[tuple[QPainterPath, int, str | None]] = []  # (path, flag, side)
        self._curves: list[tuple[str, int, np.ndarray]] = []  # (part, segment, samples)
        self._points: list[tuple[QPointF, tuple[str, int]]] = []
        self._head = QRectF()
        self._eyes: list[QPointF] = []
        self._bounds = QRectF()
        self._selected: tuple[str, int] | None = None
        self._facing: tuple[float, bool] | None = None  # (yaw, guessed)
        self._nose: QPainterPath | None = None

    def set_facing(self, yaw: float | None, guessed: bool = True) -> None:
        """Show the way the figure faces as a nose on the head (None: no indicator)."""
        facing = None if yaw is None else (float(yaw), guessed)
        if facing != self._facing:
            self._facing = facing
            self._build_nose()
            self.update()

    def facing(self) -> tuple[float, bool] | None:
        return self._facing

    def show_facing_of(self, doc: ProjectDocument, frame: int) -> None:
        """Show the facing of `frame` (set at its key, or guessed), with a tooltip saying it."""
        key = doc.key(frame)
        shown = self._pose is not None and self._pose.drawn_count > 0
        guessed = key is None or key.facing is None
        self.set_facing(doc.evaluator.facing_at(frame) if shown else None, guessed)
        if self._facing is not None:
            how = "guessed; set it in Edit ▸ Facing" if guessed else "set"
            self.setToolTip(f"Facing: {facing_name(self._facing[0])} ({how})")

    def _build_nose(self) -> None:
        self._nose = None
        if self._pose is None or self._facing is None:
            return
        tri = nose_triangle(self._pose.head_center, self._pose.head_radius, self._facing[0])
        path = QPainterPath(scene_from_canvas(tri[0]))
        for xy in tri[1:]:
            path.lineTo(scene_from_canvas(xy))
        path.closeSubpath()
        self._nose = path

    def set_style(self, color: QColor, *, depth_colours: bool = True) -> None:
        if color != self._color or depth_colours != self._depth_colours:
            self._color = QColor(color)
            self._depth_colours = depth_colours
            self.update()

    def set_selected_point(self, selection: tuple[str, int] | None) -> None:
        if selection != self._selected:
            self._selected = selection
            self.update()

    def pose(self) -> Pose | None:
        return self._pose

    def curves(self) -> list[tuple[str, int, np.ndarray]]:
        """(part name, segment, (M, 2) canvas samples) of every drawn segment, as painted."""
        return self._curves

    def set_pose(self, pose: Pose | None) -> None:
        self.prepareGeometryChange()
        self._pose = pose
        self._segments, self._curves, self._points, self._eyes = [], [], [], []
        if pose is None:
            self._bounds = QRectF()
            self.update()
            return
        for p in np.flatnonzero(pose.drawn):
            curve = smooth_curve(pose.parts[p])
            for s, samples in enumerate(curve):
                path = QPainterPath(scene_from_canvas(samples[0]))
                for xy in samples[1:]:
                    path.lineTo(scene_from_canvas(xy))
                self._segments.append((path, int(pose.depth[p, s]), side_of(PART_NAMES[p])))
                self._curves.append((PART_NAMES[p], s, samples))
        if self._handles:
            for name, i in handle_points(pose):
                xy = pose.parts[PART_NAMES.index(name), i]
                self._points.append((scene_from_canvas(xy), (name, i)))
        r = pose.head_radius
        c = scene_from_canvas(pose.head_center)
        self._head = QRectF(c.x() - r, c.y() - r, 2 * r, 2 * r)
        self._eyes = [scene_from_canvas(e) for e in eye_positions(pose.head_center, r, pose.eyes)]
        self._build_nose()
        # room for the facing nose, which pokes out of the head in profile
        bounds = self._head.adjusted(-0.3 * r, 0.0, 0.3 * r, 0.0)
        for path, _, _ in self._segments:
            bounds = bounds.united(path.boundingRect())
        self._bounds = bounds.adjusted(-12, -12, 12, 12)
        self.update()

    def boundingRect(self) -> QRectF:  # noqa: N802 (Qt name)
        return self._bounds

    def paint(self, painter: QPainter, option, widget=None) -> None:
        if self._pose is None:
            return
        painter.setRenderHint(QPainter.RenderHint.Antialiasing)
        pen = QPen(self._color, self._width)
        pen.setCapStyle(Qt.PenCapStyle.RoundCap)
        pen.setJoinStyle(Qt.PenJoinStyle.RoundJoin)
        painter.setBrush(Qt.BrushStyle.NoBrush)
        painter.setPen(pen)
        painter.drawEllipse(self._head)
        colours = {DEPTH_TOWARD: TOWARD, DEPTH_AWAY: AWAY} if self._depth_colours else {}
        sides = self._side_colours()
        for path, flag, side in self._segments:
            pen.setColor(colours.get(flag, sides.get(side, self._color)))
            painter.setPen(pen)
            painter.drawPath(path)
        if self._nose is not None and self._facing is not None:
            yaw, guessed = self._facing
            nose = QColor(self._color)
            if guessed:
                nose.setAlpha(110)
            painter.setPen(QPen(nose, 1.5))
            painter.setBrush(Qt.BrushStyle.NoBrush if abs(yaw) > 90.0 else nose)
            painter.drawPath(self._nose)
        painter.setPen(Qt.PenStyle.NoPen)
        painter.setBrush(self._color)
        eye_r = max(2.0, 0.09 * self._pose.head_radius)
        for e in self._eyes:
            painter.drawEllipse(e, eye_r, eye_r)
        if self._points:
            # handles keep their size on screen whatever the zoom
            scale = painter.worldTransform().m11() or 1.0
            r = HANDLE_RADIUS / scale
            painter.setPen(QPen(self._color, 1.2 / scale))
            for point, handle in self._points:
                painter.setBrush(SELECTED if handle == self._selected else QColor(255, 255, 255))
                if is_root(handle):  # the root handle: bigger, in Pivot's orange
                    if handle != self._selected:
                        painter.setBrush(ROOT_COLOUR)
                    painter.drawEllipse(point, 1.5 * r, 1.5 * r)
                else:
                    painter.drawEllipse(point, r, r)

    def _side_colours(self) -> dict[str | None, QColor]:
        """Left and right limbs in two colours on the editable figure; faded between keys;
        the onion skins keep their own colour."""
        if not self._depth_colours:
            return {}
        left, right = QColor(LEFT_SIDE), QColor(RIGHT_SIDE)
        if self._color == INBETWEEN:
            left.setAlpha(120)
            right.setAlpha(120)
        return {"left": left, "right": right}


def hit_point(pose: Pose | None, xy: np.ndarray, radius: float) -> tuple[str, int] | None:
    """The draggable point (part, index) nearest `xy` within `radius` canvas units."""
    if pose is None:
        return None
    best, best_d = None, radius
    for name, i in handle_points(pose):
        d = float(np.linalg.norm(pose.parts[PART_INDEX[name], i] - xy))
        if d <= best_d:
            best, best_d = (name, i), d
    return best


def hit_head(pose: Pose | None, xy: np.ndarray, slack: float = 1.0) -> bool:
    return pose is not None and bool(
        np.linalg.norm(xy - pose.head_center) <= slack * pose.head_radius
    )


def starts_stroke_at(pose: Pose | None, target: tuple[str, int]) -> bool:
    """A press on the shoulder or pelvis draws a limb while one hanging there is missing:
    that is where arms and legs are drawn from."""
    name, index = target
    if name != "torso" or pose is None:
        return False
    return any(attach == index and not pose.has(limb) for limb, attach in ATTACH_POINT.items())


class SketchView(QGraphicsView, DocumentView):
    """The drawing area. `message` carries a sentence for the status bar."""

    message = Signal(str)
    #: emitted on every preview change while a point or the eyes are dragged
    previewChanged = Signal()
    #: the drag is over (released or cancelled): views showing the preview re-read the document
    previewEnded = Signal()
    #: the left button went down on the canvas: an edit of this frame may follow
    editStarted = Signal()

    def __init__(self, state: EditorState, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._state = state
        self._doc: ProjectDocument | None = None
        scene = QGraphicsScene(self)
        scene.setSceneRect(-3000, -3000, 6000, 6000)
        scene.setBackgroundBrush(QColor(252, 252, 250))
        self.setScene(scene)
        self.setRenderHint(QPainter.RenderHint.Antialiasing)
        # repaint only around the figure: a full 800x600 antialiased repaint per frame costs
        # several milliseconds during playback
        self.setViewportUpdateMode(QGraphicsView.ViewportUpdateMode.BoundingRectViewportUpdate)
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.AnchorUnderMouse)
        self.setResizeAnchor(QGraphicsView.ViewportAnchor.AnchorViewCenter)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setVerticalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.viewport().setMouseTracking(True)  # hover moves set the cursor
        self.setAccessibleName("Sketch")

        self._onion_prev = FigureItem(color=ONION_PREV, width=2.0, handles=False)
        self._onion_next = FigureItem(color=ONION_NEXT, width=2.0, handles=False)
        for item in (self._onion_prev, self._onion_next):
            item.set_style(item._color, depth_colours=False)
            item.setVisible(False)
            scene.addItem(item)
        self._figure = FigureItem()
        scene.addItem(self._figure)
        self._raw = QGraphicsPathItem()
        pen = QPen(RAW, 2.0)
        pen.setCapStyle(Qt.PenCapStyle.RoundCap)
        pen.setCosmetic(True)
        self._raw.setPen(pen)
        scene.addItem(self._raw)
        self._hint = scene.addSimpleText("")
        self._hint.setBrush(QColor(130, 130, 130))
        # the hint keeps its size on screen whatever the zoom
        self._hint.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)

        self._pose: Pose | None = None  # the pose shown (document's, or the drag preview)
        self._is_key = False
        self._mode: str | None = None  # "stroke", "point", "eyes", "pan", "click"
        self._stroke: list[np.ndarray] = []
        self._drag_target: tuple[str, int] | None = None
        self._drag: Drag | None = None  # the point or head drag under way
        self._press_pos = QPointF()
        self._press_frame = 0
        self._press_segment: tuple[str, int] | None = None
        self._pan_last = QPointF()
        self._shown_once = False
        self._onion_shown: tuple | None = None  # (previous key, next key) the onion shows
        self.paint_count = 0
        self._legend = side_legend(self)
        self._pacer = PreviewPacer(self.previewChanged.emit, self)
        self.previewEnded.connect(self._pacer.reset)
        self.reset_view()

        state.frameChanged.connect(self.refresh)
        state.onionChanged.connect(lambda _on: self.refresh())
        state.selectionChanged.connect(self._figure.set_selected_point)

    # -- document --------------------------------------------------------------------------
    def set_document(self, doc: ProjectDocument) -> None:
        if self._doc is not None:
            self.doc.changed.disconnect(self._on_changed)
        self._doc = doc
        self._onion_shown = None
        doc.changed.connect(self._on_changed)
        self.cancel_interaction()
        self.refresh()

    def _on_changed(self, change: Change) -> None:
        if not change.poses_changed:
            return  # the avatar or the file's state: the figure is as it was
        self._onion_shown = None  # the neighbouring keys may have changed
        if self._mode in DRAG_MODES:
            # the document moved under a drag (an undo from the menu): drop the preview
            self.cancel_interaction()
        self.refresh()

    @property
    def pose(self) -> Pose | None:
        """The pose on screen: the document's at the playhead, or the drag preview."""
        return self._pose

    @property
    def dragging(self) -> bool:
        """A point or the eyes are being dragged (the pose shown is a preview)."""
        return self._mode in DRAG_MODES

    @property
    def is_key(self) -> bool:
        return self._is_key

    def refresh(self, *_args: object) -> None:
        if self._doc is None or self._mode in DRAG_MODES:
            return
        frame = self._state.frame
        self._is_key = bool(self.doc.is_key(frame))
        self._pose = self.doc.pose_at(frame)
        self._figure.show_facing_of(self.doc, frame)
        # grey means "between keys": with no key at all there is nothing in between
        inbetween = not self._is_key and bool(self.doc.key_frames())
        self._figure.set_style(INBETWEEN if inbetween else INK)
        self._figure.set_pose(self._pose)
        self._update_hint()
        self._update_onion(frame)

    def _update_hint(self) -> None:
        text = next_step_hint(
            self._pose, len(self.doc.key_frames()) if self._doc is not None else 0
        )
        self._hint.setText(text)
        self._hint.setVisible(bool(text))
        self._place_hint()

    def _place_hint(self) -> None:
        """Centre the hint 34 pixels above the head. It ignores the zoom, so its width is in
        pixels, turned into scene units at the zoom shown (again on every zoom)."""
        if not self._hint.isVisible() or self._pose is None:
            return
        centre, r = self._pose.head_center, self._pose.head_radius
        top = scene_from_canvas((centre[0], centre[1] + r))
        pixels = self._pixels()
        width = self._hint.boundingRect().width()
        self._hint.setPos(top.x() - width / 2 * pixels, top.y() - 34 * pixels)

    def _update_onion(self, frame: int) -> None:
        """Show the keys either side faintly; playback crosses many frames between two keys,
        so the figures are rebuilt only when the neighbours (or the document) change."""
        shown = neighbour_keys(self.doc.key_frames(), frame) if self._state.onion else (None, None)
        if shown == self._onion_shown:
            return
        self._onion_shown = shown
        for item, key in zip((self._onion_prev, self._onion_next), shown, strict=True):
            item.setVisible(key is not None)
            if key is not None:
                item.set_pose(self.doc.key(key))

    # -- view ------------------------------------------------------------------------------
    def reset_view(self) -> None:
        self.resetTransform()
        self.centerOn(scene_from_canvas((0.0, 20.0)))
        self._place_hint()

    def paintEvent(self, event) -> None:  # noqa: N802
        self.paint_count += 1
        super().paintEvent(event)

    def resizeEvent(self, event) -> None:  # noqa: N802
        super().resizeEvent(event)
        self._legend.move(6, self.viewport().height() - self._legend.height() - 6)

    def showEvent(self, event) -> None:  # noqa: N802
        super().showEvent(event)
        if not self._shown_once:
            self._shown_once = True
            self.reset_view()  # now that the viewport has its real size

    def zoom_by(self, factor: float) -> None:
        current = self.transform().m11()
        factor = min(max(current * factor, 0.1), 20.0) / current
        self.scale(factor, factor)
        self._place_hint()

    def wheelEvent(self, event) -> None:  # noqa: N802
        self.zoom_by(1.0015 ** event.angleDelta().y())
        event.accept()

    def _canvas(self, pos: QPointF) -> np.ndarray:
        """Canvas point under a viewport position, keeping sub-pixel (tablet) precision."""
        inverse, _ok = self.viewportTransform().inverted()
        return canvas_from_scene(inverse.map(QPointF(pos)))

    def _pixels(self) -> float:
        """Canvas units per screen pixel."""
        return 1.0 / max(self.transform().m11(), 1e-6)

    # -- hit tests -------------------------------------------------------------------------
    def _hit_segment(self, xy: np.ndarray) -> tuple[str, int] | None:
        """The segment drawn nearest `xy`, tested against the curve the figure painted
        (the pose shown is always the figure's)."""
        best, best_d = None, HIT_RADIUS * self._pixels()
        for name, s, samples in self._figure.curves():
            d = distance_to_polyline(xy, samples)
            if d <= best_d:
                best, best_d = (name, s), d
        return best

    # -- mouse -----------------------------------------------------------------------------
    def mousePressEvent(self, event) -> None:  # noqa: N802
        if self._doc is None:
            return
        if event.button() == Qt.MouseButton.MiddleButton:
            self._mode, self._pan_last = "pan", event.position()
            event.accept()
            return
        if event.button() == Qt.MouseButton.RightButton:
            event.accept()  # the context menu comes from contextMenuEvent
            return
        if event.button() != Qt.MouseButton.LeftButton or self._mode is not None:
            return
        self.editStarted.emit()  # playback stops first: the edit is for the frame under it
        xy = self._canvas(event.position())
        self._press_pos = event.position()
        # the gesture edits the frame it started on, even if the playhead moves meanwhile
        self._press_frame = self._state.frame
        target = hit_point(self._pose, xy, HIT_RADIUS * self._pixels())
        pose = self.doc.pose_at(self._press_frame)
        if target is not None and not starts_stroke_at(self._pose, target):
            self._mode, self._drag_target = "point", target
            self._drag = point_drag(pose, target, xy, event.modifiers(), self._pixels())
            self._state.set_selection(target)
        elif target is None and on_head_rim(self._pose, xy, self._pixels()):
            self._mode = "head"
            self._drag = head_drag(pose, xy, event.modifiers())
        elif target is None and hit_head(self._pose, xy):
            self._mode = "eyes"
            self._stroke = [xy]  # kept in case the drag leaves the head: then it is the torso
        else:
            self._press_segment = self._hit_segment(xy) if target is None else None
            self._mode = "click"
            self._stroke = [xy]
        event.accept()

    def mouseMoveEvent(self, event) -> None:  # noqa: N802
        if self._mode == "pan":
            delta = event.position() - self._pan_last
            self._pan_last = event.position()
            bar_h, bar_v = self.horizontalScrollBar(), self.verticalScrollBar()
            bar_h.setValue(bar_h.value() - int(delta.x()))
            bar_v.setValue(bar_v.value() - int(delta.y()))
            return
        if self._mode is None:
            self._update_cursor(event.position())
            return
        xy = self._canvas(event.position())
        if self._mode == "click":
            moved = (event.position() - self._press_pos).manhattanLength()
            if moved <= CLICK_SLOP:
                return
            if self._pose is not None and self._pose.is_complete:
                self._mode = None
                self.message.emit(
                    "All five parts are drawn: drag a point to change the pose, or erase a part "
                    "(right-click it) to draw it again."
                )
                return
            self._mode = "stroke"
        if self._mode == "stroke":
            self._stroke.append(xy)
            path = QPainterPath(scene_from_canvas(self._stroke[0]))
            for p in self._stroke[1:]:
                path.lineTo(scene_from_canvas(p))
            self._raw.setPath(path)
        elif self._mode in ("point", "head") and self._drag is not None:
            self._show_preview(self._drag.pose_at(xy))
        elif self._mode == "eyes":
            pose = self.doc.pose_at(self._press_frame)
            self._stroke.append(xy)
            if not pose.has("torso") and not hit_head(self._pose, xy, slack=1.1):
                # a drag that starts in the head and leaves it draws the torso (the engine
                # clips it where it enters the head circle), it does not turn the head
                self.refresh()
                self.previewEnded.emit()
                self._mode = "stroke"
                self.mouseMoveEvent(event)
                return
            centre = (eye_positions(pose.head_center, pose.head_radius, pose.eyes)).mean(axis=0)
            start = self._canvas(self._press_pos)
            eyes = eyes_from_drag(pose.head_center, pose.head_radius, centre + (xy - start))
            self._show_preview(pose.with_eyes(eyes))

    def _update_cursor(self, pos: QPointF) -> None:
        """Say what a press here would do: move a point, turn the head, flip a depth, draw."""
        if self._doc is None or self._pose is None:
            return
        xy = self._canvas(pos)
        target = hit_point(self._pose, xy, HIT_RADIUS * self._pixels())
        if target is not None and not starts_stroke_at(self._pose, target):
            shape = Qt.CursorShape.SizeAllCursor
        elif target is None and on_head_rim(self._pose, xy, self._pixels()):
            shape = Qt.CursorShape.SizeAllCursor
        elif target is None and hit_head(self._pose, xy):
            shape = Qt.CursorShape.OpenHandCursor
        elif target is None and self._hit_segment(xy) is not None:
            shape = Qt.CursorShape.PointingHandCursor
        elif self._pose.is_complete:
            shape = Qt.CursorShape.ArrowCursor
        else:
            shape = Qt.CursorShape.CrossCursor
        if self.viewport().cursor().shape() != shape:
            self.viewport().setCursor(shape)

    def _show_preview(self, pose: Pose) -> None:
        self._pose = pose
        self._figure.set_style(INK)
        self._figure.set_pose(pose)
        self._pacer.moved()  # previewChanged, paced so that the sketch keeps up

    def mouseReleaseEvent(self, event) -> None:  # noqa: N802
        # only the button that started the gesture ends it
        wanted = Qt.MouseButton.MiddleButton if self._mode == "pan" else Qt.MouseButton.LeftButton
        if self._mode is not None and event.button() != wanted:
            return
        mode, self._mode = self._mode, None
        frame = self._press_frame
        pose = self._pose
        if pose is None:  # no document shown yet
            event.accept()
            return
        if mode == "stroke":
            points = np.array(self._stroke)
            self._stroke = []
            self._raw.setPath(QPainterPath())
            self._commit_stroke(frame, points)
        elif mode == "click":
            self._stroke = []
            if self._press_segment is not None:
                name, segment = self._press_segment
                flag = int(pose.depth[PART_NAMES.index(name), segment])
                self.set_depth(name, segment, NEXT_DEPTH[flag])
            else:
                self.message.emit("A click does not draw: press and drag to draw a part.")
        elif mode in ("point", "head") and self._drag is not None:
            drag, self._drag = self._drag, None
            if pose != drag.start:  # one command for the whole drag
                self._report(self.doc.set_pose(frame, pose, drag.kind, drag.part))
            self.refresh()
            self.previewEnded.emit()
        elif mode == "eyes":
            eyes = pose.eyes
            if not np.allclose(eyes, self.doc.pose_at(frame).eyes):
                self._report(self.doc.set_eyes(frame, tuple(float(v) for v in eyes)))
            self.refresh()
            self.previewEnded.emit()
        event.accept()

    def _commit_stroke(self, frame: int, points: np.ndarray) -> None:
        # the engine's reason is a sentence for the status bar, accepted or not
        self._report(self.doc.add_stroke(frame, points))
        self.refresh()

    def cancel_interaction(self) -> None:
        """Drop whatever the mouse is doing, leaving no trace in the document."""
        was_dragging = self._mode in DRAG_MODES
        self._mode = None
        self._drag = None
        self._stroke = []
        self._raw.setPath(QPainterPath())
        self.refresh()
        if was_dragging:
            self.previewEnded.emit()

    def keyPressEvent(self, event) -> None:  # noqa: N802
        if event.key() == Qt.Key.Key_Escape and self._mode is not None:
            self.cancel_interaction()
            self.message.emit("Cancelled.")
            event.accept()
            return
        super().keyPressEvent(event)

    # -- edits from menus ------------------------------------------------------------------
    def _report(self, result, done: str = "") -> None:
        """Put a document edit's answer in the status bar (`messages.edit_message`)."""
        text = edit_message(result, done)
        if text:
            self.message.emit(text)

    def set_depth(self, name: str, segment: int, flag: int) -> None:
        self._report(
            self.doc.set_depth(self._state.frame, name, segment, flag),
            f"{label_capitalised(name)}, segment {segment + 1}: depth {DEPTH_NAMES[flag].lower()}.",
        )

    def erase_part(self, name: str) -> None:
        self._report(
            self.doc.erase_part(self._state.frame, name),
            f"Erased the {label(name)}: draw it again.",
        )

    def clear_pose(self) -> None:
        self._report(self.doc.clear_pose(self._state.frame), "Cleared the pose.")

    def contextMenuEvent(self, event) -> None:  # noqa: N802
        if self._doc is None or self._pose is None:
            return
        segment = self._hit_segment(self._canvas(QPointF(event.pos())))
        pose_menu(self, self._pose, segment).exec(event.globalPos())


def pose_menu(view: SketchView, pose: Pose, segment: tuple[str, int] | None) -> QMenu:
    """The sketch's context menu: the depth and erasing of the segment under the mouse,
    and clearing the pose."""
    menu = QMenu(view)
    if segment is not None:
        name, s = segment
        depth_menu = menu.addMenu(f"Depth of {label(name)}, segment {s + 1}")
        group = QActionGroup(depth_menu)
        current = int(pose.depth[PART_INDEX[name], s])
        for flag in (DEPTH_AUTO, DEPTH_TOWARD, DEPTH_AWAY):
            action = QAction(DEPTH_NAMES[flag], depth_menu, checkable=True)
            action.setChecked(flag == current)
            action.triggered.connect(functools.partial(view.set_depth, name, s, flag))
            group.addAction(action)
            depth_menu.addAction(action)
        menu.addAction(f"Erase {label(name)}", functools.partial(view.erase_part, name))
        menu.addSeparator()
    clear = menu.addAction("Clear Pose", view.clear_pose)
    clear.setEnabled(bool(pose.drawn.any()))
    return menu
