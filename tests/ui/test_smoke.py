"""First checks: the window opens on an empty pose and a full figure can be drawn."""

from __future__ import annotations

import pytest

from .conftest import draw_figure

pytestmark = pytest.mark.gui


def test_draw_figure(qtbot, window):
    assert window.sketch.pose is not None
    assert window.sketch.pose.drawn_count == 0
    draw_figure(qtbot, window)
    pose = window.doc.key(0)
    assert pose.drawn_count == 5, window.statusBar().currentMessage()
