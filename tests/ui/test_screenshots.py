"""Screenshots of the main window in three states, saved under tests/artifacts/ for a person

to look at: empty, one key, playing with the avatar."""

from __future__ import annotations

from pathlib import Path

import pytest

from .conftest import draw_figure, window_image

pytestmark = pytest.mark.gui

ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"


def save(window, name: str) -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    assert window_image(window).save(str(path))
    print(f"screenshot: {path}")
    return path


def test_screenshots(qtbot, window):
    assert save(window, "main-empty").stat().st_size > 0
    draw_figure(qtbot, window)
    assert window.doc.key(0).drawn_count == 5
    window.state.set_selection(("left_arm", 4))
    qtbot.wait(100)
    assert save(window, "main-one-key").stat().st_size > 0
    window.state.set_frame(60)
    window.editing.add_key()
    window.doc.move_point(60, "left_arm", 4, (60.0, 110.0))
    window.doc.move_point(60, "right_leg", 4, (-60.0, -110.0))
    window.state.set_frame(0)
    window.named_actions["skeleton"].trigger()
    window.named_actions["play"].trigger()
    qtbot.wait(900)
    assert window.player.playing
    assert save(window, "main-playing").stat().st_size > 0
    window.named_actions["play"].trigger()


def test_example_screenshots(qtbot, window):
    from stickanimator.resources import resource_path

    for name, frame in (("wave", 24), ("jumping-jacks", 16)):
        assert window.files.open_path(resource_path("examples", f"{name}.stick"))
        window.state.set_frame(frame)
        window.state.set_onion(True)
        qtbot.wait(100)
        assert window.sketch.is_key
        assert save(window, f"example-{name}").stat().st_size > 0
