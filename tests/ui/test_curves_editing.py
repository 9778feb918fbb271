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


def test_dragging_a_key_in_the_curves_panel_edits_it_with_a_live_preview(qtbot, window):
    draw_figure(qtbot, window, FIGURE)
    doc = window.doc
    doc.paste_keys({40: doc.key(0).with_point("left_arm", 4, (60.0, 100.0))})
    window.state.set_selection(("left_arm", 4))
    window.curves_dock.show()
    window.curves_dock.raise_()
    curves = window.curves
    qtbot.waitUntil(lambda: len(curves.keys_y.getData()[0]) == 2, timeout=3000)
    curves.plot.plotItem.vb.disableAutoRange()
    curves.plot.setYRange(-50, 200, padding=0)
    qtbot.wait(30)
    before = dumps_project(doc.project)
    count = doc.undo_stack.count()
    start = plot_pixel(curves, 40, 100.0)
    end = QPoint(start.x(), start.y() - 40)  # up: a larger y
    viewport = curves.plot.viewport()
    qtbot.mousePress(viewport, Qt.MouseButton.LeftButton, pos=start)
    for t in np.linspace(0, 1, 9)[1:]:
        qtbot.wait(15)  # pyqtgraph drops moves closer than 1/mouseRateLimit (10 ms) apart
        qtbot.mouseMove(
            viewport, pos=QPoint(start.x(), round(start.y() + (end.y() - start.y()) * t))
        )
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
