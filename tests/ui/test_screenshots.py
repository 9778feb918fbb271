"""Screenshots of the main window in three states, saved under tests/artifacts/ for a person
to look at (empty, one key, playing with the avatar), and checked where it matters: the
figure's ink where it was drawn, the avatar in its view, the avatar moving while playing."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PySide6.QtCore import QPoint
from PySide6.QtGui import QImage

from .conftest import LEFT_ARM, TORSO, draw_figure, view_pos, window_image

pytestmark = pytest.mark.gui

ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"


def save(window, name: str) -> np.ndarray:
    """Save the window's picture for a person to look at; its pixels (H, W, 3) for the test."""
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    image = window_image(window).convertToFormat(QImage.Format.Format_RGB888)
    assert image.save(str(path))
    print(f"screenshot: {path}")
    return pixels_of(image)


def pixels_of(image: QImage) -> np.ndarray:
    image = image.convertToFormat(QImage.Format.Format_RGB888)
    rows = np.frombuffer(image.constBits(), np.uint8).reshape(image.height(), -1)
    return rows[:, : image.width() * 3].reshape(image.height(), image.width(), 3).copy()


def ink_near(pixels: np.ndarray, window, canvas_xy, radius: int = 3) -> bool:
    """A pixel of the figure's ink within `radius` of a canvas point: near black, or the red
    and green of left and right limbs."""
    from stickanimator.ui.sketch_tools import LEFT_SIDE, RIGHT_SIDE

    sketch = window.sketch
    p = sketch.viewport().mapTo(window, view_pos(sketch, canvas_xy))
    patch = pixels[p.y() - radius : p.y() + radius + 1, p.x() - radius : p.x() + radius + 1]
    inks = [(20, 20, 20)] + [(c.red(), c.green(), c.blue()) for c in (LEFT_SIDE, RIGHT_SIDE)]
    near = [np.abs(patch.astype(int) - ink).sum(axis=2) < 90 for ink in inks]
    return bool(np.any(near))


def avatar_region(pixels: np.ndarray, window) -> np.ndarray:
    container = window.avatar_view.widget
    origin = container.mapTo(window, QPoint(0, 0))
    h, w = container.height(), container.width()
    return pixels[origin.y() : origin.y() + h, origin.x() : origin.x() + w].astype(int)


def test_screenshots(qtbot, window):
    empty = save(window, "main-empty")
    mid_arm, mid_torso = LEFT_ARM[2], TORSO[2]  # where the figure will be drawn
    assert not ink_near(empty, window, mid_arm) and not ink_near(empty, window, mid_torso)
    draw_figure(qtbot, window)
    assert window.doc.key(0).drawn_count == 5
    window.state.set_selection(("left_arm", 4))
    qtbot.wait(100)
    one_key = save(window, "main-one-key")
    assert ink_near(one_key, window, window.doc.key(0).part("torso")[2])
    assert ink_near(one_key, window, window.doc.key(0).part("left_arm")[2])
    # the avatar stands in its view: much of it is neither the clear colour nor the grid
    still = avatar_region(one_key, window)
    background = np.median(still.reshape(-1, 3), axis=0)
    covered = (np.abs(still - background).sum(axis=2) > 60).mean()
    print(f"avatar covers {covered:.3f} of its view")
    assert covered > 0.02
    window.state.set_frame(60)
    window.editing.add_key()
    window.doc.move_point(60, "left_arm", 4, (60.0, 110.0))
    window.doc.move_point(60, "right_leg", 4, (-60.0, -110.0))
    window.state.set_frame(0)
    window.named_actions["skeleton"].trigger()
    qtbot.wait(100)
    before = avatar_region(pixels_of(window_image(window)), window)  # frame 0, bones shown
    window.named_actions["play"].trigger()
    qtbot.wait(900)
    assert window.player.playing and window.state.frame > 0
    playing = save(window, "main-playing")
    window.named_actions["play"].trigger()
    # the arm and leg moved between the keys: the avatar's pixels moved with them
    moved = np.abs(avatar_region(playing, window) - before).sum(axis=2) > 60
    print(f"{moved.mean():.4f} of the avatar view changed while playing")
    assert moved.mean() > 0.002


def test_example_screenshots(qtbot, window):
    from stickanimator.resources import resource_path

    for name, frame in (("wave", 24), ("jumping-jacks", 16)):
        assert window.files.open_path(resource_path("examples", f"{name}.stick"))
        window.state.set_frame(frame)
        window.state.set_onion(True)
        qtbot.wait(100)
        assert window.sketch.is_key
        pixels = save(window, f"example-{name}")
        pose = window.doc.key(frame)
        for part in ("torso", "left_arm", "right_leg"):
            if pose.has(part):
                assert ink_near(pixels, window, pose.part(part)[2]), part
