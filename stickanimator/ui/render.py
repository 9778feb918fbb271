"""`stickanimator render`: one frame of a project's avatar as a PNG, drawn offscreen by the
viewport's own `AvatarRenderer` (lit, on the ground grid, the default front camera).

The pose comes from the document's avatar session (`AvatarSession.motion_at`), so a render
shows exactly what the app's 3D view shows at that frame. Qt needs a display for OpenGL here
(its offscreen platform has none): without one this says so in one sentence instead of letting
Qt abort the process.
"""

from __future__ import annotations

import logging
import os
import shlex
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import qInstallMessageHandler
from PySide6.QtGui import QGuiApplication, QImage, QOffscreenSurface, QOpenGLContext
from PySide6.QtOpenGL import QOpenGLFramebufferObject, QOpenGLFramebufferObjectFormat

from .avatar_view import AvatarRenderer, joint_world, surface_format

if TYPE_CHECKING:
    from ..core.mapping import Mapping
    from ..core.skeleton import Avatar

log = logging.getLogger(__name__)

#: width, height in pixels when --size is not given
DEFAULT_SIZE = (960, 720)
#: --size limits: below this a figure is unreadable; above it llvmpipe runs out of texture size
MIN_SIDE, MAX_SIDE = 16, 8192
#: multisampling for the still picture (the interactive view goes without, for speed)
SAMPLES = 4

_created_app: QGuiApplication | None = None


class RenderError(Exception):
    """A render that cannot be made (the frame, the avatar, the output, no OpenGL); str is
    one sentence for the user."""


def render_png(
    project: str | os.PathLike,
    frame: int,
    output: str | os.PathLike,
    size: tuple[int, int] = DEFAULT_SIZE,
) -> Path:
    """Write `output`, a `size` = (width, height) pixel PNG of the project's avatar posed at
    `frame` (0..duration-1), as the app's 3D view shows it (the document's avatar session).
    Raises io.stickfile.StickFileError for a project that cannot be read, and RenderError
    (one sentence) for its avatar, the frame, the output, and when no display with OpenGL 3.3
    is available."""
    from ..document.document import ProjectDocument

    output = Path(output)
    width, height = size
    with _quiet_qt():
        app = _application()
        doc = ProjectDocument()
        doc.open(project)
        try:
            if not 0 <= frame < doc.frame_count:
                raise RenderError(
                    f"--frame {frame} is outside the animation's frames 0..{doc.frame_count - 1}"
                )
            session = doc.avatar_session
            if session.error:
                raise RenderError(f"{project}: {session.error}")
            loaded, motion = session.loaded, session.motion_at(frame)
            if loaded is None or motion is None:
                raise RuntimeError("the avatar code is not available (a broken installation)")
            no_gl = _no_gl_sentence(app, project, frame, output, size)
            image = _draw(loaded.avatar, loaded.mapping, joint_world(motion), size, no_gl)
        finally:
            doc.autosave.discard()  # nothing was edited: leave no autosave session behind
    if image.width() != width or image.height() != height:
        raise RuntimeError(f"the framebuffer gave {image.width()}x{image.height()} pixels")
    if not image.save(str(output)):  # PNG: the suffix (the CLI allows only .png)
        raise RenderError(f"cannot write {output}")
    return output


def _application() -> QGuiApplication | None:
    """The running Qt application, or a new QGuiApplication. Qt's X11 platform aborts the
    process when it cannot reach a display, so on Linux the offscreen platform is named as a
    fallback (it starts anywhere, and then the GL context is what fails, politely). None when
    a non-GUI Qt application is running."""
    app = QGuiApplication.instance()
    if app is not None:
        return app if isinstance(app, QGuiApplication) else None
    saved = os.environ.get("QT_QPA_PLATFORM")
    if sys.platform.startswith("linux"):
        wanted = [p for p in (saved or "").split(";") if p.strip()]
        if not wanted:
            wanted = ["wayland", "xcb"] if os.environ.get("WAYLAND_DISPLAY") else ["xcb"]
        os.environ["QT_QPA_PLATFORM"] = ";".join([*wanted, "offscreen"])
    global _created_app
    try:
        # kept for the life of the process: a QGuiApplication is made once per process
        _created_app = QGuiApplication([sys.argv[0] or "stickanimator"])
        return _created_app
    finally:
        if saved is None:
            os.environ.pop("QT_QPA_PLATFORM", None)
        else:
            os.environ["QT_QPA_PLATFORM"] = saved


@contextmanager
def _quiet_qt() -> Iterator[None]:
    """Send Qt's own messages (a display it could not reach, a plugin it could not load) to
    the log rather than stderr, which carries one line for the user."""

    def to_log(_kind, _context, message: str) -> None:
        log.info("Qt: %s", message)

    previous = qInstallMessageHandler(to_log)
    try:
        yield
    finally:
        qInstallMessageHandler(previous)


def _no_gl_sentence(app, project, frame: int, output: Path, size) -> str:
    platform = app.platformName() if app is not None else "none"
    command = ["xvfb-run", "-a", "stickanimator", "render", str(project), "--frame", str(frame)]
    command += ["-o", str(output)]
    if tuple(size) != DEFAULT_SIZE:
        command += ["--size", f"{size[0]}x{size[1]}"]
    return (
        f"render needs a display with OpenGL 3.3 and found none (Qt platform {platform!r}); "
        f"on a machine without a screen run it on a virtual one: {shlex.join(command)}"
    )


def _draw(
    avatar: Avatar, mapping: Mapping, world: np.ndarray, size: tuple[int, int], no_gl: str
) -> QImage:
    """The avatar drawn by an `AvatarRenderer` into a framebuffer object of an offscreen
    context; an RGB32 image, top row first."""
    width, height = size
    context = QOpenGLContext()
    context.setFormat(surface_format())
    if QGuiApplication.instance() is None or not context.create():
        raise RenderError(no_gl)
    got = context.format()
    if (got.majorVersion(), got.minorVersion()) < (3, 3):
        raise RenderError(
            f"{no_gl} (this one offers OpenGL {got.majorVersion()}.{got.minorVersion()})"
        )
    surface = QOffscreenSurface()
    surface.setFormat(got)
    surface.create()
    if not surface.isValid() or not context.makeCurrent(surface):
        surface.destroy()
        raise RenderError(no_gl)
    try:
        fbo = _framebuffer(width, height)
        if fbo is None:
            raise RenderError(f"--size {width}x{height} is larger than this OpenGL can draw")
        renderer = AvatarRenderer()
        try:
            fbo.bind()
            renderer.initialize_gl()
            renderer.set_avatar(avatar, mapping)
            renderer.set_world(world)
            renderer.paint(width, height, width / height)
            context.functions().glFinish()
            fbo.release()
            image = fbo.toImage()  # resolves the multisampled buffer, flips to top row first
        finally:
            renderer.release_gl()
            del fbo  # its GL objects go while the context is current
    finally:
        context.doneCurrent()
        surface.destroy()
    return image.convertToFormat(QImage.Format.Format_RGB32)


def _framebuffer(width: int, height: int) -> QOpenGLFramebufferObject | None:
    """A framebuffer with depth, multisampled where the driver allows it."""
    for samples in (SAMPLES, 0):
        fmt = QOpenGLFramebufferObjectFormat()
        fmt.setAttachment(QOpenGLFramebufferObject.Attachment.Depth)
        fmt.setSamples(samples)
        fbo = QOpenGLFramebufferObject(width, height, fmt)
        if fbo.isValid():
            return fbo
    return None
