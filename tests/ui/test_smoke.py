"""First checks: the window opens on an empty pose and a full figure can be drawn."""

from __future__ import annotations

import numpy as np
import pytest

from .conftest import draw_figure

pytestmark = pytest.mark.gui


def test_draw_figure(qtbot, window):
    assert window.sketch.pose is not None
    assert window.sketch.pose.drawn_count == 0
    draw_figure(qtbot, window)
    pose = window.doc.key(0)
    assert pose.drawn_count == 5, window.statusBar().currentMessage()


def test_a_torso_drawn_from_inside_the_head_is_a_torso(qtbot, window):
    """Many people start the body inside the head; the drag leaves the head, so it draws
    the torso (clipped at the head circle) instead of turning the head."""
    from .conftest import RIGHT_ARM, draw

    doc = window.doc
    draw(qtbot, window.sketch, [(0, 118), (0, 100), (1, 60), (0, 0)])
    key = doc.key(0)
    assert key is not None and key.has("torso") and key.drawn_count == 1
    assert np.allclose(key.eyes, 0.0)  # the head was not turned
    neck = key.part("torso")[0]
    assert np.linalg.norm(neck - key.head_center) == pytest.approx(key.head_radius, abs=1e-6)
    assert doc.undo_stack.count() == 1
    draw(qtbot, window.sketch, RIGHT_ARM)
    assert doc.key(0).has("right_arm")


def test_a_drag_inside_the_head_turns_it(qtbot, window):
    from .conftest import draw

    doc = window.doc
    draw(qtbot, window.sketch, [(0, 120), (8, 126), (12, 128)])
    key = doc.key(0)
    assert key is not None and key.eyes[0] > 0.2 and key.eyes[1] > 0.1
    assert not key.has("torso")
