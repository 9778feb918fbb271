"""The exports offered under File ▸ Export, each run in steps so a progress dialog can show
how far it got and stop it.

Each `run(doc, path, progress, options)` calls `progress(fraction)` between steps; when that
returns False the export stops before writing anything and `run` returns False. `options`
says which frames (the whole animation or the playback range) and, for pictures, what size,
as `stickanimator export --frames A:B --size WxH` does.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..api import Animation
    from ..core.retarget import AvatarMotion
    from ..document.document import ProjectDocument

Progress = Callable[[float], bool]


@dataclass(frozen=True)
class ExportOptions:
    """frames: the exported frames (None: all); size: each view's picture size (None: the
    format's default, video_export.SIZE_FOR)."""

    frames: slice | None = None
    size: tuple[int, int] | None = None


@dataclass(frozen=True)
class Export:
    label: str  # menu text
    pattern: str  # file dialog filter
    suffix: str
    run: Callable[[ProjectDocument, Path, Progress, ExportOptions], bool]
    pictures: bool = False  # a picture export: it takes a size


def selected(doc: ProjectDocument, options: ExportOptions) -> slice:
    """The frames an export writes."""
    return options.frames if options.frames is not None else slice(0, doc.frame_count)


def document_motion(doc: ProjectDocument, frames: slice | None = None) -> AvatarMotion | None:
    """The avatar's motion on `frames` (default all) for the avatar the document shows (the
    default one when the project's cannot be loaded, as in the view), or None without an
    avatar: the document's AvatarSession solves it, as for the view and the CLI."""
    return doc.avatar_session.motion(frames if frames is not None else slice(0, doc.frame_count))


def _scaled(progress: Progress, lo: float, hi: float) -> Progress:
    return lambda f: progress(lo + (hi - lo) * f)


def export_frames_json(doc, path: Path, progress: Progress, options: ExportOptions) -> bool:
    """The frames as the frames JSON of CONVENTIONS.md, streamed to the file."""
    from ..io.frames_export import avatar_section, frames_document, write_frames

    if not progress(0.05):
        return False
    frames2d = doc.frames2d
    if not progress(0.2):
        return False
    stick3d = doc.stick3d
    if not progress(0.35):
        return False
    frames = selected(doc, options)
    motion = document_motion(doc, frames)
    avatar = (
        None
        if motion is None
        else avatar_section(doc.avatar_session.avatar, motion, doc.avatar_session.mapping)
    )
    if not progress(0.6):
        return False
    document = frames_document(doc.settings.fps, frames2d, stick3d, frames, avatar)
    if not write_frames(document, path, _scaled(progress, 0.6, 1.0)):
        return False
    progress(1.0)
    return True


def _needs_avatar(doc, frames: slice):
    motion = document_motion(doc, frames)
    if motion is None:
        raise ValueError("no avatar could be loaded, so there is no avatar motion to export")
    return motion


def export_gltf(doc, path: Path, progress: Progress, options: ExportOptions) -> bool:
    """The avatar with the animation, as GLB (or glTF with embedded data, by suffix)."""
    from ..io.gltf_export import write_animated_gltf

    if not progress(0.02):
        return False
    motion = _needs_avatar(doc, selected(doc, options))
    if not progress(0.3):
        return False
    return write_animated_gltf(
        path,
        doc.avatar_session.avatar,
        motion,
        doc.settings.fps,
        doc.display_name,
        _scaled(progress, 0.3, 1.0),
    )


def export_avatar_bvh(doc, path: Path, progress: Progress, options: ExportOptions) -> bool:
    """The avatar's skeleton and its animation as BVH."""
    from ..io.bvh_export import avatar_bvh, write_bvh

    if not progress(0.02):
        return False
    motion = _needs_avatar(doc, selected(doc, options))
    if not progress(0.5):
        return False
    data = avatar_bvh(doc.avatar_session.avatar.skeleton, motion, doc.settings.fps)
    if not progress(0.8):
        return False
    write_bvh(path, data)
    progress(1.0)
    return True


def export_stick_bvh(doc, path: Path, progress: Progress, options: ExportOptions) -> bool:
    """The lifted 3D stick figure as a BVH skeleton."""
    from ..io.bvh_export import stick_bvh, write_bvh

    if not progress(0.05):
        return False
    data = stick_bvh(doc.stick3d[selected(doc, options)], doc.settings.fps)
    if not progress(0.7):
        return False
    write_bvh(path, data)
    progress(1.0)
    return True


VIEWS = {"stick": "Stick Figure", "avatar": "Avatar", "both": "Side by Side"}


def document_pictures(doc, view: str, size: tuple[int, int], frames: slice | None = None):
    """RGB pictures of `frames` (default all): the 2D stick figure, the avatar (rendered
    offscreen as `stickanimator render` does) or both side by side, `size` each."""
    from ..io.video_export import StickPainter, side_by_side
    from . import render

    sel = frames if frames is not None else slice(0, doc.frame_count)
    f2 = doc.frames2d

    def sticks():
        return StickPainter(
            f2.parts[sel], f2.head_center[sel], f2.head_radius[sel], f2.eyes[sel], size
        ).frames()

    def avatars():
        no_gl = "the avatar cannot be drawn: this computer offers no OpenGL 3.3"
        return render.avatar_pictures(doc, sel, size, no_gl)

    if view == "stick":
        return sticks()
    if view == "avatar":
        return avatars()
    return side_by_side(sticks(), avatars())


def _picture_export(suffix: str, view: str):
    def run(doc, path: Path, progress: Progress, options: ExportOptions) -> bool:
        from ..io import video_export

        if not progress(0.01):
            return False
        size = options.size or video_export.SIZE_FOR[suffix]
        if suffix == ".mp4" and (size[0] % 2 or size[1] % 2):
            raise ValueError(f"an MP4 needs even sides, and {size[0]}x{size[1]} is not")
        frames = selected(doc, options)
        pictures = document_pictures(doc, view, size, frames)
        count = frames.stop - frames.start
        fps = doc.settings.fps
        if suffix == ".gif":
            return video_export.write_gif(path, pictures, count, fps, progress)
        if suffix == ".mp4":
            return video_export.write_mp4(path, pictures, count, fps, progress)
        pattern = video_export.sequence_pattern(path)
        numbers = range(frames.start, frames.stop)
        written = video_export.write_png_sequence(pattern, pictures, numbers, count, progress)
        return len(written) == count

    run.__doc__ = f"{VIEWS[view]} pictures as {suffix}"
    return run


_PICTURE_FORMATS = (
    (".gif", "GIF", "GIF animation (*.gif)"),
    (".mp4", "MP4 Video", "MP4 video (*.mp4)"),
    (".png", "PNG Sequence", "PNG pictures (*.png)"),
)

EXPORTS = (
    Export("Frames JSON…", "Frames JSON (*.json)", ".json", export_frames_json),
    Export("Animated GLB (Avatar)…", "glTF binary (*.glb)", ".glb", export_gltf),
    Export("BVH (Avatar Skeleton)…", "BVH motion (*.bvh)", ".bvh", export_avatar_bvh),
    Export("BVH (Stick Figure Skeleton)…", "BVH motion (*.bvh)", ".bvh", export_stick_bvh),
    *(
        Export(f"{name} ({VIEWS[view]})…", pattern, suffix, _picture_export(suffix, view), True)
        for suffix, name, pattern in _PICTURE_FORMATS
        for view in VIEWS
    ),
)


def traced_motion(clip: Path, every: int = 15) -> tuple[Animation, str]:
    """A BVH clip traced into an animation with a key every `every` frames (io.bvh_import),
    and the one-line report of how close the re-lifted animation comes to the clip. Raises
    ValueError (the BVH reader's and tracer's errors are ValueErrors) or OSError with one
    sentence."""
    from ..api import Animation
    from ..io.bvh import read_bvh
    from ..io.bvh_import import project_from_trace, relift_error, trace

    traced = trace(read_bvh(clip))
    anim = Animation(project_from_trace(traced, every))
    err = relift_error(traced, anim.stick3d())
    return anim, (
        f"Imported {clip.name}: {len(anim.project.keys)} keys; the animation is "
        f"{err['mean_3d']:.1f} % of the figure's height from the clip on average."
    )


def import_motion_dialog(window) -> None:
    """File ▸ Import Motion (BVH): pick a clip, trace it, pick where its project goes, open
    it. A clip that cannot be read is said so before anything is asked of its project."""
    from PySide6.QtWidgets import QApplication, QFileDialog

    clip, _ = QFileDialog.getOpenFileName(
        window, "Import Motion (BVH)", window.files.last_dir(), "BVH motion capture (*.bvh)"
    )
    if not clip:
        return
    window.show_message(f"Tracing {Path(clip).name}…")
    QApplication.processEvents()
    try:
        anim, report = traced_motion(Path(clip))
    except (OSError, ValueError) as exc:
        window.statusBar().clearMessage()  # not "Tracing …" under the error for 8 s
        window.show_error(f"Could not import {Path(clip).name}: {exc}")
        return
    window.statusBar().clearMessage()
    suggestion = str(Path(clip).with_suffix(".stick"))
    target, _ = QFileDialog.getSaveFileName(
        window, "Save the Imported Motion as a Project", suggestion, "StickAnimator (*.stick)"
    )
    if not target:
        return
    target_path = Path(target if target.lower().endswith(".stick") else target + ".stick")
    try:
        anim.save(target_path)
    except OSError as exc:
        window.show_error(f"Could not save {target_path.name}: {exc.strerror or exc}")
        return
    if window.files.open_path(target_path):
        window.show_message(report)
