"""`stickanimator render`: one frame of a project's avatar as a PNG, drawn offscreen by the
viewport's own `AvatarRenderer` (lit, on the ground grid, the default front camera).

The pose comes from the document (`ProjectDocument.open`, `avatar_motion_at`), so a render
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

from PySide6.QtCore import qInstallMessageHandler
from PySide6.QtGui import QGuiApplication, QImage, QOffscreenSurface, QOpenGLContext
from PySide6.QtOpenGL import QOpenGLFramebufferObject, QOpenGLFramebufferObjectFormat

from .avatar_view import AvatarRenderer, joint_world, surface_format

log = logging.getLogger(__name__)

#: width, height in pixels when --size is not given
DEFAULT_SIZE = (960, 720)
#: --size limits: below this a figure is unreadable; above it llvmpipe runs out of texture size
MIN_SIDE, MAX_SIDE = 16, 8192
#: multisampling for the still picture (the interactive view goes without, for speed)
SAMPLES = 4

_created_app: QGuiApplication | None = None


def render_png(
    project: str | os.PathLike,
    frame: int,
    output: str | os.PathLike,
    size: tuple[int, int] = DEFAULT_SIZE,
    error: type[Exception] = ValueError,
) -> Path:
    """Write `output`, a `size` = (width, height) pixel PNG of the project's avatar posed at
    `frame` (0..duration-1). Raises `error` with one sentence for bad input (the project,
    its avatar, the frame, the output) and when no display with OpenGL 3.3 is available."""
    output = Path(output)
    width, height = size
    with _quiet_qt():
        app = _application()
        doc = _open_document(project, error)
        try:
            if not 0 <= frame < doc.frame_count:
                raise error(
                    f"--frame {frame} is outside the animation's frames 0..{doc.frame_count - 1}"
                )
            if doc.avatar_error:
                raise error(f"{project}: {doc.avatar_error}")
            motion = doc.avatar_motion_at(frame)
            if doc.avatar is None or motion is None:
                raise RuntimeError("the avatar code is not available (a broken installation)")
            no_gl = _no_gl_sentence(app, project, frame, output, size)
            image = _draw(doc.avatar, doc.avatar_mapping, joint_world(motion), size, no_gl, error)
        finally:
            doc.discard_recovery()  # nothing was edited: leave no autosave session behind
    if image.width() != width or image.height() != height:
        raise RuntimeError(f"the framebuffer gave {image.width()}x{image.height()} pixels")
    if not image.save(str(output), "PNG"):  # type: ignore[call-overload]
        raise error(f"cannot write {output}")
    return output


def _open_document(project, error):
    from ..document.document import ProjectDocument
    from ..io.stickfile import StickFileError

    doc = ProjectDocument()
    try:
        doc.open(project)
    except StickFileError as exc:
        raise error(f"{project}: {exc}") from None
    return doc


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


class OffscreenAvatar:
    """An offscreen GL context, framebuffer and `AvatarRenderer` kept for many frames:
    `draw(world)` returns one RGB32 QImage, top row first. Use as a context manager."""

    def __init__(self, avatar, mapping, size, no_gl: str, error) -> None:
        self.size = (int(size[0]), int(size[1]))
        self._avatar, self._mapping = avatar, mapping
        self._no_gl, self._error = no_gl, error
        self._context: QOpenGLContext | None = None
        self._surface: QOffscreenSurface | None = None
        self._fbo: QOpenGLFramebufferObject | None = None
        self._renderer: AvatarRenderer | None = None

    def __enter__(self) -> OffscreenAvatar:
        width, height = self.size
        context = QOpenGLContext()
        context.setFormat(surface_format())
        if QGuiApplication.instance() is None or not context.create():
            raise self._error(self._no_gl)
        got = context.format()
        if (got.majorVersion(), got.minorVersion()) < (3, 3):
            raise self._error(
                f"{self._no_gl} (this one offers OpenGL {got.majorVersion()}.{got.minorVersion()})"
            )
        surface = QOffscreenSurface()
        surface.setFormat(got)
        surface.create()
        if not surface.isValid() or not context.makeCurrent(surface):
            surface.destroy()
            raise self._error(self._no_gl)
        self._context, self._surface = context, surface
        try:
            self._fbo = _framebuffer(width, height)
            if self._fbo is None:
                raise self._error(f"--size {width}x{height} is larger than this OpenGL can draw")
            self._renderer = AvatarRenderer()
            self._fbo.bind()
            self._renderer.initialize_gl()
            self._renderer.set_avatar(self._avatar, self._mapping)
            self._fbo.release()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def draw(self, world) -> QImage:
        """The avatar posed by `world` (J, 4, 4) joint matrices."""
        assert self._fbo is not None and self._renderer is not None and self._context is not None
        width, height = self.size
        self._fbo.bind()
        self._renderer.set_world(world)
        self._renderer.paint(width, height, width / height)
        self._context.functions().glFinish()
        self._fbo.release()
        image = self._fbo.toImage()  # resolves the multisampled buffer, flips to top row first
        return image.convertToFormat(QImage.Format.Format_RGB32)

    def __exit__(self, *_exc) -> None:
        if self._renderer is not None:
            self._renderer.release_gl()
            self._renderer = None
        self._fbo = None  # its GL objects go while the context is current
        if self._context is not None:
            self._context.doneCurrent()
        if self._surface is not None:
            self._surface.destroy()
        self._context = self._surface = None


def _draw(avatar, mapping, world, size, no_gl: str, error) -> QImage:
    """The avatar drawn once by an `OffscreenAvatar`; an RGB32 image, top row first."""
    with OffscreenAvatar(avatar, mapping, size, no_gl, error) as offscreen:
        return offscreen.draw(world)


def pil_image(image: QImage):
    """A QImage as an RGB PIL image (a copy)."""
    from PIL import Image

    rgb = image.convertToFormat(QImage.Format.Format_RGB888)
    data = bytes(rgb.constBits())[: rgb.sizeInBytes()]
    return Image.frombuffer(
        "RGB", (rgb.width(), rgb.height()), data, "raw", "RGB", rgb.bytesPerLine(), 1
    ).copy()


def open_for_render(project, error):
    """(QGuiApplication or None, the opened document) for rendering from the command line;
    the caller calls `doc.discard_recovery()` when done."""
    app = _application()
    return app, _open_document(project, error)


def posed_pictures(avatar, mapping, world_matrices, size, no_gl: str, error):
    """RGB PIL images of `avatar` posed by each of `world_matrices` (F, J, 4, 4), drawn by
    one offscreen renderer (a Qt GUI application must exist: `gui_application`)."""
    with OffscreenAvatar(avatar, mapping, size, no_gl, error) as offscreen:
        for world in world_matrices:
            yield pil_image(offscreen.draw(world))


def gui_application(error, command: str):
    """The Qt GUI application offscreen rendering needs, made quietly; `error(sentence)`
    when there is none. Returns the no-display sentence naming `command` for later use."""
    with _quiet_qt():
        app = _application()
    platform = app.platformName() if app is not None else "none"
    return (
        f"this export needs a display with OpenGL 3.3 and found none (Qt platform "
        f"{platform!r}); on a machine without a screen run it on a virtual one: "
        f"xvfb-run -a {command}"
    )


def avatar_pictures(doc, frames: slice, size, no_gl: str, error, motion=None):
    """The document's avatar posed at each of `frames`, as RGB PIL images. `motion` is an
    `AvatarMotion` already solved on `frames`, else solved here (ui.exports.document_motion)."""
    from .exports import document_motion

    if motion is None:
        motion = document_motion(doc, frames)
    if doc.avatar is None or motion is None:
        raise RuntimeError("the avatar code is not available (a broken installation)")
    yield from posed_pictures(
        doc.avatar, doc.avatar_mapping, motion.world_matrices, size, no_gl, error
    )


def render_range(
    project: str | os.PathLike,
    frames: slice,
    pattern: str,
    size: tuple[int, int] = DEFAULT_SIZE,
    error: type[Exception] = ValueError,
    progress=None,
) -> list[Path]:
    """`render --frames A:B -o out_%04d.png`: one PNG per frame, numbered by frame."""
    from ..io.video_export import write_png_sequence

    with _quiet_qt():
        app, doc = open_for_render(project, error)
        try:
            if not (0 <= frames.start < frames.stop <= doc.frame_count):
                raise error(
                    f"--frames {frames.start}:{frames.stop} is outside the animation's frames "
                    f"0:{doc.frame_count}"
                )
            if doc.avatar_error:
                raise error(f"{project}: {doc.avatar_error}")
            no_gl = _no_gl_sentence(app, project, frames.start, Path(pattern), size)
            pictures = avatar_pictures(doc, frames, size, no_gl, error)
            count = frames.stop - frames.start
            return write_png_sequence(
                pattern, pictures, range(frames.start, frames.stop), count, progress
            )
        finally:
            doc.discard_recovery()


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
