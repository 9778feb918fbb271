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


def test_a_part_is_shown_as_a_smooth_curve_through_its_five_points():
    from stickanimator.ui.geometry import smooth_curve

    pts = np.array([[0, 0], [10, 20], [30, 25], [45, 10], [60, 0]], float)
    segments = smooth_curve(pts, samples=50)
    assert segments.shape == (4, 51, 2)
    # each segment runs from one point to the next, and the pieces join up
    assert np.allclose(segments[:, 0], pts[:-1]) and np.allclose(segments[:, -1], pts[1:])
    # smooth: no kink at the inner points (tangent directions agree across a join)
    for i in range(3):
        before = segments[i, -1] - segments[i, -2]
        after = segments[i + 1, 1] - segments[i + 1, 0]
        cos = before @ after / np.linalg.norm(before) / np.linalg.norm(after)
        assert cos > 0.99
