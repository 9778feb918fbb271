"""The sketch builds a figure's curves once per pose: not again to restyle it, to select a
handle, or to hit-test a hover, and what it shows and finds stays the same."""

from __future__ import annotations

import pytest
from PySide6.QtCore import QPointF

from stickanimator.ui import sketch as sketch_module

from .conftest import FIGURE, draw_figure, view_pos

pytestmark = pytest.mark.gui


@pytest.fixture
def curves_built(monkeypatch):
    calls = []
    original = sketch_module.smooth_curve
    monkeypatch.setattr(
        sketch_module, "smooth_curve", lambda points: (calls.append(1), original(points))[1]
    )
    return calls


def test_a_refresh_samples_each_part_once(qtbot, window, curves_built):
    draw_figure(qtbot, window, FIGURE)
    window.doc.paste_keys({40: window.doc.key(0)})
    curves_built.clear()
    window.state.set_frame(20)  # an in-between: grey, where the key was black
    assert len(curves_built) == 5


def test_selecting_a_handle_rebuilds_nothing_and_colours_it(qtbot, window, curves_built):
    draw_figure(qtbot, window, FIGURE)
    view = window.sketch
    hand = window.doc.key(0).part("left_arm")[4]
    pixel = view_pos(view, hand)
    before = view.viewport().grab().toImage().pixelColor(pixel)
    curves_built.clear()
    window.state.set_selection(("left_arm", 4))
    qtbot.wait(20)
    assert curves_built == []
    after = view.viewport().grab().toImage().pixelColor(pixel)
    assert (before.red(), before.green(), before.blue()) == (255, 255, 255)
    wanted = sketch_module.SELECTED
    assert abs(after.red() - wanted.red()) + abs(after.green() - wanted.green()) < 8
    assert abs(after.blue() - wanted.blue()) < 4


def test_hovering_hit_tests_the_painted_curves(qtbot, window, curves_built):
    draw_figure(qtbot, window, FIGURE)
    view = window.sketch
    pose = window.doc.key(0)
    on_leg = pose.part("left_leg")[1:3].mean(axis=0)  # between two handles, on the curve
    curves_built.clear()
    for dx in range(-30, 31, 3):
        view._update_cursor(QPointF(view_pos(view, on_leg)) + QPointF(dx, 0))
    assert curves_built == []
    view._update_cursor(QPointF(view_pos(view, on_leg)))
    assert view.viewport().cursor().shape() == sketch_module.Qt.CursorShape.PointingHandCursor
    assert view._hit_segment(on_leg) == ("left_leg", 1)
