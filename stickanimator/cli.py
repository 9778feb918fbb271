"""The command line: the desktop app, `export`, `inspect`, `render` and `import-bvh`.

Exit status 0 on success, 2 for bad input (one plain line on stderr), 1 for a bug.
"""

from __future__ import annotations

import argparse
import re
import sys
import traceback
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    pass

EXIT_OK, EXIT_BUG, EXIT_BAD_INPUT = 0, 1, 2


class BadInput(Exception):
    """Bad input from the user: reported as one line, exit status 2."""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="stickanimator",
        description="Animate a 3D character by drawing stick figures.",
        epilog="With no command, opens the desktop app (on PROJECT.stick if given).",
    )
    sub = p.add_subparsers(dest="command")
    ex = sub.add_parser("export", help="export the animation to a file")
    ex.add_argument("project", help="the .stick project")
    ex.add_argument(
        "-o",
        "--output",
        required=True,
        help="output file; its extension picks the format: .json (the frames export), .glb or "
        ".gltf (the animated avatar), .bvh, .gif, .mp4, .png (a numbered sequence)",
    )
    ex.add_argument(
        "--avatar",
        action="append",
        help="avatar file to use instead of the project's; give it several times for one "
        "file per avatar (named OUT_AVATAR.ext)",
    )
    ex.add_argument("--frames", help="frame range A:B (A included, B excluded)")
    ex.add_argument(
        "--skeleton",
        choices=("avatar", "stick"),
        default="avatar",
        help=".bvh: the avatar's skeleton (default) or the lifted stick figure as a skeleton",
    )
    ex.add_argument(
        "--view",
        choices=("stick", "avatar", "both"),
        default="stick",
        help=".gif/.mp4/.png: the 2D stick figure (default), the avatar, or both side by side",
    )
    ex.add_argument("--size", help=".gif/.mp4/.png: picture size WxH of each view")
    ins = sub.add_parser("inspect", help="show the skeleton mapping detected in an avatar")
    ins.add_argument("avatar", help="a .glb, .gltf, .vrm or .md5mesh file")
    ins.add_argument("--json", action="store_true", help="machine-readable output")
    ren = sub.add_parser("render", help="draw the avatar at one frame into a PNG")
    ren.add_argument("project", help="the .stick project")
    which = ren.add_mutually_exclusive_group(required=True)
    which.add_argument("--frame", help="the frame to draw, 0..duration-1")
    which.add_argument(
        "--frames", help="frames A:B, one PNG each: give -o a pattern such as out_%%04d.png"
    )
    ren.add_argument("-o", "--output", required=True, help="the .png file to write")
    ren.add_argument("--size", help="picture size WxH in pixels (default 960x720)")
    imp = sub.add_parser("import-bvh", help="turn a BVH motion capture clip into a project's keys")
    imp.add_argument("clip", help="the .bvh file")
    imp.add_argument("-o", "--output", required=True, help="the .stick project to write")
    imp.add_argument(
        "--every", default="15", help="a key every N frames of the project, at 30 fps (default 15)"
    )
    vid = sub.add_parser(
        "import-video",
        help="trace keys from a video or a photo (needs the video extra)",
        description="Trace a stick figure from each frame of a video (or one photo) and save "
        "the keys as a project. Needs: pip install 'stickanimator[video]'.",
    )
    vid.add_argument("media", help="a video (.mp4, .mov, .avi, ...) or a photo (.jpg, .png)")
    vid.add_argument("-o", "--output", required=True, help="the .stick project to write")
    vid.add_argument(
        "--every", help="also put a key every N frames (keys go where the motion changes anyway)"
    )
    vid.add_argument("--fps", help="the project's frames per second (default: the video's)")
    return p


def parse_frames(text: str | None, frame_count: int) -> slice:
    """'A:B' -> slice(A, B) within 0..frame_count; ':B', 'A:' and None allowed."""
    if text is None:
        return slice(0, frame_count)
    try:
        a_text, b_text = text.split(":")
        a = int(a_text) if a_text.strip() else 0
        b = int(b_text) if b_text.strip() else frame_count
    except ValueError:
        raise BadInput(f"--frames must look like A:B with whole numbers, got {text!r}") from None
    if 0 <= a <= frame_count and 0 <= b <= frame_count and b <= a:
        raise BadInput(
            f"--frames {text} holds no frame: A:B runs from frame A up to but not including B"
        )
    if not (0 <= a < b <= frame_count):
        raise BadInput(f"--frames {text} is outside the animation's frames 0:{frame_count}")
    return slice(a, b)


def parse_size(text: str | None, default: tuple[int, int], lo: int, hi: int) -> tuple[int, int]:
    """'WxH' -> (W, H), each within lo..hi; None gives `default`."""
    if text is None:
        return default
    match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", text)
    if match is None:
        raise BadInput(f"--size must look like WxH with whole numbers, e.g. 960x720, got {text!r}")
    width, height = int(match[1]), int(match[2])
    if not (lo <= width <= hi and lo <= height <= hi):
        raise BadInput(f"--size {width}x{height}: each side must be {lo} to {hi} pixels")
    return width, height


def _progress(message: str) -> None:
    if sys.stderr.isatty():
        print(f"\r{message}", end="", file=sys.stderr, flush=True)


EXPORT_SUFFIXES = (".json", ".glb", ".gltf", ".bvh", ".gif", ".mp4", ".png")


def cmd_export(args: argparse.Namespace) -> int:
    from .api import Animation
    from .io.stickfile import StickFileError

    out = Path(args.output)
    ext = out.suffix.lower()
    if ext not in EXPORT_SUFFIXES:
        raise BadInput(
            f"cannot export to {ext or 'a file without an extension'}: use one of "
            + ", ".join(EXPORT_SUFFIXES)
        )
    if not out.parent.is_dir():
        raise BadInput(f"cannot write {out}: the folder {out.parent} does not exist")
    try:
        anim = Animation.load(args.project)
    except StickFileError as exc:
        raise BadInput(f"{args.project}: {exc}") from None
    except OSError as exc:
        raise BadInput(f"cannot read {args.project}: {exc.strerror or exc}") from None
    frames = parse_frames(args.frames, anim.settings.duration_frames)
    _progress("evaluating frames…")
    anim.frames2d(), anim.stick3d()
    from . import cli_exports

    avatars = args.avatar or [None]
    targets = [out] if len(avatars) == 1 else cli_exports.per_avatar_paths(out, avatars)
    if len(avatars) > 1:  # every avatar usable before any file is written: all or none
        for avatar_path in avatars:
            anim.avatar_session.use_file(avatar_path)
    for avatar_path, target in zip(avatars, targets, strict=True):
        try:
            cli_exports.export_one(anim, target, avatar_path, frames, args, _bar(target))
        except OSError as exc:
            raise BadInput(f"cannot write {target}: {exc.strerror or exc}") from None
        _progress(f"wrote {target}\n")
    return EXIT_OK


def _bar(target: Path):
    """A progress callback drawing 'writing NAME  42%' on a terminal."""

    def progress(fraction: float) -> bool:
        _progress(f"writing {target.name} {int(100 * min(max(fraction, 0.0), 1.0)):3d}%")
        return True

    return progress


def cmd_import_bvh(args: argparse.Namespace) -> int:
    from . import cli_exports

    out = Path(args.output)
    if out.suffix.lower() != ".stick":
        raise BadInput(f"import-bvh writes a project: give -o a .stick file, not {out.name}")
    if not out.parent.is_dir():
        raise BadInput(f"cannot write {out}: the folder {out.parent} does not exist")
    try:
        every = int(args.every)
    except ValueError:
        raise BadInput(f"--every must be a whole number, got {args.every!r}") from None
    if every < 1:
        raise BadInput(f"--every must be 1 or more, got {every}")
    _progress("tracing…")
    report = cli_exports.import_bvh(Path(args.clip), out, every)
    _progress("")
    print(report)
    return EXIT_OK


def cmd_inspect(args: argparse.Namespace) -> int:
    from .io import avatar_export

    text, data = avatar_export.inspect_report(args.avatar)
    if args.json:
        import json

        print(json.dumps(data, indent=2, allow_nan=False))  # a NaN here is a bug, never output
    else:
        from .io.limits import shown

        # joint names come from the file: no terminal escapes reach the terminal
        print("\n".join(shown(line, 10_000) for line in text.splitlines()))
    return EXIT_OK


def cmd_render(args: argparse.Namespace) -> int:
    out = Path(args.output)
    if out.suffix.lower() != ".png":
        raise BadInput(f"render writes PNG: give -o a .png file, not {out.name}")
    if not out.parent.is_dir():
        raise BadInput(f"cannot write {out}: the folder {out.parent} does not exist")
    if args.frames is not None:
        return _render_range(args, out)
    try:
        frame = int(args.frame)
    except ValueError:
        raise BadInput(f"--frame must be a whole number, got {args.frame!r}") from None
    # Qt, the document and OpenGL load only for this command
    from . import cli_exports
    from .io.video_export import MAX_SIDE, MIN_SIDE
    from .ui import render

    size = parse_size(args.size, render.DEFAULT_SIZE, MIN_SIDE, MAX_SIDE)
    _progress("rendering…")
    from .io.stickfile import StickFileError

    try:
        render.render_png(args.project, frame, out, size, warn=cli_exports.warn)
    except StickFileError as exc:
        raise BadInput(f"{args.project}: {exc}") from None
    _progress(f"wrote {out}\n")
    return EXIT_OK


def _render_range(args: argparse.Namespace, out: Path) -> int:
    from . import cli_exports
    from .io.video_export import MAX_SIDE, MIN_SIDE, sequence_pattern
    from .ui import render

    text = args.frames
    try:
        a_text, b_text = text.split(":")
        frames = slice(int(a_text), int(b_text))
    except ValueError:
        raise BadInput(f"--frames must look like A:B with whole numbers, got {text!r}") from None
    pattern = sequence_pattern(out)
    try:
        pattern % 0
    except (TypeError, ValueError):
        raise BadInput(f"-o {out.name}: use one number field such as out_%04d.png") from None
    size = parse_size(args.size, render.DEFAULT_SIZE, MIN_SIDE, MAX_SIDE)
    count = frames.stop - frames.start

    def progress(fraction: float) -> bool:
        _progress(f"rendering {int(round(fraction * count))}/{count}")
        return True

    written = render.render_range(
        args.project, frames, pattern, size, progress, warn=cli_exports.warn
    )
    _progress(f"wrote {len(written)} pictures {pattern}\n")
    return EXIT_OK


def cmd_import_video(args: argparse.Namespace) -> int:
    from .io import video_import

    out = Path(args.output)
    if out.suffix.lower() != ".stick":
        raise BadInput(f"import-video writes a project: give -o a .stick file, not {out.name}")
    if not out.parent.is_dir():
        raise BadInput(f"cannot write {out}: the folder {out.parent} does not exist")
    every = _whole_number("--every", args.every, 1, 100_000)
    fps = _whole_number("--fps", args.fps, 1, 240)

    def progress(done: int, total: int) -> None:
        _progress(f"tracing frame {done} of about {total}…")

    try:
        result = video_import.import_media(args.media, every=every, fps=fps, progress=progress)
    except video_import.ImportRefused as exc:
        raise BadInput(str(exc)) from None
    _progress("\n")
    from .io.limits import shown

    for sentence in result.messages:
        print(f"stickanimator: {shown(sentence, 1000)}", file=sys.stderr)
    try:
        video_import.save(result, out)
    except OSError as exc:
        raise BadInput(f"cannot write {out}: {exc.strerror or exc}") from None
    print(
        f"wrote {out}: {len(result.project.keys)} keys over {result.project.settings.duration_frames} frames"
    )
    return EXIT_OK


def _whole_number(flag: str, text: str | None, lo: int, hi: int) -> int | None:
    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        raise BadInput(f"{flag} must be a whole number, got {text!r}") from None
    if not lo <= value <= hi:
        raise BadInput(f"{flag} must be from {lo} to {hi}, got {value}")
    return value


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    commands = {"export", "inspect", "render", "import-bvh", "import-video"}
    if not argv or (argv[0] not in commands and argv[0] not in ("-h", "--help")):
        if len(argv) > 1:
            _parser().parse_args(argv)  # reports the unknown words, exit 2
        from .app import run_app

        return run_app(argv, argv[0] if argv else None)
    args = _parser().parse_args(argv)
    # each layer raises its own error for bad input; here they become one line and exit 2
    from .cli_exports import ExportError
    from .io.avatar import AvatarError
    from .io.limits import shown, warnings_to_log
    from .io.stickfile import StickFileError

    bad_input: tuple[type[Exception], ...] = (BadInput, AvatarError, StickFileError, ExportError)
    if args.command == "render":  # export loads no widgets or OpenGL unless it draws
        from .ui.render import RenderError

        bad_input += (RenderError,)
    try:
        run = {
            "export": cmd_export,
            "inspect": cmd_inspect,
            "render": cmd_render,
            "import-bvh": cmd_import_bvh,
            "import-video": cmd_import_video,
        }
        with warnings_to_log():  # library warnings go to the log; stderr has one line
            return run[args.command](args)
    except bad_input as exc:
        # a message may quote a file's name or contents: no terminal escapes reach stderr
        print(f"stickanimator: {shown(exc, 1000)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("stickanimator: interrupted", file=sys.stderr)
        return 130
    except Exception:  # a bug: say so, with the details a report needs
        traceback.print_exc()
        print(
            "stickanimator: this is a bug; please report it with the lines above", file=sys.stderr
        )
        return EXIT_BUG
