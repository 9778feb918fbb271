"""The 3D camera frames the animation's extent (every frame's avatar, not the rest pose), in
the view and in `stickanimator render`; an avatar without a mesh shows its skeleton."""

from __future__ import annotations

import numpy as np
import pytest

from stickanimator.cli import main
from stickanimator.core.kinematics import translated
from stickanimator.ui.avatar_view import AvatarRenderer, animation_joints

from .conftest import FIGURE, draw_figure
from .test_avatar_view import pixels
from .test_render import pixels as png_pixels

pytestmark = pytest.mark.gui


def jump(window) -> None:
    """Frame 0 drawn by hand; on frame 40 the arms go straight up and the figure jumps."""
    draw_figure(window._qtbot, window, FIGURE)
    doc = window.doc
    up = doc.key(0).with_point("left_arm", 4, (20.0, 200.0))
    up = up.with_point("right_arm", 4, (-20.0, 200.0))
    doc.paste_keys({40: translated(up, (0.0, 160.0)), 80: doc.key(0)})


def projected(renderer: AvatarRenderer, points: np.ndarray, aspect: float) -> np.ndarray:
    view, projection = renderer.matrices(aspect)
    homogeneous = np.c_[points, np.ones(len(points))] @ (projection @ view).T
    return homogeneous[:, :2] / homogeneous[:, 3:4]


@pytest.fixture
def bot_window(qtbot, window):
    window._qtbot = qtbot
    return window


def test_the_view_frames_every_frame_of_the_animation(qtbot, bot_window):
    window = bot_window
    jump(window)
    view = window.avatar_view
    joints = animation_joints(window.doc)
    assert joints is not None
    session = window.doc.avatar_session
    raised = np.asarray(session.motion_at(40).world_matrices)[0, :, :3, 3]
    aspect = view._aspect()
    # the rest pose's framing loses the jump's raised hands
    rest = AvatarRenderer()
    rest.set_avatar(session.avatar, session.mapping)
    assert np.abs(projected(rest, raised, aspect)).max() > 1.0
    # Front View (F) frames the animation: every frame's joints are in the picture
    qtbot.keyClick(window, "f")
    inside = np.abs(projected(view.renderer, joints, aspect))
    assert inside.max() < 0.98
    window.state.set_frame(40)
    qtbot.wait(80)
    image = pixels(view).astype(int)
    sky = image[2, 2]
    assert np.all(np.abs(image[1, :] - sky).sum(axis=1) < 12)  # nothing cut at the top


def test_render_frames_the_animation_too(qtbot, bot_window, tmp_path):
    window = bot_window
    jump(window)
    path = tmp_path / "jump.stick"
    window.doc.save(path)
    out = tmp_path / "jump40.png"
    assert main(["render", str(path), "--frame", "40", "--size", "320x400", "-o", str(out)]) == 0
    image = png_pixels(out)
    sky = image[2, 2]
    assert np.all(np.abs(image[1, :] - sky).sum(axis=1) < 12)
    figure = np.abs(image - sky).sum(axis=2) > 90
    rows = np.flatnonzero(figure.any(axis=1))
    assert len(rows) and rows[0] > 2  # the raised hands are below the top edge


def test_a_vrm_without_a_mesh_shows_its_skeleton(qtbot, bot_window, answers):
    from ..conftest import asset

    window = bot_window
    path = asset("vrm", "VRMC_materials_mtoon_UV_Animation_Test.vrm")
    draw_figure(qtbot, window, FIGURE)
    assert window.avatar_control.import_avatar(path), answers.errors
    assert window.doc.avatar_session.avatar.meshes == []
    assert not window.named_actions["skeleton"].isChecked()
    view = window.avatar_view
    qtbot.wait(100)
    bones = pixels(view).astype(int)
    view.renderer.joint_positions = np.zeros((0, 3))  # the same scene without the bones
    view.update()
    qtbot.wait(100)
    grid_only = pixels(view).astype(int)
    assert (np.abs(bones - grid_only).sum(axis=2) > 60).sum() > 200
