"""What one playback frame costs the views: between two keys nothing needs sorting,
re-enabling or rebuilding, and what they show still follows the playhead."""

from __future__ import annotations

import pytest

from stickanimator.document import document as document_module
from stickanimator.ui import main_window as main_window_module
from stickanimator.ui import sketch as sketch_module
from stickanimator.ui import timeline as timeline_module

from .conftest import FIGURE, draw_figure

pytestmark = pytest.mark.gui


def test_frames_between_two_keys_sort_nothing_and_touch_no_action(qtbot, window, monkeypatch):
    draw_figure(qtbot, window, FIGURE)
    doc = window.doc
    doc.paste_keys({60: doc.key(0).with_point("left_arm", 4, (90.0, 40.0))})
    window.named_actions["onion"].trigger()
    window.player.play()  # the frames below come from the test, the clock is paused at once
    window.player.pause()
    window.state.set_frame(5)
    sorts, enables, onion = [], [], []
    for module in (document_module, main_window_module, sketch_module, timeline_module):
        monkeypatch.setattr(
            module, "sorted", lambda v, **k: (sorts.append(1), sorted(v, **k))[1], raising=False
        )
    for name, action in window.named_actions.items():
        monkeypatch.setattr(
            action,
            "setEnabled",
            lambda on, n=name, a=action: (enables.append(n), type(a).setEnabled(a, on)),
        )
    for item in (window.sketch._onion_prev, window.sketch._onion_next):
        monkeypatch.setattr(
            item, "set_pose", lambda pose, i=item: (onion.append(1), type(i).set_pose(i, pose))
        )
    for frame in range(6, 60):
        window.state.set_frame(frame)
    assert (sorts, enables, onion) == ([], [], [])
    assert "Frame 59 (in-between)" in window.part_label.text()
    # past the second key: the actions and the onion follow
    window.state.set_frame(70)
    assert window.named_actions["prev_key"].isEnabled()
    assert not window.named_actions["next_key"].isEnabled()
    assert window.sketch._onion_prev.isVisible() and not window.sketch._onion_next.isVisible()
    assert window.sketch._onion_prev.pose() == doc.key(60)
    window.state.set_frame(60)
    assert not window.named_actions["add_key"].isEnabled()
    assert "Frame 60 (key)" in window.part_label.text()
