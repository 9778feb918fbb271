"""Bad input through the UI: a message, nothing lost, the app still working."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt

from ..conftest import asset
from .conftest import FIGURE, TORSO, draw, draw_figure, view_pos

pytestmark = pytest.mark.gui


def status(window) -> str:
    return window.statusBar().currentMessage()


def test_stroke_far_from_the_figure(qtbot, window):
    draw(qtbot, window.sketch, [(300, -200), (340, -260), (380, -300)])
    assert window.doc.key_frames() == []
    assert window.doc.undo_stack.count() == 0
    assert status(window)
    assert window.sketch._raw.path().isEmpty()  # the refused stroke vanished
    draw_figure(qtbot, window)  # still working
    assert window.doc.key(0).drawn_count == 5


def test_a_limb_far_from_the_torso(qtbot, window):
    draw(qtbot, window.sketch, TORSO)
    draw(qtbot, window.sketch, [(-300, 250), (-330, 280), (-360, 300)])
    assert window.doc.key(0).drawn_count == 1
    assert status(window)


def test_a_sixth_stroke(qtbot, window):
    draw_figure(qtbot, window)
    pose = window.doc.key(0)
    count = window.doc.undo_stack.count()
    draw(qtbot, window.sketch, [(0, 20), (60, -10), (90, -40)])
    assert window.doc.undo_stack.count() == count
    assert window.doc.key(0) == pose
    assert "five parts" in status(window)


def test_a_click_without_a_drag(qtbot, window):
    qtbot.mouseClick(
        window.sketch.viewport(),
        Qt.MouseButton.LeftButton,
        pos=view_pos(window.sketch, (150, -100)),
    )
    assert window.doc.undo_stack.count() == 0
    assert "click" in status(window).lower()
    draw_figure(qtbot, window, FIGURE[:1])
    assert window.doc.key(0).drawn_count == 1


def test_a_broken_stick_file(qtbot, window, answers, tmp_path):
    draw_figure(qtbot, window)
    before = {f: window.doc.key(f) for f in window.doc.key_frames()}
    broken = tmp_path / "broken.stick"
    broken.write_text('{"format": "stickanimator", "version": 1, "keyframes": [{"frame": ', "utf-8")
    window.doc.undo_stack.setClean()
    assert not window.files.open_path(broken)
    assert len(answers.errors) == 1 and "broken.stick" in answers.errors[0]
    assert {f: window.doc.key(f) for f in window.doc.key_frames()} == before
    window.named_actions["undo"].trigger()  # the session goes on
    assert window.doc.key(0).drawn_count == 4


def test_a_newer_version_is_refused(qtbot, window, answers, tmp_path):
    newer = tmp_path / "future.stick"
    newer.write_text(
        '{"format": "stickanimator", "version": 99, "settings": {}, "avatar": null, "keyframes": []}',
        "utf-8",
    )
    assert not window.files.open_path(newer)
    assert answers.errors and "future.stick" in answers.errors[0]


def test_fox_is_refused_as_an_avatar(qtbot, window, answers):
    fox = asset("gltf", "Fox.glb")
    avatar = window.doc.avatar_session.avatar
    draw_figure(qtbot, window)
    assert not window.avatar_control.import_avatar(fox)
    assert answers.errors and "Fox.glb" in answers.errors[0]
    assert "current avatar stays" in answers.errors[0]
    assert window.doc.avatar_session.avatar is avatar
    assert window.doc.avatar_ref is None
    assert answers.mapping_shown == 0
    window.state.set_frame(30)
    window.editing.add_key()  # still working
    assert window.doc.key_frames() == [0, 30]
    qtbot.wait(50)
    assert window.avatar_view.gl_error is None


def test_a_humanoid_avatar_is_taken_and_its_mapping_shown(qtbot, window, answers):
    figure = asset("gltf", "rigged_figure.glb")
    assert window.avatar_control.import_avatar(figure), answers.errors
    assert answers.mapping_shown == 1
    assert window.doc.avatar_session.avatar.name == "rigged_figure"
    qtbot.wait(100)
    assert window.avatar_view.gl_error is None
    window.named_actions["undo"].trigger()
    assert window.doc.avatar_ref is None


def test_keys_with_nothing_drawn(qtbot, window):
    qtbot.keyClick(window.sketch, Qt.Key.Key_K)  # a key on the empty figure
    window.state.set_frame(30)
    window.editing.add_key()
    assert window.doc.key_frames() == [0, 30]
    window.named_actions["play"].trigger()
    qtbot.wait(300)
    window.named_actions["play"].trigger()
    window.state.set_frame(15)
    assert window.sketch.pose.drawn_count == 0
    draw_figure(qtbot, window, FIGURE[:1])  # drawing on the in-between makes a key
    assert window.doc.key_frames() == [0, 15, 30]
