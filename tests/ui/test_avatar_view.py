"""The GL avatar view draws the avatar, and the picture follows the playhead."""

from __future__ import annotations

import numpy as np
import pytest

from .conftest import draw_figure

pytestmark = pytest.mark.gui


def pixels(view) -> np.ndarray:
    frame = view.grabFramebuffer()
    image = frame.convertToFormat(frame.Format.Format_RGB888)
    w, h = image.width(), image.height()
    data = np.frombuffer(image.constBits(), np.uint8, count=image.bytesPerLine() * h)
    return data.reshape(h, image.bytesPerLine())[:, : 3 * w].reshape(h, w, 3).copy()


def test_avatar_view_renders_and_follows_the_frame(qtbot, window):
    view = window.avatar_view
    qtbot.waitUntil(lambda: view.paint_count > 0, timeout=3000)
    assert view.gl_error is None
    assert window.doc.avatar_session.avatar is not None
    empty = pixels(view)
    background = empty[2, 2]
    assert (np.abs(empty.astype(int) - background).sum(axis=2) > 30).mean() > 0.02  # not blank

    draw_figure(qtbot, window)
    window.state.set_frame(40)
    window.editing.add_key()
    window.doc.move_point(40, "left_arm", 4, (40.0, 150.0))
    window.doc.move_point(40, "right_arm", 4, (-40.0, 150.0))
    window.state.set_frame(0)
    qtbot.wait(50)
    first = pixels(view)
    window.state.set_frame(40)
    qtbot.wait(50)
    second = pixels(view)
    changed = (np.abs(first.astype(int) - second).sum(axis=2) > 30).mean()
    assert changed > 0.005, changed


def test_skeleton_overlay_and_camera(qtbot, window):
    view = window.avatar_view
    qtbot.waitUntil(lambda: view.paint_count > 0, timeout=3000)
    plain = pixels(view)
    window.named_actions["skeleton"].trigger()
    qtbot.wait(50)
    overlay = pixels(view)
    assert (np.abs(plain.astype(int) - overlay).sum(axis=2) > 60).sum() > 50
    # orbit with a real drag, then the front view brings the first picture back
    from PySide6.QtCore import QPoint

    from .conftest import drag

    window.named_actions["skeleton"].trigger()
    drag(qtbot, view, [QPoint(200, 200), QPoint(320, 220)])
    qtbot.wait(50)
    assert not np.array_equal(pixels(view), plain)
    window.named_actions["front_view"].trigger()
    qtbot.wait(50)
    assert np.abs(pixels(view).astype(int) - plain).max() < 40


def test_the_avatar_follows_a_drag_live_and_escape_restores_it(qtbot, window):
    from PySide6.QtCore import QPoint, Qt

    from stickanimator.core.pose import PART_INDEX

    from .conftest import view_pos

    view = window.avatar_view
    draw_figure(qtbot, window)
    qtbot.wait(50)
    before = pixels(view)
    viewport = window.sketch.viewport()
    hand = window.sketch.pose.parts[PART_INDEX["left_arm"], 4]
    start = view_pos(window.sketch, hand)
    qtbot.mousePress(viewport, Qt.MouseButton.LeftButton, pos=start)
    for step in range(1, 11):
        qtbot.mouseMove(viewport, pos=start + QPoint(0, -12 * step))
    qtbot.wait(50)
    during = pixels(view)
    assert (np.abs(during.astype(int) - before).sum(axis=2) > 30).mean() > 0.002
    assert window.doc.undo_stack.count() == 5  # nothing in the document yet
    qtbot.keyClick(window.sketch, Qt.Key.Key_Escape)
    qtbot.mouseRelease(viewport, Qt.MouseButton.LeftButton, pos=start + QPoint(0, -120))
    qtbot.wait(50)
    assert window.doc.undo_stack.count() == 5
    assert np.abs(pixels(view).astype(int) - before).max() < 40


def test_a_textured_avatar_renders(qtbot, window, answers):
    from ..conftest import asset

    mannequin = asset("gltf", "kaykit_mannequin", "manny_med_mod.gltf")
    assert window.avatar_control.import_avatar(mannequin), answers.errors
    assert any(m.texture is not None for m in window.doc.avatar_session.avatar.meshes)
    qtbot.wait(100)
    view = window.avatar_view
    assert view.gl_error is None
    image = pixels(view)
    assert (np.abs(image.astype(int) - image[2, 2]).sum(axis=2) > 30).mean() > 0.02
    from .test_screenshots import save

    save(window, "avatar-kaykit-mannequin")


@pytest.mark.parametrize(
    "parts",
    [
        ("gltf", "rigged_figure.glb"),
        ("gltf", "SimpleSkin.gltf"),
        ("vrm", "VRMC_materials_mtoon_UV_Animation_Test.vrm"),
        ("md5", "bob", "Bob.md5mesh"),
    ],
    ids=lambda p: p[-1],
)
def test_every_shared_avatar_either_draws_or_is_refused(qtbot, window, answers, parts):
    from ..conftest import asset

    path = asset(*parts)
    draw_figure(qtbot, window)
    taken = window.avatar_control.import_avatar(path)
    if taken:
        assert window.doc.avatar_ref is not None
    else:
        assert answers.errors and path.name in answers.errors[0]
        assert window.doc.avatar_ref is None
    window.state.set_frame(10)
    qtbot.wait(100)
    assert window.avatar_view.gl_error is None
    from .test_screenshots import save

    save(window, f"avatar-{path.stem}")


def test_the_view_fills_its_area_after_a_resize(qtbot, window):
    view = window.avatar_view
    window.splitter.setSizes([900, 400])
    qtbot.wait(100)
    view.update()
    qtbot.wait(100)
    image = pixels(view)
    assert image.shape[1] == view.width()
    # the avatar stays centred: above the horizon only the avatar differs from the sky
    top = image[: image.shape[0] * 2 // 5].astype(int)
    columns = np.flatnonzero((np.abs(top - top[2, 2]).sum(axis=2) > 60).any(axis=0))
    assert len(columns)
    assert abs(columns.mean() - image.shape[1] / 2) < image.shape[1] * 0.15
