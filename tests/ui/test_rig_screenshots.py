"""Screenshots of the rig-like editing for docs/user-guide.md: the root handle at the pelvis,
and the two side colours with the facing nose on a profile figure. Saved under
tests/artifacts/ and checked where it matters (the colours are where the limbs are)."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtGui import QImage

from stickanimator.core.facing import RIGHT
from stickanimator.ui.sketch_tools import LEFT_SIDE, RIGHT_SIDE, ROOT_COLOUR

from .conftest import draw_figure, view_pos
from .test_screenshots import ARTIFACTS, pixels_of

pytestmark = pytest.mark.gui


def colour_near(pixels, view, canvas_xy, colour, radius: int = 4) -> bool:
    p = view_pos(view, canvas_xy)
    patch = pixels[p.y() - radius : p.y() + radius + 1, p.x() - radius : p.x() + radius + 1]
    target = (colour.red(), colour.green(), colour.blue())
    return bool((np.abs(patch.astype(int) - target).sum(axis=2) < 60).any())


def grab(view, name: str) -> np.ndarray:
    ARTIFACTS.mkdir(exist_ok=True)
    image = view.grab().toImage().convertToFormat(QImage.Format.Format_RGB888)
    assert image.save(str(ARTIFACTS / f"{name}.png"))
    return pixels_of(image)


def test_sketch_screenshots_show_sides_root_and_facing(qtbot, window):
    window.resize(1200, 800)
    draw_figure(qtbot, window)
    doc, view = window.doc, window.sketch
    qtbot.wait(50)
    pose = doc.key(0)
    pixels = grab(view, "sketch-root-handle")
    assert colour_near(pixels, view, pose.part("torso")[4], ROOT_COLOUR)

    def between(part: str) -> np.ndarray:  # a stroke's middle, between two handles
        return pose.part(part)[1:3].mean(axis=0)

    assert colour_near(pixels, view, between("left_arm"), LEFT_SIDE)
    assert colour_near(pixels, view, between("right_leg"), RIGHT_SIDE)
    assert not colour_near(pixels, view, between("right_leg"), LEFT_SIDE)
    # a key drawn in profile, marked Profile right: the nose on the head points that way
    from ..document.test_facing_edits import walk_strokes

    assert doc.clear_pose(0).accepted
    for stroke in walk_strokes(25.0):
        assert doc.add_stroke(0, stroke).accepted
    assert doc.set_facing(0, RIGHT).accepted
    assert doc.set_eyes(0, (0.7, 0.0)).accepted
    qtbot.wait(50)
    pose = doc.key(0)
    pixels = grab(view, "sketch-sides-facing")
    r = pose.head_radius
    assert view._figure.facing() == (RIGHT, False)
    # the nose pokes out of the head on the facing side only
    ink = view._figure._color
    assert colour_near(pixels, view, pose.head_center + (1.12 * r, -0.27 * r), ink, radius=1)
    assert not colour_near(pixels, view, pose.head_center + (-1.12 * r, -0.27 * r), ink, radius=1)
