"""The command line: the desktop app, `export`, `inspect` and `render`.

Exit status 0 on success, 2 for bad input (one plain line on stderr), 1 for a bug.
"""

from __future__ import annotations

import argparse
import re
import sys
import traceback
from pathlib import Path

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
        help="output file; its extension picks the format (.json: the frames export)",
    )
    ex.add_argument("--avatar", help="avatar file to use instead of the project's")
    ex.add_argument("--frames", help="frame range A:B (A included, B excluded)")
    ins = sub.add_parser("inspect", help="show the skeleton mapping detected in an avatar")
    ins.add_argument("avatar", help="a .glb, .gltf, .vrm or .md5mesh file")
    ins.add_argument("--json", action="store_true", help="machine-readable output")
    ren = sub.add_parser("render", help="draw the avatar at one frame into a PNG")
    ren.add_argument("project", help="the .stick project")
    ren.add_argument("--frame", required=True, help="the frame to draw, 0..duration-1")
    ren.add_argument("-o", "--output", required=True, help="the .png file to write")
    ren.add_argument("--size", help="picture size WxH in pixels (default 960x720)")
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


def cmd_export(args: argparse.Namespace) -> int:
    from .api import Animation
    from .io.stickfile import StickFileError

    out = Path(args.output)
    ext = out.suffix.lower()
    if ext != ".json":
        raise BadInput(
            f"cannot export to {ext or 'a file without an extension'}: use .json (the frames export)"
        )
    try:
        anim = Animation.load(args.project)
    except StickFileError as exc:
        raise BadInput(f"{args.project}: {exc}") from None
    except OSError as exc:
        raise BadInput(f"cannot read {args.project}: {exc.strerror or exc}") from None
    frames = parse_frames(args.frames, anim.settings.duration_frames)
    _progress("evaluating frames…")
    frames2d, stick3d = anim.frames2d(), anim.stick3d()
    avatar = _avatar_section(anim, args, frames, stick3d)
    from .io.frames_export import frames_document, write_frames

    _progress("writing…")
    try:
        write_frames(frames_document(anim.settings.fps, frames2d, stick3d, frames, avatar), out)
    except OSError as exc:
        raise BadInput(f"cannot write {out}: {exc.strerror or exc}") from None
    _progress(f"wrote {out}\n")
    return EXIT_OK


def _avatar_section(anim, args, frames: slice, stick3d) -> dict:
    """The frames export's `avatar` part, for --avatar, the project's avatar or the default
    (a project avatar that cannot be used falls back to the default, with a warning)."""
    from .io import avatar_export

    def warn(sentence: str) -> None:
        print(f"\rstickanimator: warning: {sentence}", file=sys.stderr)

    return avatar_export.frames_avatar_section(anim, args.avatar, frames, stick3d, BadInput, warn)


def cmd_inspect(args: argparse.Namespace) -> int:
    from .io import avatar_export

    text, data = avatar_export.inspect_report(args.avatar, BadInput)
    if args.json:
        import json

        print(json.dumps(data, indent=2))
    else:
        print(text)
    return EXIT_OK


def cmd_render(args: argparse.Namespace) -> int:
    out = Path(args.output)
    if out.suffix.lower() != ".png":
        raise BadInput(f"render writes PNG: give -o a .png file, not {out.name}")
    if not out.parent.is_dir():
        raise BadInput(f"cannot write {out}: the folder {out.parent} does not exist")
    try:
        frame = int(args.frame)
    except ValueError:
        raise BadInput(f"--frame must be a whole number, got {args.frame!r}") from None
    # Qt, the document and OpenGL load only for this command
    from .ui import render

    size = parse_size(args.size, render.DEFAULT_SIZE, render.MIN_SIDE, render.MAX_SIDE)
    _progress("rendering…")
    render.render_png(args.project, frame, out, size, BadInput)
    _progress(f"wrote {out}\n")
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
    for sentence in result.messages:
        print(f"stickanimator: {sentence}", file=sys.stderr)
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
    commands = {"export", "inspect", "render", "import-video"}
    if not argv or (argv[0] not in commands and argv[0] not in ("-h", "--help")):
        if len(argv) > 1:
            _parser().parse_args(argv)  # reports the unknown words, exit 2
        from .app import run_app

        return run_app(argv, argv[0] if argv else None)
    args = _parser().parse_args(argv)
    try:
        run = {
            "export": cmd_export,
            "inspect": cmd_inspect,
            "render": cmd_render,
            "import-video": cmd_import_video,
        }
        return run[args.command](args)
    except BadInput as exc:
        print(f"stickanimator: {exc}", file=sys.stderr)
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
