"""The Curves panel edits: a key's mark dragged with the mouse changes that channel of the
selected point on that key, the curve follows during the drag, one undo step on release."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt

from stickanimator.io.stickfile import dumps_project

from .conftest import FIGURE, draw_figure

pytestmark = pytest.mark.gui


def plot_pixel(curves, frame: float, value: float) -> QPoint:
    scene = curves.plot.plotItem.vb.mapViewToScene(QPointF(frame, value))
    return curves.plot.mapFromScene(scene)


def value_at(curves, pixel: QPoint) -> float:
    return curves.plot.plotItem.vb.mapSceneToView(curves.plot.mapToScene(pixel)).y()


def press_and_drag(qtbot, viewport, start: QPoint, end: QPoint) -> None:
    """Press at `start` and move to `end` in eight steps, not yet released."""
    qtbot.mousePress(viewport, Qt.MouseButton.LeftButton, pos=start)
    for t in np.linspace(0, 1, 9)[1:]:
        qtbot.wait(15)  # pyqtgraph drops moves closer than 1/mouseRateLimit (10 ms) apart
        qtbot.mouseMove(
            viewport, pos=QPoint(start.x(), round(start.y() + (end.y() - start.y()) * t))
        )


def test_dragging_a_key_in_the_curves_panel_edits_it_with_a_live_preview(qtbot, window):
    doc, curves = _left_hand_keyed_at(qtbot, window, 40)
    curves.plot.plotItem.vb.disableAutoRange()
    curves.plot.setYRange(-50, 200, padding=0)
    qtbot.wait(30)
    before = dumps_project(doc.project)
    count = doc.undo_stack.count()
    start = plot_pixel(curves, 40, 100.0)
    end = QPoint(start.x(), start.y() - 40)  # up: a larger y
    viewport = curves.plot.viewport()
    press_and_drag(qtbot, viewport, start, end)
    target = value_at(curves, end)
    assert target > 110
    # live: the curve shows the new value, the document is not edited yet
    _, shown = curves.curve_y.getData()
    assert shown[40] == pytest.approx(target, abs=0.5)
    assert doc.key(40).part("left_arm")[4][1] == pytest.approx(100.0)
    assert doc.undo_stack.count() == count
    qtbot.mouseRelease(viewport, Qt.MouseButton.LeftButton, pos=end)
    assert doc.undo_stack.count() == count + 1
    assert doc.undo_stack.text(count) == "Move Left Arm Point"
    assert doc.key(40).part("left_arm")[4] == pytest.approx((60.0, target), abs=0.5)
    assert doc.key(0).part("left_arm")[4][1] != pytest.approx(target, abs=0.5)
    after = dumps_project(doc.project)
    doc.undo_stack.undo()
    assert dumps_project(doc.project) == before
    doc.undo_stack.redo()
    assert dumps_project(doc.project) == after


def _left_hand_keyed_at(qtbot, window, frame: int):
    """The figure drawn, a second key at `frame` with the left hand moved, the hand selected
    and the Curves panel showing its two keys: (document, panel)."""
    draw_figure(qtbot, window, FIGURE)
    doc = window.doc
    doc.paste_keys({frame: doc.key(0).with_point("left_arm", 4, (60.0, 100.0))})
    window.state.set_selection(("left_arm", 4))
    window.curves_dock.show()
    window.curves_dock.raise_()
    curves = window.curves
    qtbot.waitUntil(lambda: len(curves.keys_y.getData()[0]) == 2, timeout=3000)
    qtbot.wait(30)
    return doc, curves


def test_a_dragged_key_stays_under_the_mouse_past_the_curves_top(qtbot, window):
    """The y axis fits the curves, and it refitted during a drag: a key dragged above the
    highest value grew the axis, so the same mouse position meant a larger value and the key
    ran away from the mouse (dragged 60 pixels up, it landed far above where it was let
    go). The axis now holds still while a key is dragged and fits again on release."""
    doc, curves = _left_hand_keyed_at(qtbot, window, 40)
    top = float(np.nanmax(curves.curve_y.getData()[1]))
    start = plot_pixel(curves, 40, 100.0)
    end = QPoint(start.x(), max(start.y() - 60, 2))
    wanted = value_at(curves, end)  # the value under the mouse where it is let go
    assert wanted > top  # above the curves' highest point: the axis would grow
    viewport = curves.plot.viewport()
    press_and_drag(qtbot, viewport, start, end)
    assert value_at(curves, end) == pytest.approx(wanted, abs=0.5)  # the axis held still
    qtbot.mouseRelease(viewport, Qt.MouseButton.LeftButton, pos=end)
    assert doc.key(40).part("left_arm")[4][1] == pytest.approx(wanted, abs=1.0)
    qtbot.waitUntil(lambda: curves.plot.plotItem.vb.state["autoRange"][1] is not False)


def test_a_key_under_the_legend_is_dragged_not_the_legend(qtbot, window):
    """The x/y legend sits in the plot's top-left corner and claimed every drag that began
    over it: the first drag on a key there (an early key, high up) moved the legend and
    left the key where it was."""
    doc, curves = _left_hand_keyed_at(qtbot, window, 14)
    legend = curves.plot.plotItem.legend
    x_value = doc.key(14).part("left_arm")[4][0]
    start = plot_pixel(curves, 14, x_value)
    assert legend.sceneBoundingRect().contains(curves.plot.mapToScene(start))
    legend_at = legend.pos()
    viewport = curves.plot.viewport()
    qtbot.mouseMove(viewport, pos=start)  # the hover before the press
    qtbot.wait(20)
    end = QPoint(start.x(), start.y() + 24)
    press_and_drag(qtbot, viewport, start, end)
    wanted = value_at(curves, end)
    qtbot.mouseRelease(viewport, Qt.MouseButton.LeftButton, pos=end)
    assert legend.pos() == legend_at
    assert doc.key(14).part("left_arm")[4][0] == pytest.approx(wanted, abs=1.0)
    assert wanted < x_value - 10
