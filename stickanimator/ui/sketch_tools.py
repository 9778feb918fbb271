"""The sketch's rig-like drags and marks: what a press on the figure drags (the root handle,
a point by FK, stretch or IK, the head by its rim), the facing indicator on the head, and the
legend of the two side colours.

A drag is computed from the pose at the press and the mouse's offset since, so it previews
live without drifting, and the view sends the last preview as ONE document command on release
(`ProjectDocument.set_pose`). The poses come from `core.kinematics`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QObject, Qt, QTimer
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QLabel, QWidget

from ..core import kinematics
from ..core.anatomy import N_POINTS, PAIRS, PART_INDEX
from ..core.facing import COMMON_FACINGS, wrap_degrees
from ..core.pose import Pose

#: left limbs and right limbs in the sketch (red to port, green to starboard)
LEFT_SIDE = QColor(200, 45, 45)
RIGHT_SIDE = QColor(35, 140, 65)
ROOT_COLOUR = QColor(240, 150, 20)  # Pivot's root dot
#: the root handle (Ctrl+drag) turns the figure this many degrees per screen pixel sideways
ROTATE_DEGREES_PER_PIXEL = 0.5
#: a press this many screen pixels either side of the head's outline drags the head
RIM_PIXELS = 6.0
#: the shortest the rim band is inside the head, as a fraction of the radius
RIM_INSIDE = 0.2

_PELVIS = N_POINTS - 1
_END = N_POINTS - 1


def side_of(part: str) -> str | None:
    """Whether `part` is a left or a right limb (None: the torso), from the anatomy's pairs
    (left first)."""
    for left, right in PAIRS.values():
        if part == left:
            return "left"
        if part == right:
            return "right"
    return None


def is_root(target: tuple[str, int]) -> bool:
    """The root handle is the pelvis (torso point 4)."""
    return target == ("torso", _PELVIS)


@dataclass(frozen=True)
class Drag:
    """One drag of the figure: `kind` names the undo text (commands.KEY_EDIT_TEXT) and `part`
    fills it; `start` is the pose at the press, `press` the canvas point pressed, `anchor`
    the dragged thing's canvas position then, `pixels` canvas units per screen pixel."""

    kind: str
    part: str
    index: int
    start: Pose
    press: np.ndarray
    anchor: np.ndarray
    pixels: float

    def pose_at(self, xy: np.ndarray) -> Pose:
        """The pose with the mouse at canvas `xy`."""
        delta = np.asarray(xy, dtype=float) - self.press
        target = self.anchor + delta
        pose = self.start
        if self.kind == "move_figure":
            return kinematics.translated(pose, delta)
        if self.kind == "rotate_figure":
            angle = -np.radians(ROTATE_DEGREES_PER_PIXEL * delta[0] / self.pixels)
            return kinematics.transformed(pose, angle=float(angle))
        if self.kind == "move_head":
            return _head_moved(pose, target, free=self.index == 1)
        if self.kind == "reach_part":
            return kinematics.reached(pose, self.part, target)
        if self.kind == "stretch_part":
            return kinematics.stretched(pose, self.part, self.index, target)
        return kinematics.rotated(pose, self.part, self.index, target)


def point_drag(
    pose: Pose,
    target: tuple[str, int],
    press: np.ndarray,
    modifiers: Qt.KeyboardModifier,
    pixels: float,
) -> Drag:
    """What a press on a point drags: FK by default; Shift stretches (changes lengths); Ctrl
    on a limb's end reaches with two-bone IK. The pelvis is the root handle: it moves the
    whole figure, and with Ctrl turns it about the pelvis."""
    part, index = target
    shift = bool(modifiers & Qt.KeyboardModifier.ShiftModifier)
    ctrl = bool(modifiers & Qt.KeyboardModifier.ControlModifier)
    if shift:
        kind = "stretch_part"
    elif is_root(target):
        kind = "rotate_figure" if ctrl else "move_figure"
    elif ctrl and part != "torso" and index == _END:
        kind = "reach_part"
    else:
        kind = "rotate_part"
    anchor = pose.parts[PART_INDEX[part], index].copy()
    return Drag(kind, part, index, pose, np.asarray(press, float), anchor, pixels)


def head_drag(pose: Pose, press: np.ndarray, modifiers: Qt.KeyboardModifier) -> Drag:
    """The head dragged by its rim: it turns about the neck, keeping its distance (Shift:
    moves freely)."""
    free = int(bool(modifiers & Qt.KeyboardModifier.ShiftModifier))
    return Drag("move_head", "", free, pose, np.asarray(press, float), pose.head_center.copy(), 1.0)


def _head_moved(pose: Pose, target: np.ndarray, free: bool) -> Pose:
    if free or not pose.has("torso"):
        return pose.replace(head_center=target)
    neck = pose.part("torso")[0]
    reach = float(np.linalg.norm(pose.head_center - neck))
    direction = target - neck
    n = float(np.linalg.norm(direction))
    if n < 1e-9 or reach < 1e-9:
        return pose
    return pose.replace(head_center=neck + reach * direction / n)


def on_head_rim(pose: Pose | None, xy: np.ndarray, pixels: float) -> bool:
    """A press on the head's outline (a band of RIM_PIXELS either side, at least RIM_INSIDE of
    the radius inside) once the torso is drawn: inside the band the press turns the eyes."""
    if pose is None or not pose.has("torso"):
        return False
    d = float(np.linalg.norm(np.asarray(xy) - pose.head_center))
    r = pose.head_radius
    inside = max(RIM_PIXELS * pixels, RIM_INSIDE * r)
    return r - inside <= d <= r + RIM_PIXELS * pixels


class PreviewPacer(QObject):
    """Paces a drag's avatar preview so the sketch keeps up: the preview runs on the same
    thread between mouse moves, and on a long project one preview can take longer than a
    frame (an FK drag that changes a limb's true length re-lifts that limb over every frame).
    When a mouse move arrives more than a frame after the one before (the loop was busy), this
    move only repaints the sketch and the preview waits for the next move, or for a frame's
    time if none comes; it never skips two moves in a row, so the avatar still follows."""

    FRAME_S = 1.0 / 30.0

    def __init__(self, emit: Callable[[], None], parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._emit = emit
        self._timer = QTimer(self, singleShot=True, interval=round(1000 * self.FRAME_S))
        self._timer.timeout.connect(self._catch_up)
        self._last: float | None = None
        self._skipped = False

    def _catch_up(self) -> None:
        self._skipped = False
        self._emit()

    def reset(self) -> None:
        """The drag is over: nothing pending."""
        self._timer.stop()
        self._last, self._skipped = None, False

    def moved(self) -> None:
        """The dragged pose changed: emit now, or at the next move when the loop is busy."""
        now = time.perf_counter()
        busy = self._last is not None and now - self._last > self.FRAME_S
        self._last = now
        if busy and not self._skipped:
            self._skipped = True
            self._timer.start()  # the avatar catches up if no move follows
            return
        self._skipped = False
        self._timer.stop()
        self._emit()


# -- the facing indicator -------------------------------------------------------------------------
def facing_name(yaw: float) -> str:
    """The common facing nearest `yaw`, capitalised ("Profile right")."""
    names = list(COMMON_FACINGS)
    values = np.array(list(COMMON_FACINGS.values()))
    nearest = int(np.argmin(np.abs(wrap_degrees(values - yaw))))
    return names[nearest].capitalize()


def nose_triangle(center: np.ndarray, radius: float, yaw: float) -> np.ndarray:
    """(3, 2) canvas points of a small nose on the head pointing the way the figure faces:
    at the head's middle seen from the front, at its rim in profile, tucked behind the rim
    (drawn hollow by the caller) when the back is turned."""
    s = float(np.sin(np.radians(yaw)))
    base_x = center[0] + 0.75 * radius * s
    y = center[1] - 0.25 * radius
    length = 0.15 * radius + 0.3 * radius * abs(s)
    tip_x = base_x + (length if s >= 0 else -length) * (abs(s) if abs(s) > 0.2 else 0.0)
    half = 0.14 * radius
    if abs(s) <= 0.2:  # facing the viewer or away: a nose pointing down
        return np.array([[base_x - half, y + half], [base_x + half, y + half], [base_x, y - half]])
    return np.array([[base_x, y + half], [base_x, y - half], [tip_x, y - 0.2 * half]])


def side_legend(parent: QWidget) -> QLabel:
    """A small legend of the two side colours and the facing mark, for the sketch's corner."""

    def swatch(colour: QColor) -> str:
        return f'<span style="color:{colour.name()}">&#9632;</span>'

    label = QLabel(
        f"{swatch(LEFT_SIDE)} left &nbsp;{swatch(RIGHT_SIDE)} right &nbsp;"
        f'<span style="color:{ROOT_COLOUR.name()}">&#9679;</span> root',
        parent,
    )
    label.setToolTip(
        "Left limbs are red, right limbs green (the figure's own left and right). The nose "
        "on the head points the way the figure faces (hollow: its back is turned; faint: "
        "guessed). The orange dot at the pelvis moves the figure (Ctrl: turns it). Drag a "
        "point to turn its segment; Shift stretches; Ctrl on a hand or foot reaches (IK)."
    )
    label.setStyleSheet("QLabel { background: rgba(255,255,255,200); padding: 2px 4px; }")
    label.setAttribute(Qt.WidgetAttribute.WA_TransparentForMouseEvents, False)
    label.adjustSize()
    return label
