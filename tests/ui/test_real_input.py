"""Real X11 input: xdotool moves the X pointer and presses the button, as a user would
(QTest events skip the window system; these do not)."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from .conftest import TORSO, view_pos

pytestmark = [
    pytest.mark.gui,
    pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool not installed"),
]


def xdotool(*args) -> None:
    subprocess.run(["xdotool", *map(str, args)], check=True, timeout=10)


def test_a_stroke_drawn_with_the_x_pointer(qtbot, window):
    view = window.sketch
    points = [view.viewport().mapToGlobal(view_pos(view, p)) for p in TORSO]
    xdotool("mousemove", points[0].x(), points[0].y())
    qtbot.wait(50)
    xdotool("mousedown", 1)
    qtbot.wait(30)
    for a, b in zip(points, points[1:], strict=False):
        for t in (0.25, 0.5, 0.75, 1.0):
            x = round(a.x() + (b.x() - a.x()) * t)
            y = round(a.y() + (b.y() - a.y()) * t)
            xdotool("mousemove", x, y)
            qtbot.wait(15)
    xdotool("mouseup", 1)
    qtbot.waitUntil(lambda: window.doc.key_frames() == [0], timeout=3000)
    assert window.doc.key(0).has("torso")
    assert window.sketch._raw.path().isEmpty()
    # and a real key press plays
    xdotool("key", "space")
    qtbot.waitUntil(lambda: window.player.playing, timeout=3000)
    xdotool("key", "space")
    qtbot.waitUntil(lambda: not window.player.playing, timeout=3000)
