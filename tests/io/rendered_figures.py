"""Frames with known truth for tracing: an avatar posed by a CMU clip (through the project's
own retargeter), drawn by the project's offscreen renderer (`ui.avatar_view.AvatarRenderer`,
as `stickanimator render` draws), with its joints projected to pixels and into the camera's
space. Used by tests/io/test_video_tracing.py and benchmarks/video_accuracy.py; needs a
display with OpenGL 3.3 (Xvfb: pytest-xvfb, or `xvfb-run -a`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stickanimator.core.retarget import Retargeter
from stickanimator.core.tracing import LIMB_LANDMARKS
from stickanimator.io.bvh import BVHMotion
from tests.core.mocap import LIMBS, TORSO, _facing_viewer, joints_at, resample3d

SIZE = (640, 480)


@dataclass(frozen=True, eq=False)
class RenderedFrames:
    """rgb (F, H, W, 3) uint8; pixels (F, 33, 2) and camera (F, 33, 3) of the landmarks a
    stick figure uses (others NaN): camera space is +y up, +z toward the camera, avatar units;
    height: the avatar's height in its units."""

    rgb: np.ndarray
    pixels: np.ndarray
    camera: np.ndarray
    height: float


def clip_sticks(motion: BVHMotion, frames: np.ndarray) -> np.ndarray:
    """(F, 5, 5, 3) stick figures of the clip, absolute (mocap units), for the retargeter,
    turned about the vertical so that the performer faces the viewer over these frames (as
    tests/core/mocap.py turns the clips it draws). A stick has no shoulder width, so the
    retargeter faces the avatar to the viewer: a performer who faced away would get the
    avatar's limbs reaching behind its back."""
    j = _facing_viewer(joints_at(motion, frames))
    # the stick's torso runs neck -> pelvis: resample3d gives head -> pelvis with point 1 at
    # the shoulders, which is the same order
    torso = resample3d(np.stack([j[n] for n in TORSO], axis=1), fixed_first=1)
    parts = [torso] + [resample3d(np.stack([j[n] for n in LIMBS[p]], axis=1)) for p in LIMBS]
    return np.stack(parts, axis=1)


def landmark_joints(mapping) -> dict[int, int]:
    """BlazePose landmark -> avatar joint, for shoulders, elbows, wrists, hips, knees, ankles."""
    out = {}
    for part, ids in LIMB_LANDMARKS.items():
        chain = getattr(mapping, part)
        for landmark, joint in zip(ids, (chain[0], chain[-2], chain[-1]), strict=True):
            out[landmark] = joint
    return out


def render_clip(
    avatar, mapping, sticks: np.ndarray, yaw_deg: float = 0.0, size=SIZE, pitch_deg=None
):
    """Pose `avatar` by `sticks` (F, 5, 5, 3) and draw each frame from the default camera
    turned by `yaw_deg` about the avatar (90: from the avatar's left side), looking down by
    the avatar view's default pitch (8 degrees) or by `pitch_deg` (0: a level camera)."""
    from PySide6.QtGui import QImage, QOffscreenSurface, QOpenGLContext
    from PySide6.QtWidgets import QApplication

    from stickanimator.ui.avatar_view import AvatarRenderer, surface_format
    from stickanimator.ui.render import _framebuffer

    # a widgets application, as pytest-qt's `qapp` expects when a GUI test runs after this
    app = QApplication.instance() or QApplication(["tests"])
    motion = Retargeter(avatar, mapping).solve(sticks, root_motion=False)
    width, height = size
    context = QOpenGLContext()
    context.setFormat(surface_format())
    if not context.create():
        raise RuntimeError("no OpenGL context")
    surface = QOffscreenSurface()
    surface.setFormat(context.format())
    surface.create()
    context.makeCurrent(surface)
    images, pixels, camera = [], [], []
    joints = landmark_joints(mapping)
    lm_ids = np.array(list(joints))
    j_ids = np.array([joints[i] for i in lm_ids])
    try:
        fbo = _framebuffer(width, height)
        renderer = AvatarRenderer()
        try:
            renderer.initialize_gl()
            renderer.set_avatar(avatar, mapping)
            renderer.yaw = yaw_deg
            if pitch_deg is not None:
                renderer.pitch = float(pitch_deg)
            view, projection = renderer.matrices(width / height)
            for f in range(len(sticks)):
                world = motion.world_matrices[f]
                renderer.set_world(world)
                fbo.bind()
                renderer.paint(width, height, width / height)
                context.functions().glFinish()
                fbo.release()
                image = fbo.toImage().convertToFormat(QImage.Format.Format_RGB888)
                buf = np.frombuffer(image.constBits(), np.uint8)
                buf = buf.reshape(height, image.bytesPerLine())[:, : width * 3]
                images.append(buf.reshape(height, width, 3).copy())
                p = np.c_[world[j_ids, :3, 3], np.ones(len(j_ids))]
                cam = p @ view.T
                clip = cam @ projection.T
                ndc = clip[:, :3] / clip[:, 3:4]
                px = np.full((33, 2), np.nan)
                px[lm_ids, 0] = (ndc[:, 0] + 1) / 2 * width
                px[lm_ids, 1] = (1 - ndc[:, 1]) / 2 * height
                c3 = np.full((33, 3), np.nan)
                c3[lm_ids] = cam[:, :3]
                pixels.append(px)
                camera.append(c3)
        finally:
            renderer.release_gl()
            del fbo
    finally:
        context.doneCurrent()
        surface.destroy()
    del app
    return RenderedFrames(np.array(images), np.array(pixels), np.array(camera), renderer.bounds[1])
