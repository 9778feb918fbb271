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
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from PySide6.QtCore import qInstallMessageHandler
from PySide6.QtGui import QGuiApplication, QImage, QOffscreenSurface, QOpenGLContext
from PySide6.QtOpenGL import QOpenGLFramebufferObject, QOpenGLFramebufferObjectFormat

from .avatar_view import AvatarRenderer, animation_joints, joint_world, surface_format

if TYPE_CHECKING:
    from ..core.mapping import Mapping
    from ..core.skeleton import Avatar
    from ..document.document import ProjectDocument

log = logging.getLogger(__name__)

#: width, height in pixels when --size is not given
DEFAULT_SIZE = (960, 720)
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
    warn: Callable[[str], None] | None = None,
) -> Path:
    """Write `output`, a `size` = (width, height) pixel PNG of the project's avatar posed at
    `frame` (0..duration-1), as the app's 3D view shows it (the document's avatar session).
    A project avatar that cannot be used is drawn as the app shows it, on the default avatar,
    and `warn` is told why (one sentence), as `export` does. Raises io.stickfile.StickFileError
    for a project that cannot be read, and RenderError (one sentence) for the frame, the
    output, and when no display with OpenGL 3.3 is available."""
    output = Path(output)
    width, height = size
    with _quiet_qt():
        app = _application()
        doc = _open_document(project)
        try:
            if not 0 <= frame < doc.frame_count:
                raise RenderError(
                    f"--frame {frame} is outside the animation's frames 0..{doc.frame_count - 1}"
                )
            session = doc.avatar_session
            _warn_fallback(session.error, warn)
            loaded, motion = session.loaded, session.motion_at(frame)
            if loaded is None or motion is None:
                raise RuntimeError("the avatar code is not available (a broken installation)")
            no_gl = _no_gl_sentence(app, project, frame, output, size)
            extent = animation_joints(doc)
            image = _draw(loaded.avatar, loaded.mapping, joint_world(motion), size, no_gl, extent)
        finally:
            doc.autosave.discard()  # nothing was edited: leave no autosave session behind
    if image.width() != width or image.height() != height:
        raise RuntimeError(f"the framebuffer gave {image.width()}x{image.height()} pixels")
    if not image.save(str(output)):  # PNG: the suffix (the CLI allows only .png)
        raise RenderError(f"cannot write {output}")
    return output


def _warn_fallback(error: str | None, warn: Callable[[str], None] | None) -> None:
    """The project's avatar could not be used (`error`): the session shows the default one."""
    if error and warn is not None:
        warn(f"{error} Rendered on the default avatar instead.")


def _open_document(project: str | os.PathLike) -> ProjectDocument:
    """The project opened in a document (StickFileError when it cannot be read)."""
    from ..document.document import ProjectDocument

    doc = ProjectDocument()
    doc.open(project, read_only=True)  # only read: no lock, open beside a window editing it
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


def _no_gl_sentence(app, project, frames: int | slice, output: Path, size) -> str:
    """The no-display sentence, with the command that renders the same frame (`frames` an
    int, `--frame`) or range (a slice, `--frames A:B`) on a virtual display."""
    platform = app.platformName() if app is not None else "none"
    command = ["xvfb-run", "-a", "stickanimator", "render", str(project)]
    if isinstance(frames, slice):
        command += ["--frames", f"{frames.start}:{frames.stop}"]
    else:
        command += ["--frame", str(frames)]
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

    def __init__(
        self,
        avatar: Avatar,
        mapping: Mapping,
        size: tuple[int, int],
        no_gl: str,
        extent: np.ndarray | None = None,
    ) -> None:
        self.size = (int(size[0]), int(size[1]))
        self._extent = extent  # joint positions over the animation, for the camera
        self._avatar, self._mapping = avatar, mapping
        self._no_gl = no_gl
        self._context: QOpenGLContext | None = None
        self._surface: QOffscreenSurface | None = None
        self._fbo: QOpenGLFramebufferObject | None = None
        self._renderer: AvatarRenderer | None = None

    def __enter__(self) -> OffscreenAvatar:
        width, height = self.size
        context = QOpenGLContext()
        context.setFormat(surface_format())
        if QGuiApplication.instance() is None or not context.create():
            raise RenderError(self._no_gl)
        got = context.format()
        if (got.majorVersion(), got.minorVersion()) < (3, 3):
            raise RenderError(
                f"{self._no_gl} (this one offers OpenGL {got.majorVersion()}.{got.minorVersion()})"
            )
        surface = QOffscreenSurface()
        surface.setFormat(got)
        surface.create()
        if not surface.isValid() or not context.makeCurrent(surface):
            surface.destroy()
            raise RenderError(self._no_gl)
        self._context, self._surface = context, surface
        try:
            self._fbo = _framebuffer(width, height)
            if self._fbo is None:
                raise RenderError(f"--size {width}x{height} is larger than this OpenGL can draw")
            self._renderer = AvatarRenderer()
            self._fbo.bind()
            self._renderer.initialize_gl()
            self._renderer.set_avatar(self._avatar, self._mapping)
            if self._extent is not None:
                self._renderer.frame_positions(self._extent)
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


def _draw(
    avatar: Avatar,
    mapping: Mapping,
    world: np.ndarray,
    size: tuple[int, int],
    no_gl: str,
    extent: np.ndarray | None = None,
) -> QImage:
    """The avatar drawn once by an `OffscreenAvatar`; an RGB32 image, top row first."""
    with OffscreenAvatar(avatar, mapping, size, no_gl, extent) as offscreen:
        return offscreen.draw(world)


def pil_image(image: QImage):
    """A QImage as an RGB PIL image (a copy)."""
    from PIL import Image

    rgb = image.convertToFormat(QImage.Format.Format_RGB888)
    data = bytes(rgb.constBits())[: rgb.sizeInBytes()]
    return Image.frombuffer(
        "RGB", (rgb.width(), rgb.height()), data, "raw", "RGB", rgb.bytesPerLine(), 1
    ).copy()


def posed_pictures(
    avatar: Avatar,
    mapping: Mapping,
    world_matrices: np.ndarray,
    size: tuple[int, int],
    no_gl: str,
    extent: np.ndarray | None = None,
):
    """RGB PIL images of `avatar` posed by each of `world_matrices` (F, J, 4, 4), drawn by
    one offscreen renderer (a Qt GUI application must exist: `gui_application`), the
    camera framing `extent` (joint positions over the animation) when given."""
    with OffscreenAvatar(avatar, mapping, size, no_gl, extent) as offscreen:
        for world in world_matrices:
            yield pil_image(offscreen.draw(world))


def gui_application(command: str) -> str:
    """Make, quietly, the Qt GUI application offscreen rendering needs; returns the
    no-display sentence naming `command`, for the RenderError raised when drawing finds no
    OpenGL."""
    with _quiet_qt():
        app = _application()
    platform = app.platformName() if app is not None else "none"
    return (
        f"this export needs a display with OpenGL 3.3 and found none (Qt platform "
        f"{platform!r}); on a machine without a screen run it on a virtual one: "
        f"xvfb-run -a {command}"
    )


def avatar_pictures(
    doc: ProjectDocument, frames: slice, size: tuple[int, int], no_gl: str, motion=None
):
    """The document's avatar posed at each of `frames`, as RGB PIL images. `motion` is an
    `AvatarMotion` already solved on `frames`, else the avatar session solves it."""
    session = doc.avatar_session
    if motion is None:
        motion = session.motion(frames)
    loaded = session.loaded
    if loaded is None or motion is None:
        raise RuntimeError("the avatar code is not available (a broken installation)")
    yield from posed_pictures(
        loaded.avatar, loaded.mapping, motion.world_matrices, size, no_gl, animation_joints(doc)
    )


def render_range(
    project: str | os.PathLike,
    frames: slice,
    pattern: str,
    size: tuple[int, int] = DEFAULT_SIZE,
    progress=None,
    warn: Callable[[str], None] | None = None,
) -> list[Path]:
    """`render --frames A:B -o out_%04d.png`: one PNG per frame, numbered by frame. Warns and
    raises as `render_png` does."""
    from ..io.video_export import write_png_sequence

    with _quiet_qt():
        app = _application()
        doc = _open_document(project)
        try:
            if not (0 <= frames.start < frames.stop <= doc.frame_count):
                raise RenderError(
                    f"--frames {frames.start}:{frames.stop} is outside the animation's frames "
                    f"0:{doc.frame_count}"
                )
            _warn_fallback(doc.avatar_session.error, warn)
            no_gl = _no_gl_sentence(app, project, frames, Path(pattern), size)
            pictures = avatar_pictures(doc, frames, size, no_gl)
            count = frames.stop - frames.start
            return write_png_sequence(
                pattern, pictures, range(frames.start, frames.stop), count, progress
            )
        finally:
            doc.autosave.discard()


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
