"""The work behind `stickanimator export` (every format, picked by suffix) and
`stickanimator import-bvh`, kept out of cli.py so the argument handling stays small.

Bad input is refused with one sentence: `ExportError` here, or the layers' own errors
(io.avatar.AvatarError, ui.render.RenderError), which the CLI turns into exit status 2.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .api import Animation
from .core.mapping import Mapping
from .core.retarget import AvatarMotion
from .core.skeleton import Avatar

Progress = Callable[[float], bool]


class ExportError(Exception):
    """An export that cannot be made from what the user gave; str is one sentence."""


@dataclass(frozen=True)
class PosedAvatar:
    """An avatar, its mapping and its motion over the exported frames."""

    avatar: Avatar
    mapping: Mapping
    motion: AvatarMotion


def warn(sentence: str) -> None:
    from .io.limits import shown

    # a warning may quote a file's name: no terminal escapes reach stderr
    print(f"\rstickanimator: warning: {shown(sentence, 1000)}", file=sys.stderr)


def per_avatar_path(out: Path, avatar_path: str | None) -> Path:
    """OUT.ext -> OUT_AVATAR.ext, for one file per --avatar."""
    label = Path(avatar_path).stem if avatar_path else "default"
    return out.with_name(f"{out.stem}_{label}{out.suffix}")


def per_avatar_paths(out: Path, avatar_paths: list[str | None]) -> list[Path]:
    """One file per --avatar (`per_avatar_path`), numbered where two avatars share a name
    (a/hero.glb and b/hero.vrm: OUT_hero.ext, OUT_hero_2.ext), so none overwrites another."""
    targets: list[Path] = []
    for avatar_path in avatar_paths:
        target = first = per_avatar_path(out, avatar_path)
        n = 2
        while target in targets:
            target = first.with_name(f"{first.stem}_{n}{first.suffix}")
            n += 1
        targets.append(target)
    return targets


def posed_avatar(
    anim: Animation, avatar_path: str | None = None, frames: slice | None = None
) -> PosedAvatar:
    """The avatar posed on `frames` by the animation's avatar session (as in the app's view):
    `avatar_path` when given (AvatarError when it cannot be used), else the project's avatar,
    falling back to the default with a warning, else the default."""
    from .io.avatar import AvatarError

    session = anim.avatar_session
    session.use_file(avatar_path)  # None: the project's own
    if avatar_path is None and session.error:
        warn(f"{session.error} Exported on the default avatar instead.")
    loaded, motion = session.loaded, session.motion(frames)  # frames None: every frame
    if loaded is None or motion is None:  # not even the built-in avatar: a broken install
        raise AvatarError(session.error or "The default avatar cannot be loaded.")
    return PosedAvatar(loaded.avatar, loaded.mapping, motion)


def _project_name(anim: Animation) -> str:
    return anim.path.stem if anim.path is not None else "Untitled"


def export_one(
    anim: Animation,
    out: Path,
    avatar_path: str | None,
    frames: slice,
    args: argparse.Namespace,
    progress: Progress,
) -> None:
    """Write one export of `anim` on `frames` to `out`, its format from the suffix."""
    ext = out.suffix.lower()
    fps = anim.settings.fps
    try:
        if ext == ".json":
            from .io.frames_export import avatar_section, frames_document, write_frames

            posed = posed_avatar(anim, avatar_path, frames)
            avatar = avatar_section(posed.avatar, posed.motion, posed.mapping)
            doc = frames_document(fps, anim.frames2d(), anim.stick3d(), frames, avatar)
            write_frames(doc, out, progress)
        elif ext in (".glb", ".gltf"):
            from .io.gltf_export import write_animated_gltf

            posed = posed_avatar(anim, avatar_path, frames)
            write_animated_gltf(out, posed.avatar, posed.motion, fps, _project_name(anim), progress)
        elif ext == ".bvh":
            from .io.bvh_export import avatar_bvh, stick_bvh, write_bvh

            if args.skeleton == "stick":
                data = stick_bvh(anim.stick3d()[frames], fps)
            else:
                posed = posed_avatar(anim, avatar_path, frames)
                data = avatar_bvh(posed.avatar.skeleton, posed.motion, fps)
            progress(0.5)
            write_bvh(out, data)
        else:
            _export_pictures(anim, out, avatar_path, frames, args, progress)
    except ValueError as exc:
        raise ExportError(f"cannot export {out.name}: {exc}") from None
    progress(1.0)


def _export_pictures(
    anim: Animation,
    out: Path,
    avatar_path: str | None,
    frames: slice,
    args: argparse.Namespace,
    progress: Progress,
) -> None:
    from .cli import parse_size
    from .io import video_export

    ext = out.suffix.lower()
    size = parse_size(
        args.size, video_export.SIZE_FOR[ext], video_export.MIN_SIDE, video_export.MAX_SIDE
    )
    if ext == ".mp4" and (size[0] % 2 or size[1] % 2):
        raise ExportError(f"--size {size[0]}x{size[1]}: an MP4 needs even sides")
    f2 = anim.frames2d()

    def sticks():
        return video_export.StickPainter(
            f2.parts[frames],
            f2.head_center[frames],
            f2.head_radius[frames],
            f2.eyes[frames],
            size,
            mode="YCbCr" if ext == ".mp4" else "RGB",
        ).frames()

    def avatars():
        from .ui import render

        posed = posed_avatar(anim, avatar_path, frames)
        command = shlex.join(["stickanimator", *sys.argv[1:]])  # pasted into a shell as is
        no_gl = render.gui_application(command)
        return render.posed_pictures(
            posed.avatar, posed.mapping, posed.motion.world_matrices, size, no_gl
        )

    if args.view == "stick":
        pictures = sticks()
    elif args.view == "avatar":
        pictures = avatars()
    else:
        pictures = video_export.side_by_side(sticks(), avatars())
    count = frames.stop - frames.start
    try:
        if ext == ".gif":
            video_export.write_gif(out, pictures, count, anim.settings.fps, progress)
        elif ext == ".mp4":
            video_export.write_mp4(out, pictures, count, anim.settings.fps, progress)
        else:
            pattern = video_export.sequence_pattern(out)
            video_export.write_png_sequence(
                pattern, pictures, range(frames.start, frames.stop), count, progress
            )
    except Exception as exc:
        # drawing the avatar loaded ui.render only if this export shows it: its refusal
        # (no OpenGL, a size too large) is the user's one sentence
        render = sys.modules.get("stickanimator.ui.render")
        if render is not None and isinstance(exc, render.RenderError):
            raise ExportError(str(exc)) from None
        raise


def import_bvh(clip: Path, out: Path, every: int) -> str:
    """Trace `clip` into a project written to `out`; the report's text (keys, frames, the
    re-lifted animation's error over every frame)."""
    from .io.bvh import BVHError, read_bvh
    from .io.bvh_import import TraceError, project_from_trace, relift_error, trace

    try:
        motion = read_bvh(clip)
        traced = trace(motion)
    except (BVHError, TraceError) as exc:
        raise ExportError(
            f"{clip.name}: {exc}" if isinstance(exc, TraceError) else str(exc)
        ) from None
    anim = Animation(project_from_trace(traced, every))
    err = relift_error(traced, anim.stick3d())
    try:
        anim.save(out)
    except OSError as exc:
        raise ExportError(f"cannot write {out}: {exc.strerror or exc}") from None
    return (
        f"wrote {out}: {len(anim.project.keys)} keys over {traced.frame_count} frames at "
        f"{anim.settings.fps} fps (a key every {every}); the re-lifted animation is "
        f"{err['mean_3d']:.1f} % of the figure's height from the clip on average "
        f"(95 % of points within {err['p95_3d']:.1f} %; on the picture plane "
        f"{err['mean_2d']:.1f} %, {err['p95_2d']:.1f} %)"
    )
